"""Figures of a scene from its result file (matplotlib, Agg backend).

- boundaries.png: stagnant-zone boundary and free surface at the report times (paper Figs 6a, 7b,
  10b), with the final repose line through the outlet edge.
- width.png: flowing-zone width at the tracked height over time (paper Fig 6b).
- outlet.png: weight fraction of each species leaving the outlet over time (paper Figs 9, 12).
- snapshots.png: material, flowing zone, velocity vectors and stagnant boundary at the report
  times (paper Figs 8, 11).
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


def plot_outlet(h5_path, png_path):
    """Outlet weight fractions over time; a single-species scene gets its mass flow instead."""
    with h5py.File(h5_path, "r") as f:
        name = f.attrs["scene"]
        fig, ax = plt.subplots(figsize=(5.5, 3.6))
        if "outlet" in f:
            t = f["outlet/sample_centres"][()]
            w = f["outlet/weight_fraction"][()]
            names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["outlet"].attrs["species"]]
            for k, n in enumerate(names):
                ax.plot(t, 100 * w[:, k], label=n)
            ax.set_ylabel("weight fraction at outlet (%)")
            ax.legend(fontsize=8)
        else:
            t_end = f["stagnant"].attrs["discharge_end_s"]
            q = f["stagnant"].attrs["flow_rate_m3_s"]
            ax.plot([0, t_end, t_end], [q, q, 0.0])
            ax.set_ylabel("outlet volume flow (m$^3$/s)")
        ax.set_xlabel("t (s)")
        ax.set_title(f"{name}: outlet")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        Path(png_path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(png_path, dpi=120)
        plt.close(fig)


def plot_snapshots(h5_path, png_path, max_panels=4):
    """Material (grey: flowing light, stagnant dark), velocity vectors and the model's stagnant
    boundary at up to `max_panels` report times."""
    st, params, grid = _read(h5_path)
    with h5py.File(h5_path, "r") as f:
        keys = sorted(f["snapshots"]) if "snapshots" in f else []
        pick = [keys[int(round(x))] for x in np.linspace(0, len(keys) - 1, min(max_panels, len(keys)))] if keys else []
        snaps = [{k: f["snapshots"][key][k][()] for k in f["snapshots"][key]} | dict(f["snapshots"][key].attrs)
                 for key in pick]
    fig, axes = plt.subplots(1, max(len(snaps), 1), figsize=(2.6 * max(len(snaps), 1), 4.6), squeeze=False)
    rf, zf = grid["r_faces"], grid["z_faces"]
    rc, zc = 0.5 * (rf[1:] + rf[:-1]), 0.5 * (zf[1:] + zf[:-1])
    wr, wz = _hopper_outline(params)
    for ax, snap in zip(axes[0], snaps):
        shade = np.where(snap["material_fraction"] > 0.5, np.where(snap["flowing"] > 0, 0.75, 0.35), 1.0)
        ax.pcolormesh(rf, zf, shade, cmap="gray", vmin=0, vmax=1, shading="flat")
        speed = np.hypot(snap["u_r"], snap["u_z"])
        vmax = speed.max() if speed.max() > 0 else 1.0
        ax.quiver(rc, zc, snap["u_r"] / vmax, snap["u_z"] / vmax, scale=8, width=0.01, color="tab:blue")
        k = int(np.argmin(np.abs(st["boundary_times"] - snap["time_s"])))
        r_b = st["boundary_radius"][k]
        ax.plot(r_b[r_b > 0], st["boundary_z"][r_b > 0], "k-", lw=1.2)
        ax.plot(wr, wz, "k-", lw=2)
        ax.set_title(f"t = {snap['time_s']:.3g} s\nmax |u| = {vmax:.2g} m/s", fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlabel("r (m)")
    axes[0][0].set_ylabel("z (m)")
    fig.suptitle(f"{params['name']}: material (light: flowing, dark: stagnant), velocity, boundary", fontsize=9)
    fig.tight_layout()
    Path(png_path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, dpi=120)
    plt.close(fig)


def plot_scene(h5_path, out_dir):
    """All figures of a scene into `out_dir`; returns their paths."""
    out_dir = Path(out_dir)
    paths = [out_dir / f"{n}.png" for n in FIGURES]
    plot_boundaries(h5_path, paths[0])
    plot_width(h5_path, paths[1])
    plot_outlet(h5_path, paths[2])
    plot_snapshots(h5_path, paths[3])
    return paths


FIGURES = ["boundaries", "width", "outlet", "snapshots"]
