"""TVD advection kernel: conservation, boundedness (no new extrema) and the shared limiter."""

import numpy as np

from continuum.hopper.geometry import FillSurface, Hopper
from continuum.hopper.grid import build_grid
from continuum.species.advection import advect_fraction, composition_faces, courant_step


def swirl_fluxes(grid, strength=1e-3):
    """Divergence-free face fluxes of a closed recirculating flow, from a Stokes stream function
    psi(r, z) that vanishes on the axis, the wall, the floor and the top: F = 2 pi d(psi)."""
    R, H = grid.r_faces[-1], grid.z_faces[-1]
    rr, zz = np.meshgrid(grid.r_faces, grid.z_faces)
    psi = strength * (rr / R) ** 2 * np.sin(np.pi * rr / R) * np.sin(np.pi * zz / H)
    psi[:, -1] = psi[0] = psi[-1] = 0.0      # exactly closed (sin(pi) is not 0 in floating point)
    F_z = 2 * np.pi * (psi[:, 1:] - psi[:, :-1])
    F_r = -2 * np.pi * (psi[1:, :] - psi[:-1, :])
    return F_r, F_z


def test_closed_swirl_conserves_and_keeps_bounds():
    h = Hopper(0.3, 0.6, 0.0, 0.03, 0.3)
    g = build_grid(h, FillSurface(0.6, 0.0, 0.3), 24, 48)
    F_r, F_z = swirl_fluxes(g)
    assert np.abs(F_z[0]).max() == 0.0 and np.abs(F_r[:, -1]).max() == 0.0
    rng = np.random.default_rng(20261213)
    phi = np.where(g.z_centers[:, None] < 0.3, 0.66, 0.0) * np.ones(g.shape)
    phi[10:20, 5:9] = rng.uniform(0.1, 0.5, (10, 4))
    lo, hi = phi.min(), phi.max()
    total = np.sum(phi * g.volume)
    dt = courant_step(F_r, F_z, g.volume, 0.5)
    for _ in range(400):
        phi, out = advect_fraction(phi, g.volume > 0, g.volume, F_r, F_z, dt)
        assert out == 0.0
    assert abs(np.sum(phi * g.volume) / total - 1) < 1e-13
    assert phi.min() >= lo - 1e-14 and phi.max() <= hi + 1e-14
    assert np.abs(np.diff(phi, axis=0)).max() > 0.1      # still a sharp interface somewhere


def test_shared_limiter_keeps_face_compositions_summing_to_one():
    h = Hopper(0.3, 0.6, 0.0, 0.03, 0.3)
    g = build_grid(h, FillSurface(0.6, 0.0, 0.3), 12, 24)
    F_r, F_z = swirl_fluxes(g)
    rng = np.random.default_rng(7)
    c = rng.dirichlet([0.5, 1, 2], size=g.shape).transpose(2, 0, 1).copy()
    c_r, c_z = composition_faces(c, g.volume > 0, F_r, F_z)
    moving_r, moving_z = F_r != 0, F_z != 0
    assert np.allclose(c_r.sum(axis=0)[moving_r], 1.0, atol=1e-14)
    assert np.allclose(c_z.sum(axis=0)[moving_z], 1.0, atol=1e-14)
    assert c_r.min() >= 0 and c_z.min() >= 0


def test_inflow_through_the_boundary_carries_nothing():
    h = Hopper(0.3, 0.6, 0.0, 0.03, 0.3)
    g = build_grid(h, FillSurface(0.6, 0.0, 0.3), 6, 10)
    phi = np.full(g.shape, 0.5)
    F_r = np.zeros((g.n_z, g.n_r + 1))
    F_z = np.zeros((g.n_z + 1, g.n_r))
    F_z[-1] = -1e-4          # air drawn in through the open top
    F_z[0] = -1e-4           # and out of the outlet rings
    q_r, q_z = composition_faces(phi[None], g.volume > 0, F_r, F_z)
    assert np.all(q_z[0, -1] == 0.0) and np.all(q_z[0, 0] == 0.5)
