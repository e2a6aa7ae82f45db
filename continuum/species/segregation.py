"""Segregation fluxes of the species equations (paper eq 1) and the strain rate that drives them.

State: composition c_k = f_k / phi of each species k in the material (sum_k c_k = 1), phi the
solids fraction of the material (constant in the flowing material here). The fluxes are written
per unit of bulk material, j_k = J_k / phi (m/s), so that d(c_k M)/dt = -sum_faces(j_k A):

  diffusion      j_d,k = -(D_k grad c_k - c_k sum_l D_l grad c_l)
  shear-induced  j_s,k =  c_k (S_k - S_bar) grad ln(gamma_dot),        S_bar = sum_l c_l S_l
  percolation    j_p,k =  c_k (P_k - P_bar) g_hat / d_bar,             d_bar = sum_l c_l d_l

(D, S, P in m^2/s; g_hat = -z_hat.) These are the forms of the design notes with one change: the
diffusion flux subtracts the mixture-mean flux c_k sum_l D_l grad c_l. With unequal D_k the plain
Fickian fluxes -D_k grad c_k do not add up to zero and would move bulk solids; with the correction
they do exactly, and for two species the flux becomes -(D_1 c_2 + D_2 c_1) grad c_1, the usual
interpolated binary diffusivity. All three vanish where either side of a face is stagnant or empty
(the face carries no segregation flux), so segregation acts only inside the flowing zone.

Discretisation (faces between two flowing material cells):
- gradients are two-point differences between the cells' centres;
- all three fluxes are written as pairwise exchanges, j_k = sum_l x_kl with x_kl = -x_lk, which
  is an identity of the continuous forms (c_k (S_k - S_bar) = sum_l c_k c_l (S_k - S_l), and
  likewise for P and for the corrected diffusion), so the fluxes sum to zero on every face to
  round-off. The drift part of x_kl, v_kl c_k c_l with v_kl = (S_k - S_l) grad ln(gamma_dot)
  + (P_k - P_l) g_hat.n / d_bar, takes each species' composition from the side it leaves
  (c_k from the upwind side of v_kl, c_l from the other): a species absent from a cell cannot
  leave it, so c_k >= 0 holds at the cell Peclet numbers of the paper's meshes (v h / D ~ 100),
  where central differences would oscillate;
- ln(gamma_dot) is regularised as ln(gamma_dot + GAMMA_DOT_FLOOR).
In 'scaled' coefficient mode, D_k = D*_k gamma_dot d_k^2 (and likewise S_k, P_k) with gamma_dot
the face average.

Strain rate: gamma_dot = sqrt(2 E:E) with E the axisymmetric strain-rate tensor
(E_rr = du_r/dr, E_zz = du_z/dz, E_tt = u_r/r, E_rz = (du_r/dz + du_z/dr)/2), from the face
velocities F / A; velocity is zero in stagnant and empty cells.
"""

import numpy as np

from common.jit import njit

GAMMA_DOT_FLOOR = 1e-3   # 1/s: regularises ln(gamma_dot) where material barely moves


@njit
def strain_rate(F_r, F_z, area_r, area_z, r_centers, dr, dz, moving):
    """gamma_dot (1/s) of every cell from the face volume fluxes; zero where `moving` is False."""
    n_z, n_r = moving.shape
    ur_f = np.zeros((n_z, n_r + 1))
    uz_f = np.zeros((n_z + 1, n_r))
    for j in range(n_z):
        for i in range(n_r + 1):
            if area_r[j, i] > 0.0:
                ur_f[j, i] = F_r[j, i] / area_r[j, i]
    for j in range(n_z + 1):
        for i in range(n_r):
            if area_z[j, i] > 0.0:
                uz_f[j, i] = F_z[j, i] / area_z[j, i]
            elif j == 0:
                uz_f[j, i] = 0.0
    ur = np.zeros((n_z, n_r))
    uz = np.zeros((n_z, n_r))
    for j in range(n_z):
        for i in range(n_r):
            if moving[j, i]:
                ur[j, i] = 0.5 * (ur_f[j, i] + ur_f[j, i + 1])
                uz[j, i] = 0.5 * (uz_f[j, i] + uz_f[j + 1, i])
    g = np.zeros((n_z, n_r))
    for j in range(n_z):
        for i in range(n_r):
            if not moving[j, i]:
                continue
            err = (ur_f[j, i + 1] - ur_f[j, i]) / dr
            ezz = (uz_f[j + 1, i] - uz_f[j, i]) / dz
            ett = ur[j, i] / r_centers[i]
            # d/dr by central differences; symmetry at the axis (u_z even, u_r odd in r)
            uz_left = uz[j, i - 1] if i > 0 else uz[j, i]
            uz_right = uz[j, i + 1] if i < n_r - 1 else 0.0
            duz_dr = (uz_right - uz_left) / (2.0 * dr if i > 0 else dr)
            ur_down = ur[j - 1, i] if j > 0 else 0.0
            ur_up = ur[j + 1, i] if j < n_z - 1 else ur[j, i]
            dur_dz = (ur_up - ur_down) / (2.0 * dz)
            erz = 0.5 * (dur_dz + duz_dr)
            g[j, i] = np.sqrt(2.0 * (err**2 + ezz**2 + ett**2 + 2.0 * erz**2))
    return g


