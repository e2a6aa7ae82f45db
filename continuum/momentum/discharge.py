"""Discharge of a single-fraction fill with the momentum closure: the time loop that alternates
the momentum solve (`continuum.momentum.solver`) and the bounded TVD transport of the solids fraction
(`continuum.species.advection`), with the diagnostics of issue 3 (outlet rate, stagnant speed, width of
the flowing zone, end of discharge, volume balance). The orchestrator `continuum.run` owns the
scene-level loop with species and output; this module is the momentum closure's reference loop,
used by the scene tests and the flow benchmark.

Coupling, per step of length dt (s):
1. momentum at t -> t + dt from phi(t): face fluxes F (divergence-free, F_z[0] = -Q per ring);
2. transport phi(t) -> phi(t + dt) with F. Air enters through the open top: the transport kernel
   takes the inside cell's value on the top face, so the top inflow is passed to it with zero
   flux (the air it carries holds no solids, phi = 0, which is what a zero flux contributes);
   top outflow (material pushed out of the domain, none in practice) is kept and counted;
3. optional compaction (`settling_speed`, m/s; None: off): in flowing cells, solids fall into
   a partly filled cell below (`settle_solids`). The one-fluid model advects phi with the bulk
   velocity and has no mechanism that refills a diluted cell: the channel, faster on the axis
   than at its edges, draws the air-material interface down the axis and numerical diffusion
   spreads it into a diluted column that reaches the outlet (without compaction the solids
   outflow of scene 6.1 falls to ~0.6-0.75 Q after 40 s). The paper keeps "the flowing channel
   maintained filled" (its Fig 2); this is our closure for it, not the paper's;
4. dt for the next step from the transport Courant number, at most max_step.

Diagnostics (every `sample_every` steps):
* outlet: volume rate (m^3/s, Q by construction) and bulk-material rate = solids rate / phi_max;
* stagnant speed ratio: largest cell speed among stagnant cells holding material (phi >
  phi_max / 2), over the outlet speed Q / A_out. Stagnant: the flowing fraction of the
  solver's viscosity is zero (no sub-cell sample of T_c under the cell's material has been
  reached, `continuum.stagnant.flowing_fraction`; with one T_c per cell, T_c > t); a partly flowing cell
  is not stagnant, a surface cell whose air part only has passed T_c is. Also excluding the
  transition band (cells face-adjacent to flowing cells), where the cell-centred speed
  averages in a face shared with the flowing zone;
* width of the flowing zone at a height: 2 r where the cell speed falls below
  `flow_threshold` (default 1e-2; also recorded at 1e-3) times the outlet speed, by linear
  interpolation between ring centres. The zone is everything inside the stagnant material, as
  the stagnant-zone model's width is: air (phi <= phi_max / 2; above the crater's surface, when
  the crater comes down through the height) counts as inside it, whatever the speed of the air
  (on 6.3's 4x mesh the calm air over the crater cut the width measured at 1.025 m to a third
  for 7 s); its speed is taken as the outlet speed, so where air meets stagnant material the
  threshold is crossed next to the stagnant ring's centre: that boundary is placed to within a
  cell, outwards. Two ways to reach a height between two rows:
    - "width", "width_1e-3": threshold on the rows' speeds interpolated linearly in z (the
      first estimator; air where phi interpolated the same way is < phi_max / 2: a cell of
      the row above that is air while the one below is full puts the surface above the
      level, not at it); where the boundary radius changes fast with z (the crater cone crosses
      a row: 1.5 cells of radius per row at 34 degrees) the threshold, small against the
      channel speed, picks the wider row's extent, so this estimator leans to the wider row;
    - "width_rows", "width_rows_1e-3": each row's width at the threshold, interpolated
      linearly in z: the boundary radius r_b(z) sampled at the row centres, a smooth function
      of z, interpolated as such;
    - "width_faces_1e-3": the finite-volume reading of the level's speeds: a ring is flowing
      when its speed is at or above the threshold, and the zone ends at the outer face of the
      last flowing ring from the axis (`speed_width_faces`). The solver holds a ring still
      until the boundary passes its centre, so this reading is off by up to half a ring,
      inwards or outwards; the interpolating estimators lean outwards. Recorded to show that
      the paper mesh's width error is set by the rings, not by the estimator;
  also "width_mask" (2 x the outer face radius of the flowing mask) and "width_fraction" (the
  equivalent width of the flowing fraction, 2 sqrt(sum f (r_i+1^2 - r_i^2)), interpolated in z
  the same way): the stagnant-zone field as the solver samples it. NaN once the free surface at
  the wall is below the level;
* material volume inside (sum phi V / phi_max) and discharged, for the volume balance.
"""

import time

import numpy as np

from common.jit import njit
from continuum.momentum.transport import settle_species
from continuum.species.advection import advect_fraction


