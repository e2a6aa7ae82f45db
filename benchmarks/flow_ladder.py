"""Benchmark: run time against error of the momentum closure, over meshes and time-step settings
(issue #7 items 1-2 for the momentum closure; the kinematic ladders are `segregation_mesh.py`
and `time_step.py`).

Each point is a full discharge (to 1.1 x the stagnant-zone model's end) of a paper scene with
physics.flow_closure = momentum and mesh.headroom_cells = 4 (`flow_benchmark.scene_case`, the
path `python -m continuum run` takes), with segregation for the mixtures, at mesh refinement k
(1x = the paper's mesh) and one of the step settings:
- paper: time.max_step_s = 1e-3 and momentum.viscosity_interval = 1 (fixed 1e-3 s step, viscosity
  and factorisation every step, as the paper ran);
- default: the 1e-3 s cap of the paper's Table 1, viscosity renewed every 20 steps;
- courant: time.max_step_s = 1 (the scene asks for the Courant-limited step), Courant number 0.5;
- cfl 0.25: the same with momentum.cfl = 0.25;
- fast: the velocity field updated at Courant number 1 (momentum.cfl = 1), the transport in two
  sub-steps at 1/2 each (`momentum.closure`, "Time step").
Per point: wall time (grid, model and the run; median of 3 where the first run took < 20 s,
else that single run: column wall_time_stat), steps, median step, factorisations;
- discharge end: the first time after which the bulk-material outflow stays below Q / 2
  (`momentum.discharge.discharge_end`, as `flow_scene_6_1`), on 400 equal intervals of the run,
  against the paper's end (6.1: 250 s; 6.2: 57.3 s, the middle of the 54.6-60 s it gives; 6.3:
  360 s) and the stagnant-zone model's own end;
- flowing-zone width (`momentum.discharge.flow_diagnostics`, speed above 1e-3 of the outlet
  speed, sampled 400 times) against the stagnant-zone model's width at the same level: 6.1 at
  0.47 m for t <= 160 s (the paper's comparison); 6.2 at half the fill height (0.385 m) and 6.3 at
  the middle of its cylinder (1.025 m; half its fill height is the cylinder-cone junction), both
  for t <= 0.64 x the model's end (6.1's 160 of 250 s); always after the model's channel has
  reached the surface and while the level holds a stagnant annulus; max and mean relative error;
- outlet weight-fraction curves (6.2, 6.3; 400 intervals): the L2 error over time,
  sqrt(mean_t sum_k (w_k - w_k,ref)^2), against the scene's finest run (highest refinement,
  smallest step of those run), against the paper mode on the same mesh (the step error), and
  against the next finer mesh at the same setting, with the observed order
  p = log2(e_h / e_h/2) where three meshes exist; the first two also over the discharge only
  (intervals ending before both runs' discharge end, "_discharging": the trickle after the end
  carries a few crumbs whose weight fractions dominate the full-window norm);
- volume and species conservation (initial = inside + outlet + lost through the top), the
  solids balance and the largest phi-species deviation removed per step.
Every row records the commit (with "+dirty" when tracked files differ from it), a hash of the
continuum/ sources, the load average, versions, CPU and thread count. The outlet curves are kept
in results/benchmarks/raw/flow_ladder/ so that a later invocation (another scene, a finer mesh)
recomputes every row's errors against the finest run. Writes results/benchmarks/flow_ladder.csv
and its summary flow_ladder.md (tables regenerated; the notes at its end are kept).

    .venv/bin/python benchmarks/flow_ladder.py [--points 6.2:1:courant 6.2:2:courant ...]
    .venv/bin/python benchmarks/flow_ladder.py --tables-only     # errors from the stored curves
"""

