"""The figures of a scene draw the numbers of its result file (continuum/io/figures*.py): the
data each figure draws, not its looks, checked against the HDF5 record and the geometry.

Results come from real scene runs (kinematic 6.2 binary, 6.3 ternary in a cone, 6.1 single size
without transport), so a change of the result layout shows up here."""

from pathlib import Path

import h5py
import numpy as np
import pytest

from continuum.io.figures import FIGURES, boundary_curves, plot_scene, width_curves
from continuum.io.figures_fields import (
    composition_panels,
    snapshot_panels,
    speed_label,
)
from continuum.run import run_scene

REPO = Path(__file__).resolve().parents[2]


def run(tmp_path_factory, scene):
    out = tmp_path_factory.mktemp(scene) / f"{scene}.h5"
    run_scene(REPO / f"cases/{scene}.yaml", out)
    return out


@pytest.fixture(scope="module")
def binary(tmp_path_factory):
    return run(tmp_path_factory, "flat_binary_6_2")


@pytest.fixture(scope="module")
def ternary(tmp_path_factory):
    return run(tmp_path_factory, "conical_ternary_6_3")


@pytest.fixture(scope="module")
def single(tmp_path_factory):
    return run(tmp_path_factory, "consistency_6_1")


def snapshots_by_time(h5):
    return {float(g.attrs["time_s"]): g for g in h5["snapshots"].values()}


def test_snapshot_label_is_the_largest_speed_of_the_material_drawn(binary):
    panels = snapshot_panels(binary, max_panels=10)
    with h5py.File(binary) as h5:
        snaps = snapshots_by_time(h5)
        assert [p["time_s"] for p in panels] == sorted(snaps)
        for p in panels:
            g = snaps[p["time_s"]]
            material = g["material_fraction"][()] >= 0.5
            speed = np.hypot(g["u_r"][()], g["u_z"][()])
            assert p["speed_max"] == pytest.approx(speed[material].max(), rel=1e-12)
            assert p["speed_max"] == np.hypot(p["u_r"], p["u_z"]).max()
    # after the end of discharge (57.6 s) the material is at rest and nothing leaves: the label
    # says 0, not a fallback scale of 1 m/s
    last = panels[-1]
    assert last["time_s"] == 60.0 and last["speed_max"] == 0.0 and last["outlet_kg_s"] == 0.0
    assert speed_label(last) == "max |u| = 0 m/s (at rest)"
    assert "0.58 m/s" in speed_label(panels[0])


def test_snapshot_in_the_last_phase_shows_the_outflow_at_the_outlet(binary):
    """From about 53 s the crater's apex is in the outlet row: the kinematic closure has no
    channel any more and sends what the crater uncovers straight out. The snapshot at 55 s shows
    the outflow of its last step at the outlet face (the outlet cells' u_z is the mean of that
    face's speed and the zero of the face above), not a material at rest while ~1.5 kg/s leaves."""
    with h5py.File(binary) as h5:
        g = snapshots_by_time(h5)[55.0]
        t, volume = h5["outlet/step_times"][()], h5["outlet/step_volume"][()].sum(axis=1)
        k = int(np.flatnonzero(np.isclose(t, 55.0, rtol=0, atol=1e-9))[0])
        rate = volume[k] / (t[k] - t[k - 1])             # m^3/s of bulk material, last step
        outlet_area = h5["grid/outlet_area"][()]
        u_z = g["u_z"][()]
    assert rate > 0.9 * 2.8e-3                           # about Q still leaves
    expected = np.where(outlet_area > 0, -0.5 * rate / outlet_area.sum(), 0.0)
    np.testing.assert_allclose(u_z[0], expected, rtol=1e-12, atol=0.0)
    assert np.all(u_z[1:] == 0.0)                        # no channel above the outlet row
    panel = next(p for p in snapshot_panels(binary, max_panels=10) if p["time_s"] == 55.0)
    assert panel["speed_max"] == pytest.approx(0.5 * rate / outlet_area.sum(), rel=1e-12)
    assert panel["outlet_kg_s"] > 1.4


@pytest.mark.parametrize("scene", ["binary", "ternary"])
def test_no_free_surface_point_lies_outside_the_hopper(scene, request):
    h5_path = request.getfixturevalue(scene)
    curves, line, label = boundary_curves(h5_path)
    with h5py.File(h5_path) as h5:
        surface = h5["stagnant/surface_height"][()]
        surface_r = h5["stagnant/surface_r"][()]
    if scene == "binary":     # flat floor at z = 0, outlet radius 0.0375 m
        def floor(r):
            return np.zeros_like(r)
    else:                     # cone from (0.0375, 0) to (0.4, 0.65) m
        def floor(r):
            return np.where(r > 0.0375, 0.65 * (r - 0.0375) / (0.4 - 0.0375), 0.0)
    below_anywhere = False
    for k, c in enumerate(curves):
        r, z = c["surface"]
        drawn = np.isfinite(z)
        assert drawn.any()
        assert np.all(z[drawn] >= floor(r[drawn]) - 1e-12) and np.all(z[drawn] >= 0.0)
        # where drawn, the model's surface itself (besides the inserted wall points)
        on_samples = np.isin(r, surface_r) & drawn
        np.testing.assert_array_equal(z[on_samples], np.interp(r[on_samples], surface_r, surface[k]))
        below_anywhere |= bool(np.any(surface[k] < floor(surface_r) - 1e-9))
    assert below_anywhere     # the model's surface does dip below: the clipping is exercised
    r, z = line
    if scene == "binary":     # line L: 32 deg from the outlet edge, inside the hopper
        drawn = np.isfinite(z)
        np.testing.assert_allclose(z[drawn], (r[drawn] - 0.0375) * np.tan(np.radians(32.0)),
                                   atol=1e-12)
        assert label.startswith("L: final stagnant zone at 57.6 s")
    else:                     # the cone (61 deg) is steeper than 32 deg: drains completely
        assert not np.isfinite(z).any() and label.startswith("no L")


