"""Per-step bookkeeping kernels of `continuum.momentum.solver.MomentumSolver.step`: the checks of the
state (solids fraction in bounds, finite unknowns, discrete divergence), the bulk density, the
permutation and scaling around the band LU solve, and the face fluxes.

Each replaces a handful of numpy expressions that built temporaries of the mesh size every step;
on scene 6.2's full discharge at the Courant-limited step (5600 steps, 3.7 s) those cost about
as much as the band solve itself. The checks are the same as before, to the same limits: they
report the first offending cell in C order, as np.argwhere / np.argmax did.
"""

import numpy as np

from common.jit import njit


@njit
def first_bad_fraction(phi, upper):
    """Flat index of the first cell with phi < -1e-12, phi > upper or phi not finite; -1 if none."""
    flat = phi.ravel()
    for k in range(flat.size):
        v = flat[k]
        if not (v >= -1e-12 and v <= upper):       # also catches NaN
            return k
    return -1


@njit
def bulk_density(phi, rho_s, rho_air):
    """rho_b = phi rho_s + (1 - phi) rho_air, kg/m^3 (paper eq 2a)."""
    out = np.empty_like(phi)
    n_z, n_r = phi.shape
    for j in range(n_z):
        for i in range(n_r):
            out[j, i] = phi[j, i] * rho_s + (1.0 - phi[j, i]) * rho_air
    return out


@njit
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


@njit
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


@njit
def unpermute(z, perm):
    """y with y[perm] = z."""
    y = np.empty_like(z)
    for k in range(z.size):
        y[perm[k]] = z[k]
    return y


@njit
def scale_checked(scale, y):
    """(x = scale * y, index of the first non-finite x or -1)."""
    x = np.empty_like(y)
    bad = -1
    for k in range(y.size):
        x[k] = scale[k] * y[k]
        if bad < 0 and not np.isfinite(x[k]):
            bad = k
    return x, bad


@njit
def face_fluxes(u_r, u_z, area_r, area_z, bottom_flux):
    """Face volume fluxes F = u A (m^3/s), new arrays; the bottom row is the outlet flux."""
    F_r = u_r * area_r
    F_z = u_z * area_z
    F_z[0, :] = bottom_flux
    return F_r, F_z


@njit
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


@njit
def equilibrate(rows, cols, vals, n_velocity, n):
    """Symmetric equilibration S A S of the coupled matrix given as triplets (duplicates add):
    velocity rows by 1/sqrt(|diagonal|), pressure rows by 1/sqrt of the diagonal of the Schur
    complement D diag(A_uu)^-1 D^T. Returns (scale (n,), scaled triplet values)."""
    diag = np.zeros(n)
    for k in range(len(rows)):
        if rows[k] == cols[k]:
            diag[rows[k]] += vals[k]
    scale = np.ones(n)
    schur = np.zeros(n)
    for k in range(len(rows)):
        r, c = rows[k], cols[k]
        if r >= n_velocity and c < n_velocity:
            schur[r] += vals[k] * vals[k] / abs(diag[c])
    for i in range(n):
        if i < n_velocity:
            scale[i] = 1.0 / np.sqrt(abs(diag[i]))
        else:
            scale[i] = 1.0 / np.sqrt(max(schur[i], 1e-300))
    out = np.empty(len(vals))
    for k in range(len(rows)):
        out[k] = vals[k] * scale[rows[k]] * scale[cols[k]]
    return scale, out


@njit
def band_layout(rows, cols, inverse_perm):
    """Band storage of a fixed pattern under the ordering new = inverse_perm[old]: returns
    (perm (new -> old), kl, ku, flat index of each triplet into the (2 kl + ku + 1, n) band
    array in Fortran order, as LAPACK dgbtrf expects: ab[kl + ku + i - j, j] = A[i, j])."""
    n = len(inverse_perm)
    kl = 0
    ku = 0
    for k in range(len(rows)):
        d = inverse_perm[rows[k]] - inverse_perm[cols[k]]
        kl = max(kl, d)
        ku = max(ku, -d)
    ld = 2 * kl + ku + 1
    index = np.empty(len(rows), dtype=np.int64)
    for k in range(len(rows)):
        i, j = inverse_perm[rows[k]], inverse_perm[cols[k]]
        index[k] = (kl + ku + i - j) + ld * j
    perm = np.empty(n, dtype=np.int64)
    for old in range(n):
        perm[inverse_perm[old]] = old
    return perm, kl, ku, index


@njit
def fill_band(band, index, vals):
    """Zero the band array (Fortran order) and add the triplet values at their positions."""
    flat = band.T.ravel()     # Fortran-ordered (ld, n) -> C-ordered (n, ld) view, same memory
    flat[:] = 0.0
    for k in range(len(vals)):
        flat[index[k]] += vals[k]


@njit
def coo_residual(rows, cols, vals, y, b):
    """|| A y - b ||_2 for A given as triplets."""
    r = -b.copy()
    for k in range(len(rows)):
        r[rows[k]] += vals[k] * y[cols[k]]
    return np.sqrt(np.sum(r * r))
