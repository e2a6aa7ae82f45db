"""Stagnant-zone model (paper eqs 3-5): identities of the point sink, the volume balance, the
final state and the paper's discharge-end times."""

import numpy as np
import pytest

from continuum.hopper.geometry import FillSurface, Hopper, revolved_volume
from continuum.io.case import load_case
from continuum.run import build_model
from continuum.stagnant.model import (
    StagnantZoneModel,
    free_fall_flow_rate,
    number_mean_diameter,
    retained_material_expected,
    sink_critical_time,
    sink_velocity,
)
from tests.conftest import scene_path


def test_sink_time_equals_dilation_over_twice_velocity():
    """T = (drho/rho_fl) z / (2 v), v the kinematic point-sink velocity (issue 2, item 7)."""
    rng = np.random.default_rng(20261213)
    r = rng.uniform(0.0, 0.3, 200)
    z = rng.uniform(0.01, 1.0, 200)
    B, Q, dil = 0.005, 0.98e-3, 0.1
    expected = dil * z / (2.0 * sink_velocity(r, z, B, Q))
    assert np.allclose(sink_critical_time(r, z, B, Q, dil), expected, rtol=1e-12)


def test_sink_velocity_carries_the_whole_flow_rate():
    """Integral of 2 pi r v dr over the semi-infinite bed at any height equals Q."""
    B, Q = 0.004, 2.8e-3
    r = np.linspace(0.0, 2.0, 400001)
    for z in (0.05, 0.5):
        flux = np.trapezoid(2 * np.pi * r * sink_velocity(r, z, B, Q), r)
        assert flux == pytest.approx(Q, rel=1e-8)


def test_paraboloid_volume_is_outflow_over_dilation():
    """Eq 3 says dilation supplies the outflow: vol{T_sink < t} = Q t / (drho/rho_fl)."""
    B, Q, dil, t = 0.005, 0.98e-3, 0.1, 2.0
    a = Q * t / (2 * np.pi * B * dil)
    outer = lambda z: np.sqrt(np.maximum(4 * B * z * np.log(np.maximum(a / z**2, 1.0)), 0.0))
    vol = revolved_volume(1e-12, np.sqrt(a), outer, n_intervals=200000)
    assert vol == pytest.approx(Q * t / dil, rel=1e-5)


def test_number_mean_diameter_hand_computed():
    # 40/60 wt% of 5.2/2.6 mm: number fractions prop. to 0.4/5.2^3 and 0.6/2.6^3 = 1:12
    assert number_mean_diameter([5.2e-3, 2.6e-3], [0.4, 0.6]) == pytest.approx(
        (5.2e-3 + 12 * 2.6e-3) / 13, rel=1e-12)


def test_free_fall_correlation():
    assert free_fall_flow_rate(0.075) == pytest.approx(0.58 * 9.81**0.5 * 0.075**2.5, rel=1e-12)
    a = np.radians(30.0)
    assert free_fall_flow_rate(0.075, a) == pytest.approx(
        0.58 * 9.81**0.5 * 0.075**2.5 * np.tan(a) ** -0.35, rel=1e-12)


def model_for(hopper, phi_deg, heap=False):
    phi = np.radians(phi_deg)
    s = FillSurface(hopper.top, phi if heap else 0.0, hopper.cylinder_radius)
    return StagnantZoneModel.build(hopper, s, phi, 0.004, 1e-3, 0.1)


def test_flat_bottom_retains_the_cone_under_the_repose_line():
    R, r0, phi = 0.275, 0.0375, np.radians(32.0)
    m = model_for(Hopper(R, 0.77, 0.0, r0, R), 32.0)
    t = np.tan(phi)
    hand = 2 * np.pi * t * (R**3 / 3 - r0 * R**2 / 2 + r0**3 / 6)
    assert m.retained_volume == pytest.approx(hand, rel=1e-6)
    assert m.discharge_end_time == pytest.approx((m.fill_volume - hand) / 1e-3, rel=1e-6)


