"""Tests that pin the coefficients stage's statistics (issue 17, item 8) against hand
computations on synthetic blocks: the block standard error (ddof = 1) of a Green-Kubo value and
of an Einstein slope, and the mean subtraction in the energy flux of the thermal-diffusion
integral."""

import numpy as np
import pytest

from coefficients.block_statistics import species_blocks
from coefficients.estimators import einstein_diffusion
from coefficients.greenkubo import green_kubo


def test_green_kubo_value_and_standard_error_by_hand():
    """Four blocks whose correlation is a constant c_b = 1, 2, 3, 4 m^2 s^-2 over 9 lags of
    0.25 s; cutoff k = 2, so each block's value is its running integral at t_2k = 1 s, c_b x 1 s.
    By hand: mean 2.5 m^2/s; sample variance ((1.5^2 + 0.5^2) x 2) / 3 = 5/3, so the standard
    error of the mean is sqrt(5/3) / 2 = 0.6455 m^2/s (ddof = 0 would give sqrt(5/4) / 2 = 0.559)."""
    blocks = np.array([1.0, 2.0, 3.0, 4.0])[:, None] * np.ones((1, 9))
    res = green_kubo(blocks, 0.25, cutoff_index=2)
    assert res.value == pytest.approx(2.5, rel=1e-12)
    assert res.stderr == pytest.approx(np.sqrt(5.0 / 3.0) / 2.0, rel=1e-12)
    assert np.allclose(res.block_values, [1.0, 2.0, 3.0, 4.0], rtol=1e-12)


def test_einstein_slope_standard_error_by_hand():
    """Five blocks of an exactly linear MSD, 2 D_b t + 1e-8 m^2, D_b = 1, 2, 2, 3, 7 (x 1e-6
    m^2/s). By hand: mean 3e-6; deviations -2, -1, -1, 0, 4 (x 1e-6), squares sum 22e-12, sample
    variance 22e-12 / 4, standard error sqrt(5.5e-12 / 5) = 1.0488e-6 m^2/s."""
    D = np.array([1.0, 2.0, 2.0, 3.0, 7.0]) * 1e-6
    dt = 1e-3
    t = np.arange(40) * dt
    msd = 2 * D[:, None] * t[None, :] + 1e-8
    est, window = einstein_diffusion(msd, dt, 10)
    assert est.value == pytest.approx(3e-6, rel=1e-9)
    assert est.stderr == pytest.approx(np.sqrt(5.5e-12 / 5), rel=1e-9)
    assert window == pytest.approx((10 * dt, 39 * dt))


def alternating_cell(b, a, n_frames=200):
    """Synthetic core velocities of four particles in pairs of opposite sign (so every mean
    velocity is exactly zero): u_z = +-b_p (-1)^t and u_x = +-a (constant). Each particle's
    fluctuation energy e_p = (a^2 + b_p^2) / 2 is constant in time; <e> = (a^2 + <b^2>) / 2 holds
    the known mean a^2 / 2 that must drop out."""
    sign = (-1.0) ** np.arange(n_frames)
    v = np.zeros((n_frames, 4, 3))
    for p, (bp, s) in enumerate([(b[0], 1), (b[0], -1), (b[1], 1), (b[1], -1)]):
        v[:, p, 2] = s * bp * sign
        v[:, p, 0] = s * a
    return np.zeros((n_frames, 4, 3)), v, np.zeros(4, dtype=int)


def test_energy_flux_subtracts_the_mean_energy_by_hand():
    """The energy-flux correlation < u_z(t) [e(t + k) - <e>] u_z(t + k) > / theta_zz of the
    alternating cell, by hand: with x_p = b_p^2 (half the particles x_1, half x_2),
    u_z(t) u_z(t + k) = (-1)^k x_p and e_p - <e> = (x_p - <x>) / 2, so the correlation is
    (-1)^k var(x) / (2 <x>) = (-1)^k (x_1 - x_2)^2 / (4 (x_1 + x_2)) at every lag, whatever the
    constant a. Without the subtraction it would carry (-1)^k (a^2 + ...) / 2 instead."""
    b = (0.02, 0.01)
    x1, x2 = b[0] ** 2, b[1] ** 2
    expected = (x1 - x2) ** 2 / (4 * (x1 + x2))        # 4.5e-5 m^2 s^-2
    for a in (0.0, 0.05):
        pos, v, species = alternating_cell(b, a)
        blocks = species_blocks(pos, v, species, 0, -1.0, 1.0, 1e-3, 2)
        lags = blocks.energy_flux.shape[1]
        assert blocks.n_particles.tolist() == [4, 4]
        assert np.allclose(blocks.theta[:, 2], 0.5 * (x1 + x2), rtol=1e-12)
        assert np.allclose(blocks.energy_flux, expected * (-1.0) ** np.arange(lags)[None, :],
                           rtol=1e-9, atol=1e-12 * expected)
