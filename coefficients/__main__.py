"""Command line of the coefficients stage:

    python -m coefficients MATERIAL TRAJECTORY.h5 OUTPUT.json [--figures DIR]
                           [--shear-gradient TRAJ.h5] [--gravity TRAJ.h5] [--blocks N]

(the same as `python -m coefficients.run`; see `coefficients/run.py`)."""

import sys

from coefficients.run import main

if __name__ == "__main__":
    sys.exit(main())
