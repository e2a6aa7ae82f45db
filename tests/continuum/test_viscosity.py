"""Pseudo-viscosity: stagnant / flowing switch at T_c, the Drucker-Prager law with its bounds,
the linear transition band and eq 2b."""

import numpy as np
import pytest

from continuum.momentum.viscosity import (
    ViscosityParams,
    drucker_prager,
    pseudo_viscosity,
)

PHI_R = np.radians(34.0)


def test_drucker_prager_value_and_bounds():
    s = np.sin(PHI_R)
    mu = drucker_prager(2000.0, 3.0, s, 0.66, 0.1, 1.0, 1e6)
    assert mu == pytest.approx(2000.0 * s / (0.66 * np.sqrt(9.0 + 0.01)), rel=1e-14)
    assert drucker_prager(2000.0, 0.0, s, 0.66, 1e-9, 1.0, 1e6) == 1e6       # capped
    assert drucker_prager(-50.0, 3.0, s, 0.66, 0.1, 1.0, 1e6) == 1.0         # tension: floor
    # bulk stress of packed flowing material at a high rate is the yield stress p sin(phi)
    gd = 1e3
    assert 0.66 * drucker_prager(2000.0, gd, s, 0.66, 0.1, 1.0, 1e6) * gd == pytest.approx(
        2000.0 * s, rel=1e-6)


def test_switch_band_and_bulk_average():
    params = ViscosityParams(PHI_R, band_cells=2, mu_air=1e-5)
    n_z, n_r = 3, 6
    tc = np.tile(np.array([0.0, 0.0, 5.0, 6.0, 7.0, 8.0]), (n_z, 1))   # flows at r < 2 cells
    phi = np.full((n_z, n_r), 0.66)
    phi[2] = 0.33
    p = np.full((n_z, n_r), 1000.0)
    gd = np.full((n_z, n_r), 2.0)
    vol = np.ones((n_z, n_r))
    mu_g, mu_b, flowing, mean, _ = pseudo_viscosity(params, tc, 1.0, phi, vol, p, gd)
    dp = 1000.0 * np.sin(PHI_R) / (0.66 * np.sqrt(4.0 + 0.01))
    assert np.all(flowing[:, :2]) and not flowing[:, 2:].any()
    assert np.allclose(mu_g[:, :2], dp)
    assert mean == pytest.approx(dp)
    # band: two layers, linear from the mean flowing value to mu_max
    assert np.allclose(mu_g[:, 2], dp + (1 / 3) * (1e6 - dp))
    assert np.allclose(mu_g[:, 3], dp + (2 / 3) * (1e6 - dp))
    assert np.allclose(mu_g[:, 4:], 1e6)
    assert np.allclose(mu_b, phi * mu_g + (1 - phi) * 1e-5)
    # at t >= every T_c everything flows
    _, _, flowing, _, _ = pseudo_viscosity(params, tc, 8.0, phi, vol, p, gd)
    assert flowing.all()


def test_nothing_flows_before_critical_time():
    params = ViscosityParams(PHI_R)
    tc = np.full((2, 2), 3.0)
    one = np.ones((2, 2))
    mu_g, _, flowing, mean, _ = pseudo_viscosity(params, tc, 2.9, 0.66 * one, one, one, one)
    assert not flowing.any() and np.all(mu_g == 1e6) and mean == 1e6


def test_partly_flowing_cells_blend_harmonically_and_the_band_stays_monotone():
    """A flowing fraction f in (0, 1): 1/mu = f/mu_fl + (1 - f)/mu_max; flowing mask f > 0; the
    band cell next to a cell with tiny f is at least as stiff as that cell."""
    from continuum.stagnant.flowing_fraction import SubcellCriticalTime
    params = ViscosityParams(PHI_R, band_cells=1)
    n_z, n_r = 2, 5
    f = np.array([1.0, 0.5, 1e-5, 0.0, 0.0])
    # two samples per cell: T_c = 0 with weight f, inf with weight 1 - f
    times = np.tile(np.array([0.0, np.inf]), (n_z, n_r, 1))
    cum = np.stack([np.tile(f, (n_z, 1)), np.ones((n_z, n_r))], axis=2)
    tc = SubcellCriticalTime(times, cum, times[..., 0].copy())
    phi = np.full((n_z, n_r), 0.66)
    p = np.full((n_z, n_r), 1000.0)
    gd = np.full((n_z, n_r), 2.0)
    vol = np.ones((n_z, n_r))
    mu_g, _, flowing, mean, frac = pseudo_viscosity(params, tc, 1.0, phi, vol, p, gd)
    dp = 1000.0 * np.sin(PHI_R) / (0.66 * np.sqrt(4.0 + 0.01))
    assert np.allclose(frac, f[None, :])
    assert np.array_equal(flowing, np.tile(f > 0, (n_z, 1)))
    assert np.allclose(mu_g[:, :3], 1.0 / (f[:3] / dp + (1 - f[:3]) / 1e6), rtol=1e-12)
    assert mean == pytest.approx(dp)          # mean of the Drucker-Prager value, weights f phi V
    linear = dp + 0.5 * (1e6 - dp)
    assert mu_g[0, 2] > linear                 # f = 1e-5: stiffer than the linear band value
    assert np.allclose(mu_g[:, 3], mu_g[:, 2])  # band: monotone outwards
    assert np.allclose(mu_g[:, 4], 1e6)
    # a fraction reached in time: T_c samples 0 and 2 s of equal weight
    times2 = np.tile(np.array([0.0, 2.0]), (1, 1, 1))
    cum2 = np.array([[[0.5, 1.0]]])
    tc2 = SubcellCriticalTime(times2, cum2, times2[..., 0].copy())
    one = np.ones((1, 1))
    for t, expected in ((-1.0, 0.0), (1.0, 0.5), (2.0, 1.0)):
        assert pseudo_viscosity(params, tc2, t, 0.66 * one, one, one, one)[4][0, 0] == expected


