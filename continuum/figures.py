"""Figures of a scene from its result file (matplotlib, Agg backend).

- boundaries.png: stagnant-zone boundary and free surface at the report times (paper Figs 6a, 7b,
  10b), with the final repose line through the outlet edge.
- width.png: flowing-zone width at the tracked height over time (paper Fig 6b).
"""

from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402


def _read(path):
    with h5py.File(path, "r") as f:
        st = {k: f["stagnant"][k][()] for k in f["stagnant"]}
        st.update(dict(f["stagnant"].attrs))
        params = yaml.safe_load(f["case"].attrs["parameters_yaml"])
        grid = {k: f["grid"][k][()] for k in ("r_faces", "z_faces")}
    return st, params, grid


def _hopper_outline(params):
    g = params["geometry"]
    R, Hc, Hcon = 0.5 * g["cylinder_diameter_m"], g["cylinder_height_m"], g["cone_height_m"]
    r_out = 0.5 * g["outlet_diameter_m"]
    if Hcon == 0:
        return [r_out, R, R], [0, 0, Hc]
    return [r_out, R, R], [0, Hcon, Hcon + Hc]


def plot_boundaries(h5_path, png_path):
    st, params, _ = _read(h5_path)
    fig, ax = plt.subplots(figsize=(5.0, 6.0))
    wr, wz = _hopper_outline(params)
    ax.plot(wr, wz, "k-", lw=2)
    cmap = plt.get_cmap("viridis")
    times = st["boundary_times"]
    for k, t in enumerate(times):
        colour = cmap(k / max(len(times) - 1, 1))
        r_b = st["boundary_radius"][k]
        surf = st["surface_height"][k]
        below = (st["boundary_z"] <= np.interp(r_b, st["surface_r"], surf) + 1e-9) & (r_b > 0.0)
        ax.plot(r_b[below], st["boundary_z"][below], color=colour, lw=1.2, label=f"{t:g} s")
        ax.plot(st["surface_r"], surf, color=colour, lw=0.8, ls="--")
    phi = np.radians(params["mixture"]["angle_of_repose_deg"])
    r_out = 0.5 * params["geometry"]["outlet_diameter_m"]
    rr = np.linspace(r_out, wr[-1], 50)
    ax.plot(rr, (rr - r_out) * np.tan(phi), "r:", lw=1.5, label="final (L)")
    ax.set_xlabel("r (m)")
    ax.set_ylabel("z (m)")
    ax.set_aspect("equal")
    ax.set_title(f"{params['name']}: stagnant-zone boundary (solid)\nand free surface (dashed)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    Path(png_path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, dpi=120)
    plt.close(fig)


def plot_width(h5_path, png_path):
    st, params, _ = _read(h5_path)
    fig, ax = plt.subplots(figsize=(5.0, 3.5))
    ax.plot(st["series_time"], st["width"], "b-")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("flowing-zone width (m)")
    ax.set_title(f"{params['name']}: width at z = {st['width_height_m']:.3g} m")
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    Path(png_path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, dpi=120)
    plt.close(fig)


def plot_scene(h5_path, out_dir):
    """All figures of a scene into `out_dir`; returns their paths."""
    out_dir = Path(out_dir)
    paths = [out_dir / "boundaries.png", out_dir / "width.png"]
    plot_boundaries(h5_path, paths[0])
    plot_width(h5_path, paths[1])
    return paths
