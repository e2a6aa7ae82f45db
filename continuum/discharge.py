"""Time loop of a discharge with the kinematic closure: species transport with segregation, the
material-air interface from the stagnant-zone model, and outlet sampling.

Each step (explicit, adaptive):
  1. t -> t + dt; crater apex z_a(t + dt); material of every cell M(z_a) (`kinematic.py`);
     loss = (M_old - M_new) / dt, the volume rate the crater uncovers;
  2. flowing cells: t + dt >= T_c (cell centroid) and material present;
  3. channel fluxes carrying the uncovered volume from the channel top to the outlet;
  4. strain rate, segregation fluxes (skipped when every coefficient is zero);
  5. species step (`transport.py`); outlet volumes per species recorded.
The step is the largest that keeps (a) the transport Courant number sum_out(F) dt / M <= cfl in
every cell, (b) the crater apex moving at most a quarter cell per step, (c) the explicit
segregation bound (`segregation.stable_step`), and (d) time.max_step_s when the scene sets it;
the bound that was active is counted and reported.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from continuum.advection import outflow_rate
from continuum.fill import initial_composition
from continuum.kinematic import build_material_tables, channel_fluxes, channel_top, material_at
from continuum.segregation import segregation_fluxes, stable_step, strain_rate
from continuum.transport import species_step

APEX_MOVE_PER_STEP = 0.25   # cells
POSITIVITY_TOLERANCE = 1e-13  # relative to the largest cell volume: round-off, not a bound violation


class SolverError(RuntimeError):
    """The transport left its bounds; the message names the time, the cell and the quantity."""


@dataclass
class DischargeResult:
    times: np.ndarray            # (n_steps,) s, end of each step
    outlet_volume: np.ndarray    # (n_steps, k) m^3 of bulk material of each species out per step
    initial: np.ndarray          # (k, n_z, n_r) m^3 per species at t = 0
    final: np.ndarray            # (k, n_z, n_r) m^3 per species at the end
    snapshots: dict              # time -> dict of fields
    stats: dict = field(default_factory=dict)


def _snapshot(m, M, flowing, F_r, F_z, gamma, grid):
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(M > 0.0, m / np.where(M > 0.0, M, 1.0), np.nan)
        ur_f = np.where(grid.area_r > 0, F_r / np.where(grid.area_r > 0, grid.area_r, 1.0), 0.0)
        uz_f = np.where(grid.area_z > 0, F_z / np.where(grid.area_z > 0, grid.area_z, 1.0), 0.0)
        uz_f[0] = np.where(grid.outlet_area > 0, F_z[0] / np.where(grid.outlet_area > 0, grid.outlet_area, 1.0), 0.0)
        material_fraction = np.where(grid.volume > 0.0, M / np.where(grid.volume > 0, grid.volume, 1.0), 0.0)
    return {"composition": c, "material_fraction": material_fraction, "flowing": flowing.copy(),
            "u_r": 0.5 * (ur_f[:, 1:] + ur_f[:, :-1]), "u_z": 0.5 * (uz_f[1:] + uz_f[:-1]),
            "strain_rate": gamma.copy()}


def simulate_kinematic(case, grid, model, coefficients, end_time, snapshot_times=(), progress=None):
    """Run the discharge to `end_time` (s). Returns a DischargeResult."""
    start = time.perf_counter()
    tp = case.params["time"]
    cfl = tp["cfl"]
    max_step = tp["max_step_s"] if tp["max_step_s"] is not None else np.inf
    tables = build_material_tables(grid, case.hopper, case.surface, case.repose_angle)
    tc = model.critical_time(grid.r_centroid, grid.z_centroid)
    d = np.asarray(case.params["mixture"]["diameters_m"], float)
    D, S, P = coefficients.diffusion, coefficients.shear_segregation, coefficients.percolation
    segregating = not coefficients.all_zero
    outlet_rows = grid.outlet_area > 0.0

    apex = model.crater_apex(0.0)
    M = material_at(apex, tables.full, tables.apex_lo, tables.apex_hi, tables.table)
    m = initial_composition(case, grid) * M[None]
    initial = m.copy()
    n_k = m.shape[0]
    apex_rate = case.flow_rate / (np.pi * case.hopper.cylinder_radius**2)   # crater descent, m/s (upper bound in the cylinder)
    dt_apex = APEX_MOVE_PER_STEP * grid.dz / apex_rate
    gamma = np.zeros(grid.shape)
    F_r, F_z = np.zeros((grid.n_z, grid.n_r + 1)), np.zeros((grid.n_z + 1, grid.n_r))
    flowing = np.zeros(grid.shape, dtype=bool)
    times, outlet = [], []
    snaps, pending = {}, sorted(float(s) for s in snapshot_times)
    limits = {"courant": 0, "positivity": 0, "apex": 0, "segregation": 0, "max_step": 0, "end": 0}
    dt = min(dt_apex, max_step, 1e-3)
    t = 0.0
    while pending and pending[0] <= 0.0:
        snaps[pending.pop(0)] = _snapshot(m, M, flowing, F_r, F_z, gamma, grid)
    n_steps = 0
    while t < end_time * (1 - 1e-12):
        bounds = {"apex": dt_apex, "max_step": max_step, "end": end_time - t}
        if segregating:
            bounds["segregation"] = stable_step(D, S, P, d, max(gamma.max(), 1.0), grid.dr, grid.dz,
                                                coefficients.scaled)
        name = min(bounds, key=bounds.get)
        dt = min(bounds[name], 2.0 * dt) if name != "end" else bounds[name]
        for attempt in range(40):   # shrink until the Courant condition and positivity hold
            t_new = t + dt
            M_new = material_at(model.crater_apex(t_new), tables.full, tables.apex_lo,
                                tables.apex_hi, tables.table)
            loss = np.maximum(M - M_new, 0.0) / dt
            flowing = (tc <= t_new) & (M_new > 0.0)
            flowing[0] |= outlet_rows & (M_new[0] > 0.0)
            target = channel_top(M_new, tables.full, flowing)
            F_r, F_z = channel_fluxes(float(loss.sum()), target, flowing, grid.r_faces,
                                      grid.z_faces, grid.outlet_area, case.B)
            out = outflow_rate(F_r, F_z)
            moving = out > 0.0
            courant = float(np.max(out[moving] * dt / M[moving])) if moving.any() else 0.0
            if courant > cfl:
                dt *= 0.9 * cfl / courant
                name = "courant"
                continue
            if segregating:
                active = flowing & (M > 0.0) & (M_new > 0.0)
                gamma = strain_rate(F_r, F_z, grid.area_r, grid.area_z, grid.r_centers, grid.dr,
                                    grid.dz, flowing)
                with np.errstate(invalid="ignore", divide="ignore"):
                    c = np.where(M > 0.0, m / np.where(M > 0.0, M, 1.0), 0.0)
                J_r, J_z = segregation_fluxes(c, gamma, active, grid.area_r, grid.area_z, grid.dr,
                                              grid.dz, D, S, P, d, coefficients.scaled)
            else:
                J_r = np.zeros((n_k, grid.n_z, grid.n_r + 1))
                J_z = np.zeros((n_k, grid.n_z + 1, grid.n_r))
            m_try, out_k = species_step(m, M, loss, F_r, F_z, J_r, J_z, target, dt)
            if np.isfinite(m_try).all() and m_try.min() >= -POSITIVITY_TOLERANCE * grid.volume.max():
                break
            dt *= 0.5   # a species would go negative: the explicit step was too long
            name = "positivity"
        else:
            k, j, i = np.unravel_index(np.nanargmin(m_try), m_try.shape)
            raise SolverError(f"t = {t:.6g} s: no step keeps species {case.species[k]!r} bounded in "
                              f"cell (z index {j}, r index {i}) (volume {m_try[k, j, i]:.3g} m3, "
                              f"Courant number {courant:.3g})")
        m = m_try
        limits[name] = limits.get(name, 0) + 1
        M = M_new
        t = t_new
        n_steps += 1
        times.append(t)
        outlet.append(out_k)
        while pending and pending[0] <= t + 1e-12:
            snaps[pending.pop(0)] = _snapshot(m, M, flowing, F_r, F_z, gamma, grid)
        if progress is not None:
            progress(t, end_time)
    stats = {"steps": n_steps, "wall_time_s": time.perf_counter() - start,
             "step_limited_by": limits, "max_step_s": float(np.max(np.diff([0.0] + times))) if times else 0.0,
             "min_step_s": float(np.min(np.diff([0.0] + times))) if times else 0.0,
             "cfl": cfl, "segregation_kernels_run": segregating}
    return DischargeResult(np.asarray(times), np.asarray(outlet).reshape(-1, n_k), initial, m, snaps, stats)
