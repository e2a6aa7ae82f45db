"""Scene 6.1 (paper section 6.1, Watson / Nedderman consistency test) with the momentum closure.

Builds the hopper directly (H_cyl 0.94 m, D 0.65 m, flat bottom, d_out 0.065 m, phi_r 34 deg,
rho_s 900 kg/m^3, phi_max 0.66, Q 0.98e-3 m^3/s, B 5 mm, drho/rho_fl 0.1), runs the discharge
on the paper's 14 x 40 mesh (or --refine k), and writes the time series and the issue-3 numbers
to results/benchmarks/flow_scene_6_1[_xk].{csv,json}:

    .venv/bin/python benchmarks/flow_scene_6_1.py [--refine 1] [--t-end 300]
"""

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from continuum.geometry import FillSurface, Hopper  # noqa: E402
from continuum.grid import build_grid  # noqa: E402
from continuum.momentum import MomentumSolver  # noqa: E402
from continuum.momentum_discharge import discharge_end, run_discharge  # noqa: E402
from continuum.stagnant import StagnantZoneModel  # noqa: E402
from continuum.stress_at_rest import StressAtRest  # noqa: E402
from continuum.viscosity import ViscosityParams  # noqa: E402

SCENE = dict(cylinder_height=0.94, diameter=0.65, outlet_diameter=0.065, repose_deg=34.0,
             solid_density=900.0, max_packing=0.66, flow_rate=0.98e-3, B=0.005, dilation=0.1,
             n_r=14, n_z=40, width_height=0.47)