@njit
def settle_solids(phi, volume, area_z, flowing, max_packing, speed, dt):
    """Compaction of flowing material: solids fall from a flowing cell into the cell below at
    the hindered-settling rate speed * area * phi_up * (1 - phi_low / phi_max) (m^3/s of
    solids); air is displaced upwards. The one-fraction case of
    `momentum.transport.settle_species` (one species holding all the solids). Returns the solids
    volume moved (m^3)."""
    m = (phi * volume / max_packing).reshape((1,) + phi.shape)
    return settle_species(m, phi, volume, area_z, flowing, max_packing, speed, dt)


def speed_width(speed, r_centers, threshold):
    """Width 2 r (m) of the region from the axis where the speed exceeds `threshold` (m/s),
    interpolated linearly in r between ring centres; 0 if the axis ring is below threshold."""
    above = speed >= threshold
    if not above[0]:
        return 0.0
    k = int(np.argmin(above)) if not above.all() else len(speed)
    if k >= len(speed):
        return 2.0 * r_centers[-1]
    s0, s1 = speed[k - 1], speed[k]
    frac = (s0 - threshold) / (s0 - s1)
    return 2.0 * (r_centers[k - 1] + frac * (r_centers[k] - r_centers[k - 1]))


def speed_width_faces(speed, r_faces, threshold):
    """Width 2 r (m) of the rings from the axis whose speed is at or above `threshold` (m/s):
    twice the outer face radius of the last of them; 0 if the axis ring is below threshold."""
    above = speed >= threshold
    k = len(speed) if above.all() else int(np.argmin(above))
    return 2.0 * r_faces[k]


def level_speed(speed, grid, height):
    """Cell speeds interpolated linearly in z to `height` (m), per ring."""
    zc = grid.z_centers
    j = int(np.clip(np.searchsorted(zc, height) - 1, 0, len(zc) - 2))
    w = np.clip((height - zc[j]) / (zc[j + 1] - zc[j]), 0.0, 1.0)
    return (1.0 - w) * speed[j] + w * speed[j + 1]


def level_rows(measure, field, grid, height):
    """measure(row) of the two rows of `field` around `height` (m), interpolated linearly in z."""
    zc = grid.z_centers
    j = int(np.clip(np.searchsorted(zc, height) - 1, 0, len(zc) - 2))
    w = np.clip((height - zc[j]) / (zc[j + 1] - zc[j]), 0.0, 1.0)
    return (1.0 - w) * measure(field[j]) + w * measure(field[j + 1])


def band_cells(flowing):
    """Stagnant cells face-adjacent to a flowing cell."""
    nb = np.zeros_like(flowing)
    nb[1:] |= flowing[:-1]
    nb[:-1] |= flowing[1:]
    nb[:, 1:] |= flowing[:, :-1]
    nb[:, :-1] |= flowing[:, 1:]
    return nb & ~flowing


def flow_diagnostics(solver, phi, flowing, width_height, max_packing, flow_threshold=1e-2):
    """The issue-3 numbers of the solver's current velocity field (module docstring):
    stagnant_ratio, stagnant_ratio_outside_band (speed over the outlet speed Q / A_out at s = 1),
    width, width_1e-3 (speed thresholds flow_threshold and 1e-3 of the outlet speed),
    width_faces_1e-3 (the outer face of the last ring at or above 1e-3 of it) and
    width_mask (of `flowing`, the solver's onset mask stats["flowing"]), width_rows,
    width_rows_1e-3 (row widths interpolated in z) and width_fraction (of the solver's flowing
    fraction), m, at `width_height` (NaN once the wall ring there is empty)."""
    grid = solver.grid
    u_out = solver.outlet_speed
    speed = solver.cell_speed()
    material = phi > 0.5 * max_packing
    moving = solver.flowing_fraction > 0.0          # f of the viscosity (flowing: T_c onset)
    stagnant = material & ~moving
    air = (grid.volume > 0.0) & ~material
    band = band_cells(moving)
    ratio = speed[stagnant].max() / u_out if stagnant.any() else 0.0
    outside = stagnant & ~band
    ratio_out = speed[outside].max() / u_out if outside.any() else 0.0
    # the level still holds a stagnant annulus while the wall ring is filled there
    j_lvl = int(np.searchsorted(grid.z_faces, width_height) - 1)
    if phi[min(j_lvl + 1, grid.n_z - 1), -1] > 0.5 * max_packing:
        # air at the level where phi interpolated to it is below phi_max / 2 (the surface of
        # a column crossing the level, not the air of the row above it)
        lvl_air = ((level_speed(phi, grid, width_height) < 0.5 * max_packing)
                   & (level_speed((grid.volume > 0.0) * 1.0, grid, width_height) > 0.5))
        lvl = level_speed(speed, grid, width_height)
        lvl = np.where(lvl_air, np.maximum(lvl, u_out), lvl)          # air is not stagnant
        inside = np.where(air, np.maximum(speed, u_out), speed)
        w = speed_width(lvl, grid.r_centers, flow_threshold * u_out)
        w3 = speed_width(lvl, grid.r_centers, 1e-3 * u_out)
        w3f = speed_width_faces(lvl, grid.r_faces, 1e-3 * u_out)
        wm = speed_width(level_speed(flowing.astype(float), grid, width_height),
                         grid.r_centers, 0.5)
        wr = level_rows(lambda row: speed_width(row, grid.r_centers, flow_threshold * u_out),
                        inside, grid, width_height)
        wr3 = level_rows(lambda row: speed_width(row, grid.r_centers, 1e-3 * u_out),
                         inside, grid, width_height)
        ring = grid.r_faces[1:] ** 2 - grid.r_faces[:-1] ** 2
        wf = level_rows(lambda row: 2.0 * np.sqrt(np.dot(row, ring)),
                        solver.flowing_fraction, grid, width_height)
    else:
        w = w3 = w3f = wm = wr = wr3 = wf = np.nan
    return {"stagnant_ratio": ratio, "stagnant_ratio_outside_band": ratio_out, "width": w,
            "width_1e-3": w3, "width_faces_1e-3": w3f, "width_mask": wm, "width_rows": wr,
            "width_rows_1e-3": wr3, "width_fraction": wf}


