"""Benchmark: run time against error of the outlet composition curves, kinematic closure.

For each paper scene with a mixture (6.2, 6.3) and mesh refinements 1x, 2x, 4x (8x) of the
paper's mesh: the wall time of the full discharge with segregation (median of repeats, after a
first run that compiles the numba kernels), and the L2 error over time of the outlet
weight-fraction curves against the finest mesh of the ladder:
    err = sqrt( mean_t sum_k (w_k(t) - w_k,finest(t))^2 )   (weight fractions, 0..1)
on the common sample times (401 samples over the discharge). Also the same norm of the difference
to the next finer mesh, e_h = ||w_h - w_h/2||, and the observed convergence order from successive
differences, p = log2(e_h / e_h/2); the species conservation error; the number of steps. Writes
results/benchmarks/segregation_mesh.csv with versions, CPU, thread count and date on every row.

With --kernels: where the time of a step goes. Each kernel of the step (material_at, the flowing
mask and avalanche destination, channel_fluxes, outflow_rate, strain_rate, segregation_fluxes,
species_step) is called on its own, from a compiled repeat loop (no dispatch cost), on the states
at 10%, 50% and 90% of the discharge; microseconds per call and the share of the measured time per
step of the whole run. Writes results/benchmarks/segregation_mesh_kernels.csv.

    .venv/bin/python benchmarks/segregation_mesh.py [--scenes flat_binary_6_2 ...] [--levels 1 2 4 8] [--repeats 3]
(rows of scenes not run are kept in the CSV: `--scenes flat_binary_6_2 --levels 1 2 4 8`, then
`--scenes conical_ternary_6_3 --levels 1 2 4`.)
    .venv/bin/python benchmarks/segregation_mesh.py --kernels [--scenes ...] [--levels 1 4]
"""

import argparse
import csv
import statistics
import time
from pathlib import Path

import numpy as np

from benchmarks.environment import environment, write_table
from common.jit import njit
from continuum.hopper.grid import build_grid
from continuum.io.case import load_case
from continuum.io.outlet import sample_outlet, weight_fractions
from continuum.kinematic.discharge import kinematic_step_fields, simulate_kinematic
from continuum.kinematic.kernel import crater_apex, kinematic_state
from continuum.kinematic.velocity import (
    build_material_tables,
    channel_fluxes,
    face_critical_times,
    face_openings,
    material_at,
    virtual_sink_depth,
)
from continuum.run import build_model
from continuum.species.advection import outflow_rate
from continuum.species.coefficients import scene_coefficients
from continuum.species.segregation import (
    segregation_fluxes,
    segregation_fluxes_into,
    strain_rate,
)
from continuum.species.transport import compositions_into, species_step_into

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "results" / "benchmarks" / "segregation_mesh.csv"


def run_once(name, level, overrides=None):
    """One full kinematic discharge with segregation: (wall s, outlet weight fractions at 401
    samples, steps, species conservation error, mesh shape)."""
    case = load_case(REPO / "cases" / f"{name}.yaml", {"mesh.refinement": level, **(overrides or {})})
    start = time.perf_counter()
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
    model = build_model(case)
    end = 1.05 * model.discharge_end_time
    res = simulate_kinematic(case, grid, model, scene_coefficients(case), end)
    wall = time.perf_counter() - start
    _, mass, _ = sample_outlet(res.times, res.outlet_volume, end, 400, 1.0)
    init = res.initial.sum(axis=(1, 2))
    cons = float(np.max(np.abs(init - res.final.sum(axis=(1, 2)) - res.outlet_volume.sum(axis=0)) / init))
    return wall, weight_fractions(mass), res.stats["steps"], cons, case.mesh_shape


# ---- per-kernel profile -------------------------------------------------------------------------
KERNEL_OUT = REPO / "results" / "benchmarks" / "segregation_mesh_kernels.csv"
STATE_FRACTIONS = (0.1, 0.5, 0.9)   # states sampled over the discharge for the kernel timings


@njit
def _rep_material_at(n, apex, full, lo, hi, table):
    s = 0.0
    for _ in range(n):
        s += material_at(apex, full, lo, hi, table)[0, 0]
    return s


@njit
def _rep_setup(n, t_new, M, M_new, dt, tc, tc_face, channel_cell, full, outlet_area, volume, flowing,
               loss, opening, apex, z_faces):
    """kinematic_state (loss, flowing mask, avalanche rows and weights) + face_openings."""
    s = 0.0
    for _ in range(n):
        S_total, rows, target, w = kinematic_state(M, M_new, dt, t_new, tc, channel_cell, outlet_area,
                                                   full, volume, loss, flowing, apex, z_faces)
        face_openings(tc_face, t_new, M_new, channel_cell, opening)
        s += S_total + w[0, 0]
    return s


@njit
def _rep_channel_fluxes(n, S, target, weights, opening, r_faces, z_faces, outlet_area, B, z_v):
    s = 0.0
    for _ in range(n):
        F_r, F_z = channel_fluxes(S, target, weights, opening, r_faces, z_faces, outlet_area, B, z_v)
        s += F_z[0, 0]
    return s


