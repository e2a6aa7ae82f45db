"""What the figures of a scene share: reading a result file, the hopper's outline, clipping a
curve to the inside of the hopper, the report times shown, and saving a figure.

Lengths in m, times in s. The hopper is axisymmetric, flat-bottomed (cone height 0) or with a
cone of height H_c from the outlet radius r_o at z = 0 to the cylinder radius R at z = H_c:
    wall radius      r_w(z) = r_o + (R - r_o) z / H_c   (z < H_c),   R above;
    floor height     z_f(r) = H_c (r - r_o) / (R - r_o) (r > r_o),   0 over the outlet.
Material lies only at z >= z_f(r): a free surface or a repose line that the stagnant-zone model
continues below the floor or through the wall (its crater is a cone through a virtual apex that
ends below the outlet) is no material and is not drawn.
"""

from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import yaml
from matplotlib.patches import Polygon

MATERIAL_SHOWN = 0.5   # a cell is drawn as material when at least this share of it holds material


def read_scene(path):
    """(stagnant group as a dict with its attributes, merged case parameters, grid faces and
    centroids) of a result file."""
    with h5py.File(path, "r") as f:
        st = {k: f["stagnant"][k][()] for k in f["stagnant"]}
        st.update(dict(f["stagnant"].attrs))
        params = yaml.safe_load(f["case"].attrs["parameters_yaml"])
        grid = {k: f["grid"][k][()] for k in ("r_faces", "z_faces", "volume", "fill_fraction",
                                              "r_centroid", "z_centroid")}
    return st, params, grid


def hopper_dimensions(params):
    """(R, r_o, H_c, H) in m: cylinder and outlet radii, cone and total height."""
    g = params["geometry"]
    R, r_out = 0.5 * g["cylinder_diameter_m"], 0.5 * g["outlet_diameter_m"]
    return R, r_out, g["cone_height_m"], g["cone_height_m"] + g["cylinder_height_m"]


def hopper_outline(params):
    """(r, z) of the wall from the outlet edge to the top, m."""
    R, r_out, Hcon, H = hopper_dimensions(params)
    return [r_out, R, R], [0.0, Hcon, H]


def clip_to_hopper(artist, ax, params, top, mirror=False):
    """Clip a drawn field (a pcolormesh) to the inside of the hopper up to height `top` (m),
    the full section about the axis if `mirror`: cut cells at a cone wall are drawn as whole
    rectangles otherwise, and stick out of the wall."""
    R, r_out, Hcon, _ = hopper_dimensions(params)
    half = [(r_out, 0.0), (R, Hcon), (R, top)]
    left = [(-r, z) for r, z in reversed(half)] if mirror else [(0.0, top), (0.0, 0.0)]
    artist.set_clip_path(Polygon(left + half, closed=True, transform=ax.transData))


def floor_height(params, r):
    """z_f(r), m: the height of the hopper's bottom (floor or cone) under radius r."""
    R, r_out, Hcon, _ = hopper_dimensions(params)
    r = np.asarray(r, dtype=float)
    return np.where(r > r_out, Hcon * (r - r_out) / (R - r_out), 0.0) if Hcon > 0 else np.zeros_like(r)


def inside_hopper(params, r, z):
    """The part of the curve z(r) (m) that lies above the hopper's bottom: NaN below it, with the
    point where the curve meets the bottom inserted, so that a drawn line ends on the wall or the
    floor. Returns (r, z)."""
    r, z = np.asarray(r, dtype=float), np.asarray(z, dtype=float)
    gap = z - floor_height(params, r)
    out_r, out_z = [], []
    for k in range(len(r)):
        if k > 0 and np.sign(gap[k]) * np.sign(gap[k - 1]) < 0:
            s = gap[k - 1] / (gap[k - 1] - gap[k])
            rc = r[k - 1] + s * (r[k] - r[k - 1])
            out_r.append(rc)
            out_z.append(float(floor_height(params, rc)))
        out_r.append(r[k])
        out_z.append(z[k] if gap[k] >= 0.0 else np.nan)
    return np.array(out_r), np.array(out_z)


def report_picks(times, max_panels):
    """Indices of up to `max_panels` of `times`, spread evenly, first and last included."""
    if len(times) == 0:
        return []
    return sorted({round(x) for x in np.linspace(0, len(times) - 1, min(max_panels, len(times)))})


def snapshot_groups(f):
    """[(time s, {field: array} with the group's attributes)] of a result file, by time."""
    if "snapshots" not in f:
        return []
    snaps = [{k: g[k][()] for k in g} | dict(g.attrs) for g in f["snapshots"].values()]
    return sorted(((float(s["time_s"]), s) for s in snaps), key=lambda ts: ts[0])


def boundary_at(st, t):
    """(r, z) of the stagnant-zone model's boundary at report time t (s), m: the points that flow
    and lie under the free surface; empty before anything flows (t = 0)."""
    k = int(np.argmin(np.abs(st["boundary_times"] - t)))
    if not np.isclose(st["boundary_times"][k], t, rtol=1e-9, atol=1e-9):
        return np.zeros(0), np.zeros(0)
    r_b, z = st["boundary_radius"][k], st["boundary_z"]
    shown = (r_b > 0.0) & (z <= np.interp(r_b, st["surface_r"], st["surface_height"][k]) + 1e-9)
    return r_b[shown], z[shown]


def model_material(st, grid, t):
    """Cells (n_z, n_r) that hold material at time t (s) by the stagnant-zone model: filled at
    t = 0 and with the centroid below the model's free surface at t (a report time, or 0)."""
    filled = grid["fill_fraction"] >= MATERIAL_SHOWN
    if t <= 0.0:
        return filled
    k = int(np.argmin(np.abs(st["boundary_times"] - t)))
    surface = np.interp(grid["r_centroid"], st["surface_r"], st["surface_height"][k])
    return filled & (grid["z_centroid"] <= surface)


def outlet_mass_flow_at(f, st, params, t):
    """Mass flow (kg/s) leaving the outlet at time t (s): the outlet record's sample interval
    that holds t (the one that ends at t when t is an edge), or, for a scene without one, the
    stagnant-zone model's stream (Q of fill-packed material until its end of discharge)."""
    if "outlet" in f:
        edges = f["outlet/sample_edges"][()]
        rate = f["outlet/mass_flow"][()].sum(axis=1)
        k = int(np.clip(np.searchsorted(edges, t) - 1, 0, len(rate) - 1))
        return float(rate[k])
    packing = params["fill"]["solids_fraction"] or params["mixture"]["max_packing_fraction"]
    rho = params["mixture"]["solid_density_kg_m3"] * packing
    return st["flow_rate_m3_s"] * rho if t < st["discharge_end_s"] else 0.0


def save(fig, png_path, tight=True):
    if tight:
        fig.tight_layout()
    Path(png_path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
