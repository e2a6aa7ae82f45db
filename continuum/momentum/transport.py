"""Transport of the momentum closure (steps 2-4 of `continuum.momentum.closure`): the solids
fraction phi and the species volumes m[k] carried by the divergence-free face fluxes of the
momentum solve, with bounded TVD faces, a positivity-preserving limiter on the species, the
segregation fluxes of the species equations (paper eq 1) and the compaction of flowing material.
The units, the order of the terms and why each is there are in the closure's docstring.
"""

import math

import numpy as np

from common.jit import njit
from continuum.momentum.faces import limited_faces
from continuum.momentum.kernels import cfl_time_step
from continuum.species.advection import flux_divergence
from continuum.species.segregation import segregation_fluxes

SEGREGATION_MIN_FILL = 1e-3     # M / V below which a cell takes no segregation flux (air crumbs)


@njit
def settle_species(m, phi, volume, area_z, flowing, packing, speed, dt):
    """Compaction of flowing material with its species: solids fall from a flowing cell into the
    cell below at speed * area * phi_up * (1 - phi_low / packing) (m^3/s of solids), limited by
    the solids above and the room below (packing: the fill's solids fraction), carrying the
    upper cell's composition. Conservative per species and bounded (0 <= phi <= packing).
    Sweeps from the bottom up. Returns the solids volume moved (m^3)."""
    n_k, n_z, n_r = m.shape
    moved = 0.0
    for j in range(1, n_z):
        for i in range(n_r):
            if not flowing[j, i] or area_z[j, i] <= 0.0:
                continue
            up, low = phi[j, i], phi[j - 1, i]
            room = (packing - low) * volume[j - 1, i]
            if up <= 0.0 or room <= 0.0:
                continue
            g = speed * area_z[j, i] * up * (1.0 - low / packing) * dt
            g = min(g, up * volume[j, i], room)
            total = 0.0
            for k in range(n_k):
                total += m[k, j, i]
            if total <= 0.0:
                continue
            frac = min(g / packing / total, 1.0)     # share of the upper cell's material moved
            for k in range(n_k):
                x = m[k, j, i] * frac
                m[k, j, i] -= x
                m[k, j - 1, i] += x
            phi[j, i] -= g / volume[j, i]
            phi[j - 1, i] += g / volume[j - 1, i]
            moved += g
    return moved


@njit
def positive_compositions(m):
    """(c, has): c[k] = max(m[k], 0) / sum_l max(m[l], 0) where that sum is > 0 (has), else 0;
    0 <= c <= 1 and sum_k c[k] = 1 in every cell holding material."""
    n_k, n_z, n_r = m.shape
    c = np.zeros((n_k, n_z, n_r))
    has = np.zeros((n_z, n_r), dtype=np.bool_)
    for j in range(n_z):
        for i in range(n_r):
            total = 0.0
            for k in range(n_k):
                if m[k, j, i] > 0.0:
                    total += m[k, j, i]
            if total > 0.0:
                has[j, i] = True
                for k in range(n_k):
                    if m[k, j, i] > 0.0:
                        c[k, j, i] = m[k, j, i] / total
    return c, has


@njit
def limited_species_step(m, Fm_r, Fm_z, J_r, J_z, dt):
    """Positivity-preserving species step with the material fluxes Fm (m^3/s of bulk material,
    F phi_f / phi_fill) and the segregation fluxes J (sum to zero over species on each face).

    Each face carries species k as T_k = dt [Fm (c_U,k + a (c_f,k - c_U,k)) + a J_k]: the
    upwind composition c_U plus a share a in [0, 1] of the correction to the bounded TVD face
    composition c_f (`advection.composition_faces`, sum_k c_f,k = 1) and of the segregation
    flux. The share is a zero-sided Zalesak limiter: per cell, with O = dt sum_out |Fm| the
    material leaving by the upwind part, the room for corrections of species k is
    A_k = m_k - c_k O = c_k (M - O) >= 0, their demand D_k is the sum of the positive outgoing
    corrections and segregation fluxes, and R = min_k min(1, A_k / D_k); a face takes the smaller
    R of its two cells. Then m_new[k] >= m_k - c_k O - R D_k >= 0 for every species (inflows and
    reduced outflows only add; each face's share c_U + a (c_f - c_U) is a convex combination of
    non-negative compositions), provided O <= M, which the bounded transport of phi guarantees
    at a Courant number <= 1/2 (phi_f <= 2 phi_U on outflow faces; `_transport` sub-steps to
    it). Because sum_k (c_U,k + a (c_f,k - c_U,k)) = 1 and sum_k J_k = 0 on every face, the
    species update sums to the update of phi times V / phi_fill whatever a is: the identity
    sum_k m[k] = phi V / phi_fill is kept and nothing is clipped. Where no bound binds (a = 1)
    this is the TVD scheme of `transport.species_step`.

    Compositions are those of the non-negative parts of m (`positive_compositions`): a cell
    emptied to round-off holds species volumes of ~1e-19 m^3 of either sign, whose quotient
    m_k / M is meaningless (|c| ~ 1e13 seen); with c_k = max(m_k, 0) / sum_l max(m_l, 0) a
    round-off negative never leaves its cell, so it cannot grow, and nothing is clipped.

    Why not the plain product phi_f c_f: both factors are TVD-limited, up to 2 phi_U and 2 c_U
    on an outflow face, so a species can lose up to twice what it holds in a partly filled
    interface cell (scene 6.2 stopped at 19.7 s on a negative species volume).

    Returns (m_new, outlet (k,), top (k,) bulk material m^3 through the outlet / the open top,
    number of faces with a < 1)."""
    c, has = positive_compositions(m)
    return _limited_species_step(m, c, has, Fm_r, Fm_z, J_r, J_z, dt)


