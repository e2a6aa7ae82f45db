"""Command line: run one shear cell. `python -m dem MATERIAL.yaml OUT.h5 [--size] [--cell-kind] [--procs]`."""

import argparse
import json
import signal
import sys

from dem import LiggghtsError, MaterialError, RunCheckError, run_cell
from dem.deck import CELL_KINDS, SIZES


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m dem", description=__doc__)
    parser.add_argument("material", help="material file, dem/materials/<name>.yaml")
    parser.add_argument("out", help="trajectory to write (.h5)")
    parser.add_argument("--size", default="default", choices=list(SIZES))
    parser.add_argument("--cell-kind", default="shear", choices=list(CELL_KINDS))
    parser.add_argument("--procs", type=int, default=1, help="MPI ranks (1 = serial)")
    parser.add_argument("--liggghts-log", default=None, help="keep LIGGGHTS' screen output here")
    args = parser.parse_args(argv)
    # a cancelled Snakemake job sends SIGTERM: exit through Python so that LIGGGHTS is stopped and
    # the scratch directory with the raw dump is removed
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    try:
        summary = run_cell(args.material, args.out, size=args.size, cell_kind=args.cell_kind,
                           n_procs=args.procs, log_path=args.liggghts_log)
    except (MaterialError, LiggghtsError, RunCheckError) as err:
        print(f"dem: {type(err).__name__}: {err}", file=sys.stderr)
        return 1
    print(json.dumps(summary, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
