"""Benchmark: cost of the coefficient estimators against trajectory length.

Times `coefficients.analysis.analyse_shear_cell` (all Green-Kubo estimators, one species pair)
on synthetic Ornstein-Uhlenbeck binary cells of fixed particle count and growing frame count,
and records the wall time, the particle-frames processed and the recovered D against its truth.
Writes results/benchmarks/coefficients.csv with versions, CPU, thread count and date on every row.

    .venv/bin/python benchmarks/coefficients_cost.py [--particles 400] [--frames 500 1000 2000 4000]

Single-threaded numpy FFTs; numba compiles (cached) before the first timed run.
"""

import argparse
import datetime
import os
import platform
import time

import numba
import numpy as np
import scipy

from benchmarks.environment import write_table
from coefficients.analysis import analyse_shear_cell
from coefficients.synthetic import ornstein_uhlenbeck_cell

OUT = os.path.join(os.path.dirname(__file__), "..", "results", "benchmarks", "coefficients.csv")
CELL = dict(dt=1e-3, diameters=(5.2e-3, 2.6e-3), fractions=(0.2, 0.8), sigma=(0.03, 0.02),
            tau=(0.01, 0.008), shear_rate=10.0)


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--particles", type=int, default=400)
    p.add_argument("--frames", type=int, nargs="+", default=[500, 1000, 2000, 4000])
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    truth = [s**2 * t for s, t in zip(CELL["sigma"], CELL["tau"])]
    meta = {"date": datetime.datetime.now().isoformat(timespec="seconds"), "cpu": cpu_name(),
            "threads": os.environ.get("OMP_NUM_THREADS", "default"),
            "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__}
    ornstein_uhlenbeck_cell(n_particles=10, n_frames=10, **CELL)   # compile
    rows = []
    for n_frames in a.frames:
        traj = ornstein_uhlenbeck_cell(n_particles=a.particles, n_frames=n_frames, **CELL, seed=1)
        times = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            res = analyse_shear_cell(traj)
            times.append(time.perf_counter() - t0)
        for name, d_true in zip(res["names"], truth):
            d = res["species"][name].diffusion
            rows.append({**meta, "n_particles": a.particles, "n_frames": n_frames,
                         "particle_frames": a.particles * n_frames, "species": name,
                         "wall_time_s_min": min(times), "wall_time_s_median": float(np.median(times)),
                         "D_true_m2_s": d_true, "D_gk_m2_s": d.value if d.plateau_reached else "",
                         "D_stderr_m2_s": d.stderr if d.plateau_reached else "",
                         "plateau_reached": d.plateau_reached})
        print(f"{n_frames} frames: {min(times):.3f} s")
    write_table(OUT, rows)
    print("wrote", os.path.abspath(OUT))


if __name__ == "__main__":
    main()