import argparse
import csv
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.environment import environment, write_table, write_text  # noqa: E402
from benchmarks.flow_benchmark import PAPER_MODE, scene_case  # noqa: E402
from benchmarks.time_step import l2  # noqa: E402
from common import versioning  # noqa: E402
from common.jit import source_hash  # noqa: E402
from continuum.io.outlet import sample_outlet, weight_fractions  # noqa: E402
from continuum.momentum.closure import build_momentum_grid, simulate_momentum  # noqa: E402
from continuum.momentum.discharge import discharge_end, flow_diagnostics  # noqa: E402
from continuum.run import build_model  # noqa: E402
from continuum.species.coefficients import scene_coefficients  # noqa: E402

OUT = ROOT / "results" / "benchmarks" / "flow_ladder.csv"
RAW = ROOT / "results" / "benchmarks" / "raw" / "flow_ladder"
SETTINGS = {"paper": PAPER_MODE, "default": {},
            "courant": {"time.max_step_s": 1.0},
            "cfl 0.25": {"time.max_step_s": 1.0, "momentum.cfl": 0.25},
            "fast": {"time.max_step_s": 1.0, "momentum.cfl": 1.0}}
STEP_ORDER = ["paper", "default", "cfl 0.25", "courant", "fast"]     # smallest step first
PAPER_END_S = {"6.1": 250.0, "6.2": 57.3, "6.3": 360.0}
WIDTH_LEVEL_M = {"6.1": 0.47, "6.2": 0.385, "6.3": 1.025}
WIDTH_UNTIL = {"6.1": lambda end: 160.0, "6.2": lambda end: 0.64 * end,
               "6.3": lambda end: 0.64 * end}
SAMPLES = 400
REPEAT_BELOW_S = 20.0
# the default plan, cheapest first; about 50 min on the shared 2-core machine (see flow_ladder.md)
PLAN = ["6.2:1:courant", "6.2:1:cfl 0.25", "6.2:1:default", "6.2:1:paper",
        "6.1:1:courant", "6.1:1:cfl 0.25", "6.1:1:default", "6.1:1:paper",
        "6.3:1:courant", "6.3:1:cfl 0.25", "6.3:1:default",
        "6.2:2:courant", "6.2:2:cfl 0.25", "6.2:2:default",
        "6.2:4:courant", "6.1:2:courant"]


def code_version():
    """(short commit, with '-dirty' when tracked files differ; hash of the continuum/ sources)."""
    version = versioning.code_version()
    return version[:12] + ("-dirty" if version.endswith("-dirty") else ""), \
        source_hash(packages=("continuum",))


def run_point(scene, refine, setting):
    """One full discharge: (wall s, result dict of the curves and numbers)."""
    case = scene_case(scene, refine, SETTINGS[setting])
    start = time.perf_counter()
    grid = build_momentum_grid(case)
    model = build_model(case)
    coefficients = scene_coefficients(case) if len(case.species) > 1 else None
    end = 1.1 * model.discharge_end_time
    level, packing = WIDTH_LEVEL_M[scene], case.fill_solids_fraction
    samples = {"t": [], "width": []}
    next_t = [0.0]

    def monitor(t, solver, phi, flowing):           # every step; samples at SAMPLES times
        if t >= next_t[0]:
            next_t[0] += end / SAMPLES
            samples["t"].append(t)
            samples["width"].append(flow_diagnostics(solver, phi, flowing, level, packing)["width_1e-3"])

    res = simulate_momentum(case, grid, model, coefficients, end, monitor=monitor, monitor_every=1)
    wall = time.perf_counter() - start
    edges, mass, _ = sample_outlet(res.times, res.outlet_volume, end, SAMPLES, 1.0)
    rate = mass.sum(axis=1) / np.diff(edges)                  # bulk material, m^3/s
    t_w = np.asarray(samples["t"])
    width = np.asarray(samples["width"], float)
    model_width = model.level_width(level, t_w)
    window = ((t_w > model.channel_reaches_surface_time)
              & (t_w <= WIDTH_UNTIL[scene](model.discharge_end_time))
              & np.isfinite(width) & np.isfinite(model_width) & (model_width > 0))
    werr = np.abs(width[window] / model_width[window] - 1.0)
    st = res.stats
    initial = res.initial.sum(axis=(1, 2))
    lost = np.asarray(st["lost_through_top_m3"])
    residual = initial - res.final.sum(axis=(1, 2)) - res.outlet_volume.sum(axis=0) - lost
    return wall, {
        "n_r": grid.n_r, "n_z": grid.n_z, "steps": st["steps"],
        "median_step_s": st["median_step_s"], "max_step_s": st["max_step_s"],
        "factorisations": st["factorisations"], "viscosity_interval": st["viscosity_interval"],
        "cfl": st["cfl"], "end": discharge_end(edges[1:], rate, case.flow_rate),
        "model_end": model.discharge_end_time,
        "width_err_max": float(werr.max()) if werr.size else np.nan,
        "width_err_mean": float(werr.mean()) if werr.size else np.nan,
        "width_samples": int(werr.size),
        "volume_balance": float(abs(residual.sum()) / initial.sum()),
        "species_conservation": float(np.max(np.abs(residual) / initial)),
        "solids_balance": st["solids_balance_rel_error"],
        "phi_species_deviation": st["species_phi_mismatch"],
        "min_species_m3": float(res.final.min()),
        "w": weight_fractions(mass) if mass.shape[1] > 1 else None, "edges": edges,
        "width_t": t_w, "width": width, "model_width": model_width}


