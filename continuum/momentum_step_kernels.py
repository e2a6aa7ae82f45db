"""Per-step bookkeeping kernels of `continuum.momentum.MomentumSolver.step`: the checks of the
state (solids fraction in bounds, finite unknowns, discrete divergence), the bulk density, the
permutation and scaling around the band LU solve, and the face fluxes.

Each replaces a handful of numpy expressions that built temporaries of the mesh size every step;
on scene 6.2's full discharge at the Courant-limited step (5600 steps, 3.7 s) those cost about
as much as the band solve itself. The checks are the same as before, to the same limits: they
report the first offending cell in C order, as np.argwhere / np.argmax did.
"""

import numpy as np
from numba import njit


@njit(cache=True)
def first_bad_fraction(phi, upper):
    """Flat index of the first cell with phi < -1e-12, phi > upper or phi not finite; -1 if none."""
    flat = phi.ravel()
    for k in range(flat.size):
        v = flat[k]
        if not (v >= -1e-12 and v <= upper):       # also catches NaN
            return k
    return -1


@njit(cache=True)
def bulk_density(phi, rho_s, rho_air):
    """rho_b = phi rho_s + (1 - phi) rho_air, kg/m^3 (paper eq 2a)."""
    out = np.empty_like(phi)
    n_z, n_r = phi.shape
    for j in range(n_z):
        for i in range(n_r):
            out[j, i] = phi[j, i] * rho_s + (1.0 - phi[j, i]) * rho_air
    return out


@njit(cache=True)
def onset_mask(critical_time, volume, t, previous):
    """(mask of open cells with T_c onset <= t, whether it differs from `previous`)."""
    n_z, n_r = volume.shape
    out = np.zeros((n_z, n_r), dtype=np.bool_)
    changed = False
    for j in range(n_z):
        for i in range(n_r):
            m = volume[j, i] > 0.0 and critical_time[j, i] <= t
            out[j, i] = m
            if m != previous[j, i]:
                changed = True
    return out, changed


@njit(cache=True)
def scale_permute(scale, rhs, perm):
    """b = scale * rhs (the equilibrated right-hand side), b[perm] (the band LU's order) and
    the 2-norm of b."""
    n = rhs.size
    b = np.empty(n)
    pb = np.empty(n)
    ss = 0.0
    for k in range(n):
        b[k] = scale[k] * rhs[k]
        ss += b[k] * b[k]
    for k in range(n):
        pb[k] = b[perm[k]]
    return b, pb, np.sqrt(ss)


@njit(cache=True)
def unpermute(z, perm):
    """y with y[perm] = z."""
    y = np.empty_like(z)
    for k in range(z.size):
        y[perm[k]] = z[k]
    return y


@njit(cache=True)
def scale_checked(scale, y):
    """(x = scale * y, index of the first non-finite x or -1)."""
    x = np.empty_like(y)
    bad = -1
    for k in range(y.size):
        x[k] = scale[k] * y[k]
        if bad < 0 and not np.isfinite(x[k]):
            bad = k
    return x, bad


@njit(cache=True)
def face_fluxes(u_r, u_z, area_r, area_z, bottom_flux):
    """Face volume fluxes F = u A (m^3/s), new arrays; the bottom row is the outlet flux."""
    F_r = u_r * area_r
    F_z = u_z * area_z
    F_z[0, :] = bottom_flux
    return F_r, F_z


@njit(cache=True)
def flux_imbalance(F_r, F_z, volume, dt):
    """(largest |net volume flux| dt / V over open cells, its j, i and net flux in m^3/s);
    the first cell in C order on ties, as np.argmax."""
    n_z, n_r = volume.shape
    worst, wj, wi, wnet = -1.0, 0, 0, 0.0
    for j in range(n_z):
        for i in range(n_r):
            net = F_r[j, i + 1] - F_r[j, i] + F_z[j + 1, i] - F_z[j, i]
            rel = abs(net) * dt / volume[j, i] if volume[j, i] > 0.0 else 0.0
            if rel > worst or not np.isfinite(rel):
                worst, wj, wi, wnet = rel, j, i, net
                if not np.isfinite(rel):
                    return worst, wj, wi, wnet
    return worst, wj, wi, wnet
