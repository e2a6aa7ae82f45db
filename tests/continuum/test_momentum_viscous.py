"""The viscous operator of the momentum solver against analytic axisymmetric solutions.

* u_z: steady Poiseuille flow in a pipe, mu L u_z = -G with L the axisymmetric Laplacian
  (1/r) d/dr (r du/dr): u_z = G (R^2 - r^2) / (4 mu). Solved with the u_z block of the assembled
  matrix (z-uniform solution: prescribed parabola at the bottom, zero gradient at the top);
  second-order convergence of the max error is measured.
* u_r: the radial block applied to u_r = r (R^2 - r^2), whose vector Laplacian
  d2u/dr2 + (1/r) du/dr - u/r^2 = -8 r checks the hoop term -mu u_r / r^2; the finite-volume
  residual against the control-volume average of -8 mu r converges at second order at a fixed
  radius (r = R/2). Next to the axis it is dr^2 / (4 r), the usual truncation error of the
  cylindrical finite-volume Laplacian on a cubic, which is first order at r = dr only and does
  not spoil the second-order solution error (the u_z stencil has the same structure and its
  Poiseuille solution converges at second order).
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from continuum import momentum_kernels as mk
from continuum.geometry import FillSurface, Hopper
from continuum.grid import build_grid

R, H, MU, G = 0.1, 0.05, 3.0, 50.0     # m, m, Pa s, Pa/m


def pipe_system(n_r, n_z=4, bottom=None):
    hopper = Hopper(R, H, 0.0, 0.5 * R, R)
    grid = build_grid(hopper, FillSurface(H, 0.0, R), n_r, n_z)
    ur_id, uz_id, p_id, n = mk.number_unknowns(grid.area_r, grid.area_z, grid.volume)
    mu = np.full(grid.shape, MU)
    rho = np.full(grid.shape, 1e-30)            # steady: no mass term
    bottom = np.zeros(n_r) if bottom is None else bottom
    rows, cols, vals, rhs = mk.assemble(
        grid.r_faces, grid.dr, grid.dz, grid.area_r, grid.area_z, grid.volume, ur_id, uz_id,
        p_id, n, mu, rho, 1.0, np.zeros((n_z, n_r + 1)), np.zeros((n_z + 1, n_r)),
        np.zeros(n_r), bottom)
    A = sp.csr_matrix((vals, (rows, cols)), shape=(n, n))
    return grid, ur_id, uz_id, A, rhs


def poiseuille_error(n_r):
    r_c = (np.arange(n_r) + 0.5) * R / n_r
    exact = G * (R**2 - r_c**2) / (4.0 * MU)
    grid, ur_id, uz_id, A, rhs = pipe_system(n_r, bottom=exact)
    ids = uz_id[uz_id >= 0]
    K = A[ids][:, ids]
    V = grid.area_z[1:] * grid.dz
    V[-1] *= 0.5                                # top faces: half control volume
    f = rhs[ids] + G * V[uz_id[1:] >= 0]
    u = spsolve(K.tocsc(), f).reshape(grid.n_z, n_r)
    return np.abs(u - exact[None, :]).max() / exact.max()


def hoop_truncation(n_r):
    grid, ur_id, uz_id, A, rhs = pipe_system(n_r)
    ids = ur_id[ur_id >= 0]
    K = A[ids][:, ids]
    r = grid.r_faces[None, :] * np.ones((grid.n_z, 1))
    u = np.where(ur_id >= 0, r * (R**2 - r**2), 0.0)
    Ku = (K @ u[ur_id >= 0]).reshape(grid.n_z, n_r - 1)
    V = (grid.area_r * grid.dr)[:, 1:-1]
    # -mu L u = 8 mu r averaged over each control volume [r_i - dr/2, r_i + dr/2] (r-weighted)
    lo, hi = grid.r_faces[1:-1] - 0.5 * grid.dr, grid.r_faces[1:-1] + 0.5 * grid.dr
    expected = 8.0 * MU * (2.0 / 3.0) * (hi**3 - lo**3) / (hi**2 - lo**2)
    rows = slice(1, None)                           # the bottom row also sees the no-slip floor
    err = np.abs(Ku[rows] / V[rows] - expected[None, :])
    half = n_r // 2 - 1                             # face index i = n_r/2 is at r = R/2
    return err[:, half].max() / expected.max()


def orders(errors):
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


def test_poiseuille_second_order():
    errors = [poiseuille_error(n) for n in (8, 16, 32, 64)]
    assert errors[-1] < 2e-3
    assert np.all(orders(errors) > 1.9), (errors, orders(errors))


def test_hoop_term_second_order():
    errors = [hoop_truncation(n) for n in (8, 16, 32, 64)]
    assert errors[-1] < 1e-3
    assert np.all(orders(errors) > 1.9), (errors, orders(errors))


def test_hoop_term_matters():
    """Dropping -mu u_r/r^2 would leave an O(1) error: the check above can fail."""
    grid, ur_id, uz_id, A, rhs = pipe_system(32)
    ids = ur_id[ur_id >= 0]
    K = A[ids][:, ids].tolil()
    V = (grid.area_r * grid.dr)[ur_id >= 0]
    r = (grid.r_faces[None, :] * np.ones((grid.n_z, 1)))[ur_id >= 0]
    K.setdiag(K.diagonal() - MU * V / r**2)
    u = r * (R**2 - r**2)
    err = np.abs((K.tocsr() @ u) / V - 8.0 * MU * r).max() / (8 * MU * R)
    assert err > 0.1