@njit
def _rep_outflow(n, F_r, F_z):
    s = 0.0
    for _ in range(n):
        s += outflow_rate(F_r, F_z)[0, 0]
    return s


@njit
def _rep_strain_rate(n, F_r, F_z, area_r, area_z, r_centers, dr, dz, flowing):
    s = 0.0
    for _ in range(n):
        s += strain_rate(F_r, F_z, area_r, area_z, r_centers, dr, dz, flowing)[0, 0]
    return s


@njit
def _rep_segregation(n, c, gamma, active, area_r, area_z, dr, dz, D, S, P, d, scaled):
    J_r = np.zeros((c.shape[0], c.shape[1], c.shape[2] + 1))
    J_z = np.zeros((c.shape[0], c.shape[1] + 1, c.shape[2]))
    lng = np.zeros(gamma.shape)
    s = 0.0
    for _ in range(n):
        segregation_fluxes_into(c, gamma, active, area_r, area_z, dr, dz, D, S, P, d, scaled, J_r, J_z, lng)
        s += J_r[0, 0, 0]
    return s


@njit
def _rep_species_step(n, m, M, loss, F_r, F_z, J_r, J_z, target, weights, dt, rows):
    """compositions_into + species_step_into, as the loop calls them (work arrays owned here)."""
    n_k, n_z, n_r = m.shape
    c, has = np.zeros(m.shape), np.zeros((n_z, n_r), dtype=np.bool_)
    c_r, c_z = np.zeros((n_k, n_z, n_r + 1)), np.zeros((n_k, n_z + 1, n_r))
    m_new, out, arrivals = np.zeros(m.shape), np.zeros(n_k), np.zeros(n_k)
    s = 0.0
    for _ in range(n):
        compositions_into(m, M, c, has)
        species_step_into(m, c, has, loss, F_r, F_z, J_r, J_z, target, weights, dt, rows,
                          c_r, c_z, m_new, out, arrivals)
        s += out[0]
    return s


def _time_per_call(fn, *args, target_s=0.05, repeats=5):
    """Median seconds per call of a jitted repeat wrapper fn(n, *args)."""
    fn(1, *args)
    n = 1
    while True:
        t = time.perf_counter()
        fn(n, *args)
        if time.perf_counter() - t > 0.01 or n > 1 << 20:
            break
        n *= 4
    n = max(1, int(n * target_s / max(time.perf_counter() - t, 1e-9)))
    samples = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn(n, *args)
        samples.append((time.perf_counter() - t) / n)
    return statistics.median(samples)


