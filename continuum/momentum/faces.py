"""Bounded TVD face values for the momentum closure's transport (`momentum.closure`): the
scheme of `advection.composition_faces` (van Leer correction of the upwind value, one shared
limiter psi = min_k psi_k per face, first-order upwind where the cell upwind of the upwind cell
is missing; inside value leaving through the outlet or the open top, zero entering), written
with scalar indexing.

Why a second implementation: `advection.composition_faces_into` passes array views
c[:, j, u] to a pointwise helper, and numba builds four view structs per face; on the momentum
closure's meshes those face values were most of its transport step (scene 6.3 state, phi:
84 us per call against 30 us here; 3 species: 139 against 48 us). This one does the same
arithmetic in the same order, so it returns bitwise the same face values (tested against the
original).
"""

import numpy as np

from common.jit import njit
from continuum.species.advection import van_leer


@njit
def limited_faces_into(c, open_cell, F_r, F_z, c_r, c_z):
    """Face values of c[k, j, i] for the fluxes F_r (n_z, n_r + 1), F_z (n_z + 1, n_r) into
    c_r (k, n_z, n_r + 1), c_z (k, n_z + 1, n_r) (overwritten; zero where F = 0): bitwise
    `advection.composition_faces_into`. Written out in one loop nest (a pointwise helper, even
    inlined, ran 3x slower)."""
    n_k, n_z, n_r = c.shape
    c_r[:] = 0.0
    c_z[:] = 0.0
    for j in range(n_z):
        for i in range(1, n_r):
            f = F_r[j, i]
            if f == 0.0:
                continue
            if f > 0.0:
                u, d, uu = i - 1, i, i - 2
            else:
                u, d, uu = i, i - 1, i + 1
            psi = 0.0                                   # first order without the UU cell
            if 0 <= uu < n_r and open_cell[j, uu]:
                psi = 2.0
                for k in range(n_k):
                    cu = c[k, j, u]
                    psi = min(psi, van_leer(cu - c[k, j, uu], c[k, j, d] - cu))
            for k in range(n_k):
                cu = c[k, j, u]
                c_r[k, j, i] = cu + 0.5 * psi * (c[k, j, d] - cu)
    for j in range(n_z + 1):
        for i in range(n_r):
            f = F_z[j, i]
            if f == 0.0:
                continue
            if j == 0 or j == n_z:       # outlet or top: the inside value leaves, nothing enters
                leaving = f < 0.0 if j == 0 else f > 0.0
                if leaving:
                    jin = 0 if j == 0 else n_z - 1
                    for k in range(n_k):
                        c_z[k, j, i] = c[k, jin, i]
                continue
            if f > 0.0:
                u, d, uu = j - 1, j, j - 2
            else:
                u, d, uu = j, j - 1, j + 1
            psi = 0.0
            if 0 <= uu < n_z and open_cell[uu, i]:
                psi = 2.0
                for k in range(n_k):
                    cu = c[k, u, i]
                    psi = min(psi, van_leer(cu - c[k, uu, i], c[k, d, i] - cu))
            for k in range(n_k):
                cu = c[k, u, i]
                c_z[k, j, i] = cu + 0.5 * psi * (c[k, d, i] - cu)


@njit
def limited_faces(c, open_cell, F_r, F_z):
    """(c_r, c_z) of `limited_faces_into`, newly allocated."""
    n_k, n_z, n_r = c.shape
    c_r = np.empty((n_k, n_z, n_r + 1))
    c_z = np.empty((n_k, n_z + 1, n_r))
    limited_faces_into(c, open_cell, F_r, F_z, c_r, c_z)
    return c_r, c_z
