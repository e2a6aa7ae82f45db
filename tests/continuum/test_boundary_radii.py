"""The stagnant-zone boundary found by bisection (`StagnantZoneModel.boundary_radii`, issue 22)
against the scan it replaced, kept here as the reference: T_c at every one of the n_r sampled
radii of every height, the last sample with T_c <= t. Equal, not close: the same sample."""

import numpy as np
import pytest

from continuum.io.case import load_case
from continuum.run import BOUNDARY_HEIGHTS, build_model, default_boundary_times, width_height
from tests.conftest import scene_path

SCENES = ("consistency_6_1", "flat_binary_6_2", "conical_ternary_6_3")


def scan_boundary_radius(model, z, t, n_r=2001):
    """The scan (model.boundary_radius before issue 22): every sample, then the last moving one."""
    z = np.atleast_1d(np.asarray(z, dtype=float))
    wall = model.hopper.wall_radius(z)
    s = np.linspace(0.0, 1.0, n_r)
    r = wall[:, None] * s[None, :]
    moving = model.critical_time(r, z[:, None] * np.ones_like(s)[None, :]) <= t
    last = np.where(moving.any(axis=1), n_r - 1 - np.argmax(moving[:, ::-1], axis=1), -1)
    return np.where(last >= 0, wall * s[np.maximum(last, 0)], 0.0)


def scan_level_width(model, height, times):
    """model.level_width before issue 22: a scan per time."""
    widths = np.array([2.0 * scan_boundary_radius(model, height, t)[0] for t in times])
    wall_r = float(model.hopper.wall_radius(height))
    below = np.array([model.free_surface(wall_r, t) < height for t in times])
    return np.where(below, np.nan, widths)


@pytest.fixture(scope="module", params=SCENES)
def scene(request):
    case = load_case(scene_path(request.param))
    return case, build_model(case)


def test_boundary_radii_equal_the_scan_on_the_paper_scenes(scene):
    """The heights and times the scene's result records (run.stagnant_results), plus t = 0, a
    time before any flow reaches high up, and a time after the end of discharge."""
    case, model = scene
    z_top = case.surface.apex_height
    z = np.linspace(z_top / BOUNDARY_HEIGHTS, z_top, BOUNDARY_HEIGHTS)
    t_end = model.discharge_end_time
    times = [0.0, 0.01, *default_boundary_times(t_end), 1.5 * t_end]
    got = model.boundary_radii(z, times)
    expected = np.array([scan_boundary_radius(model, z, t) for t in times])
    assert got.shape == (len(times), z.size)
    np.testing.assert_array_equal(got, expected)
    assert np.any((got > 0.0) & (got < model.hopper.wall_radius(z)[None, :]))   # a real boundary
    for t, row in zip(times, expected):
        np.testing.assert_array_equal(model.boundary_radius(z, t), row)


def test_boundary_radii_at_other_sample_counts(scene):
    """n_r of 2 (axis and wall only), an odd and an even count, and the pins' 400001."""
    case, model = scene
    z = np.linspace(0.01, case.surface.apex_height, 37)
    t = 0.4 * model.discharge_end_time
    for n_r in (2, 3, 1000, 2001, 400001):
        np.testing.assert_array_equal(model.boundary_radii(z, [t], n_r)[0],
                                      scan_boundary_radius(model, z, t, n_r))


def test_level_width_equals_the_scan(scene):
    """The width series of the result (run.stagnant_results: n_times over the discharge), NaN
    where the free surface at the wall has dropped below the level."""
    case, model = scene
    height = width_height(case)
    times = np.linspace(0.0, model.discharge_end_time, case.params["report"]["n_times"])
    got = model.level_width(height, times)
    expected = scan_level_width(model, height, times)
    np.testing.assert_array_equal(got, expected)
    assert np.isfinite(got).any()
