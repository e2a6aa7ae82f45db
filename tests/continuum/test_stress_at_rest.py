"""Stress at rest: Janssen in the cylinder, the cone slice balance, matching, equilibrium."""

import numpy as np
import pytest

from continuum.hopper.geometry import FillSurface, Hopper
from continuum.hopper.grid import build_grid
from continuum.stagnant.stress_at_rest import (
    StressAtRest,
    cone_slice,
    figure_stress_at_rest,
    janssen,
)

RHO, G = 594.0, 9.81


def conical():
    hopper = Hopper(0.4, 0.75, 0.65, 0.0375, 0.0375)
    return hopper, StressAtRest.build(hopper, FillSurface(1.4, 0.0, 0.4), np.radians(32), RHO)


def test_janssen_limits():
    D, K, mu = 0.65, 0.4, 0.3
    assert janssen(0.0, RHO, D, K, mu) == 0.0
    assert janssen(1e3, RHO, D, K, mu) == pytest.approx(RHO * G * D / (4 * K * mu), rel=1e-12)
    y = 1e-6
    assert janssen(y, RHO, D, K, mu) / y == pytest.approx(RHO * G, rel=1e-5)   # hydrostatic top
    # slice balance d sigma/dy = rho g - 4 K mu sigma / D
    y = np.linspace(0.1, 1.0, 10)
    h = 1e-6
    d = (janssen(y + h, RHO, D, K, mu) - janssen(y - h, RHO, D, K, mu)) / (2 * h)
    assert np.allclose(d, RHO * G - 4 * K * mu * janssen(y, RHO, D, K, mu) / D, rtol=1e-6)


def test_flat_cylinder_is_janssen():
    hopper = Hopper(0.325, 0.94, 0.0, 0.0325, 0.325)
    rest = StressAtRest.build(hopper, FillSurface(0.94, 0.0, 0.325), np.radians(34), RHO)
    z = np.linspace(0.0, 0.94, 20)
    assert np.allclose(rest.sigma_v(z), janssen(0.94 - z, RHO, 0.65, 0.4, 0.3))


def test_cone_slice_ode_and_matching():
    hopper, rest = conical()
    n = rest.cone_exponent
    apex = hopper.cone_bottom_radius / np.tan(hopper.half_angle)
    h = np.linspace(0.1, 0.6, 11) + apex
    dh = 1e-6
    s = lambda x: cone_slice(x, 0.65 + apex, 1234.0, RHO, n)
    d = (s(h + dh) - s(h - dh)) / (2 * dh)
    assert np.allclose(d, n * s(h) / h - RHO * G, rtol=1e-5)
    # continuous at the transition from cylinder to cone
    below, above = rest.sigma_v(0.65 - 1e-9), rest.sigma_v(0.65 + 1e-9)
    assert below == pytest.approx(above, rel=1e-6)


def test_axial_equilibrium_and_principal_axes():
    hopper, rest = conical()
    z = np.array([0.3, 1.0])
    r = 0.5 * hopper.wall_radius(z)
    dz, dr = 1e-5, 1e-5
    _, szz_p, _, _ = rest.tensor(r, z + dz)
    _, szz_m, _, _ = rest.tensor(r, z - dz)
    _, _, _, t_p = rest.tensor(r + dr, z)
    _, _, _, t_m = rest.tensor(r - dr, z)
    # compression positive: d sigma_zz/dz - (1/r) d(r tau)/dr = -rho g
    div = (szz_p - szz_m) / (2 * dz) - ((r + dr) * t_p - (r - dr) * t_m) / (2 * dr * r)
    assert np.allclose(div, -RHO * G, rtol=1e-4)
    s1, s3, ang = rest.principal(np.zeros(2), z)
    assert np.allclose(ang, 0.0) and np.all(s1 >= s3)     # vertical major axis on the axis


def test_mean_stress_and_figure(tmp_path):
    hopper, rest = conical()
    grid = build_grid(hopper, FillSurface(1.4, 0.0, 0.4), 9, 35)
    p0 = rest.mean_stress_on(grid)
    assert p0.max() > 0 and np.all(p0[grid.volume <= 0] == 0)
    path = tmp_path / "fig3.png"
    figure_stress_at_rest(rest, grid, path)
    assert path.stat().st_size > 1000