# continuum/ source hashes that give bitwise the same curves (re-run and compared, L2 = 0):
# 1ca88c88b72f differs from 64d10511c5da by the coupled band LU's RCM call, the Cholesky
# fallback and a stats field (6.2 1x courant and 6.3 1x fast re-run at 1ca88c88b72f: same curves)
# 2f8b09af4d87 differs from 0f66b7413943 by one more width reading in flow_diagnostics
# (width_faces_1e-3; 6.2 1x courant re-run at 2f8b09af4d87: same curves and widths)
EQUIVALENT_CODE = {"1ca88c88b72f": "64d10511c5da", "2f8b09af4d87": "0f66b7413943"}


def _same_code(row):
    return EQUIVALENT_CODE.get(row["code_hash"], row["code_hash"])


def point_key(scene, refine, setting):
    return f"{scene}_{refine}x_{setting.replace(' ', '')}"


def measure(scene, refine, setting, version, env):
    walls, (wall, res) = [], run_point(scene, refine, setting)
    load = os.getloadavg()[0]
    walls.append(wall)
    if wall < REPEAT_BELOW_S:
        walls += [run_point(scene, refine, setting)[0] for _ in range(2)]
    row = {"scene": scene, "refinement": refine, "n_r": res["n_r"], "n_z": res["n_z"],
           "setting": setting, "max_step_s": res["max_step_s"], "cfl": res["cfl"],
           "viscosity_interval": res["viscosity_interval"],
           "wall_time_s": round(statistics.median(walls), 3),
           "wall_time_stat": f"median of {len(walls)}" if len(walls) > 1 else "single run",
           "steps": res["steps"], "median_step_s": res["median_step_s"],
           "factorisations": res["factorisations"],
           "discharge_end_s": round(res["end"], 3), "discharge_end_paper_s": PAPER_END_S[scene],
           "end_rel_error_vs_paper": round(res["end"] / PAPER_END_S[scene] - 1.0, 5),
           "discharge_end_model_s": round(res["model_end"], 3),
           "end_rel_error_vs_model": round(res["end"] / res["model_end"] - 1.0, 5),
           "width_level_m": WIDTH_LEVEL_M[scene], "width_rel_error_max": res["width_err_max"],
           "width_rel_error_mean": res["width_err_mean"], "width_samples": res["width_samples"],
           "volume_balance_rel_error": res["volume_balance"],
           "species_conservation_error": res["species_conservation"],
           "solids_balance_rel_error": res["solids_balance"],
           "phi_species_deviation_per_step": res["phi_species_deviation"],
           "min_species_volume_m3": res["min_species_m3"],
           "load_average_1min": round(load, 2), "commit": version[0], "code_hash": version[1],
           **env}
    RAW.mkdir(parents=True, exist_ok=True)
    key = point_key(scene, refine, setting)
    tmp = RAW / f"{key}.tmp.npz"               # atomic: an interrupted write leaves the old file
    np.savez(tmp, edges=res["edges"], w=res["w"] if res["w"] is not None else np.zeros((0, 0)),
             width_t=res["width_t"], width=res["width"], model_width=res["model_width"])
    tmp.replace(RAW / f"{key}.npz")
    print(f"{key}: {row['wall_time_s']} s ({row['wall_time_stat']}), {row['steps']} steps, end "
          f"{row['discharge_end_s']} s, width err {row['width_rel_error_max']:.3f}, "
          f"load {load:.2f}", flush=True)
    return row


