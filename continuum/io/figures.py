"""Figures of a scene from its result file (matplotlib, Agg backend).

- boundaries.png: stagnant-zone boundary and free surface at the report times (paper Figs 6a, 7b,
  10b), with the final repose line through the outlet edge.
- width.png: flowing-zone width at the tracked height over time, the stagnant-zone model's and
  (momentum closure) the computed flow's (paper Fig 6b).
- outlet.png: weight fraction of each species leaving the outlet over time (paper Figs 9, 12).
- snapshots.png: material, flowing zone, velocity vectors and stagnant boundary at the report
  times (paper Figs 8, 11).
- against_base.png (a variant scene, `base:` set, whose base is run too): its outlet curves and
  mass flow against the base scene's (e.g. the momentum closure against the kinematic one).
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


def _save(fig, png_path):
    fig.tight_layout()
    Path(png_path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, dpi=120)
    plt.close(fig)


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
    _save(fig, png_path)


def plot_width(h5_path, png_path):
    """The stagnant-zone model's flowing-zone width at the tracked level (paper Fig 6b's
    Nedderman curve) and, with the momentum closure, the computed flow's (speed above 1e-3 of
    the outlet speed; paper Fig 6b's PHYSICA curve)."""
    st, params, _ = _read(h5_path)
    fig, ax = plt.subplots(figsize=(5.0, 3.5))
    ax.plot(st["series_time"], st["width"], "b-", label="stagnant-zone model")
    with h5py.File(h5_path, "r") as f:
        if "flow" in f:
            # from the moment the channel reaches the surface: before it, the whole fill
            # creeps above the threshold while the pseudo-viscosity sets in, and there is no
            # flowing zone to compare
            t, w = f["flow/time"][()], f["flow/width"][()]
            shown = t > st["channel_reaches_surface_s"]
            ax.plot(t[shown], w[shown], "r.", ms=2,
                    label="momentum flow (|u| > 1e-3 outlet speed)")
            ax.legend(fontsize=7, loc="lower right")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("flowing-zone width (m)")
    ax.set_title(f"{params['name']}: width at z = {st['width_height_m']:.3g} m")
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    _save(fig, png_path)


def _outlet_curves(f):
    """(t s, {species: weight fraction %}, mass flow kg/s) of a result's outlet group; None
    without one (a single-size scene on the kinematic closure runs no transport)."""
    if "outlet" not in f:
        return None
    t = f["outlet/sample_centres"][()]
    w = f["outlet/weight_fraction"][()]
    names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["outlet"].attrs["species"]]
    return t, {n: 100 * w[:, k] for k, n in enumerate(names)}, f["outlet/mass_flow"][()].sum(axis=1)


def _model_mass_flow(f, params):
    """The stagnant-zone model's outlet stream, kg/s: Q of fill-packed material until its end."""
    packing = params["fill"]["solids_fraction"] or params["mixture"]["max_packing_fraction"]
    rate = f["stagnant"].attrs["flow_rate_m3_s"] * params["mixture"]["solid_density_kg_m3"] * packing
    t_end = f["stagnant"].attrs["discharge_end_s"]
    return [0.0, t_end, t_end], [rate, rate, 0.0]


def plot_outlet(h5_path, png_path):
    """Outlet weight fractions over time; a single-species scene gets its mass flow instead
    (the computed one where the closure computes it, and the stagnant-zone model's)."""
    with h5py.File(h5_path, "r") as f:
        name = f.attrs["scene"]
        params = yaml.safe_load(f["case"].attrs["parameters_yaml"])
        curves = _outlet_curves(f)
        fig, ax = plt.subplots(figsize=(5.5, 3.6))
        if curves is not None and len(curves[1]) > 1:
            for n, w in curves[1].items():
                ax.plot(curves[0], w, label=n)
            ax.set_ylabel("weight fraction at outlet (%)")
        else:
            ax.plot(*_model_mass_flow(f, params), "k--", lw=1, label="stagnant-zone model")
            if curves is not None:
                ax.plot(curves[0], curves[2], label=params["physics"]["flow_closure"])
            ax.set_ylabel("outlet mass flow (kg/s)")
        ax.legend(fontsize=8)
        ax.set_xlabel("t (s)")
        ax.set_title(f"{name}: outlet")
        ax.grid(alpha=0.3)
        _save(fig, png_path)


def plot_against_base(h5_path, base_h5_path, png_path):
    """A variant scene against the scene it varies (its `base`): outlet weight fractions
    (solid: the variant, dashed: the base) and outlet mass flows, on one time axis."""
    runs = []
    for path in (h5_path, base_h5_path):
        with h5py.File(path, "r") as f:
            params = yaml.safe_load(f["case"].attrs["parameters_yaml"])
            curves = _outlet_curves(f)
            if curves is None:         # the base's outlet stream is the stagnant-zone model's
                t, rate = _model_mass_flow(f, params)
                curves = (np.asarray(t), {}, np.asarray(rate))
            runs.append((params, curves))
    mixtures = any(len(curves[1]) > 1 for _, curves in runs)
    if mixtures:
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.0, 6.0), sharex=True)
    else:                              # one species: its weight fraction is 100% throughout
        fig, bottom = plt.subplots(figsize=(6.0, 3.6))
        top = None
    for (params, (t, w, rate)), style in zip(runs, ("-", "--")):
        label = f"{params['name']} ({params['physics']['flow_closure']})"
        for k, (n, wk) in enumerate(w.items() if mixtures else ()):
            # colour: species (named once); line style: the run (in the title)
            top.plot(t, wk, style, color=f"C{k}", label=n if style == "-" else None)
        bottom.plot(t, rate, style, color="k", lw=1, label=label)
    (top or bottom).set_title(f"{runs[0][0]['name']} (solid) against its base "
                              f"{runs[1][0]['name']} (dashed)", fontsize=9)
    if top is not None:
        top.set_ylabel("weight fraction at outlet (%)")
    bottom.set_ylabel("outlet mass flow (kg/s)")
    bottom.set_xlabel("t (s)")
    for ax in (top, bottom) if top is not None else (bottom,):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    _save(fig, png_path)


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
        # the material's velocity (paper Figs 8, 11): the momentum closure also moves the air
        # over the crater, often faster than the material, which would set the arrows' scale
        material = snap["material_fraction"] > 0.5
        speed = np.where(material, np.hypot(snap["u_r"], snap["u_z"]), 0.0)
        vmax = speed.max() if speed.max() > 0 else 1.0
        # arrow length ~ sqrt(|u|): the channel above the orifice moves 10-100x slower than the
        # orifice itself, and linear arrows would show the orifice only
        scale = np.sqrt(speed / vmax) / np.where(speed > 0.0, speed, 1.0)
        ax.quiver(rc, zc, snap["u_r"] * scale, snap["u_z"] * scale, scale=8, width=0.01,
                  color="tab:blue")
        k = int(np.argmin(np.abs(st["boundary_times"] - snap["time_s"])))
        r_b = st["boundary_radius"][k]
        ax.plot(r_b[r_b > 0], st["boundary_z"][r_b > 0], "k-", lw=1.2)
        ax.plot(wr, wz, "k-", lw=2)
        ax.set_title(f"t = {snap['time_s']:.3g} s\nmaterial max |u| = {vmax:.2g} m/s", fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlabel("r (m)")
    axes[0][0].set_ylabel("z (m)")
    fig.suptitle(f"{params['name']}: material (light: flowing, dark: stagnant), its velocity "
                 "(arrow length ~ sqrt |u|), stagnant-zone model's boundary", fontsize=9)
    _save(fig, png_path)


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
