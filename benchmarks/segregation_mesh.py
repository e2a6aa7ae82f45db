"""Benchmark: run time against error of the outlet composition curves, kinematic closure.

For each paper scene with a mixture (6.2, 6.3) and mesh refinements 1x, 2x, 4x of the paper's
mesh: the wall time of the full discharge with segregation (median of repeats, after a first
run that compiles the numba kernels), and the L2 error over time of the outlet weight-fraction
curves against the finest mesh of the ladder:
    err = sqrt( mean_t sum_k (w_k(t) - w_k,finest(t))^2 )   (weight fractions, 0..1)
on the common sample times (401 samples over the discharge). Also the species conservation
error and the number of steps. Writes results/benchmarks/segregation_mesh.csv with versions,
CPU, thread count and date on every row.

    .venv/bin/python benchmarks/segregation_mesh.py [--scenes flat_binary_6_2 ...] [--levels 1 2 4] [--repeats 3]
"""

import argparse
import csv
import datetime
import os
import platform
import statistics
import time
from pathlib import Path

import numba
import numpy as np

from continuum.case import load_case
from continuum.coefficients_source import scene_coefficients
from continuum.discharge import simulate_kinematic
from continuum.grid import build_grid
from continuum.outlet import sample_outlet, weight_fractions
from continuum.run import build_model

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "results" / "benchmarks" / "segregation_mesh.csv"


def environment():
    cpu = platform.processor() or "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"date": datetime.date.today().isoformat(), "cpu": cpu,
            "numba_threads": numba.config.NUMBA_NUM_THREADS, "numpy": np.__version__,
            "numba": numba.__version__, "python": platform.python_version()}


def run_once(name, level):
    case = load_case(REPO / "cases" / f"{name}.yaml", {"mesh.refinement": level})
    start = time.perf_counter()
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
    model = build_model(case)
    end = 1.05 * model.discharge_end_time
    res = simulate_kinematic(case, grid, model, scene_coefficients(case), end)
    wall = time.perf_counter() - start
    _, mass, _ = sample_outlet(res.times, res.outlet_volume, end, 400, 1.0)
    init = res.initial.sum(axis=(1, 2))
    cons = float(np.max(np.abs(init - res.final.sum(axis=(1, 2)) - res.outlet_volume.sum(axis=0)) / init))
    return wall, weight_fractions(mass), res.stats["steps"], cons, case.mesh_shape


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs="+", default=["flat_binary_6_2", "conical_ternary_6_3"])
    ap.add_argument("--levels", nargs="+", type=int, default=[1, 2, 4])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    env = environment()
    rows = []
    for name in args.scenes:
        runs = {}
        for level in args.levels:
            run_once(name, level)  # compile / warm caches
            walls, last = [], None
            for _ in range(args.repeats if level < max(args.levels) else 1):
                wall, w, steps, cons, shape = run_once(name, level)
                walls.append(wall)
                last = (w, steps, cons, shape)
            runs[level] = (statistics.median(walls), *last)
        finest = runs[max(args.levels)][1]
        for level, (wall, w, steps, cons, shape) in runs.items():
            ok = ~np.isnan(w).any(axis=1) & ~np.isnan(finest).any(axis=1)
            err = float(np.sqrt(np.mean(np.sum((w[ok] - finest[ok]) ** 2, axis=1))))
            rows.append({"scene": name, "refinement": level, "n_r": shape[0], "n_z": shape[1],
                         "wall_time_median_s": round(wall, 4), "steps": steps,
                         "outlet_l2_error_vs_finest": err, "species_conservation_error": cons, **env})
            print(rows[-1])
    OUT.parent.mkdir(parents=True, exist_ok=True)
    with open(OUT, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    main()
