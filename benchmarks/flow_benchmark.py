"""Wall time of the momentum closure on the paper's meshes (Table 1) at 1x and 2x refinement.

Each scene runs as `python -m continuum run` runs it (cases/*.yaml with physics.flow_closure =
momentum, mesh.headroom_cells = 4, mesh.refinement = k; the paper's segregation coefficients for
the mixtures) through `momentum.closure.simulate_momentum`, for a fixed stretch of discharge
(`--seconds` of simulated time from t = 0, with transport, segregation and compaction), after a
warm-up run that compiles the numba kernels; the median over `--repeats` is written with the
per-step cost and the projected wall time of the full discharge (steps = model discharge end /
median dt) to results/benchmarks/flow.csv, with the package versions, CPU, threads and date.
`--paper-mode` adds, per scene and refinement, the same stretch with time.max_step_s = 1e-3 and
momentum.viscosity_interval = 1 (viscosity and factorisation every step, as the paper's
solver did) and its wall-time ratio to the default settings.

    .venv/bin/python benchmarks/flow_benchmark.py [--seconds 0.5] [--repeats 3] [--paper-mode]
"""

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numba  # noqa: E402
import scipy  # noqa: E402

from benchmarks.environment import write_table  # noqa: E402
from continuum.io.case import load_case  # noqa: E402
from continuum.momentum.closure import build_momentum_grid, simulate_momentum  # noqa: E402
from continuum.run import build_model  # noqa: E402
from continuum.species.coefficients import scene_coefficients  # noqa: E402

SCENES = {"6.1": "consistency_6_1", "6.2": "flat_binary_6_2", "6.3": "conical_ternary_6_3"}
PAPER_MODE = {"time.max_step_s": 1e-3, "momentum.viscosity_interval": 1}


def scene_case(name, refine, overrides=None):
    ov = {"physics.flow_closure": "momentum", "mesh.headroom_cells": 4,
          "mesh.refinement": refine}
    ov.update(overrides or {})
    return load_case(str(ROOT / "cases" / f"{SCENES[name]}.yaml"), ov)


def time_scene(name, refine, seconds, repeats, overrides=None):
    walls = []
    for k in range(repeats + 1):                         # k = 0 compiles and warms up
        case = scene_case(name, refine, overrides)
        grid = build_momentum_grid(case)
        model = build_model(case)
        coefficients = scene_coefficients(case) if len(case.species) > 1 else None
        t0 = time.perf_counter()
        res = simulate_momentum(case, grid, model, coefficients, seconds)
        if k > 0:
            walls.append(time.perf_counter() - t0)
    st = res.stats
    wall = float(np.median(walls))
    per_step = wall / st["steps"]
    full_steps = model.discharge_end_time / st["median_step_s"]
    return dict(scene=name, refine=refine, n_r=grid.n_r, n_z=grid.n_z,
                mode="paper" if overrides else "default",
                viscosity_interval=st["viscosity_interval"], simulated_s=seconds,
                steps=st["steps"], factorisations=st["factorisations"],
                median_step_s=st["median_step_s"], wall_median_s=round(wall, 4),
                ms_per_step=round(1e3 * per_step, 4),
                projected_full_discharge_s=round(per_step * full_steps, 1),
                model_discharge_end_s=round(model.discharge_end_time, 2))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=0.5)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--refine", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--scenes", nargs="+", default=list(SCENES))
    ap.add_argument("--paper-mode", action="store_true")
    args = ap.parse_args(argv)
    env = dict(python=platform.python_version(), numpy=np.__version__, scipy=scipy.__version__,
               numba=numba.__version__, cpu=platform.processor() or platform.machine(),
               threads=os.environ.get("OMP_NUM_THREADS", str(os.cpu_count())),
               date=time.strftime("%Y-%m-%d %H:%M:%S"))
    rows = []
    for name in args.scenes:
        for refine in args.refine:
            base = time_scene(name, refine, args.seconds, args.repeats)
            base["wall_ratio_to_default"] = 1.0
            rows.append(dict(base, **env))
            print(rows[-1], flush=True)
            if args.paper_mode:
                paper = time_scene(name, refine, args.seconds, args.repeats, PAPER_MODE)
                paper["wall_ratio_to_default"] = round(paper["wall_median_s"]
                                                       / base["wall_median_s"], 2)
                rows.append(dict(paper, **env))
                print(rows[-1], flush=True)
    write_table(ROOT / "results" / "benchmarks" / "flow.csv", rows)


if __name__ == "__main__":
    main()
