"""What sets the outlet composition curves of scenes 6.2 and 6.3: the segregation fluxes, or the
fill? (Evidence for issue #4 item 7, the 6.2 coarse/fine crossing.)

Kinematic closure, paper meshes, paper-mode coefficients (the case files). Two sweeps:

1. coefficients: every coefficient (D, S, P) times m = 0, 1, 10, 100, and S alone times 10, 100.
   For each: the largest outlet coarse weight fraction, the coarse/fine crossing times, the
   composition at the quartiles of discharged mass, and the L2 difference over time of the
   outlet weight-fraction curves from the m = 0 run (no segregation at all):
       diff = sqrt( mean_t sum_k (w_k(t) - w_k,m=0(t))^2 )
   A difference far below the curves' own variation says the fluxes do not shape the outlet.
2. fill (6.2 only): segregation-tester profiles of increasing contrast, coarse fraction per
   compartment from the axis to the wall, mapped with equal radial widths or equal areas
   (`fill.compartment_widths`), each with the blend's 40 wt% coarse as its mean.

Writes results/benchmarks/segregation_sensitivity.csv (with versions and CPU on every row).

    .venv/bin/python benchmarks/segregation_sensitivity.py
"""

import tempfile
from pathlib import Path

import h5py
import numpy as np

from benchmarks.environment import environment, write_table
from continuum.run import run_scene

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "results" / "benchmarks" / "segregation_sensitivity.csv"

MULTIPLIERS = [("all", 0.0), ("all", 1.0), ("all", 10.0), ("all", 100.0), ("S", 10.0), ("S", 100.0)]

# coarse weight fraction per compartment, axis to wall; mean 0.4 over the rings each maps to
FILLS_6_2 = [
    ("equal_radius", [0.19, 0.265, 0.34, 0.415, 0.49]),
    ("equal_radius", [0.10, 0.18, 0.28, 0.36, 0.604]),      # the case file's fill
    ("equal_radius", [0.05, 0.10, 0.20, 0.35, 0.70]),
    ("equal_radius", [0.03, 0.06, 0.12, 0.28, 0.80]),
    ("equal_area", [0.20, 0.30, 0.40, 0.50, 0.60]),
    ("equal_area", [0.10, 0.20, 0.40, 0.60, 0.70]),
    ("equal_area", [0.02, 0.10, 0.40, 0.70, 0.78]),
]


def outlet_curve(h5):
    with h5py.File(h5) as f:
        return f["outlet/sample_centres"][...], f["outlet/weight_fraction"][...]


def run(scene, overrides, workdir, tag):
    h5 = Path(workdir) / tag / f"{tag}.h5"       # one folder per result (continuum.run)
    summary = run_scene(REPO / "cases" / f"{scene}.yaml", h5, Path(workdir) / f"{tag}.json",
                        overrides=overrides)
    t, w = outlet_curve(h5)
    return summary, t, w


def row(scene, sweep, setting, summary, w, w_ref):
    ok = np.all(np.isfinite(w), axis=1) & np.all(np.isfinite(w_ref), axis=1)
    diff = float(np.sqrt(np.mean(np.sum((w[ok] - w_ref[ok]) ** 2, axis=1))))
    crossings = summary["outlet_crossing_times_s"]
    q = summary["outlet_composition_at_discharged_mass_quartiles"]
    first = summary["outlet_initial_weight_fractions"]
    coarse = next(iter(first))
    return {"scene": scene, "sweep": sweep, "setting": setting,
            "max_outlet_coarse": round(float(np.nanmax(w[:, 0])), 4),
            "crossings": "; ".join(f"{pair}: " + ",".join(f"{x:.1f}" for x in ts)
                                   for pair, ts in crossings.items()),
            "coarse_at_quartiles": ",".join(f"{q[k][coarse]:.4f}" for k in q),
            "l2_diff_from_no_segregation": f"{diff:.2e}",
            "retained_coarse": round(summary["retained_weight_fractions"][coarse], 4),
            **environment()}


def coefficient_sweep(scene, workdir):
    from continuum.io.case import load_case
    physics = load_case(REPO / "cases" / f"{scene}.yaml").params["physics"]
    base = {key: np.asarray(physics[key]) for key in
            ("diffusion_m2_s", "shear_segregation_m2_s", "percolation_m2_s")}
    rows, w_ref = [], None
    for which, m in MULTIPLIERS:
        overrides = {f"physics.{key}": (value * (m if which == "all" or key.startswith("shear")
                                                 else 1.0)).tolist()
                     for key, value in base.items()}
        summary, _, w = run(scene, overrides, workdir, f"{scene}_{which}{m:g}")
        if w_ref is None:
            w_ref = w
        rows.append(row(scene, "coefficients", f"{which} x{m:g}", summary, w, w_ref))
        print(rows[-1]["setting"], rows[-1]["max_outlet_coarse"], rows[-1]["crossings"],
              rows[-1]["l2_diff_from_no_segregation"], flush=True)
    return rows


def fill_sweep(workdir):
    rows = []
    for widths, coarse in FILLS_6_2:
        overrides = {"fill.compartment_widths": widths,
                     "fill.compartment_weight_fractions": [[c, 1.0 - c] for c in coarse]}
        summary, _, w = run("flat_binary_6_2", overrides, workdir, "fill")
        zero = {key: [0.0, 0.0] for key in
                ("physics.diffusion_m2_s", "physics.shear_segregation_m2_s", "physics.percolation_m2_s")}
        _, _, w0 = run("flat_binary_6_2", {**overrides, **zero}, workdir, "fill0")
        rows.append(row("flat_binary_6_2", "fill", f"{widths} coarse " + "/".join(f"{c:g}" for c in coarse),
                        summary, w, w0))
        print(rows[-1]["setting"], rows[-1]["max_outlet_coarse"], rows[-1]["crossings"], flush=True)
    return rows


def main():
    with tempfile.TemporaryDirectory() as workdir:
        rows = coefficient_sweep("flat_binary_6_2", workdir)
        rows += coefficient_sweep("conical_ternary_6_3", workdir)
        rows += fill_sweep(workdir)
    write_table(OUT, rows)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