def test_quarter_viscosity_blends_each_quarter_with_its_own_fraction():
    """A partly flowing cell's quarters take the harmonic blend with their own fraction and the
    cell's flowing value; a quarter at the cell's fraction gets the cell's viscosity back;
    stagnant, band and flowing cells give theirs to all quarters."""
    from continuum.momentum.viscosity import quarter_viscosity
    mu_max, mu_fl = 1e6, 250.0
    f = np.array([[0.0, 0.3, 1.0, 0.0]])
    mu_gran = np.array([[mu_max, 1.0 / (0.3 / mu_fl + 0.7 / mu_max), mu_fl, 4e5]])   # 4e5: band
    fq = np.zeros((1, 4, 2, 2))
    fq[0, 1] = [[0.0, 0.6], [0.3, 1.0]]
    fq[0, 2] = 0.5                     # ignored: the cell is flowing whole
    mu_q = quarter_viscosity(mu_gran, f, fq, mu_max)
    assert mu_q.shape == (1, 4, 2, 2)
    for b in range(2):
        for a in range(2):
            assert mu_q[0, 0, a, b] == mu_max and mu_q[0, 2, a, b] == mu_fl and mu_q[0, 3, a, b] == 4e5
    assert mu_q[0, 1, 0, 0] == pytest.approx(mu_max, rel=1e-9)                  # f_q = 0
    assert mu_q[0, 1, 1, 1] == pytest.approx(mu_fl, rel=1e-9)                   # f_q = 1
    assert mu_q[0, 1, 1, 0] == pytest.approx(mu_gran[0, 1], rel=1e-12)          # f_q = f
    assert mu_q[0, 1, 0, 1] == pytest.approx(1.0 / (0.6 / mu_fl + 0.4 / mu_max), rel=1e-9)


def test_quarter_blend_is_the_cell_blend_of_granular_viscosity():
    """The quarters use the law of `granular_viscosity` (one cell, f = 0.3, no band): a quarter
    at the cell's fraction gets the cell's mu_gran back, one at f_q = 1 the Drucker-Prager
    value, to round-off."""
    from continuum.momentum.viscosity import granular_viscosity, quarter_viscosity
    mu_max, sin_phi, packing, reg, mu_min = 1e6, np.sin(np.radians(34.0)), 0.66, 0.1, 1.0
    p, gamma = np.array([[3000.0]]), np.array([[2.0]])
    f = np.array([[0.3]])
    mu_gran, flowing = np.empty((1, 1)), np.zeros((1, 1), dtype=np.int64)
    granular_viscosity(f, np.full((1, 1), packing), np.ones((1, 1)), p, gamma, sin_phi, packing,
                       reg, mu_min, mu_max, 0, mu_gran, flowing)
    mu_fl = drucker_prager(3000.0, 2.0, sin_phi, packing, reg, mu_min, mu_max)
    fq = np.array([[[[0.3, 1.0], [0.0, 0.3]]]])
    mu_q = quarter_viscosity(mu_gran, f, fq, mu_max)
    assert mu_q[0, 0, 0, 0] == pytest.approx(mu_gran[0, 0], rel=1e-12)
    assert mu_q[0, 0, 0, 1] == pytest.approx(mu_fl, rel=1e-9)
    assert mu_q[0, 0, 1, 0] == pytest.approx(mu_max, rel=1e-9)
