"""Run one scene of the continuum stage: validate, build the grid and the stagnant-zone model,
compute what the scene asks for, and write the result file and summary.

    python -m continuum run cases/flat_binary_6_2.yaml --out results/continuum/flat_binary_6_2/flat_binary_6_2.h5

Order of work: the case is validated first (nothing is written if it fails); results are written
atomically at the very end.
"""

import time
from pathlib import Path

import numpy as np

from continuum.case import load_case
from continuum.grid import build_grid
from continuum.output import write_result, write_summary
from continuum.stagnant import StagnantZoneModel, retained_material_expected

BOUNDARY_HEIGHTS = 401   # samples of z for each stagnant-boundary curve


def build_model(case):
    return StagnantZoneModel.build(case.hopper, case.surface, case.repose_angle, case.B,
                                   case.flow_rate, case.params["discharge"]["dilation_ratio"])


def default_boundary_times(t_end):
    return list(np.round(np.linspace(0.1, 1.0, 10) * t_end, 3))


def stagnant_results(case, grid, model):
    """Everything the stagnant-zone model says about a scene, as HDF5 groups and summary entries."""
    rep = case.params["report"]
    t_end = model.discharge_end_time
    times = rep["boundary_times_s"] or default_boundary_times(t_end)
    z_top = case.surface.apex_height
    z = np.linspace(z_top / BOUNDARY_HEIGHTS, z_top, BOUNDARY_HEIGHTS)
    boundary = np.array([model.boundary_radius(z, t) for t in times])
    r_surface = np.linspace(0.0, case.hopper.cylinder_radius, 201)
    surface = np.array([model.free_surface(r_surface, t) for t in times])

    height = rep["width_height_m"] or 0.5 * case.surface.rim_height
    series_t = np.linspace(0.0, t_end, rep["n_times"])
    width = model.level_width(height, series_t)
    crater_apex = model.crater_apex(series_t)

    tc = model.critical_time(grid.r_centroid, grid.z_centroid)
    tc = np.where(grid.volume * grid.fill > 0.0, tc, np.nan)

    hopper = case.hopper
    groups = {"stagnant": {
        "critical_time": (tc, "s"),
        "boundary_times": (np.asarray(times, float), "s"),
        "boundary_z": (z, "m"),
        "boundary_radius": (boundary, "m"),
        "surface_r": (r_surface, "m"),
        "surface_height": (surface, "m"),
        "series_time": (series_t, "s"),
        "width": (width, "m"),
        "crater_apex_height": (crater_apex, "m"),
        "width_height_m": height,
        "kinematic_constant_m": case.B,
        "flow_rate_m3_s": case.flow_rate,
        "dilation_ratio": case.params["discharge"]["dilation_ratio"],
        "discharge_end_s": t_end,
        "channel_reaches_surface_s": model.channel_reaches_surface_time,
        "fill_volume_m3": model.fill_volume,
        "retained_volume_m3": model.retained_volume,
    }}
    valid = ~np.isnan(width)
    summary = {
        "discharge_end_s": t_end,
        "channel_reaches_surface_s": model.channel_reaches_surface_time,
        "fill_volume_m3": model.fill_volume,
        "retained_volume_m3": model.retained_volume,
        "retained_fraction": model.retained_volume / model.fill_volume,
        "retained_material_expected_by_paper_conditions": retained_material_expected(
            hopper.half_angle, case.repose_angle, hopper.cylinder_radius, hopper.outlet_radius,
            hopper.cone_height, hopper.cone_height == 0.0),
        "flow_rate_m3_s": case.flow_rate,
        "free_fall_flow_rate_m3_s": case.free_fall_flow_rate,
        "kinematic_constant_m": case.B,
        "width_height_m": height,
        "width_tracked_until_s": float(series_t[valid][-1]) if valid.any() else 0.0,
        "width_at_end_of_tracking_m": float(width[valid][-1]) if valid.any() else float("nan"),
    }
    return groups, summary


def grid_group(grid):
    return {"grid": {
        "r_faces": (grid.r_faces, "m"), "z_faces": (grid.z_faces, "m"),
        "volume": (grid.volume, "m3"), "area_r": (grid.area_r, "m2"), "area_z": (grid.area_z, "m2"),
        "outlet_area": (grid.outlet_area, "m2"), "fill_fraction": (grid.fill, "1"),
        "r_centroid": (grid.r_centroid, "m"), "z_centroid": (grid.z_centroid, "m"),
    }}


def run_scene(case_path, out_h5, summary_json=None, overrides=None):
    """Run a scene end to end and write its results. Returns the summary dict."""
    start = time.perf_counter()
    case = load_case(case_path, overrides)
    n_r, n_z = case.mesh_shape
    grid = build_grid(case.hopper, case.surface, n_r, n_z)
    model = build_model(case)
    groups, summary = stagnant_results(case, grid, model)
    groups.update(grid_group(grid))
    summary = {"scene": case.name, **summary, "mesh_n_r": n_r, "mesh_n_z": n_z,
               "wall_time_s": time.perf_counter() - start}
    write_result(out_h5, case, groups)
    summary_json = summary_json or Path(out_h5).with_name("summary.json")
    write_summary(summary_json, summary)
    return summary
