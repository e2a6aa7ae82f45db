"""Scene 6.1 (paper section 6.1, Watson / Nedderman consistency test) with the momentum closure.

Runs the scene as `python -m continuum run` does: cases/consistency_6_1.yaml with
physics.flow_closure = momentum and mesh.headroom_cells = 4 (the paper's 14 x 40 mesh plus four
air rows), through `momentum.closure.simulate_momentum`, with `momentum.discharge.flow_diagnostics`
sampled every `--sample-every` steps. Writes the time series and the issue-3 numbers to
results/benchmarks/flow_scene_6_1[_xk][tag].{csv,json}:

    .venv/bin/python benchmarks/flow_scene_6_1.py [--refine 1] [--t-end 300]
    .venv/bin/python benchmarks/flow_scene_6_1.py --paper-mode --tag _paper   # dt 1e-3 s,
                                                     # viscosity and factorisation every step

Targets (issue 3): outlet material rate Q +-1% while material remains above the outlet (from the
moment the channel reaches the surface to 5 s before the stagnant-zone model's end; also to the
moment the model's crater apex reaches the outlet plane, 268.8 s of its 276.2 s, after which no
material is left above the orifice), flowing-zone
width at 0.47 m within 8% of the stagnant-zone model for t <= 160 s (the speed threshold 1e-3
of the outlet speed on the rows' speeds interpolated to 0.47 m; also recorded: at 1e-2, with
each row's width interpolated instead ("width_rows"), the outer face of the last ring above the
threshold ("width_faces", the finite-volume reading), and the widths of the flowing mask and of
the flowing fraction, `momentum.discharge.flow_diagnostics`), stagnant speed below 1e-3
of the outlet speed once the channel is open, discharge end within 8% of 250 s, volume balance
1e-10. The end of discharge is the first time after which the material rate stays below Q / 2.
"""

import argparse
import io
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.environment import write_text  # noqa: E402
from continuum.io.case import load_case  # noqa: E402
from continuum.io.results import finite_or_null  # noqa: E402
from continuum.momentum.closure import (  # noqa: E402
    build_momentum_grid,
    build_momentum_solver,
    simulate_momentum,
)
from continuum.momentum.discharge import discharge_end, flow_diagnostics  # noqa: E402
from continuum.momentum.viscosity import critical_time_field  # noqa: E402
from continuum.run import build_model  # noqa: E402

CASE = ROOT / "cases" / "consistency_6_1.yaml"
WIDTH_HEIGHT = 0.47          # m, the paper's level
WIDTH_TARGET, RATE_TARGET, STAGNANT_TARGET, END_TARGET = 0.08, 0.01, 1e-3, 0.08
PAPER_END = 250.0            # s


def scene_case(refine=1, headroom=4, overrides=None):
    ov = {"physics.flow_closure": "momentum", "mesh.headroom_cells": headroom,
          "mesh.refinement": refine}
    ov.update(overrides or {})
    return load_case(str(CASE), ov)