def test_width_once_the_crater_reaches_the_level_is_the_crater_diameter(binary):
    c = width_curves(binary)
    with h5py.File(binary) as h5:
        st = h5["stagnant"]
        height, t_series = st.attrs["width_height_m"], st["series_time"][()]
        apex = st["crater_apex_height"][()]
    assert np.interp(c["apex_below_s"], t_series, apex) == pytest.approx(height, abs=1e-4)
    assert c["apex_below_s"] < c["crater_s"] < c["tracked_until_s"]
    t, w = c["model"]
    tc, dc = c["crater"]
    np.testing.assert_allclose(dc, np.minimum(2 * (height - np.interp(tc, t_series, apex))
                                              / np.tan(np.radians(32.0)), 0.55), atol=1e-12)
    after = (tc > c["crater_s"]) & (tc <= c["tracked_until_s"])
    before = (tc > c["apex_below_s"]) & (tc < c["crater_s"])
    assert after.sum() > 10 and before.sum() > 10
    w_at = np.interp(tc, t, w)
    # the model's boundary is sampled at 2001 radii of the wall: width resolution 0.55/2000 m
    np.testing.assert_allclose(w_at[after], dc[after], atol=0.55 / 2000 + 1e-12)
    assert np.all(dc[before] < w_at[before])
    assert np.isnan(np.interp(c["tracked_until_s"] + 0.5, t, w))


@pytest.mark.parametrize("scene", ["binary", "ternary"])
def test_composition_panels_are_the_hdf5_compositions(scene, request):
    h5_path = request.getfixturevalue(scene)
    names, panels, ranges = composition_panels(h5_path)
    with h5py.File(h5_path) as h5:
        assert names == [s.decode() for s in h5["outlet"].attrs["species"]]
        snaps = snapshots_by_time(h5)
        volume = h5["grid/volume"][()]
        m0 = h5["inventory/initial_fields/species_volume"][()]
        # the fill's field is the fill: its species volumes are the inventory's initial masses
        rho = h5["inventory/initial_mass"][()] / m0.sum(axis=(1, 2))
        np.testing.assert_allclose(rho, rho[0], rtol=1e-12)
        assert panels[0]["time_s"] == 0.0
        shown0 = (m0.sum(axis=0) >= 0.5 * volume) & (volume > 0.0)
        for k, n in enumerate(names):
            expected = np.where(shown0, 100 * m0[k] / np.where(shown0, m0.sum(axis=0), 1.0), np.nan)
            np.testing.assert_allclose(panels[0]["wt"][n], expected, rtol=1e-12, equal_nan=True)
        assert len(panels) == 5
        for p in panels[1:]:
            g = snaps[p["time_s"]]
            shown = g["material_fraction"][()] >= 0.5
            for k, n in enumerate(names):
                expected = np.where(shown, 100 * g["composition"][k], np.nan)
                np.testing.assert_array_equal(p["wt"][n], expected)
    for n in names:           # one colour range per species, spanning every time's values
        values = np.concatenate([p["wt"][n][np.isfinite(p["wt"][n])] for p in panels])
        assert ranges[n] == (values.min(), values.max())
    # the fill is segregated: fines-rich at the axis (by 50 and 16 wt% in the two fills)
    fine = panels[0]["wt"]["fine"]
    assert fine[5, 0] > fine[5, np.flatnonzero(np.isfinite(fine[5]))[-1]] + 10


def test_single_size_scene_draws_the_models_material(single):
    """No transport, no snapshot: the panels show the stagnant-zone model's material, whose
    volume is the fill less Q t (to the mesh's resolution), one species at 100 wt%."""
    panels = snapshot_panels(single)
    assert len(panels) == 4
    with h5py.File(single) as h5:
        assert "snapshots" not in h5
        volume = h5["grid/volume"][()]
        st = h5["stagnant"].attrs
        fill, Q = st["fill_volume_m3"], st["flow_rate_m3_s"]
    for p in panels:
        assert not p["has_velocity"] and p["speed_max"] == 0.0
        assert speed_label(p) == "velocity: not computed"
        held = np.sum(volume * p["material"])
        assert held == pytest.approx(fill - Q * p["time_s"], rel=0.03)
        assert p["flowing"][p["material"]].any() and not p["flowing"][p["material"]].all()
    names, comp, ranges = composition_panels(single)
    assert names == ["mono"] and ranges["mono"] == (0.0, 100.0) and len(comp) == 5
    for p, q in zip(comp[1:], panels):
        np.testing.assert_array_equal(np.isfinite(p["wt"]["mono"]), q["material"])
        assert np.all(p["wt"]["mono"][q["material"]] == 100.0)


@pytest.mark.parametrize("scene", ["binary", "single"])
def test_plot_scene_writes_the_figure_list(scene, request, tmp_path):
    paths = plot_scene(request.getfixturevalue(scene), tmp_path)
    assert [p.stem for p in paths] == FIGURES and "composition" in FIGURES
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{n}.png" for n in FIGURES)
    assert all(p.stat().st_size > 10_000 for p in paths)
