"""Field figures of a scene in the (r, z) plane, from its result file.

- snapshots.png: material (light: flowing, dark: stagnant), its velocity and the stagnant-zone
  model's boundary at up to four report times (paper Figs 8, 11). One arrow scale for every
  panel; each panel names the largest speed it draws and the mass flow leaving the outlet then.
- composition.png: each species' weight fraction (wt%) in the full vertical section (the
  axisymmetric half mirrored about the axis) at t = 0 (the fill, paper Figs 7a, 10a) and at the
  snapshot times, with the stagnant-zone model's boundary and free surface over it. One colour
  scale per species, fixed over time.

Each figure has a `*_panels` function that returns the numbers drawn, so that tests check data,
not looks. A cell is drawn as material when at least half of it holds material (MATERIAL_SHOWN):
the composition of a nearly empty cell is the ratio of two round-off volumes.

A single-size scene on the kinematic closure runs no transport and has no snapshot: its panels
show the stagnant-zone model's material (fill below the model's free surface) and flowing zone
(T_c <= t), without a velocity, and its single species at 100 wt%.
"""

import textwrap

import h5py
import numpy as np
from matplotlib import patheffects
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LogNorm

from continuum.io.figures_common import (
    MATERIAL_SHOWN,
    boundary_at,
    clip_to_hopper,
    hopper_outline,
    inside_hopper,
    model_material,
    outlet_mass_flow_at,
    plt,
    read_scene,
    report_picks,
    save,
    snapshot_groups,
)

MAX_PANELS = 4   # report times shown (composition.png: t = 0 besides)
ARROWS_ACROSS = 8   # direction arrows at most across the radius of snapshots.png
SPEED_DECADES = 1e-3   # snapshots.png's speed colours span [1e-3, 1] x the largest speed shown
SPEED_CMAP = "plasma"


def snapshot_panels(h5_path, max_panels=MAX_PANELS):
    """What snapshots.png draws: [{time_s, shade (n_z, n_r: 1 air, 0.75 flowing, 0.35
    stagnant), u_r, u_z (m/s, zero outside the material), speed_max (m/s, the largest |u| drawn),
    outlet_kg_s, has_velocity}], at up to `max_panels` report times."""
    st, params, grid = read_scene(h5_path)
    panels = []
    with h5py.File(h5_path, "r") as f:
        snaps = snapshot_groups(f)
        if snaps:
            for k in report_picks([t for t, _ in snaps], max_panels):
                t, snap = snaps[k]
                material = snap["material_fraction"] >= MATERIAL_SHOWN
                u_r = np.where(material, snap["u_r"], 0.0)
                u_z = np.where(material, snap["u_z"], 0.0)
                panels.append({"time_s": t, "material": material, "flowing": snap["flowing"] > 0,
                               "u_r": u_r, "u_z": u_z, "has_velocity": True})
        else:     # no transport: the stagnant-zone model's material and flowing zone
            tc = np.nan_to_num(st["critical_time"], nan=np.inf)
            for k in report_picks(st["boundary_times"], max_panels):
                t = float(st["boundary_times"][k])
                material = model_material(st, grid, t)
                zero = np.zeros(material.shape)
                panels.append({"time_s": t, "material": material, "flowing": tc <= t,
                               "u_r": zero, "u_z": zero, "has_velocity": False})
        for p in panels:
            p["shade"] = np.where(p["material"], np.where(p["flowing"], 0.75, 0.35), 1.0)
            p["speed_max"] = float(np.hypot(p["u_r"], p["u_z"]).max())
            p["outlet_kg_s"] = outlet_mass_flow_at(f, st, params, p["time_s"])
    return panels


def speed_label(panel):
    """A snapshot panel's speed line: the largest speed of the field it draws, m/s."""
    if not panel["has_velocity"]:
        return "velocity: not computed"
    if panel["speed_max"] > 0.0:
        return f"max |u| = {panel['speed_max']:.2g} m/s"
    return "max |u| = 0 m/s (at rest)"


def arrow_cells(n_z, n_r, dr, dz, across=ARROWS_ACROSS):
    """Row and column indices of the cells that get an arrow: every k-th cell from the axis and
    the outlet row, at most `across` in r, about as far apart in z as in r (m)."""
    k_r = max(1, int(np.ceil(n_r / across)))
    k_z = max(1, round(k_r * dr / dz))
    return np.arange(0, n_z, k_z), np.arange(0, n_r, k_r), k_r * dr


