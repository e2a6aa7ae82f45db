"""Wall time of the momentum closure on the paper's meshes (Table 1) at 1x and 2x refinement.

For each scene a fixed stretch of discharge (`--seconds` of simulated time, from t = 0, with
transport and compaction) is timed after a warm-up run that compiles the numba kernels; the
median over `--repeats` is written with the per-step cost and the projected wall time of the
full discharge (steps = model discharge end / dt_max) to results/benchmarks/flow.csv, with the
package versions, CPU, threads and date.

    .venv/bin/python benchmarks/flow_benchmark.py [--seconds 1.0] [--repeats 3]
"""

import argparse
import csv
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

from continuum.geometry import FillSurface, Hopper  # noqa: E402
from continuum.grid import build_grid  # noqa: E402
from continuum.momentum import MomentumSolver  # noqa: E402
from continuum.momentum_discharge import run_discharge  # noqa: E402
from continuum.stagnant import StagnantZoneModel, number_mean_diameter  # noqa: E402
from continuum.viscosity import ViscosityParams  # noqa: E402

# name: (R_cyl, H_cyl, H_con, r_out, repose deg, rho_s, Q, diameters, wt, heap, n_r, n_z)
SCENES = {
    "6.1": (0.325, 0.94, 0.0, 0.0325, 34.0, 900.0, 0.98e-3, [5e-3], [1.0], False, 14, 40),
    "6.2": (0.275, 0.77, 0.0, 0.0375, 32.0, 825.0, 2.8e-3, [5.2e-3, 2.6e-3], [0.4, 0.6], False, 14, 20),
    "6.3": (0.40, 0.75, 0.65, 0.0375, 32.0, 825.0, 1.4e-3, [7.8e-3, 5.5e-3, 2.6e-3],
            [1 / 3, 1 / 3, 1 / 3], True, 18, 70),
}
PHI_MAX = 0.66


def build(name, refine):
    R, Hc, Hk, r_out, rep, rho, Q, d, w, heap, n_r, n_z = SCENES[name]
    repose = np.radians(rep)
    rim = Hk + Hc
    surface = FillSurface(rim, repose if heap else 0.0, R)
    top = surface.apex_height
    nz = n_z * refine
    extra = 2 * refine                                   # air rows above the fill
    dz = top / nz
    rb = r_out if Hk > 0 else R
    hopper = Hopper(R, Hc + (top - rim) + extra * dz, Hk, r_out, rb)
    grid = build_grid(hopper, surface, n_r * refine, nz + extra)
    B = number_mean_diameter(d, w)
    model = StagnantZoneModel.build(hopper, surface, repose, B, Q, 0.1)
    tc = model.critical_time(grid.r_centroid, grid.z_centroid)
    solver = MomentumSolver(grid, rho, ViscosityParams(repose, PHI_MAX), tc, Q)
    return grid, model, solver, PHI_MAX * grid.fill


def time_scene(name, refine, seconds, repeats):
    walls = []
    for k in range(repeats + 1):                         # k = 0 compiles and warms up
        grid, model, solver, phi0 = build(name, refine)
        t0 = time.perf_counter()
        res = run_discharge(solver, phi0, seconds, 0.5 * grid.z_faces[-1], PHI_MAX,
                            sample_every=10**9, settling_speed=0.2)
        if k > 0:
            walls.append(time.perf_counter() - t0)
    wall = float(np.median(walls))
    per_step = wall / res["n_steps"]
    full_steps = model.discharge_end_time / solver.max_step
    return dict(scene=name, refine=refine, n_r=grid.n_r, n_z=grid.n_z,
                unknowns=solver.n_unknowns, simulated_s=seconds, steps=res["n_steps"],
                factorisations=res["n_factorisations"], wall_median_s=round(wall, 4),
                ms_per_step=round(1e3 * per_step, 4),
                projected_full_discharge_s=round(per_step * full_steps, 1),
                model_discharge_end_s=round(model.discharge_end_time, 2))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=1.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--refine", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--scenes", nargs="+", default=list(SCENES))
    args = ap.parse_args(argv)
    env = dict(python=platform.python_version(), numpy=np.__version__, scipy=scipy.__version__,
               numba=numba.__version__, cpu=platform.processor() or platform.machine(),
               threads=os.environ.get("OMP_NUM_THREADS", str(os.cpu_count())),
               date=time.strftime("%Y-%m-%d %H:%M:%S"))
    rows = []
    for name in args.scenes:
        for refine in args.refine:
            row = dict(time_scene(name, refine, args.seconds, args.repeats), **env)
            print(row, flush=True)
            rows.append(row)
    out = ROOT / "results" / "benchmarks" / "flow.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(rows[0]))
        wr.writeheader()
        wr.writerows(rows)


if __name__ == "__main__":
    main()