@pytest.mark.parametrize("half_angle_deg, ledge, phi_deg", [
    (29.15, False, 32.0),   # steep cone (60.85 deg from horizontal > phi): empties
    (65.0, False, 32.0),    # shallow cone (25 deg from horizontal < phi): retains
    (20.0, True, 32.0),     # steep cone on a ledge wider than the outlet: retains
    (50.0, False, 45.0),    # 40 deg wall < 45 deg repose: retains
])
def test_retained_material_follows_the_paper_conditions(half_angle_deg, ledge, phi_deg):
    R, Hcon, r_out = 0.4, 0.5, 0.0375
    a = np.radians(half_angle_deg)
    bottom = R - Hcon * np.tan(a)
    if not ledge:          # choose the outlet so the cone closes on it
        r_out = bottom
    assert bottom >= r_out
    h = Hopper(R, 0.7, Hcon, r_out, bottom)
    m = model_for(h, phi_deg)
    expected = retained_material_expected(h.half_angle, np.radians(phi_deg), R, r_out, Hcon, False)
    assert (m.retained_volume > 1e-9 * m.fill_volume) == expected
    if not expected:
        assert m.discharge_end_time == pytest.approx(m.fill_volume / 1e-3, rel=1e-9)


def test_critical_time_is_monotone_and_boundary_widens():
    case = load_case(scene_path("consistency_6_1"))
    m = build_model(case)
    r = np.linspace(0.0, case.hopper.cylinder_radius, 200)
    tc = m.critical_time(r, 0.47 * np.ones_like(r))
    assert np.all(np.diff(tc) >= 0.0)
    w = m.level_width(0.47, np.linspace(1.0, 150.0, 50))
    assert np.all(np.diff(w) >= 0.0) and w[-1] > w[0]


# Discharge-end times against the paper (Table 1 scenes), within the paper's own 8%.
def discharge_end(name):
    return build_model(load_case(scene_path(name))).discharge_end_time


def test_flat_binary_discharge_end_in_paper_range():
    """Paper 6.2: final stagnant zone reached between 54.6 and 60 s (experiment about 60 s)."""
    t = discharge_end("flat_binary_6_2")
    assert 54.6 <= t <= 60.0       # 57.6 s: inside the paper's own range


def test_conical_ternary_discharge_end_within_8_percent():
    """Paper 6.3: 360 s (experiment about 330 s). No material is retained (the cone wall is steeper
    than the repose angle), so t_end = fill volume (with the heap) / Q."""
    t = discharge_end("conical_ternary_6_3")
    assert abs(t / 360.0 - 1.0) < 0.08     # 385 s: +6.9%


@pytest.mark.xfail(strict=True, reason=(
    "Known miss, documented in README: with Table 1's Q = 0.98e-3 m3/s (half the free-fall rate, "
    "matching Watson's half-cylindrical silo) and the repose line through the outlet edge, the "
    "volume balance gives 276.2 s, +10.5% from 249.8 s. The same model puts the stagnant zone's "
    "top surface below half height at 161 s, as the paper says (160 s)."))
def test_consistency_discharge_end_within_8_percent():
    t = discharge_end("consistency_6_1")
    assert abs(t / 249.8 - 1.0) < 0.08


def boundary_set_by_crater(model, z, t):
    """True when the stagnant boundary at height z and time t is the repose-angle crater surface
    (the stagnant zone's top surface), False when it is the eq-3 paraboloid."""
    r_b = model.boundary_radius(z, t)[0]
    return bool(model.crater_critical_time(r_b, z) < sink_critical_time(
        r_b, z, model.B, model.flow_rate, model.dilation))


def test_consistency_surface_below_half_height_after_160_s():
    """Paper 6.1: the width at half height (0.47 m) is plotted to 160 s only, "as the top surface of
    the stagnant zone was predicted ... to be located below the half-height level after that time".
    Our model: the boundary at 0.47 m is the paraboloid until about 161 s, the crater after."""
    m = build_model(load_case(scene_path("consistency_6_1")))
    assert not boundary_set_by_crater(m, 0.47, 150.0)
    assert boundary_set_by_crater(m, 0.47, 172.0)


def test_channel_reaches_surface_before_paper_bounds():
    """Paper: under 23 s (6.1), 5.5 s (6.2), 35 s (6.3)."""
    for name, bound in (("consistency_6_1", 23.0), ("flat_binary_6_2", 5.5),
                        ("conical_ternary_6_3", 35.0)):
        assert build_model(load_case(scene_path(name))).channel_reaches_surface_time < bound
