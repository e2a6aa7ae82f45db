"""Benchmark: first-run cost of the numba kernels (compilation) against a cached run, scene 6.2,
both flow closures.

Every kernel is `@njit`: the first run on a machine compiles them and writes the
cache; later runs load it. Each measurement is a fresh Python process running the full discharge
with segregation of scene 6.2 on the paper mesh (`CHILD` below), with the kinematic closure
(`cases/flat_binary_6_2.yaml`) and with the momentum closure (`cases/flat_binary_6_2_momentum.yaml`
at the Courant-limited step, time.max_step_s = 1, so that the discharge itself is short against
the compilation), timed from the process start (imports included) and, inside, for the discharge
alone:

- cold:   NUMBA_CACHE_DIR set to an empty temporary directory (compiles everything);
- cached: the same directory again, now filled (loads the cache);
- warm:   a second discharge in the same process (what the mesh benchmark calls "after
          compilation").
Repeats each, reports medians and the cold/cached ratio, with versions, CPU, threads and date.
Writes results/benchmarks/compile.csv.

    .venv/bin/python benchmarks/compile_cost.py [--repeats 3] [--closures kinematic momentum]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "results" / "benchmarks" / "compile.csv"

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
sys.path.insert(0, sys.argv[1])
from continuum.io.case import load_case
from continuum.species.coefficients import scene_coefficients
from continuum.run import build_model
if sys.argv[2] == "momentum":
    from continuum.momentum.closure import build_momentum_grid, simulate_momentum as simulate
    t_import = time.perf_counter() - t0
    case = load_case(sys.argv[1] + "/cases/flat_binary_6_2_momentum.yaml", {"time.max_step_s": 1})
    grid = build_momentum_grid(case)
else:
    from continuum.kinematic.discharge import simulate_kinematic as simulate
    from continuum.hopper.grid import build_grid
    t_import = time.perf_counter() - t0
    case = load_case(sys.argv[1] + "/cases/flat_binary_6_2.yaml")
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
model = build_model(case)
co = scene_coefficients(case)
end = 1.05 * model.discharge_end_time
t1 = time.perf_counter()
first = simulate(case, grid, model, co, end)
t_first = time.perf_counter() - t1
t2 = time.perf_counter()
second = simulate(case, grid, model, co, end)
t_second = time.perf_counter() - t2
print(json.dumps({"import_s": t_import, "first_discharge_s": t_first, "second_discharge_s": t_second,
                  "process_s": time.perf_counter() - t0, "steps": first.stats["steps"]}))
"""


def child(cache_dir, closure):
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", CHILD, str(REPO), closure], env=env, check=True,
                         capture_output=True, text=True).stdout
    result = json.loads(out.strip().splitlines()[-1])
    result["wall_with_interpreter_s"] = time.perf_counter() - start
    return result


def main():
    from benchmarks.environment import environment, write_table
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--closures", nargs="+", choices=("kinematic", "momentum"),
                    default=["kinematic", "momentum"])
    args = ap.parse_args()
    env = environment()
    med = lambda runs, key: statistics.median(r[key] for r in runs)
    rows = []
    for closure in args.closures:
        cold, cached = [], []
        for _ in range(args.repeats):
            with tempfile.TemporaryDirectory() as cache_dir:
                cold.append(child(cache_dir, closure))
                cached.append(child(cache_dir, closure))
        pair = []
        for name, runs in (("cold (empty NUMBA_CACHE_DIR)", cold), ("cached", cached)):
            pair.append({"scene": "flat_binary_6_2", "closure": closure, "run": name,
                         "repeats": len(runs),
                         "process_wall_median_s": round(med(runs, "wall_with_interpreter_s"), 3),
                         "import_median_s": round(med(runs, "import_s"), 3),
                         "first_discharge_median_s": round(med(runs, "first_discharge_s"), 3),
                         "warm_discharge_median_s": round(med(runs, "second_discharge_s"), 4),
                         "steps": runs[0]["steps"], "load_average_1min": os.getloadavg()[0],
                         **env})
        ratio = pair[0]["process_wall_median_s"] / pair[1]["process_wall_median_s"]
        for row in pair:
            row["cold_over_cached_process_ratio"] = round(ratio, 2)
            print(row, flush=True)
        rows += pair
    write_table(OUT, rows)


if __name__ == "__main__":
    main()