@njit
def _face_flux(ca, cb, ga, gb, h, area, vertical, D, S, P, d, scaled, out):
    """Segregation fluxes (m^3/s of bulk material per species) through one face from cell a
    (lower r or z) to cell b; written into out[k]. Pairwise form: species k and l exchange
    across the face, j_k = sum_l x_kl, x_kl = -x_lk (see the module docstring)."""
    n_k = ca.shape[0]
    gface = 0.5 * (ga + gb)
    dlng = (np.log(gb + GAMMA_DOT_FLOOR) - np.log(ga + GAMMA_DOT_FLOOR)) / h
    d_bar = 0.0
    for k in range(n_k):
        d_bar += 0.5 * (ca[k] + cb[k]) * d[k]
    for k in range(n_k):
        out[k] = 0.0
    for k in range(n_k):
        sk = gface * d[k] ** 2 if scaled else 1.0
        for l in range(k + 1, n_k):
            sl = gface * d[l] ** 2 if scaled else 1.0
            # drift of k relative to l along the face normal (a -> b), m/s
            v = (S[k] * sk - S[l] * sl) * dlng
            if vertical:
                v -= (P[k] * sk - P[l] * sl) / d_bar
            # each species leaves with its own donor's composition: k from the upwind side of v,
            # l from the other side, so the exchange stops when either is absent there
            x = v * (ca[k] * cb[l] if v > 0.0 else cb[k] * ca[l])
            # diffusive exchange, from face averages and two-point gradients
            ck, cl = 0.5 * (ca[k] + cb[k]), 0.5 * (ca[l] + cb[l])
            x -= (D[k] * sk * cl * (cb[k] - ca[k]) - D[l] * sl * ck * (cb[l] - ca[l])) / h
            out[k] += x
            out[l] -= x
    for k in range(n_k):
        out[k] *= area


@njit
def mechanisms(D, S, P):
    """Which flux mechanisms can be non-zero: (diffusion, shear, percolation). A mechanism whose
    coefficients are all zero contributes exactly 0 to every face flux and is skipped."""
    return np.any(D != 0.0), np.any(S != 0.0), np.any(P != 0.0)


@njit(inline="always")
def _pair_fluxes(c, a_j, a_i, b_j, b_i, lng_a, lng_b, ga, gb, h, area, vertical, D, S, P, d, scaled,
                 use_d, use_s, use_p, J, f_j, f_i):
    """`_face_flux` for the face between cells a and b of c[k, j, i], written into J[k, f_j, f_i],
    with ln(gamma_dot + floor) precomputed per cell and the mechanisms without coefficients left
    out (the same arithmetic as `_face_flux` for the terms that remain)."""
    n_k = c.shape[0]
    gface = 0.5 * (ga + gb)
    dlng = (lng_b - lng_a) / h
    d_bar = 0.0
    if use_p and vertical:
        for k in range(n_k):
            d_bar += 0.5 * (c[k, a_j, a_i] + c[k, b_j, b_i]) * d[k]
    for k in range(n_k):
        J[k, f_j, f_i] = 0.0
    for k in range(n_k):
        cak, cbk = c[k, a_j, a_i], c[k, b_j, b_i]
        sk = gface * d[k] ** 2 if scaled else 1.0
        for l in range(k + 1, n_k):
            cal, cbl = c[l, a_j, a_i], c[l, b_j, b_i]
            sl = gface * d[l] ** 2 if scaled else 1.0
            x = 0.0
            if use_s or (use_p and vertical):
                v = (S[k] * sk - S[l] * sl) * dlng if use_s else 0.0
                if use_p and vertical:
                    v -= (P[k] * sk - P[l] * sl) / d_bar
                x = v * (cak * cbl if v > 0.0 else cbk * cal)
            if use_d:
                ck, cl = 0.5 * (cak + cbk), 0.5 * (cal + cbl)
                x -= (D[k] * sk * cl * (cbk - cak) - D[l] * sl * ck * (cbl - cal)) / h
            J[k, f_j, f_i] += x
            J[l, f_j, f_i] -= x
    for k in range(n_k):
        J[k, f_j, f_i] *= area