@njit
def _limited_species_step(m, c, has, Fm_r, Fm_z, J_r, J_z, dt):
    """`limited_species_step` with the compositions (c, has) = positive_compositions(m) given."""
    n_k, n_z, n_r = m.shape
    c_r, c_z = limited_faces(c, has, Fm_r, Fm_z)
    out = np.zeros((n_z, n_r))                 # O: material leaving by the upwind part, m^3
    demand = np.zeros((n_k, n_z, n_r))
    for j in range(n_z):
        for i in range(1, n_r):
            f = Fm_r[j, i]
            iu = i - 1 if f > 0.0 else i
            if f != 0.0:
                out[j, iu] += dt * abs(f)
            for k in range(n_k):
                corr = dt * abs(f) * (c_r[k, j, i] - c[k, j, iu])
                if corr > 0.0:
                    demand[k, j, iu] += corr
                x = dt * J_r[k, j, i]
                if x > 0.0:
                    demand[k, j, i - 1] += x
                elif x < 0.0:
                    demand[k, j, i] -= x
    for j in range(n_z + 1):
        for i in range(n_r):
            f = Fm_z[j, i]
            if f == 0.0:
                continue
            ju = j - 1 if f > 0.0 else j
            if ju < 0 or ju >= n_z:                # entering through the outlet or the top
                continue
            out[ju, i] += dt * abs(f)
            for k in range(n_k):
                corr = dt * abs(f) * (c_z[k, j, i] - c[k, ju, i])
                if corr > 0.0:
                    demand[k, ju, i] += corr
    for j in range(1, n_z):
        for i in range(n_r):
            for k in range(n_k):
                x = dt * J_z[k, j, i]
                if x > 0.0:
                    demand[k, j - 1, i] += x
                elif x < 0.0:
                    demand[k, j, i] -= x
    R = np.ones((n_z, n_r))
    for j in range(n_z):
        for i in range(n_r):
            for k in range(n_k):
                if demand[k, j, i] > 0.0:
                    room = max(m[k, j, i] - c[k, j, i] * out[j, i], 0.0)
                    if room < demand[k, j, i]:
                        R[j, i] = min(R[j, i], room / demand[k, j, i])
    m_new = m.copy()
    outlet = np.zeros(n_k)
    top = np.zeros(n_k)
    limited = 0
    for j in range(n_z):
        for i in range(1, n_r):
            f = Fm_r[j, i]
            a = min(R[j, i - 1], R[j, i])
            iu = i - 1 if f > 0.0 else i
            if a < 1.0 and (f != 0.0 or J_r[0, j, i] != 0.0):
                limited += 1
            for k in range(n_k):
                T = dt * (f * (c[k, j, iu] + a * (c_r[k, j, i] - c[k, j, iu])) + a * J_r[k, j, i])
                m_new[k, j, i - 1] -= T
                m_new[k, j, i] += T
    for j in range(n_z + 1):
        for i in range(n_r):
            f = Fm_z[j, i]
            if j == 0 or j == n_z:
                jin = 0 if j == 0 else n_z - 1
                leaving = f < 0.0 if j == 0 else f > 0.0
                if not leaving:
                    continue
                for k in range(n_k):
                    T = dt * abs(f) * c[k, jin, i]          # the face value is the inside cell's
                    m_new[k, jin, i] -= T
                    if j == 0:
                        outlet[k] += T
                    else:
                        top[k] += T
                continue
            a = min(R[j - 1, i], R[j, i])
            ju = j - 1 if f > 0.0 else j
            if a < 1.0 and (f != 0.0 or J_z[0, j, i] != 0.0):
                limited += 1
            for k in range(n_k):
                T = dt * (f * (c[k, ju, i] + a * (c_z[k, j, i] - c[k, ju, i])) + a * J_z[k, j, i])
                m_new[k, j - 1, i] -= T
                m_new[k, j, i] += T
    return m_new, outlet, top, limited