def run_scene_6_1(case, t_end=None, sample_every=250, progress=True, outlet_control=None,
                  subsamples=None):
    """Run the scene; returns (summary dict, table columns dict). `outlet_control`: the
    MomentumSolver's (default: its default); `subsamples`: sub-cell samples of T_c per direction
    (`viscosity.critical_time_field`; None its default, 0 the whole-cell switch at the centroid)."""
    grid = build_momentum_grid(case)
    model = build_model(case)
    solver = build_momentum_solver(case, grid, model)
    if subsamples is not None:
        solver.use_critical_time(critical_time_field(model, grid, subsamples))
    if outlet_control is not None:
        solver.outlet_control = outlet_control
    t_end = t_end or 1.1 * model.discharge_end_time
    packing = case.fill_solids_fraction
    samples = {k: [] for k in ("t", "stagnant_ratio", "stagnant_ratio_outside_band", "width",
                               "width_1e-3", "width_faces_1e-3", "width_mask", "width_rows",
                               "width_rows_1e-3", "width_fraction", "outlet_speedup")}
    wall0 = time.perf_counter()

    def monitor(t, solver, phi, flowing):
        d = flow_diagnostics(solver, phi, flowing, WIDTH_HEIGHT, packing)
        samples["t"].append(t)
        samples["outlet_speedup"].append(solver.outlet_speedup)
        for k, v in d.items():
            samples[k].append(v)
        if progress and len(samples["t"]) % 40 == 0:
            print(f"t={t:7.2f} s  s={solver.outlet_speedup:.3f}  stagnant ratio="
                  f"{d['stagnant_ratio']:.2e}  width={d['width_1e-3']:.3f}  "
                  f"wall={time.perf_counter() - wall0:.0f} s", flush=True)

    res = simulate_momentum(case, grid, model, None, t_end, monitor=monitor,
                            monitor_every=sample_every, solver=solver)
    st = res.stats
    cols = {k: np.asarray(v, float) for k, v in samples.items()}
    t = cols["t"]
    # outlet material rate per sample interval, from the per-step outlet record
    cum = np.concatenate([[0.0], np.cumsum(res.outlet_volume.sum(axis=1))])
    times = np.concatenate([[0.0], res.times])
    idx = np.searchsorted(times, t)
    edges_t = np.concatenate([[0.0], times[idx]])
    edges_v = np.concatenate([[0.0], cum[idx]])
    rate = np.diff(edges_v) / np.diff(edges_t)
    cols["outlet_material_rate"] = rate
    cols["discharged"] = cum[idx]
    model_width = model.level_width(WIDTH_HEIGHT, t)
    cols["width_stagnant_model"] = model_width
    Q = case.flow_rate
    reach = model.channel_reaches_surface_time
    t_model_end = model.discharge_end_time
    remains = (t > reach) & (t < t_model_end - 5.0)
    rate_err = np.abs(rate[remains] / Q - 1.0)
    # the stagnant-zone model's crater apex reaches the outlet plane: no material is left above
    # the orifice (the last ~7 s of the model's discharge slide in from the sides of the orifice)
    t_apex = float(np.interp(0.0, model.apex_table[::-1], model.vacated_table[::-1]) / Q)
    above = (t > reach) & (t < t_apex)
    rate_err_above = np.abs(rate[above] / Q - 1.0)
    cmp_ = (t <= 160.0) & np.isfinite(cols["width_1e-3"]) & np.isfinite(model_width) & (t > reach)

    def werr(key):
        e = np.abs(cols[key][cmp_] / model_width[cmp_] - 1.0)
        return (float(e.max()), float(e.mean()), float(t[cmp_][np.argmax(e)])) if e.size else (None,) * 3

    in_1pct = np.abs(rate / Q - 1.0) <= RATE_TARGET
    first_bad = t[~in_1pct & (t > reach)]
    end = discharge_end(t, rate, Q)
    after = t > reach + 1.0
    initial = res.initial.sum()
    balance = abs(initial - res.final.sum() - res.outlet_volume.sum()
                  - sum(st["lost_through_top_m3"])) / initial
    w3, w2, wm = werr("width_1e-3"), werr("width"), werr("width_mask")
    wr3, wr2, wf = werr("width_rows_1e-3"), werr("width_rows"), werr("width_fraction")
    w3f = werr("width_faces_1e-3")
    ratio_after = cols["stagnant_ratio"][after]
    summary = {
        "scene": "6.1", "case": str(CASE.relative_to(ROOT)), "mesh": list(grid.shape[::-1]),
        "refine": case.params["mesh"]["refinement"], "t_end_s": t_end,
        "max_step_s": st["max_step_s"], "viscosity_interval": st["viscosity_interval"],
        "outlet_control": st["outlet_control"], "steps": st["steps"],
        "factorisations": st["factorisations"], "wall_time_s": st["wall_time_s"],
        "ms_per_step": 1e3 * st["wall_time_s"] / st["steps"],
        "channel_reaches_surface_model_s": reach,
        "outlet_material_rate_rel_error_max_while_material_remains": float(rate_err.max()),
        "outlet_material_rate_rel_error_median": float(np.median(rate_err)),
        "model_crater_apex_reaches_outlet_s": t_apex,
        "outlet_material_rate_rel_error_max_while_apex_above_outlet": float(rate_err_above.max()),
        "material_rate_first_leaves_1pct_s": float(first_bad[0]) if first_bad.size else None,
        "outlet_speedup_max_while_material_remains": float(cols["outlet_speedup"][remains].max()),
        "outlet_speedup_max": st["outlet_speedup_max"],
        "stagnant_speed_ratio_max_after_channel_reaches_top": float(ratio_after.max()),
        "stagnant_speed_ratio_max_after_at_s": float(t[after][np.argmax(ratio_after)]),
        "stagnant_speed_ratio_outside_band_max_after":
            float(cols["stagnant_ratio_outside_band"][after].max()),
        "stagnant_speed_ratio_max_before": float(cols["stagnant_ratio"][~after].max()),
        "critical_time_subsamples": (None if isinstance(solver.critical_time_sampler, np.ndarray)
                                     else int(round(solver.critical_time_sampler.times.shape[2] ** 0.5))),
        "width_threshold_1e-3_rel_error_max_t_le_160": w3[0],
        "width_threshold_1e-3_rel_error_mean_t_le_160": w3[1],
        "width_threshold_1e-3_rel_error_max_at_s": w3[2],
        "width_threshold_1e-2_rel_error_max_t_le_160": w2[0],
        "width_threshold_1e-2_rel_error_mean_t_le_160": w2[1],
        "width_rows_1e-3_rel_error_max_t_le_160": wr3[0],
        "width_rows_1e-3_rel_error_mean_t_le_160": wr3[1],
        "width_rows_1e-3_rel_error_max_at_s": wr3[2],
        "width_rows_1e-2_rel_error_max_t_le_160": wr2[0],
        "width_rows_1e-2_rel_error_mean_t_le_160": wr2[1],
        "width_faces_1e-3_rel_error_max_t_le_160": w3f[0],
        "width_faces_1e-3_rel_error_mean_t_le_160": w3f[1],
        "width_faces_1e-3_rel_error_max_at_s": w3f[2],
        "width_tc_mask_rel_error_max_t_le_160": wm[0],
        "width_flowing_fraction_rel_error_max_t_le_160": wf[0],
        "discharge_end_s": end, "discharge_end_model_s": t_model_end,
        "discharge_end_paper_s": PAPER_END,
        "discharge_end_rel_error_vs_paper": (end / PAPER_END - 1.0) if np.isfinite(end) else None,
        "discharge_end_rel_error_vs_model": (end / t_model_end - 1.0) if np.isfinite(end) else None,
        "volume_balance_rel_error": balance, "solids_balance_rel_error": st["solids_balance_rel_error"],
        "lost_through_top_m3": float(sum(st["lost_through_top_m3"])),
        "species_phi_mismatch": st["species_phi_mismatch"],
        "avalanche": st["avalanche"], "avalanche_moved_m3": st["avalanche_moved_m3"],
        "steps_with_avalanche": st["steps_with_avalanche"],
        "avalanche_slope_excess_max_dz": st["avalanche_slope_excess_max_dz"],
        "min_species_volume_m3": float(res.final.min()),
        "python": platform.python_version(), "cpu": platform.processor() or platform.machine(),
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    return summary, cols


COMPARE_KEYS = [
    ("wall_time_s", "wall time, s"), ("ms_per_step", "ms per step"), ("steps", "steps"),
    ("factorisations", "factorisations"),
    ("outlet_material_rate_rel_error_max_while_material_remains",
     "outlet rate error, max while material remains"),
    ("outlet_material_rate_rel_error_max_while_apex_above_outlet",
     "outlet rate error, max while the model's crater apex is above the outlet"),
    ("material_rate_first_leaves_1pct_s", "rate first leaves Q +-1%, s"),
    ("width_threshold_1e-3_rel_error_max_t_le_160", "width error at 0.47 m, max t <= 160 s"),
    ("width_threshold_1e-3_rel_error_mean_t_le_160", "width error at 0.47 m, mean t <= 160 s"),
    ("stagnant_speed_ratio_max_after_channel_reaches_top", "stagnant / outlet speed, max"),
    ("stagnant_speed_ratio_outside_band_max_after", "stagnant / outlet speed outside band, max"),
    ("discharge_end_s", "discharge end, s"),
    ("discharge_end_rel_error_vs_paper", "end vs paper's 250 s"),
    ("discharge_end_rel_error_vs_model", "end vs stagnant-zone model's 276.2 s"),
    ("volume_balance_rel_error", "volume balance, relative"),
]


def compare_modes(default_json, paper_json):
    """results/benchmarks/flow_paper_mode.{csv,md}: the default settings against the paper's
    (dt = 1e-3 s, viscosity and factorisation every step) on scene 6.1."""
    a = json.loads(Path(default_json).read_text())
    b = json.loads(Path(paper_json).read_text())
    out = ROOT / "results" / "benchmarks"
    rows = [("quantity", "default", "paper_mode")]
    rows += [(label, a[k], b[k]) for k, label in COMPARE_KEYS]
    rows.append(("wall-time ratio paper / default", 1.0, b["wall_time_s"] / a["wall_time_s"]))
    write_text(out / "flow_paper_mode.csv", "quantity,default,paper_mode\n"
               + "".join(f"{r[0]},{r[1]},{r[2]}\n" for r in rows[1:]))

    def fmt(x):
        return "-" if x is None else (f"{x:.4g}" if isinstance(x, float) else str(x))

    lines = ["# Scene 6.1, momentum closure: default settings against the paper's mode", "",
             f"Default: time.max_step_s = {a['max_step_s']:g} s, momentum.viscosity_interval = "
             f"{a['viscosity_interval']} (viscosity and LU factorisation renewed every "
             f"{a['viscosity_interval']} steps, or when a cell crosses T_c or dt changes). Paper "
             f"mode: time.max_step_s = 1e-3 s, momentum.viscosity_interval = 1 (renewed every "
             f"step, as the paper's solver iterated its viscosity every step). Same case "
             f"({a['case']}, {a['mesh'][0]} x {a['mesh'][1]} with 4 air rows), same code; "
             f"{a['date']} / {b['date']}, {a['cpu']}, one core.", "",
             "| quantity | default | paper mode |", "|---|---|---|"]
    lines += [f"| {r[0]} | {fmt(r[1])} | {fmt(r[2])} |" for r in rows[1:]]
    lines += ["", "Sources: flow_scene_6_1.json (default), flow_scene_6_1_paper.json (paper "
              "mode); regenerate with `benchmarks/flow_scene_6_1.py [--paper-mode --tag _paper]` "
              "and `--compare`."]
    write_text(out / "flow_paper_mode.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--refine", type=int, default=1)
    ap.add_argument("--t-end", type=float, default=None, help="s; default 1.1 x model end")
    ap.add_argument("--sample-every", type=int, default=250, help="steps between diagnostics")
    ap.add_argument("--headroom", type=int, default=4, help="rows of air above the fill")
    ap.add_argument("--paper-mode", action="store_true",
                    help="time.max_step_s 1e-3 and momentum.viscosity_interval 1")
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                    help="further case overrides (YAML values)")
    ap.add_argument("--outlet-control", choices=("solids", "bulk"), default=None,
                    help="MomentumSolver outlet_control (default: the solver's)")
    ap.add_argument("--subsamples", type=int, default=None,
                    help="sub-cell T_c samples per direction (0: whole-cell switch at the centroid)")
    ap.add_argument("--tag", default="", help="suffix of the output files")
    ap.add_argument("--compare", nargs=2, metavar=("DEFAULT_JSON", "PAPER_JSON"),
                    help="only write flow_paper_mode.{csv,md} from two finished runs")
    args = ap.parse_args(argv)
    if args.compare:
        compare_modes(*args.compare)
        return
    import yaml
    ov = {k: yaml.safe_load(v) for k, v in (x.split("=", 1) for x in args.set)}
    if args.paper_mode:
        ov.update({"time.max_step_s": 1e-3, "momentum.viscosity_interval": 1})
    case = scene_case(args.refine, args.headroom, ov)
    summary, cols = run_scene_6_1(case, args.t_end, args.sample_every,
                                  outlet_control=args.outlet_control, subsamples=args.subsamples)
    summary["overrides"] = ov
    summary["paper_mode"] = bool(args.paper_mode)
    out = ROOT / "results" / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    tag = ("" if args.refine == 1 else f"_x{args.refine}") + args.tag
    names = ["t", "outlet_material_rate", "outlet_speedup", "stagnant_ratio",
             "stagnant_ratio_outside_band", "width", "width_1e-3", "width_faces_1e-3", "width_mask",
             "width_rows", "width_rows_1e-3", "width_fraction", "width_stagnant_model",
             "discharged"]
    table = io.StringIO()
    np.savetxt(table, np.column_stack([cols[c] for c in names]), delimiter=",",
               header=",".join(names), comments="")
    write_text(out / f"flow_scene_6_1{tag}.csv", table.getvalue())
    # NaN (an end the run does not reach) as null: JSON has no NaN
    write_text(out / f"flow_scene_6_1{tag}.json",
               json.dumps(finite_or_null(summary), indent=2, allow_nan=False) + "\n")
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
