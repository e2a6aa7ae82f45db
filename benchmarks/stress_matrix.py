"""Stability stress matrix for both flow closures (issue 7 item 5).

Each case is a paper scene with overrides pushed past the paper's settings: time steps up to and
beyond the Courant limit (time.cfl up to 1, a forced time.max_step_s far above the stable step),
coefficients 100x the paper's, meshes up to 8x, tall-narrow and wide-shallow hoppers, steep and
shallow cones, an outlet nearly as wide as the hopper (kinematic closure, full discharges); and,
for the momentum closure, the first seconds of 6.1 and 6.2 with mu_max from 1e3 to 1e9 Pa s, a
step 10x the paper's or only Courant-limited, coefficients 100x, a 2x mesh, and full discharges
of 6.1, 6.2 (and, long, 6.3) at the Courant-limited step. A case passes when it either

- runs the full discharge with bounded fields: every species volume >= -1e-13 of the largest
  cell (round-off), compositions in [0, 1] (to 1e-12) in every cell holding more than 1e-9 of
  its volume (a cell emptied to round-off, ~1e-20 of its volume, has a composition that is
  round-off over round-off), no cell holding more material than the fill put in it (to 1e-9
  of the largest cell: the kinematic closure only takes material away; this is also the
  solids-fraction bound, phi_fill M / V <= the cell's initial value; the largest solids fraction
  at the start and the end are recorded, and must not exceed phi_max: the material tables are
  rescaled to the grid's fill so that cut cells at a cone wall hold exactly phi_max V), and each species
  conserved (initial = left + discharged) to 1e-10 relative; or
- is refused with a clear message (CaseError at validation, SolverError from the time loop).

Anything else (an exception of another kind, a NaN, a bound violated) is a failure. Writes
results/benchmarks/stress.csv and stress.md with outcome, conservation error, smallest species
volume, steps, step limits and wall time, and versions, CPU, threads and date.

    .venv/bin/python benchmarks/stress_matrix.py [--only NAME ...] [--skip-long]
(with --only or --skip-long the stored rows of the cases not run are kept.)
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from benchmarks.environment import environment, write_table, write_text
from continuum.errors import (
    CaseError,  # noqa: E402
    SolverError,
)
from continuum.io.case import load_case  # noqa: E402
from continuum.kinematic.discharge import simulate_kinematic  # noqa: E402
from continuum.momentum.closure import simulate_momentum  # noqa: E402
from continuum.run import build_model, scene_grid  # noqa: E402
from continuum.species.coefficients import scene_coefficients  # noqa: E402

OUT_CSV = REPO / "results" / "benchmarks" / "stress.csv"
OUT_MD = REPO / "results" / "benchmarks" / "stress.md"
CONSERVATION_TOL = 1e-10     # relative, per species
NEGATIVE_TOL = 1e-13         # of the largest cell volume (the solver's own check is per cell,
                             # 1e-13 of its volume plus its throughput in the step)
HOLDS_MATERIAL = 1e-9        # material fraction above which a cell's composition is checked
GAIN_TOL = 1e-9              # of the largest cell: material a cell may gain over its fill (drift)

B62, B63 = "flat_binary_6_2", "conical_ternary_6_3"
P62 = {"physics.diffusion_m2_s": [4.0e-8, 1.0e-8], "physics.shear_segregation_m2_s": [1.0e-6, 1.0e-7],
       "physics.percolation_m2_s": [0.0, 1.0e-10]}
P63 = {"physics.diffusion_m2_s": [2.0e-8, 1.0e-10, 1.0e-8],
       "physics.shear_segregation_m2_s": [1.0e-6, 1.0e-10, 1.0e-7],
       "physics.percolation_m2_s": [0.0, 0.0, 1.0e-10]}


def times100(paper):
    return {k: [100.0 * x for x in v] for k, v in paper.items()}


# (name, scene, overrides, long): long cases take minutes and are left out with --skip-long
CASES = [
    ("6.2 paper settings", B62, {}, False),
    ("6.2 cfl 0.9", B62, {"time.cfl": 0.9}, False),
    ("6.2 cfl 1.0", B62, {"time.cfl": 1.0}, False),
    ("6.2 cfl 1.0, max_step 1 s", B62, {"time.cfl": 1.0, "time.max_step_s": 1.0}, False),
    ("6.2 max_step 10 s (schema max)", B62, {"time.max_step_s": 10.0}, False),
    ("6.2 cfl 1.5 (beyond the limit)", B62, {"time.cfl": 1.5}, False),
    ("6.2 coefficients x100", B62, times100(P62), False),
    ("6.2 coefficients x100, cfl 1.0", B62, {**times100(P62), "time.cfl": 1.0}, False),
    ("6.2 mesh 2x", B62, {"mesh.refinement": 2}, False),
    ("6.2 mesh 4x", B62, {"mesh.refinement": 4}, False),
    ("6.2 mesh 8x", B62, {"mesh.refinement": 8}, True),
    ("6.2 mesh 4x, coefficients x100", B62, {**times100(P62), "mesh.refinement": 4}, True),
    ("tall-narrow (6.2 mixture, 0.15 x 1.5 m, outlet 0.03 m)", B62,
     {"geometry.cylinder_diameter_m": 0.15, "geometry.cylinder_height_m": 1.5,
      "geometry.outlet_diameter_m": 0.03, "discharge.flow_rate_m3_s": 2.0e-4,
      "mesh.n_r": 8, "mesh.n_z": 80}, False),
    ("wide-shallow (6.2 mixture, 2.0 x 0.3 m)", B62,
     {"geometry.cylinder_diameter_m": 2.0, "geometry.cylinder_height_m": 0.3,
      "mesh.n_r": 50, "mesh.n_z": 8}, False),
    ("outlet 0.50 m in a 0.55 m hopper", B62, {"geometry.outlet_diameter_m": 0.50}, False),
    ("outlet 0.54 m in a 0.55 m hopper", B62, {"geometry.outlet_diameter_m": 0.54}, False),
    ("6.3 paper settings", B63, {}, False),
    ("6.3 cfl 1.0, max_step 1 s", B63, {"time.cfl": 1.0, "time.max_step_s": 1.0}, False),
    ("6.3 coefficients x100", B63, times100(P63), False),
    ("6.3 mesh 2x", B63, {"mesh.refinement": 2}, True),
    ("steep cone (6.3, cone 2.0 m, half-angle 10 deg)", B63,
     {"geometry.cone_height_m": 2.0, "mesh.n_z": 120}, False),
    ("shallow cone (6.3, cone 0.1 m, half-angle 74 deg)", B63,
     {"geometry.cone_height_m": 0.1, "mesh.n_z": 40}, False),
    ("6.3 outlet 0.7 m in a 0.8 m hopper", B63, {"geometry.outlet_diameter_m": 0.70}, False),
]

# Momentum closure: the first seconds of 6.1 (the channel forms and reaches the top in 2.8 s) and
# of 6.2 with segregation, pushed past the paper's settings.
C61 = "consistency_6_1"
MOMENTUM = {"physics.flow_closure": "momentum", "mesh.headroom_cells": 4}
CASES += [
    (f"6.1 momentum, mu_max {mu:g} Pa s, 5 s", C61,
     {**MOMENTUM, "physics.mu_max_Pa_s": mu, "time.end_time_s": 5.0}, False)
    for mu in (1e3, 1e6, 1e9)
] + [
    ("6.1 momentum, max_step 1e-2 s (10x the paper's), 5 s", C61,
     {**MOMENTUM, "time.max_step_s": 1e-2, "time.end_time_s": 5.0}, False),
    ("6.1 momentum, cfl 1.0, max_step 1 s, 5 s", C61,
     {**MOMENTUM, "time.cfl": 1.0, "time.max_step_s": 1.0, "time.end_time_s": 5.0}, False),
    ("6.1 momentum, mesh 2x, 1 s", C61, {**MOMENTUM, "mesh.refinement": 2, "time.end_time_s": 1.0}, True),
    ("6.2 momentum, coefficients x100, 5 s", B62, {**MOMENTUM, **times100(P62), "time.end_time_s": 5.0}, False),
    ("6.2 momentum, mu_max 1e9 Pa s, 5 s", B62,
     {**MOMENTUM, "physics.mu_max_Pa_s": 1e9, "time.end_time_s": 5.0}, False),
    # full discharges at the Courant-limited step (the scene asks for it: time.max_step_s 1)
    ("6.1 momentum, Courant-limited (max_step 1 s), full discharge", C61,
     {**MOMENTUM, "time.max_step_s": 1.0}, False),
    ("6.2 momentum, Courant-limited (max_step 1 s), full discharge", B62,
     {**MOMENTUM, "time.max_step_s": 1.0}, False),
    ("6.2 momentum, Courant-limited, cfl 0.25, full discharge", B62,
     {**MOMENTUM, "time.max_step_s": 1.0, "momentum.cfl": 0.25}, False),
    ("6.2 momentum, Courant-limited, coefficients x100, full discharge", B62,
     {**MOMENTUM, **times100(P62), "time.max_step_s": 1.0}, False),
    ("6.3 momentum, Courant-limited (max_step 1 s), full discharge", B63,
     {**MOMENTUM, "time.max_step_s": 1.0}, True),
    # the two-rate step: velocity at Courant number 1, transport sub-stepped at 1/2
    ("6.2 momentum, two-rate step (momentum.cfl 1), full discharge", B62,
     {**MOMENTUM, "time.max_step_s": 1.0, "momentum.cfl": 1.0}, False),
    ("6.3 momentum, two-rate step (momentum.cfl 1), full discharge", B63,
     {**MOMENTUM, "time.max_step_s": 1.0, "momentum.cfl": 1.0}, False),
    ("6.1 momentum, two-rate step, mu_max 1e9 Pa s, 20 s", C61,
     {**MOMENTUM, "time.max_step_s": 1.0, "momentum.cfl": 1.0, "physics.mu_max_Pa_s": 1e9,
      "time.end_time_s": 20.0}, False),
]


def check_bounds(case, grid, res, momentum=False):
    """Problems with a finished run (empty list when bounded and conserving), and its numbers.
    The kinematic closure only takes material away, so no cell may gain any; the momentum flow
    moves material between cells, and the bound is the solids fraction phi_max."""
    problems = []
    vol_max = grid.volume.max()
    initial = res.initial.sum(axis=(1, 2))
    left = res.final.sum(axis=(1, 2))
    out = res.outlet_volume.sum(axis=0)
    # the momentum flow may push material out of the open top; it is counted, not hidden
    lost = np.asarray(res.stats.get("lost_through_top_m3", np.zeros_like(out)), float)
    cons = float(np.max(np.abs(initial - left - out - lost) / initial))
    finite = bool(np.isfinite(res.final).all() and np.isfinite(res.outlet_volume).all())
    m_min = float(res.final.min()) if finite else float("nan")
    if not finite:
        problems.append("non-finite species volumes")
    if not cons <= CONSERVATION_TOL:
        problems.append(f"species conservation error {cons:.3g} > {CONSERVATION_TOL:g}")
    if not m_min >= -NEGATIVE_TOL * vol_max:
        problems.append(f"negative species volume {m_min:.3g} m3")
    M = res.final.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        holds = M > HOLDS_MATERIAL * grid.volume
        c = res.final / np.where(holds, M, np.nan)[None]
        solids = case.fill_solids_fraction * np.stack([res.initial.sum(axis=0), M]) / np.where(
            grid.volume > 0, grid.volume, np.nan)[None]
    solids_max = (float(np.nanmax(solids[0])), float(np.nanmax(solids[1])))
    phi_max = case.params["mixture"]["max_packing_fraction"]
    if max(solids_max) > phi_max * (1.0 + 1e-9):
        problems.append(f"solids fraction {max(solids_max):.6g} above phi_max {phi_max:g}")
    gain = float(np.max(M - res.initial.sum(axis=0)))
    if not momentum and gain > GAIN_TOL * vol_max:
        problems.append(f"a cell holds {gain:.3g} m3 more material than the fill put in it")
    if np.nanmin(c, initial=0.0) < -1e-12 or np.nanmax(c, initial=0.0) > 1 + 1e-12:
        problems.append("composition outside [0, 1]")
    discharged = float(out.sum())
    return problems, cons, m_min, discharged, solids_max


def run_case(scene, overrides):
    """One stress run. Returns a dict: outcome ('ok', 'refused', 'FAILED'), message and numbers."""
    start = time.perf_counter()
    row = {"outcome": "", "message": "", "conservation_error": "", "min_species_volume_m3": "",
           "max_solids_fraction_initial": "", "max_solids_fraction_final": "",
           "discharged_fraction_of_model": "", "steps": "", "step_limited_by": "", "wall_time_s": ""}
    try:
        case = load_case(REPO / "cases" / f"{scene}.yaml", overrides)
        momentum = case.params["physics"]["flow_closure"] == "momentum"
        grid = scene_grid(case)
        model = build_model(case)
        end = case.params["time"]["end_time_s"] or 1.05 * model.discharge_end_time
        coefficients = scene_coefficients(case) if len(case.species) > 1 else None
        simulate = simulate_momentum if momentum else simulate_kinematic
        res = simulate(case, grid, model, coefficients, end)
    except (CaseError, SolverError) as err:
        row.update(outcome="refused", message=f"{type(err).__name__}: {err}")
    except Exception as err:   # anything else is a failure of the solver, recorded as such
        row.update(outcome="FAILED", message=f"{type(err).__name__}: {err}")
    else:
        problems, cons, m_min, discharged, solids_max = check_bounds(case, grid, res, momentum)
        row.update(max_solids_fraction_initial=solids_max[0], max_solids_fraction_final=solids_max[1],
                   outcome="FAILED" if problems else "ok", message="; ".join(problems),
                   conservation_error=cons, min_species_volume_m3=m_min,
                   discharged_fraction_of_model=discharged / model.end_vacated,
                   steps=res.stats["steps"],
                   step_limited_by=json.dumps({k: v for k, v in res.stats["step_limited_by"].items() if v}))
    row["wall_time_s"] = round(time.perf_counter() - start, 3)
    return row


def markdown(rows):
    # rows kept from earlier runs (--only, --skip-long) carry their own machine: name it per row
    lines = ["Stress matrix, both flow closures (the date, machine and numba thread count of "
             "each row are in its last column; its versions in stress.csv). "
             "`benchmarks/stress_matrix.py`; pass = bounded, conserving run or a clear refusal.", "",
             "| case | outcome | conservation error | min species volume (m³) | max solids fraction, start / end | steps | wall (s) | note | run |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        fmt = lambda x: f"{x:.3g}" if isinstance(x, float) else str(x)
        threads = int(float(r["numba_threads"]))
        lines.append(f"| {r['case']} | {r['outcome']} | {fmt(r['conservation_error'])} | "
                     f"{fmt(r['min_species_volume_m3'])} | "
                     f"{fmt(r['max_solids_fraction_initial'])} / {fmt(r['max_solids_fraction_final'])} | "
                     f"{r['steps']} | {r['wall_time_s']} | "
                     f"{r['message'] or r['step_limited_by']} | "
                     f"{r['date']}, {r['cpu']}, {threads} thread{'s' if threads > 1 else ''} |")
    return "\n".join(lines) + "\n"


def merge_rows(rows):
    """The stored rows with those of this run replacing theirs (same case name), in CASES
    order; stored numbers come back as floats."""
    import csv
    stored = {}
    if OUT_CSV.exists():
        with open(OUT_CSV, newline="") as f:
            for r in csv.DictReader(f):
                for k, v in r.items():
                    try:
                        r[k] = float(v) if k != "steps" or v == "" else int(v)
                    except (TypeError, ValueError):
                        pass
                stored[r["case"]] = r
    for r in rows:
        stored[r["case"]] = r
    order = {name: n for n, (name, *_) in enumerate(CASES)}
    merged = sorted(stored.values(), key=lambda r: order.get(r["case"], len(order)))
    columns = list(rows[0]) if rows else list(merged[0])
    return [{c: r.get(c, "") for c in columns} for r in merged]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", help="run only the cases whose name starts with one of these")
    ap.add_argument("--skip-long", action="store_true", help="leave out the cases that take minutes")
    args = ap.parse_args()
    env = environment()
    run_case(B62, {"time.end_time_s": 1.0})   # compile
    rows = []
    for name, scene, overrides, long in CASES:
        if args.skip_long and long:
            continue
        if args.only and not any(name.startswith(o) for o in args.only):
            continue
        row = {"case": name, "scene": scene, "overrides": json.dumps(overrides), **run_case(scene, overrides), **env}
        rows.append(row)
        print({k: row[k] for k in ("case", "outcome", "message", "conservation_error", "steps", "wall_time_s")},
              flush=True)
    if args.only or args.skip_long:                 # keep the rows of the cases not run
        rows = merge_rows(rows)
    write_table(OUT_CSV, rows)
    write_text(OUT_MD, markdown(rows))
    bad = [r["case"] for r in rows if r["outcome"] == "FAILED"]
    if bad:
        print("FAILED:", bad)
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