@njit
def transport_step(phi, m, F_r, F_z, volume, open_cell, area_r, area_z, dr, dz, packing,
                   gamma, flowing, D, S, P, d, scaled, segregating, settling_speed, dt):
    """Steps 2-4 of the module docstring over dt (at a Courant number <= 1/2). Returns
    (phi_new, m_new, outlet (k,) bulk material m^3, top (k,) bulk material m^3 lost through the
    open top, solids out m^3, faces limited by `limited_species_step`)."""
    c, has = positive_compositions(m)
    J_r, J_z = material_segregation_fluxes(m, c, volume, flowing, gamma, area_r, area_z, dr, dz,
                                           D, S, P, d, scaled, segregating)
    return _advect_step(phi, m, c, has, J_r, J_z, F_r, F_z, volume, open_cell, area_z, packing,
                        flowing, settling_speed, dt)


@njit
def material_segregation_fluxes(m, c, volume, flowing, gamma, area_r, area_z, dr, dz, D, S, P,
                                d, scaled, segregating):
    """Segregation fluxes J (paper eq 1, `segregation_fluxes`) of step 3 on faces between
    flowing cells holding material (M / V >= SEGREGATION_MIN_FILL), times the smaller fill
    fraction of the two cells; zeros when not `segregating`. c = positive_compositions(m)[0]."""
    n_k, n_z, n_r = m.shape
    if not segregating:
        return np.zeros((n_k, n_z, n_r + 1)), np.zeros((n_k, n_z + 1, n_r))
    M = np.zeros((n_z, n_r))
    for k in range(n_k):
        M += m[k]
    active = np.zeros((n_z, n_r), dtype=np.bool_)
    for j in range(n_z):
        for i in range(n_r):
            active[j, i] = flowing[j, i] and M[j, i] >= SEGREGATION_MIN_FILL * volume[j, i]
    J_r, J_z = segregation_fluxes(c, gamma, active, area_r, area_z, dr, dz, D, S, P, d, scaled)
    # the fluxes are per unit of bulk material: a face carries them on its material part,
    # the smaller fill fraction M / V of its two cells (a partly filled cell at the
    # interface would otherwise be drained faster than it holds material)
    for j in range(n_z):
        for i in range(1, n_r):
            if active[j, i - 1] and active[j, i]:
                f = min(M[j, i - 1] / volume[j, i - 1], M[j, i] / volume[j, i], 1.0)
                for k in range(n_k):
                    J_r[k, j, i] *= f
    for j in range(1, n_z):
        for i in range(n_r):
            if active[j - 1, i] and active[j, i]:
                f = min(M[j - 1, i] / volume[j - 1, i], M[j, i] / volume[j, i], 1.0)
                for k in range(n_k):
                    J_z[k, j, i] *= f
    return J_r, J_z


@njit
def _advect_step(phi, m, c, has, J_r, J_z, F_r, F_z, volume, open_cell, area_z, packing,
                 flowing, settling_speed, dt):
    """`transport_step` with the compositions (c, has) of m and the segregation fluxes given."""
    n_k, n_z, n_r = m.shape
    q_r, q_z = limited_faces(phi.reshape((1, n_z, n_r)), open_cell, F_r, F_z)
    G_r = F_r * q_r[0]
    G_z = F_z * q_z[0]
    div = flux_divergence(G_r, G_z)
    phi_new = np.zeros((n_z, n_r))
    for j in range(n_z):
        for i in range(n_r):
            if volume[j, i] > 0.0:
                phi_new[j, i] = phi[j, i] - dt * div[j, i] / volume[j, i]
    solids_out = 0.0
    for i in range(n_r):
        solids_out -= dt * G_z[0, i]
    Fm_r = G_r / packing
    Fm_z = G_z / packing
    m_new, outlet, top, limited = _limited_species_step(m, c, has, Fm_r, Fm_z, J_r, J_z, dt)
    if settling_speed > 0.0:
        settle_species(m_new, phi_new, volume, area_z, flowing, packing, settling_speed, dt)
    return phi_new, m_new, outlet, top, solids_out, limited


@njit
def species_phi_mismatch(m, phi, volume, packing):
    """Largest |sum_k m[k] - phi V / packing| over cells, relative to the largest cell volume."""
    n_k, n_z, n_r = m.shape
    worst = 0.0
    for j in range(n_z):
        for i in range(n_r):
            s = 0.0
            for k in range(n_k):
                s += m[k, j, i]
            worst = max(worst, abs(s - phi[j, i] * volume[j, i] / packing))
    return worst / volume.max()