def kernel_profile(name, level, env):
    """Seconds per call of each kernel of the kinematic step, on the states at STATE_FRACTIONS of
    the discharge, against the measured seconds per step of the whole run."""
    case = load_case(REPO / "cases" / f"{name}.yaml", {"mesh.refinement": level})
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
    model = build_model(case)
    co = scene_coefficients(case)
    end = 1.05 * model.discharge_end_time
    simulate_kinematic(case, grid, model, co, min(end, 1.0))     # compile
    walls = []
    for _ in range(2):
        res = simulate_kinematic(case, grid, model, co, end)
        walls.append(res.stats["wall_time_s"])
    per_step = statistics.median(walls) / res.stats["steps"]
    attempts_per_step = 1.0   # rejected attempts are rare (see step_limited_by); counted as 1
    tables = build_material_tables(grid, case.hopper, case.surface, case.repose_angle)
    tc = model.critical_time(grid.r_centroid, grid.z_centroid)
    tc_face = face_critical_times(model, grid)
    d = np.asarray(case.params["mixture"]["diameters_m"], float)
    z_v = virtual_sink_depth(case.hopper.outlet_radius, case.B)
    rows = []
    steps = np.diff(np.concatenate([[0.0], res.times]))
    for frac in STATE_FRACTIONS:
        t = frac * model.discharge_end_time
        state = simulate_kinematic(case, grid, model, co, t)
        m = state.final
        dt = float(np.median(steps[(res.times > t - 1.0) & (res.times < t + 1.0)]))
        f = kinematic_step_fields(case, grid, model, t, dt)
        M, M_new, loss, flowing, opening = f["M"], f["M_new"], f["loss"], f["flowing"], f["opening"]
        F_r, F_z, target, weights, upd = f["F_r"], f["F_z"], f["target"], f["weights"], f["rows"]
        apex = lambda tt: crater_apex(tt, case.flow_rate, model.end_vacated, model.vacated_table, model.apex_table)
        gamma = strain_rate(F_r, F_z, grid.area_r, grid.area_z, grid.r_centers, grid.dr, grid.dz, flowing)
        active = flowing & (M > 0.0) & (M_new > 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            c = np.where(M > 0.0, m / np.where(M > 0.0, M, 1.0), 0.0)
        args = (co.diffusion, co.shear_segregation, co.percolation, d, co.scaled)
        J_r, J_z = segregation_fluxes(c, gamma, active, grid.area_r, grid.area_z, grid.dr, grid.dz, *args)
        timings = {
            "material_at": _time_per_call(_rep_material_at, apex(t + dt), tables.full, tables.apex_lo,
                                          tables.apex_hi, tables.table),
            "flowing_and_source": _time_per_call(_rep_setup, t + dt, M, M_new, dt, tc, tc_face,
                                                 f["channel_cell"], tables.full, grid.outlet_area,
                                                 grid.volume, flowing.copy(), loss.copy(), opening.copy(),
                                                 apex(t + dt), grid.z_faces),
            "channel_fluxes": _time_per_call(_rep_channel_fluxes, loss.sum(), target, weights, opening,
                                             grid.r_faces, grid.z_faces, grid.outlet_area, case.B, z_v),
            "outflow_rate": _time_per_call(_rep_outflow, F_r, F_z),
            "strain_rate": _time_per_call(_rep_strain_rate, F_r, F_z, grid.area_r, grid.area_z,
                                          grid.r_centers, grid.dr, grid.dz, flowing),
            "segregation_fluxes": _time_per_call(_rep_segregation, c, gamma, active, grid.area_r,
                                                 grid.area_z, grid.dr, grid.dz, *args),
            "species_step": _time_per_call(_rep_species_step, m, M, loss, F_r, F_z, J_r, J_z, target,
                                           weights, dt, upd),
        }
        for kernel, sec in timings.items():
            rows.append({"scene": name, "refinement": level, "state_time_s": round(t, 3),
                         "kernel": kernel, "us_per_call": round(sec * 1e6, 3),
                         "share_of_step": round(sec * attempts_per_step / per_step, 4),
                         "us_per_step_whole_run": round(per_step * 1e6, 3),
                         "flowing_cells": int(flowing.sum()), "updated_rows": upd, "rows": int(flowing.shape[0]),
                         "cells": int(flowing.size), **env})
            print({k: rows[-1][k] for k in ("scene", "refinement", "state_time_s", "kernel",
                                            "us_per_call", "share_of_step", "us_per_step_whole_run")})
    return rows


def mesh_ladder(name, levels, repeats, env):
    run_once(name, min(levels))  # compile (the kernels do not depend on the mesh size)
    runs = {}
    for level in levels:
        walls, last = [], None
        for _ in range(repeats if level < max(levels) else 1):
            wall, w, steps, cons, shape = run_once(name, level)
            walls.append(wall)
            last = (w, steps, cons, shape)
        runs[level] = (statistics.median(walls), *last)
        print(name, level, f"{runs[level][0]:.3f} s", steps, flush=True)

    def l2(a, b):
        ok = ~np.isnan(a).any(axis=1) & ~np.isnan(b).any(axis=1)
        return float(np.sqrt(np.mean(np.sum((a[ok] - b[ok]) ** 2, axis=1))))

    levels = sorted(runs)
    finest = runs[levels[-1]][1]
    diff_next = {lv: l2(runs[lv][1], runs[nx][1]) for lv, nx in zip(levels[:-1], levels[1:])}
    rows = []
    for n, level in enumerate(levels):
        wall, w, steps, cons, shape = runs[level]
        nxt = levels[n + 1] if n + 1 < len(levels) else None
        order = ""
        if nxt is not None and nxt in diff_next and diff_next[nxt] > 0.0:
            order = round(float(np.log(diff_next[level] / diff_next[nxt]) / np.log(nxt / level)), 3)
        rows.append({"scene": name, "refinement": level, "n_r": shape[0], "n_z": shape[1],
                     "wall_time_median_s": round(wall, 4), "repeats": repeats if level < max(levels) else 1,
                     "steps": steps, "outlet_l2_error_vs_finest": l2(w, finest),
                     "outlet_l2_diff_vs_next_finer": diff_next.get(level, ""),
                     "observed_order": order, "species_conservation_error": cons, **env})
        print(rows[-1])
    return rows


def write_csv(path, rows):
    """Write rows, keeping the rows of scenes not run this time (so that scenes can be run with
    different ladders, e.g. 8x for 6.2 only) when the file has the same columns."""
    path.parent.mkdir(parents=True, exist_ok=True)
    scenes = {r["scene"] for r in rows}
    if path.exists():
        with open(path, newline="") as f:
            old = list(csv.DictReader(f))
        if old and list(old[0]) == list(rows[0]):
            rows = [r for r in old if r["scene"] not in scenes] + rows
    write_table(path, rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs="+", default=["flat_binary_6_2", "conical_ternary_6_3"])
    ap.add_argument("--levels", nargs="+", type=int, default=[1, 2, 4])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--kernels", action="store_true", help="per-kernel profile instead of the mesh ladder")
    args = ap.parse_args()
    env = environment()
    rows = []
    for name in args.scenes:
        if args.kernels:
            for level in args.levels:
                rows += kernel_profile(name, level, env)
        else:
            rows += mesh_ladder(name, sorted(args.levels), args.repeats, env)
    write_csv(KERNEL_OUT if args.kernels else OUT, rows)


if __name__ == "__main__":
    main()