@njit
def segregation_fluxes_into(c, gamma_dot, active, area_r, area_z, dr, dz, D, S, P, d, scaled,
                            J_r, J_z, lng):
    """`segregation_fluxes` into caller-owned arrays J_r, J_z (overwritten) with a work array lng
    (n_z, n_r). Identical results: the same arithmetic face by face, ln(gamma_dot) evaluated once
    per active cell instead of twice per face, and a mechanism without coefficients skipped (its
    terms are exactly zero)."""
    n_k, n_z, n_r = c.shape
    use_d, use_s, use_p = mechanisms(D, S, P)
    J_r[:] = 0.0
    J_z[:] = 0.0
    for j in range(n_z):
        for i in range(n_r):
            if active[j, i]:
                lng[j, i] = np.log(gamma_dot[j, i] + GAMMA_DOT_FLOOR)
    for j in range(n_z):
        for i in range(1, n_r):
            if active[j, i - 1] and active[j, i] and area_r[j, i] > 0.0:
                _pair_fluxes(c, j, i - 1, j, i, lng[j, i - 1], lng[j, i], gamma_dot[j, i - 1],
                             gamma_dot[j, i], dr, area_r[j, i], False, D, S, P, d, scaled,
                             use_d, use_s, use_p, J_r, j, i)
    for j in range(1, n_z):
        for i in range(n_r):
            if active[j - 1, i] and active[j, i] and area_z[j, i] > 0.0:
                _pair_fluxes(c, j - 1, i, j, i, lng[j - 1, i], lng[j, i], gamma_dot[j - 1, i],
                             gamma_dot[j, i], dz, area_z[j, i], True, D, S, P, d, scaled,
                             use_d, use_s, use_p, J_z, j, i)


@njit
def segregation_fluxes(c, gamma_dot, active, area_r, area_z, dr, dz, D, S, P, d, scaled):
    """Face fluxes j_k A (m^3/s of bulk material) of every species: J_r (k, n_z, n_r+1),
    J_z (k, n_z+1, n_r), zero on faces touching a cell that is not `active`."""
    n_k, n_z, n_r = c.shape
    J_r = np.zeros((n_k, n_z, n_r + 1))
    J_z = np.zeros((n_k, n_z + 1, n_r))
    segregation_fluxes_into(c, gamma_dot, active, area_r, area_z, dr, dz, D, S, P, d, scaled,
                            J_r, J_z, np.empty((n_z, n_r)))
    return J_r, J_z


@njit
def segregation_fluxes_reference(c, gamma_dot, active, area_r, area_z, dr, dz, D, S, P, d, scaled):
    """The plain face-by-face form through `_face_flux` (every mechanism, no skips): the reference
    the fast kernel is tested against."""
    n_k, n_z, n_r = c.shape
    J_r = np.zeros((n_k, n_z, n_r + 1))
    J_z = np.zeros((n_k, n_z + 1, n_r))
    out = np.zeros(n_k)
    for j in range(n_z):
        for i in range(1, n_r):
            if active[j, i - 1] and active[j, i] and area_r[j, i] > 0.0:
                _face_flux(c[:, j, i - 1], c[:, j, i], gamma_dot[j, i - 1], gamma_dot[j, i],
                           dr, area_r[j, i], False, D, S, P, d, scaled, out)
                for k in range(n_k):
                    J_r[k, j, i] = out[k]
    for j in range(1, n_z):
        for i in range(n_r):
            if active[j - 1, i] and active[j, i] and area_z[j, i] > 0.0:
                _face_flux(c[:, j - 1, i], c[:, j, i], gamma_dot[j - 1, i], gamma_dot[j, i],
                           dz, area_z[j, i], True, D, S, P, d, scaled, out)
                for k in range(n_k):
                    J_z[k, j, i] = out[k]
    return J_r, J_z


@njit
def segregation_step_bound(D, S, P, d, gamma_max, h, scaled, cfl):
    """Largest explicit step (s) for the segregation fluxes: diffusion dt <= h^2 / (4 D) and drift
    |v| dt <= cfl h, with the largest coefficient magnitudes and ln(gamma_dot) gradients bounded
    by ln((gamma_max + floor) / floor) / h."""
    scale = gamma_max * np.max(d) ** 2 if scaled else 1.0
    dmax = np.max(np.abs(D)) * scale
    smax = (np.max(S) - np.min(S)) * scale
    pmax = (np.max(P) - np.min(P)) * scale
    dlng = np.log((gamma_max + GAMMA_DOT_FLOOR) / GAMMA_DOT_FLOOR) / h
    vmax = smax * dlng + pmax / np.min(d)
    bound = np.inf
    if dmax > 0.0:
        bound = min(bound, h * h / (4.0 * dmax))
    if vmax > 0.0:
        bound = min(bound, cfl * h / vmax)
    return bound