@njit
def negative_species(m, volume, F_r, F_z, dt, tolerance):
    """(k, j, i) of the species volume most below its round-off bound, -tolerance (V + dt
    sum_faces |F|) (the cell's volume plus the bulk volume through its faces over dt: the
    scale of the sums the step adds in that cell), or not finite; (-1, -1, -1) if none."""
    n_k, n_z, n_r = m.shape
    worst, at = 0.0, (-1, -1, -1)
    for j in range(n_z):
        for i in range(n_r):
            scale = volume[j, i] + dt * (abs(F_r[j, i]) + abs(F_r[j, i + 1]) + abs(F_z[j, i])
                                         + abs(F_z[j + 1, i]))
            for k in range(n_k):
                x = m[k, j, i]
                if not np.isfinite(x):
                    return k, j, i
                if x < -tolerance * scale and x / scale < worst:
                    worst, at = x / scale, (k, j, i)
    return at


@njit
def tie_fraction(phi, m, volume, packing):
    """Restore sum_k m[k] = phi V / packing exactly: phi <- packing sum_k m[k] / V in every open
    cell (in place). Returns the deviation it removed, max |sum_k m - phi V / packing| over
    cells relative to the largest cell volume (one step's round-off).

    Why: phi and the species are two conservative records of the same material, each updated
    with its own round-off (the divergence of phi, the limited species fluxes, the avalanche's
    partial removals and its landings snapped to phi_fill). Left alone their difference is a
    random walk fed by every volume that passes through a cell: in scene 6.1 at the Courant-
    limited step the axis cell above the outlet had passed ~0.1 m^3 through it (the avalanche
    feeds the channel there) and, once emptied to phi ~ 2e-11, held 2.8e-17 m^3 of species
    against phi V / phi_fill = 1.4e-15 m^3. The limiter's positivity rests on the upwind
    outflow O = dt sum_out F phi_f / phi_fill (from phi) not exceeding the species it takes
    from (`limited_species_step`); with O > M the cell went to -1.8e-16 m^3 (t = 269 s). Tying
    phi to the species every step keeps the two within one step's round-off, so the bound holds
    to the round-off of the cell's own throughput. The species (flux form, exactly
    conservative) are the primary record; phi follows them."""
    n_k, n_z, n_r = m.shape
    worst = 0.0
    for j in range(n_z):
        for i in range(n_r):
            v = volume[j, i]
            if v <= 0.0:
                continue
            s = 0.0
            for k in range(n_k):
                s += m[k, j, i]
            worst = max(worst, abs(s - phi[j, i] * v / packing))
            phi[j, i] = packing * s / v
    return worst / volume.max()


@njit
def transport_substeps(phi, m, F_r, F_z, volume, open_cell, area_r, area_z, dr, dz, packing,
                       gamma, flowing, D, S, P, d, scaled, segregating, settling, dt,
                       courant, tolerance):
    """`_transport`'s loop in one kernel: n = ceil(dt / dt_tvd) sub-steps of `transport_step`
    with the same F and the same segregation fluxes (of the state at the start of the step: the
    step whose dt the segregation bound limits; the compositions the advection carries are each
    sub-step's), their outlet and top volumes summed, then `negative_species` over dt.
    Returns (phi, m, outlet (k,), top (k,), solids out, n, faces limited, (k, j, i) of a
    negative species volume or (-1, -1, -1))."""
    dt_tvd = cfl_time_step(F_r, F_z, volume, courant)
    n_sub = 1
    if np.isfinite(dt_tvd):
        n_sub = max(1, int(math.ceil(dt / dt_tvd * (1.0 - 1e-12))))
    h = dt / n_sub
    n_k = m.shape[0]
    out = np.zeros(n_k)
    top = np.zeros(n_k)
    s_out = 0.0
    limited = 0
    ph, mm = phi, m
    c, has = positive_compositions(m)
    J_r, J_z = material_segregation_fluxes(m, c, volume, flowing, gamma, area_r, area_z, dr, dz,
                                           D, S, P, d, scaled, segregating)
    for n in range(n_sub):
        if n > 0:
            c, has = positive_compositions(mm)
        ph, mm, o, tp_, so, lim = _advect_step(ph, mm, c, has, J_r, J_z, F_r, F_z, volume,
                                               open_cell, area_z, packing, flowing, settling, h)
        out += o
        top += tp_
        s_out += so
        limited += lim
    return ph, mm, out, top, s_out, n_sub, limited, negative_species(mm, volume, F_r, F_z, dt,
                                                                      tolerance)