ERROR_COLUMNS = ["outlet_l2_vs_finest", "finest_run", "outlet_l2_vs_paper_mode_same_mesh",
                 "outlet_l2_diff_vs_next_finer", "observed_order",
                 "outlet_l2_vs_finest_discharging", "outlet_l2_vs_paper_mode_discharging"]


def l2_discharging(a, b, edges, end_a, end_b):
    """L2 over the intervals ending before both runs' discharge end: without the trickle after
    it, whose weight fractions are those of a few crumbs."""
    ok = edges[1:] <= min(float(end_a), float(end_b))
    return l2(a[ok], b[ok])


def add_errors(rows):
    """Outlet-curve errors of every row from the stored curves (module docstring)."""
    curves, edges, ends = {}, {}, {}
    for r in rows:
        k = (r["scene"], int(r["refinement"]), r["setting"])
        path = RAW / f"{point_key(*k)}.npz"
        if path.exists():
            data = np.load(path)
            curves[k] = data["w"] if data["w"].size else None
            edges[k], ends[k] = data["edges"], r["discharge_end_s"]
    for r in rows:
        for c in ERROR_COLUMNS:
            r[c] = ""
    for scene in {r["scene"] for r in rows}:
        have = [k for k in curves if k[0] == scene and curves[k] is not None]
        if not have:
            continue
        finest = max(have, key=lambda k: (k[1], -STEP_ORDER.index(k[2])))
        for r in rows:
            k = (r["scene"], int(r["refinement"]), r["setting"])
            if r["scene"] != scene or curves.get(k) is None:
                continue
            w = curves[k]
            if k != finest:
                r["outlet_l2_vs_finest"] = l2(w, curves[finest])
                r["outlet_l2_vs_finest_discharging"] = l2_discharging(
                    w, curves[finest], edges[k], ends[k], ends[finest])
            r["finest_run"] = f"{finest[1]}x {finest[2]}"
            paper = (scene, k[1], "paper")
            if k[2] != "paper" and curves.get(paper) is not None:
                r["outlet_l2_vs_paper_mode_same_mesh"] = l2(w, curves[paper])
                r["outlet_l2_vs_paper_mode_discharging"] = l2_discharging(
                    w, curves[paper], edges[k], ends[k], ends[paper])
            finer = (scene, 2 * k[1], k[2])
            if curves.get(finer) is not None:
                r["outlet_l2_diff_vs_next_finer"] = l2(w, curves[finer])
        for r in rows:                                   # p from successive differences
            k = (r["scene"], int(r["refinement"]), r["setting"])
            nxt = next((x for x in rows if (x["scene"], int(x["refinement"]), x["setting"])
                        == (scene, 2 * k[1], k[2])), None)
            if r["scene"] == scene and nxt is not None and r["outlet_l2_diff_vs_next_finer"] != "" \
                    and nxt["outlet_l2_diff_vs_next_finer"] not in ("", 0.0):
                r["observed_order"] = round(float(np.log2(
                    r["outlet_l2_diff_vs_next_finer"] / nxt["outlet_l2_diff_vs_next_finer"])), 3)
    return rows


def read_rows():
    if not OUT.exists():
        return []
    with open(OUT, newline="") as f:
        return list(csv.DictReader(f))