def run_discharge(solver, phi0, t_end, width_height, max_packing, sample_every=100,
                  flow_threshold=1e-2, settling_speed=None, progress=None):
    """Run the momentum-closure discharge from solids fraction phi0 to t_end (s).
    Returns a dict of time series (numpy arrays) and totals; see the module docstring."""
    grid = solver.grid
    open_cell = grid.volume > 0.0
    phi = phi0.copy()
    initial = float(np.sum(phi * grid.volume))          # solids volume, m^3
    discharged = 0.0
    lost_top = 0.0
    t, dt = 0.0, solver.max_step
    series = {k: [] for k in ("t", "dt", "outlet_volume_rate", "outlet_material_rate",
                              "stagnant_ratio", "stagnant_ratio_outside_band", "width",
                              "width_1e-3", "width_mask", "inside", "discharged", "n_flowing")}
    last_discharged, last_t = 0.0, 0.0
    wall0 = time.perf_counter()
    n = 0
    while t < t_end - 1e-12:
        dt = min(dt, t_end - t)
        F_r, F_z, stats = solver.advance(phi, t, dt)   # p only when asked for
        F_adv = F_z.copy()
        F_adv[-1] = np.maximum(F_z[-1], 0.0)             # air inflow carries no solids
        top_out = float(dt * np.sum(F_adv[-1] * phi[-1]))
        phi, out = advect_fraction(phi, open_cell, grid.volume, F_r, F_adv, dt)
        if settling_speed:
            settle_solids(phi, grid.volume, grid.area_z, stats["flowing"], max_packing,
                          settling_speed, dt)
        discharged += out
        lost_top += top_out
        t += dt
        n += 1
        if n % sample_every == 0 or t >= t_end - 1e-12:
            diag = flow_diagnostics(solver, phi, stats["flowing"], width_height, max_packing,
                                    flow_threshold)
            rate = (discharged - last_discharged) / (t - last_t) / max_packing
            last_discharged, last_t = discharged, t
            for k, v in (("t", t), ("dt", dt), ("outlet_volume_rate", -F_z[0].sum()),
                         ("outlet_material_rate", rate), ("stagnant_ratio", diag["stagnant_ratio"]),
                         ("stagnant_ratio_outside_band", diag["stagnant_ratio_outside_band"]),
                         ("width", diag["width"]), ("width_1e-3", diag["width_1e-3"]),
                         ("width_mask", diag["width_mask"]),
                         ("inside", float(np.sum(phi * grid.volume))),
                         ("discharged", discharged), ("n_flowing", stats["n_flowing"])):
                series[k].append(v)
            if progress is not None:
                progress(t, series, time.perf_counter() - wall0)
        dt = solver.max_time_step()
    result = {k: np.asarray(v) for k, v in series.items()}
    inside = float(np.sum(phi * grid.volume))
    result.update(phi=phi, initial=initial, final_inside=inside, total_discharged=discharged,
                  lost_top=lost_top, n_steps=n, n_factorisations=solver.n_factorisations,
                  wall_time=time.perf_counter() - wall0,
                  balance_error=abs(inside + discharged + lost_top - initial) / initial)
    return result


def discharge_end(t, material_rate, flow_rate, fraction=0.5):
    """End of discharge, s: the end of the first sample interval after which the bulk-material
    outflow stays below `fraction` of Q. material_rate[i] is the mean over the interval that
    ends at t[i]; the answer is t[i + 1] for the last interval i at or above fraction * Q, so it
    lies up to one interval after the drop (an upper bound, never early). NaN if the outflow
    has not dropped by the last interval."""
    above = material_rate >= fraction * flow_rate
    if not above.any():
        return np.nan
    last = int(np.flatnonzero(above)[-1])
    return float(t[last + 1]) if last + 1 < len(t) else np.nan
