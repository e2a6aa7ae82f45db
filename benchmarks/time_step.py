"""Benchmark: run time against error over time-step settings, and the paper-mode baseline
(issue #7 items 1-2), kinematic closure, paper meshes.

Settings per scene (6.2, 6.3):
- default: the adaptive step, Courant number time.cfl = 0.5 and the stability bounds;
- cfl 0.25, cfl 0.125: the same with a smaller Courant number;
- paper mode: time.max_step_s = 1e-3, the paper's maximum step (Table 1), which on these meshes
  is below every other bound, so every step is 1e-3 s, as the paper ran;
- reference: a fixed step 4x (6.2) or 2x (6.3) below the paper's, the time-step error reference.
For each: the wall time (median of repeats after a compiling run; one repeat for runs over 20 s),
steps, the L2 error over time of the outlet weight-fraction curves against the reference,
    err = sqrt( mean_t sum_k (w_k(t) - w_k,ref(t))^2 ),
the same norm against a finer mesh (4x for 6.2, 2x for 6.3, cfl 0.125), which is the total error
of the run (mesh plus step), and the species conservation error. The speed-up over the paper
mode is the wall time ratio; it is "at equal error" where the total errors agree, that is where
the step error is small against the mesh error. Writes results/benchmarks/time_step.csv (versions and CPU on every row).

    .venv/bin/python benchmarks/time_step.py [--scenes flat_binary_6_2 conical_ternary_6_3]
"""

import argparse
import statistics
from pathlib import Path

import numpy as np

from benchmarks.environment import environment, write_table
from benchmarks.segregation_mesh import run_once

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "results" / "benchmarks" / "time_step.csv"

SETTINGS = [("default", {}), ("cfl 0.25", {"time.cfl": 0.25}), ("cfl 0.125", {"time.cfl": 0.125}),
            ("paper mode", {"time.max_step_s": 1e-3})]
REFERENCE_STEP_S = {"flat_binary_6_2": 2.5e-4, "conical_ternary_6_3": 5e-4}
FINE_MESH = {"flat_binary_6_2": 4, "conical_ternary_6_3": 2}


def measure(name, overrides, repeats):
    wall, w, steps, cons, _ = run_once(name, 1, overrides)
    walls = [wall]
    if wall < 20.0:
        walls += [run_once(name, 1, overrides)[0] for _ in range(repeats - 1)]
    return statistics.median(walls), len(walls), w, steps, cons


def l2(w, w_ref):
    ok = np.all(np.isfinite(w), axis=1) & np.all(np.isfinite(w_ref), axis=1)
    return float(np.sqrt(np.mean(np.sum((w[ok] - w_ref[ok]) ** 2, axis=1))))


def scene_rows(name, repeats):
    run_once(name, 1, {"time.end_time_s": 1.0})          # compile
    ref_step = REFERENCE_STEP_S[name]
    _, _, w_ref, ref_steps, _ = measure(name, {"time.max_step_s": ref_step}, 1)
    _, w_fine, _, _, _ = run_once(name, FINE_MESH[name], {"time.cfl": 0.125})
    rows = []
    for label, overrides in SETTINGS:
        wall, n, w, steps, cons = measure(name, overrides, repeats)
        rows.append({"scene": name, "setting": label, "wall_time_median_s": round(wall, 4),
                     "repeats": n, "steps": steps, "outlet_l2_error_vs_reference": l2(w, w_ref),
                     "reference_step_s": ref_step,
                     "outlet_l2_error_vs_finer_mesh": l2(w, w_fine), "finer_mesh": FINE_MESH[name],
                     "species_conservation_error": cons,
                     **environment()})
        print(name, label, f"{wall:.3f} s", steps, f"{rows[-1]['outlet_l2_error_vs_reference']:.2e}",
              f"{rows[-1]['outlet_l2_error_vs_finer_mesh']:.2e}", flush=True)
    paper = next(r for r in rows if r["setting"] == "paper mode")
    for r in rows:
        r["speedup_over_paper_mode"] = round(paper["wall_time_median_s"] / r["wall_time_median_s"], 2)
        r["total_error_ratio_to_paper_mode"] = round(
            r["outlet_l2_error_vs_finer_mesh"] / paper["outlet_l2_error_vs_finer_mesh"], 4)
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=list(REFERENCE_STEP_S))
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    rows = []
    for name in args.scenes:
        rows += scene_rows(name, args.repeats)
    write_table(OUT, rows)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