def plot_snapshots(h5_path, png_path, max_panels=MAX_PANELS):
    """Material, its velocity and the model's stagnant boundary at up to `max_panels` report
    times. Every moving cell is coloured by its speed on a log scale that is the same for every
    panel (the channel above the orifice moves 10-100x slower than the orifice itself: arrows
    scaled with the speed would show the orifice only); arrows of one length on a coarser
    lattice (`arrow_cells`) give the direction. Speeds below SPEED_DECADES of the largest count
    as at rest, as the momentum flow's width does (`run.FlowSampler`: |u| > 1e-3 of the outlet
    speed): the momentum closure's stagnant zone creeps at 1e-4-1e-3 of it."""
    st, params, grid = read_scene(h5_path)
    panels = snapshot_panels(h5_path, max_panels)
    n = max(len(panels), 1)
    rf, zf = grid["r_faces"], grid["z_faces"]
    panel_height = 4.6                 # inches; the width follows the hopper's aspect
    fig, axes = plt.subplots(1, n, squeeze=False, layout="constrained", figsize=(
        n * (panel_height * rf[-1] / zf[-1] + 0.75) + 1.3, panel_height + 1.3))
    rc, zc = np.meshgrid(0.5 * (rf[1:] + rf[:-1]), 0.5 * (zf[1:] + zf[:-1]))
    rows, cols, spacing = arrow_cells(len(zf) - 1, len(rf) - 1, rf[1] - rf[0], zf[1] - zf[0])
    wr, wz = hopper_outline(params)
    u_ref = max([p["speed_max"] for p in panels] + [0.0])
    norm = LogNorm(vmin=SPEED_DECADES * u_ref, vmax=u_ref) if u_ref > 0 else None
    for ax, p in zip(axes[0], panels):
        shade = ax.pcolormesh(rf, zf, p["shade"], cmap="gray", vmin=0, vmax=1, shading="flat")
        clip_to_hopper(shade, ax, params, zf[-1])
        speed = np.hypot(p["u_r"], p["u_z"])
        if norm is not None and speed.max() > 0.0:
            shown = np.ma.masked_less(speed, norm.vmin)
            colour = ax.pcolormesh(rf, zf, shown, cmap=SPEED_CMAP, norm=norm, shading="flat")
            clip_to_hopper(colour, ax, params, zf[-1])
            u_r, u_z = p["u_r"][np.ix_(rows, cols)], p["u_z"][np.ix_(rows, cols)]
            sub = np.hypot(u_r, u_z)
            moving = sub >= norm.vmin
            length = 0.8 * spacing / sub[moving]
            ax.quiver(rc[np.ix_(rows, cols)][moving], zc[np.ix_(rows, cols)][moving],
                      u_r[moving] * length, u_z[moving] * length, color="w", edgecolor="k",
                      linewidth=0.3, angles="xy", scale_units="xy", scale=1.0, width=0.014,
                      pivot="mid")
        r_b, z_b = boundary_at(st, p["time_s"])
        ax.plot(r_b, z_b, "k-", lw=1.2)
        ax.plot(wr, wz, "k-", lw=2)
        ax.set_title(f"t = {p['time_s']:.3g} s\n{speed_label(p)}\n"
                     f"outlet {p['outlet_kg_s']:.3g} kg/s", fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlabel("r (m)")
    axes[0][0].set_ylabel("z (m)")
    if norm is not None:
        bar = fig.colorbar(ScalarMappable(norm=norm, cmap=SPEED_CMAP), ax=list(axes[0]),
                           shrink=0.8, pad=0.02)
        bar.set_label("material speed |u| (m/s)", fontsize=8)
        bar.ax.tick_params(labelsize=7)
        how = ("colour: speed of the moving material (one log scale for all panels), "
               "arrows: its direction;\ngrey: material at rest or slower than 1e-3 of the "
               "largest speed (light: in the flowing zone, dark: stagnant)")
    else:
        how = ("grey: material (light: flowing, dark: stagnant), no velocity field: a "
               "single-size scene\non the kinematic closure runs no transport; its material "
               "and flowing zone are the stagnant-zone model's")
    fig.suptitle(f"{params['name']}: {how}; black: stagnant-zone model's boundary", fontsize=8)
    save(fig, png_path, tight=False)


def composition_panels(h5_path, max_panels=MAX_PANELS):
    """What composition.png draws: (species names, [{time_s, wt: {species: (n_z, n_r) wt%, NaN
    where no material is drawn}}] at t = 0 and up to `max_panels` snapshot times, {species:
    (low, high) wt%, the colour range, the same at every time})."""
    st, params, grid = read_scene(h5_path)
    names = list(params["mixture"]["species"])
    panels = []
    with h5py.File(h5_path, "r") as f:
        snaps = snapshot_groups(f)
        if "inventory/initial_fields/species_volume" in f:
            m = f["inventory/initial_fields/species_volume"][()]
            M = m.sum(axis=0)
            with np.errstate(invalid="ignore", divide="ignore"):
                shown = M >= MATERIAL_SHOWN * grid["volume"]
                c = np.where(shown[None] & (M > 0.0), m / np.where(M > 0.0, M, 1.0), np.nan)
            panels.append((0.0, c))
        for k in report_picks([t for t, _ in snaps], max_panels):
            t, snap = snaps[k]
            shown = snap["material_fraction"] >= MATERIAL_SHOWN
            panels.append((t, np.where(shown[None], snap["composition"], np.nan)))
    if not snaps:     # one species, no transport: 100 wt% wherever the model has material
        times = [0.0] + [float(st["boundary_times"][k])
                         for k in report_picks(st["boundary_times"], max_panels)]
        panels = [(t, np.where(model_material(st, grid, t)[None], 1.0, np.nan)) for t in times]
    out = [{"time_s": t, "wt": {n: 100.0 * c[k] for k, n in enumerate(names)}} for t, c in panels]
    ranges = {}
    for n in names:
        values = np.concatenate([p["wt"][n][np.isfinite(p["wt"][n])] for p in out])
        low, high = (float(values.min()), float(values.max())) if values.size else (0.0, 100.0)
        if high - low < 1.0:           # a uniform field (one species): the whole range
            low, high = 0.0, 100.0
        ranges[n] = (low, high)
    return names, out, ranges


def mirrored(r_faces, field):
    """The full section of an axisymmetric (n_z, n_r) field: faces (-r ... r) and values."""
    return np.concatenate([-r_faces[::-1], r_faces[1:]]), np.concatenate([field[:, ::-1], field], axis=1)


def plot_composition(h5_path, png_path, max_panels=MAX_PANELS):
    """Each species' weight fraction in the full vertical section at t = 0 and the snapshot
    times (rows: species, columns: times), the model's stagnant boundary (solid) and free
    surface (dashed) over it."""
    st, params, grid = read_scene(h5_path)
    names, panels, ranges = composition_panels(h5_path, max_panels)
    R = 0.5 * params["geometry"]["cylinder_diameter_m"]
    top = grid["z_faces"][-1]
    H = max(hopper_outline(params)[1][-1], st["boundary_z"][-1])   # the wall's or a heap's top
    n_rows, n_cols = len(names), len(panels)
    width = 1.6                        # inches per panel
    fig, axes = plt.subplots(n_rows, n_cols, squeeze=False, layout="constrained",
                             figsize=(width * n_cols + 1.3, n_rows * (width * H / (2 * R) + 0.35) + 0.8))
    outlined = [patheffects.withStroke(linewidth=2.2, foreground="k")]
    wr, wz = hopper_outline(params)
    for row, name in enumerate(names):
        low, high = ranges[name]
        for col, p in enumerate(panels):
            ax = axes[row][col]
            x, values = mirrored(grid["r_faces"], p["wt"][name])
            mesh = ax.pcolormesh(x, grid["z_faces"], np.ma.masked_invalid(values), cmap="viridis",
                                 vmin=low, vmax=high, shading="flat")
            clip_to_hopper(mesh, ax, params, top, mirror=True)
            for sign in (-1.0, 1.0):
                ax.plot(sign * np.asarray(wr), wz, "k-", lw=1.5)
                r_b, z_b = boundary_at(st, p["time_s"])
                ax.plot(sign * r_b, z_b, "w-", lw=1.0, path_effects=outlined)
                k = int(np.argmin(np.abs(st["boundary_times"] - p["time_s"])))
                if p["time_s"] > 0.0 and np.isclose(st["boundary_times"][k], p["time_s"]):
                    r_s, z_s = inside_hopper(params, st["surface_r"], st["surface_height"][k])
                    ax.plot(sign * r_s, z_s, "w--", lw=0.8, path_effects=outlined)
            ax.plot([0.0, 0.0], [0.0, H], color="0.5", lw=0.5, ls="-.")
            ax.set_aspect("equal")
            ax.set_xlim(-1.04 * R, 1.04 * R)
            ax.set_ylim(-0.02 * H, 1.02 * H)
            ax.tick_params(labelsize=6)
            if row == 0:
                ax.set_title("t = 0 (fill)" if p["time_s"] == 0.0 else f"t = {p['time_s']:.3g} s",
                             fontsize=8)
            if row == n_rows - 1:
                ax.set_xlabel("x (m), axis at 0", fontsize=7)
            if col == 0:
                ax.set_ylabel(f"{name}\nz (m)", fontsize=7)
        bar = fig.colorbar(mesh, ax=list(axes[row]), shrink=0.9, pad=0.02)
        bar.set_label(f"{name} (wt%)", fontsize=8)
        bar.ax.tick_params(labelsize=6)
    note = " (one species: 100 wt% wherever there is material)" if len(names) == 1 else ""
    title = (f"{params['name']}: weight fraction of each species in the vertical section (the "
             f"axisymmetric result mirrored about the axis){note}; one colour scale per species, "
             "the same at every time; white: stagnant-zone model's boundary (solid), free surface "
             "(dashed); cells less than half full left blank")
    fig.suptitle(textwrap.fill(title, int(15 * fig.get_figwidth())), fontsize=8)
    save(fig, png_path, tight=False)