def build_scene(refine=1, viscosity=None, solver_options=None, **overrides):
    """Grid, stagnant-zone model, initial fraction and momentum solver of scene 6.1.
    `viscosity`: ViscosityParams overrides; `solver_options`: MomentumSolver keywords."""
    s = dict(SCENE, **overrides)
    R = 0.5 * s["diameter"]
    n_z = s["n_z"] * refine
    # Headroom: the paper's n_z cells span the fill; `headroom_cells` rows of air above it (same
    # dz, wall extended) give material pushed up at the surface somewhere to go.
    extra = s.get("headroom_cells", 2) * refine
    dz = s["cylinder_height"] / n_z
    hopper = Hopper(R, s["cylinder_height"] + extra * dz, 0.0, 0.5 * s["outlet_diameter"], R)
    surface = FillSurface(s["cylinder_height"], 0.0, R)
    grid = build_grid(hopper, surface, s["n_r"] * refine, n_z + extra)
    repose = np.radians(s["repose_deg"])
    model = StagnantZoneModel.build(hopper, surface, repose, s["B"], s["flow_rate"], s["dilation"])
    tc = model.critical_time(grid.r_centroid, grid.z_centroid)
    phi0 = s["max_packing"] * grid.fill
    rest = StressAtRest.build(hopper, surface, repose, s["solid_density"] * s["max_packing"])
    params = ViscosityParams(repose, s["max_packing"], **(viscosity or {}))
    solver = MomentumSolver(grid, s["solid_density"], params, tc, s["flow_rate"],
                            initial_pressure=rest.mean_stress_on(grid), **(solver_options or {}))
    return s, hopper, surface, grid, model, phi0, solver


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--refine", type=int, default=1)
    ap.add_argument("--t-end", type=float, default=None, help="s; default 1.1 x model end")
    ap.add_argument("--sample-every", type=int, default=250)
    ap.add_argument("--headroom", type=int, default=4, help="rows of air above the fill")
    ap.add_argument("--gamma-reg", type=float, default=None, help="1/s; default ViscosityParams")
    ap.add_argument("--tag", default="", help="suffix of the output files")
    ap.add_argument("--settling-speed", type=float, default=0.2,
                    help="m/s, compaction of flowing material (0: off); default ~ sqrt(g d)")
    args = ap.parse_args(argv)
    visc = {} if args.gamma_reg is None else {"gamma_reg": args.gamma_reg}
    s, hopper, surface, grid, model, phi0, solver = build_scene(
        args.refine, viscosity=visc, headroom_cells=args.headroom)
    t_end = args.t_end or 1.1 * model.discharge_end_time

    def progress(t, series, wall):
        if len(series["t"]) % 20 == 0:
            print(f"t={t:7.2f} s  material rate/Q={series['outlet_material_rate'][-1] / s['flow_rate']:.4f}"
                  f"  stagnant ratio={series['stagnant_ratio'][-1]:.2e}"
                  f" (outside band {series['stagnant_ratio_outside_band'][-1]:.2e})"
                  f"  width={series['width'][-1]:.3f}  wall={wall:.0f} s", flush=True)

    res = run_discharge(solver, phi0, t_end, s["width_height"], s["max_packing"],
                        sample_every=args.sample_every, settling_speed=args.settling_speed,
                        progress=progress)
    t = res["t"]
    model_width = model.level_width(s["width_height"], t)
    reach = model.channel_reaches_surface_time
    Q = s["flow_rate"]
    t_model_end = model.discharge_end_time
    remains = (t > reach) & (t < t_model_end - 5.0)
    rate_err = np.abs(res["outlet_material_rate"][remains] / Q - 1.0)
    # the paper's width comparison: t <= 160 s while the level holds a stagnant annulus
    cmp_ = (t <= 160.0) & np.isfinite(res["width"]) & np.isfinite(model_width) & (t > reach)
    width_rel = np.abs(res["width"][cmp_] / model_width[cmp_] - 1.0)
    width3_rel = np.abs(res["width_1e-3"][cmp_] / model_width[cmp_] - 1.0)
    mask_rel = np.abs(res["width_mask"][cmp_] / model_width[cmp_] - 1.0)
    in_1pct = np.abs(res["outlet_material_rate"] / Q - 1.0) <= 0.01
    first_bad = t[~in_1pct & (t > reach)]
    end = discharge_end(t, res["outlet_material_rate"], Q)
    after = t > reach + 1.0
    summary = {
        "scene": "6.1", "mesh": [grid.n_r, grid.n_z], "refine": args.refine,
        "t_end_s": t_end, "headroom_cells": args.headroom, "gamma_reg_1_s": solver.params.gamma_reg,
        "linear_solver": solver.linear_solver, "ms_per_step": 1e3 * res["wall_time"] / res["n_steps"], "settling_speed_m_s": args.settling_speed, "steps": res["n_steps"], "factorisations": res["n_factorisations"],
        "wall_time_s": res["wall_time"],
        "channel_reaches_surface_model_s": reach,
        "outlet_volume_rate_rel_error_max": float(np.abs(res["outlet_volume_rate"] / Q - 1).max()),
        "outlet_material_rate_rel_error_max_while_material_remains": float(rate_err.max()),
        "outlet_material_rate_rel_error_median": float(np.median(rate_err)),
        "stagnant_speed_ratio_max_after_channel_reaches_top": float(res["stagnant_ratio"][after].max()),
        "stagnant_speed_ratio_outside_band_max_after": float(res["stagnant_ratio_outside_band"][after].max()),
        "stagnant_speed_ratio_max_before": float(res["stagnant_ratio"][~after].max()),
        "width_rel_error_max_t_le_160": float(width_rel.max()) if width_rel.size else None,
        "width_rel_error_mean_t_le_160": float(width_rel.mean()) if width_rel.size else None,
        "width_threshold_1e-3_rel_error_max_t_le_160": float(width3_rel.max()) if width3_rel.size else None,
        "width_threshold_1e-3_rel_error_mean_t_le_160": float(width3_rel.mean()) if width3_rel.size else None,
        "width_tc_mask_rel_error_max_t_le_160": float(mask_rel.max()) if mask_rel.size else None,
        "material_rate_first_leaves_1pct_s": float(first_bad[0]) if first_bad.size else None,
        "discharge_end_s": end, "discharge_end_model_s": t_model_end, "discharge_end_paper_s": 250.0,
        "volume_balance_rel_error": res["balance_error"], "lost_through_top_m3": res["lost_top"],
        "python": platform.python_version(), "cpu": platform.processor() or platform.machine(),
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    out = ROOT / "results" / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    tag = ("" if args.refine == 1 else f"_x{args.refine}") + args.tag
    cols = ["t", "dt", "outlet_volume_rate", "outlet_material_rate", "stagnant_ratio",
            "stagnant_ratio_outside_band", "width", "width_1e-3", "width_mask", "inside",
            "discharged"]
    table = np.column_stack([res[c] for c in cols] + [model_width])
    np.savetxt(out / f"flow_scene_6_1{tag}.csv", table, delimiter=",",
               header=",".join(cols + ["width_stagnant_model"]), comments="")
    (out / f"flow_scene_6_1{tag}.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