def save(rows):
    """Merge with the stored rows (a point run again replaces its row), recompute the errors,
    write atomically."""
    keyed = {(r["scene"], str(r["refinement"]), r["setting"]): r for r in read_rows()}
    for r in rows:
        keyed[(r["scene"], str(r["refinement"]), r["setting"])] = r
    order = {s: n for n, s in enumerate(STEP_ORDER)}
    merged = sorted(keyed.values(), key=lambda r: (r["scene"], int(r["refinement"]),
                                                   order[r["setting"]]))
    for r in merged:                                    # stored rows come back as strings
        for c in ("outlet_l2_diff_vs_next_finer",):
            if isinstance(r.get(c), str) and r[c]:
                r[c] = float(r[c])
    merged = add_errors(merged)
    columns = list(rows[0]) if rows else list(merged[0])
    columns += [c for c in ERROR_COLUMNS if c not in columns]
    write_table(OUT, [{c: r.get(c, "") for c in columns} for r in merged])


MD = OUT.with_suffix(".md")
NOTES_MARK = "<!-- notes: kept when the tables are regenerated -->"


def _f(x, fmt):
    try:
        return format(float(x), fmt)
    except (TypeError, ValueError):
        return "-"


def markdown():
    """results/benchmarks/flow_ladder.md: the table, the speed-ups over the paper mode and the
    points of the plan not run; the notes below NOTES_MARK in an existing file are kept."""
    rows = read_rows()
    notes = ""
    if MD.exists() and NOTES_MARK in MD.read_text():
        notes = MD.read_text().split(NOTES_MARK, 1)[1]
    machines = sorted({f"{r['cpu']} ({r['numba_threads']} numba threads)" for r in rows})
    commits = sorted({r["commit"] for r in rows})
    lines = ["# Momentum closure: run time against error (flow ladder)", "",
             f"`benchmarks/flow_ladder.py` -> `flow_ladder.csv`. Full discharges (1.1 x the "
             f"stagnant-zone model's end) with segregation, mesh.headroom_cells = 4; one process "
             f"per run on {', '.join(machines)}, often sharing the machine with another job (the "
             f"CPU, date and 1-min load average of each row are in the table); code "
             f"{', '.join(commits)}. Wall times include 400 samples of the flow diagnostics "
             f"(~0.3 ms each on 6.2).", "",
             "Settings: paper = fixed 1e-3 s step and viscosity every step; default = 1e-3 s "
             "cap, viscosity every 20 steps; courant = time.max_step_s 1 (Courant number 0.5); "
             "cfl 0.25 = the same at Courant number 0.25; fast = time.max_step_s 1 and "
             "momentum.cfl 1 (velocity at Courant number 1, transport in sub-steps at 1/2). "
             "The last column names the hash of the continuum/ sources each row ran: rows with "
             "different hashes ran different code (errors between them mix both).", "",
             "| scene | mesh | setting | wall s | steps | median dt s | end s (vs paper, vs model) "
             "| width err max / mean | L2 vs finest: full / discharging | L2 vs paper mode, same "
             "mesh: full / discharging | volume balance | CPU, date, load, code |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        stat = "" if r["wall_time_stat"] == "single run" else " (med 3)"
        lines.append(
            f"| {r['scene']} | {r['refinement']}x ({r['n_r']} x {r['n_z']}) | {r['setting']} | "
            f"{_f(r['wall_time_s'], '.4g')}{stat} | {r['steps']} | {_f(r['median_step_s'], '.3g')} | "
            f"{_f(r['discharge_end_s'], '.1f')} ({_f(100 * float(r['end_rel_error_vs_paper']), '+.1f')}%, "
            f"{_f(100 * float(r['end_rel_error_vs_model']), '+.1f')}%) | "
            f"{_f(r['width_rel_error_max'], '.3f')} / {_f(r['width_rel_error_mean'], '.3f')} | "
            f"{_f(r['outlet_l2_vs_finest'], '.2e')} / {_f(r['outlet_l2_vs_finest_discharging'], '.2e')} | "
            f"{_f(r['outlet_l2_vs_paper_mode_same_mesh'], '.2e')} / "
            f"{_f(r['outlet_l2_vs_paper_mode_discharging'], '.2e')} | "
            f"{_f(r['volume_balance_rel_error'], '.1e')} | "
            f"{r['cpu'].split()[0]}, {r['date']}, {r['load_average_1min']}, {r['code_hash']} |")
    lines += ["", "Finest run per scene (the L2 reference): " + ", ".join(
        sorted({f"{r['scene']}: {r['finest_run']}" for r in rows if r["finest_run"]})) + ".", ""]
    lines += ["Speed-up over the paper mode on the same mesh (wall-time ratio; only between rows "
              "measured on the same CPU):", ""]
    for r in rows:
        paper = next((x for x in rows if x["scene"] == r["scene"] and x["setting"] == "paper"
                      and x["refinement"] == r["refinement"]), None)
        if paper is None or r is paper:
            continue
        if paper["cpu"] != r["cpu"]:
            lines.append(f"- {r['scene']} {r['refinement']}x {r['setting']}: - (the paper-mode "
                         f"row was measured on another machine)")
            continue
        if _same_code(paper) != _same_code(r):
            lines.append(f"- {r['scene']} {r['refinement']}x {r['setting']}: - (the paper-mode "
                         f"row ran other code)")
            continue
        lines.append(f"- {r['scene']} {r['refinement']}x {r['setting']}: "
                     f"{float(paper['wall_time_s']) / float(r['wall_time_s']):.1f}x "
                     f"(L2 vs finest over the discharge "
                     f"{_f(r['outlet_l2_vs_finest_discharging'], '.2e')} against "
                     f"{_f(paper['outlet_l2_vs_finest_discharging'], '.2e')}, full window "
                     f"{_f(r['outlet_l2_vs_finest'], '.2e')} against "
                     f"{_f(paper['outlet_l2_vs_finest'], '.2e')}; end {_f(r['discharge_end_s'], '.1f')} "
                     f"against {_f(paper['discharge_end_s'], '.1f')} s; width err max "
                     f"{_f(r['width_rel_error_max'], '.3f')} against {_f(paper['width_rel_error_max'], '.3f')})")
    orders = [r for r in rows if r["observed_order"] not in ("", None)]
    lines += ["", "Observed order (outlet curves, successive mesh differences): "
              + ("; ".join(f"{r['scene']} {r['setting']} {r['refinement']}x-{2 * int(r['refinement'])}x"
                           f"-{4 * int(r['refinement'])}x: {r['observed_order']}" for r in orders)
                 if orders else "none (no scene has three meshes at one setting)") + "."]
    done = {(r["scene"], str(r["refinement"]), r["setting"]) for r in rows}
    missing = [p for p in PLAN if tuple(p.split(":")) not in done]
    if missing:
        lines += ["", "Points of the default plan not run: " + ", ".join(missing) + "."]
    write_text(MD, "\n".join(lines) + "\n\n" + NOTES_MARK + (notes or "\n"))
    print(f"wrote {MD}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", nargs="+", default=PLAN, metavar="SCENE:REFINE:SETTING")
    ap.add_argument("--tables-only", action="store_true",
                    help="recompute the errors from the stored curves and write the markdown")
    args = ap.parse_args(argv)
    if args.tables_only:
        save([])
        markdown()
        return
    env, version = environment(), code_version()
    points = [(s, int(k), st) for s, k, st in (p.split(":") for p in args.points)]
    for scene in dict.fromkeys(p[0] for p in points):   # compile once per scene (not timed)
        case = scene_case(scene, 1, SETTINGS["courant"])
        grid, model = build_momentum_grid(case), build_model(case)
        simulate_momentum(case, grid, model, scene_coefficients(case)
                          if len(case.species) > 1 else None, 0.5)
    t0 = time.perf_counter()
    for scene, refine, setting in points:
        save([measure(scene, refine, setting, version, env)])
        print(f"  ladder wall so far {time.perf_counter() - t0:.0f} s", flush=True)
    markdown()


if __name__ == "__main__":
    main()
