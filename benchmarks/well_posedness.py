"""Benchmark: does the momentum closure's early outlet curve converge with the mesh, with the
paper's flowing-zone law and with a Newtonian floor under it?

Scene 6.2 (`flow_ladder` settings "courant": Courant-limited step) with the momentum closure,
the first 12 s of the discharge (the fines-rich axis column drains and the second compartment
reaches the outlet), on the 1x, 2x and 4x meshes, twice:

- "drucker_prager": the paper's law, mu_fl = p sin(phi_r) / (phi_max |gamma_dot|) regularised,
  floor momentum.mu_min_Pa_s = 1 Pa s (the default): rate-independent friction;
- "newtonian_floor": the same with mu_min_Pa_s = 5000 Pa s, 5 to 40 times the Drucker-Prager
  value over most of the young channel (over its fully flowing cells at 2, 5 and 8 s on the
  1x mesh: median 120-260 Pa s, 90th percentile 900-990 Pa s), so the flowing zone is close
  to a Newtonian fluid.

Incompressible flow with rate-independent friction is ill-posed in unsteady flow (Schaeffer
1987; Barker, Schaeffer, Shearer & Gray, arXiv:1610.05135): if that is why the 6.2 outlet
curves converge slowly (`flow_ladder.md`), the Newtonian floor should converge and the paper's
law should not. Records the coarse weight fraction at the outlet at a few times and the L2
difference of the curves (48 intervals of 0.25 s) between successive meshes, with the observed
order log2(d_1x-2x / d_2x-4x). Writes results/benchmarks/well_posedness.csv.

    .venv/bin/python benchmarks/well_posedness.py
"""

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.environment import environment, write_table  # noqa: E402
from benchmarks.flow_ladder import SETTINGS, scene_case  # noqa: E402
from continuum.io.outlet import sample_outlet, weight_fractions  # noqa: E402
from continuum.momentum.closure import build_momentum_grid, simulate_momentum  # noqa: E402
from continuum.run import build_model  # noqa: E402
from continuum.species.coefficients import scene_coefficients  # noqa: E402

OUT = ROOT / "results" / "benchmarks" / "well_posedness.csv"
END_S, INTERVALS = 12.0, 48
TIMES_S = (2.0, 4.5, 6.4, 7.7, 9.6, 11.5)
LAWS = {"drucker_prager": 1.0, "newtonian_floor": 5000.0}     # momentum.mu_min_Pa_s
MESHES = (1, 2, 4)


def early_curve(refine, mu_min):
    """(interval centres s, outlet weight fractions (n, 2), wall s) of 6.2's first END_S."""
    case = scene_case("6.2", refine, {**SETTINGS["courant"], "momentum.mu_min_Pa_s": mu_min})
    start = time.perf_counter()
    grid, model = build_momentum_grid(case), build_model(case)
    res = simulate_momentum(case, grid, model, scene_coefficients(case), END_S)
    edges, mass, _ = sample_outlet(res.times, res.outlet_volume, END_S, INTERVALS, 1.0)
    return 0.5 * (edges[1:] + edges[:-1]), weight_fractions(mass), time.perf_counter() - start


def main():
    env = environment()
    rows = []
    for law, mu_min in LAWS.items():
        curves = {k: early_curve(k, mu_min) for k in MESHES}
        diffs = {k: float(np.sqrt(np.mean(np.sum((curves[k][1] - curves[2 * k][1]) ** 2, axis=1))))
                 for k in MESHES[:-1]}
        order = float(np.log2(diffs[1] / diffs[2]))
        for k in MESHES:
            t, w, wall = curves[k]
            row = {"law": law, "mu_min_Pa_s": mu_min, "refinement": k, "wall_time_s": round(wall, 2),
                   **{f"coarse_at_{T:g}_s": round(float(np.interp(T, t, w[:, 0])), 4)
                      for T in TIMES_S},
                   "l2_diff_vs_next_finer": diffs.get(k, ""),
                   "observed_order_1x_2x_4x": round(order, 2), **env}
            rows.append(row)
            print({c: row[c] for c in list(row)[:10]}, flush=True)
    write_table(OUT, rows)


if __name__ == "__main__":
    main()
