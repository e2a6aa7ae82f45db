"""Kinematic flow closure: the material flux field of Nedderman's modified kinematic model.

The fast closure of the two the continuum stage offers (the other solves the bulk momentum
equation, `continuum/momentum/solver.py`). It takes the stagnant-zone model as given and builds, at every
step, a volume flux field on the grid that moves exactly the material the model says moves:

1. Free surface. The material-air interface is the stagnant-zone model's surface: the initial
   fill cut by the repose-angle crater of apex z_a(t) (paper eqs 4, 5; `stagnant.py`). The
   material volume of each cell is a function of z_a only, M_cell(z_a); it is tabulated once per
   cell over the apex range in which the crater line crosses that cell (`MaterialTables`), so a
   step costs O(cells). Cells lose material only while the crater cuts them.

2. Avalanche. Material uncovered by the descending crater rolls down the crater surface into the
   channel (paper Figs 1d-f, 2). That is fast compared with discharge (a grain slides down a
   0.3 m slope in a fraction of a second, discharge lasts minutes), so it is modelled as an
   instantaneous transfer: each cut cell's loss, with its composition, is delivered in the same
   step to the top of the flowing channel, where the crater's apex meets it: shared between the
   row of the highest full flowing axis cell and the row above, which holds the apex, linearly
   in the apex's height within that row (`source_weights`), and within each row among its
   flowing cells (contiguous from the axis) in proportion to their volume. When no such cell is
   left (the crater has reached the outlet), it leaves through the outlet.

3. Channel. From there to the outlet the flow is the kinematic point-sink field restricted to the
   flowing zone (t >= T_c): through each horizontal face z_j the whole flow S passes downward,
   shared in proportion to the point-sink profile, exp(-r_i^2/4Bz') - exp(-r_{i+1}^2/4Bz'),
   which in an unbounded bed is exactly the Nedderman-Tuzun solution u_r = -B du_z/dr, among the
   rings that are open on that face from the axis out. The flowing boundary is found on the face
   itself, from T_c sampled across each ring (`face_openings`): the ring it crosses carries the
   profile over its open part [r_i, r_b] only, so the boundary moves continuously through the
   ring instead of switching a whole cell when its centroid's T_c is reached (which released a
   stagnant cell's fill in one burst). The sink is virtual, a height
   z_v = r_out^2 / (4B) below the outlet plane (z' = z + z_v), so that the profile is as wide as
   the orifice where it meets it instead of collapsing onto the axis: a point sink would send the
   whole flow through the axis cell of the bottom row, at several times the outlet speed, which is
   neither what a finite orifice does nor affordable for an explicit step. Through the outlet the
   flow is uniform over the open area (material pulled out at a fixed velocity). The radial fluxes follow from each cell's
   volume balance, marching out from the axis, so the field is discretely divergence-free except
   at the source row, and zero in stagnant cells and in air. Cut cells at the cone wall smaller
   than SMALL_CELL of a full cell take no part in the channel (their material leaves only when
   the crater uncovers it): such slivers would otherwise set the explicit step.

Bulk density changes at the onset of flow are not modelled (phi stays at the fill value), as in the
paper's volume balance. The result is a flux field F (m^3 of bulk material per s) on the faces,
which the species transport carries compositions with.
"""

from dataclasses import dataclass

import numpy as np

from common.jit import njit
from continuum.hopper.geometry import fill_outer_radius, quadrature_nodes

SMALL_CELL = 0.25           # cut cells below this fraction of a full cell stay out of the channel
CUT_SAMPLES = 33            # samples of M_cell(z_a) across the apex range that cuts a cell
QUADRATURE_PER_CELL = 48    # Gauss intervals per cell height for those samples
FACE_SAMPLES = 16           # radial intervals per ring at which T_c is sampled on each face


def virtual_sink_depth(outlet_radius, B):
    """Depth (m) of the virtual point sink below the outlet plane: 4 B z_v = r_out^2."""
    return outlet_radius**2 / (4.0 * B)


@dataclass
class MaterialTables:
    full: np.ndarray      # (n_z, n_r) material volume of each cell in the initial fill, m^3
    apex_lo: np.ndarray   # (n_z, n_r) below this apex height the cell is empty, m
    apex_hi: np.ndarray   # (n_z, n_r) above it the cell is as filled, m
    table: np.ndarray     # (n_z, n_r, CUT_SAMPLES) M_cell at apex = linspace(lo, hi), m^3


def build_material_tables(grid, hopper, surface, repose_angle, progress=None):
    """Tabulate every cell's material volume under the crater, by quadrature in z of the exact
    ring areas between the crater surface and the fill's outer radius. `progress(fraction)`, if
    given, is called after each row (the longest part of a fine mesh's set-up)."""
    tan_phi = np.tan(repose_angle)
    outer = fill_outer_radius(hopper, surface)
    r0, r1 = grid.r_faces[:-1], grid.r_faces[1:]
    n_z, n_r = grid.shape
    lo = grid.z_faces[:-1, None] - r1[None, :] * tan_phi
    # above hi the crater misses the cell's material: its top at r_i is the row's top or, lower,
    # the fill surface (S0 does not rise with r), so a rim inside a row starts exactly full
    top = np.minimum(grid.z_faces[1:, None], surface.height(r0)[None, :])
    hi = top - r0[None, :] * tan_phi
    s = np.linspace(0.0, 1.0, CUT_SAMPLES)
    table = np.empty((n_z, n_r, CUT_SAMPLES))
    full = np.empty((n_z, n_r))
    for j in range(n_z):   # rows only; vectorised over rings, samples and quadrature nodes
        z, w = quadrature_nodes(grid.z_faces[j], grid.z_faces[j + 1], QUADRATURE_PER_CELL)
        b = np.clip(outer(z)[:, None], r0[None, :], r1[None, :])                  # (q, n_r)
        full[j] = w @ (np.pi * (b**2 - r0[None, :] ** 2))
        apex = lo[j][:, None] + (hi[j] - lo[j])[:, None] * s[None, :]            # (n_r, K)
        inner = (z[:, None, None] - apex[None, :, :]) / tan_phi                  # (q, n_r, K)
        a = np.clip(inner, r0[None, :, None], r1[None, :, None])
        area = np.pi * np.maximum(b[:, :, None] ** 2 - a**2, 0.0)
        table[j] = np.einsum("q,qrk->rk", w, area)
        if progress is not None:
            progress((j + 1) / n_z)
    # One fill, one number: scale every cell's table so that a full cell holds exactly the grid's
    # filled volume (volume * fill). The two quadratures differ by up to ~2% in cut-cell slivers
    # at the cone wall, which would otherwise put phi above phi_max there.
    grid_full = grid.volume * grid.fill
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(full > 0.0, grid_full / np.where(full > 0.0, full, 1.0), 0.0)
    table *= scale[:, :, None]
    table[:, :, -1] = grid_full    # exact at the ends of each range
    table[:, :, 0] = 0.0
    return MaterialTables(grid_full, lo, hi, table)


@njit
def material_at(apex, full, apex_lo, apex_hi, table):
    """Material volume of every cell (m^3) when the crater apex is at `apex` (m)."""
    n_z, n_r = full.shape
    K = table.shape[2]
    M = np.empty((n_z, n_r))
    for j in range(n_z):
        for i in range(n_r):
            if apex >= apex_hi[j, i]:
                M[j, i] = full[j, i]
            elif apex <= apex_lo[j, i]:
                M[j, i] = 0.0
            else:
                x = (apex - apex_lo[j, i]) / (apex_hi[j, i] - apex_lo[j, i]) * (K - 1)
                k = min(int(x), K - 2)
                f = x - k
                M[j, i] = (1.0 - f) * table[j, i, k] + f * table[j, i, k + 1]
    return M


@njit
def channel_top(M, full, flowing):
    """Row of the highest flowing axis cell that is full (the avalanche's destination), or -1."""
    for j in range(M.shape[0] - 1, -1, -1):
        if flowing[j, 0] and full[j, 0] > 0.0 and M[j, 0] >= full[j, 0] * (1.0 - 1e-9):
            return j
    return -1


@njit
def _row_shares(row, flowing, volume, share, w):
    """`share` of the avalanche over the flowing cells of `row` contiguous from the axis, by
    volume, into w (the axis cell alone if none flows)."""
    n_r = flowing.shape[1]
    total = 0.0
    i = 0
    while i < n_r and flowing[row, i]:
        total += volume[row, i]
        i += 1
    if total == 0.0:
        w[0] = share
        return
    for k in range(i):
        w[k] = share * volume[row, k] / total


@njit
def source_weights(target, flowing, volume, apex, z_faces):
    """Shares (2, n_r) of the avalanche arriving in the cells of row `target` (row 0 of the
    result) and of the row above it (row 1), which holds the crater apex; they sum to one.

    The avalanche lands where the crater surface meets the channel, at the apex height z_a, which
    descends continuously. Row `target` is the highest whose axis cell is still full, so z_a lies
    in the row above; the share of that row is beta = (z_a - z_bottom) / dz of the apex within
    it, the rest goes to row `target`. The injection height then moves linearly with the apex:
    as z_a reaches the bottom of its row, beta -> 0, the target moves down a row and the new
    upper row is the old target (beta -> 1). A whole-row jump of the destination every time the
    apex crossed a face shifted the channel's transit time by a cell and left a sawtooth in the
    outlet composition (scene 6.3: +-0.3 wt% with the period of the apex's row crossings)."""
    n_z, n_r = flowing.shape
    w = np.zeros((2, n_r))
    if target < 0:
        return w
    beta = 0.0
    if target + 1 < n_z and flowing[target + 1, 0]:
        dz = z_faces[target + 2] - z_faces[target + 1]
        beta = min(max((apex - z_faces[target + 1]) / dz, 0.0), 1.0)
    _row_shares(target, flowing, volume, 1.0 - beta, w[0])
    if beta > 0.0:
        _row_shares(target + 1, flowing, volume, beta, w[1])
    return w


def face_critical_times(model, grid, samples=FACE_SAMPLES):
    """T_c (s) of the stagnant-zone `model` on every horizontal face, at `samples` + 1 radii
    evenly spaced across each ring from its inner to its outer radius: (n_z + 1, n_r, samples + 1).
    Row 0 (the outlet plane) and row n_z (the top) are included for indexing; the channel uses
    the faces between rows."""
    frac = np.linspace(0.0, 1.0, samples + 1)
    r = grid.r_faces[:-1, None] + (grid.r_faces[1:] - grid.r_faces[:-1])[:, None] * frac[None, :]
    R = np.broadcast_to(r[None], (grid.n_z + 1,) + r.shape)
    Z = np.broadcast_to(grid.z_faces[:, None, None], R.shape)
    return np.ascontiguousarray(model.critical_time(R, Z), dtype=float)


@njit
def face_openings(tc_face, t, M, channel_cell, opening):
    """Open fraction of each ring's share of every horizontal face between rows at time t, in
    place into `opening` (n_z + 1, n_r): the radial fraction of the ring, from its inner radius
    outwards, where T_c <= t (linear between the samples of `tc_face`), when both cells the face
    joins hold material and are channel cells; 0 otherwise. Rows 0 and n_z stay 0.

    Why per face and sub-cell: the flowing boundary of the stagnant-zone model moves continuously
    through a ring; switching a whole cell at its centroid's T_c (the closure before) released a
    stagnant cell's fill in one burst when its centroid was reached (scene 6.2: a 7 wt% fines
    spike at 22.7 s from the cell beside the outlet, whose T_c runs from 0.03 s at its inner top
    corner to never at its outer bottom corner)."""
    n_z1, n_r, K1 = tc_face.shape
    K = K1 - 1
    for i in range(n_r):
        opening[0, i] = 0.0
        opening[n_z1 - 1, i] = 0.0
    for j in range(1, n_z1 - 1):
        for i in range(n_r):
            opening[j, i] = 0.0
            if not (M[j - 1, i] > 0.0 and M[j, i] > 0.0 and channel_cell[j - 1, i]
                    and channel_cell[j, i]):
                continue
            if tc_face[j, i, 0] > t:
                continue
            k = 1
            while k <= K and tc_face[j, i, k] <= t:
                k += 1
            if k > K:
                opening[j, i] = 1.0
                continue
            lo, hi = tc_face[j, i, k - 1], tc_face[j, i, k]
            part = (t - lo) / (hi - lo) if np.isfinite(hi) and hi > lo else 0.0
            opening[j, i] = (k - 1 + part) / K


@njit
def channel_fluxes(S, target, weights, opening, r_faces, z_faces, outlet_area, B, z_virtual):
    """Face volume fluxes (m^3/s) carrying a source S (m^3/s), arriving in rows `target` and
    `target` + 1 by `weights` (2, n_r; `source_weights`), to the outlet through the open parts
    of the faces between rows (`opening`, from `face_openings`), with the virtual sink
    `z_virtual` (m) below the outlet plane. Through face j the rings that are fully open from the
    axis carry the point-sink profile over their whole width, the first ring that is not fully
    open over its open part [r_i, r_i + opening (r_{i+1} - r_i)]; the axis ring always carries
    the channel below its top. The faces up to `target` carry S, the face above it the upper
    row's share. Returns F_r (n_z, n_r+1), F_z (n_z+1, n_r); F_z < 0 is downward."""
    n_z = z_faces.shape[0] - 1
    n_r = r_faces.shape[0] - 1
    F_r = np.zeros((n_z, n_r + 1))
    F_z = np.zeros((n_z + 1, n_r))
    if target < 0 or S == 0.0:
        return F_r, F_z
    upper = 0.0
    for i in range(n_r):
        upper += weights[1, i]
    top = target + 1 if upper > 0.0 and target + 1 < n_z else target
    down = np.zeros((n_z + 1, n_r))
    total_out = 0.0
    for i in range(n_r):
        total_out += outlet_area[i]
    for i in range(n_r):
        down[0, i] = S * outlet_area[i] / total_out
    for j in range(1, top + 1):
        S_face = S if j <= target else S * upper
        z = z_faces[j] + z_virtual
        n_open = 0
        while n_open < n_r and opening[j, n_open] >= 1.0:
            n_open += 1
        n_open = max(n_open, 1)     # the axis ring always carries the channel below its top
        weight_sum = 0.0
        for i in range(n_open):
            w = np.exp(-r_faces[i] ** 2 / (4.0 * B * z)) - np.exp(-r_faces[i + 1] ** 2 / (4.0 * B * z))
            down[j, i] = w
            weight_sum += w
        n_carry = n_open
        if n_open < n_r and opening[j, n_open] > 0.0 and opening[j, n_open - 1] >= 1.0:
            i = n_open
            r_b = r_faces[i] + opening[j, i] * (r_faces[i + 1] - r_faces[i])
            w = np.exp(-r_faces[i] ** 2 / (4.0 * B * z)) - np.exp(-r_b ** 2 / (4.0 * B * z))
            down[j, i] = w
            weight_sum += w
            n_carry = n_open + 1
        if weight_sum < 1e-300:      # far tail of the profile: share by open ring area instead
            weight_sum = 0.0
            for i in range(n_carry):
                r_out = r_faces[i + 1] if i < n_open else r_faces[i] + opening[j, i] * (r_faces[i + 1] - r_faces[i])
                down[j, i] = r_out ** 2 - r_faces[i] ** 2
                weight_sum += down[j, i]
        for i in range(n_carry):
            down[j, i] *= S_face / weight_sum
    for j in range(top + 1):
        row = 0 if j == target else 1
        arrives = j == target or j == target + 1
        last = 0                    # outermost ring of the row that carries any flow
        for i in range(n_r):
            if down[j, i] != 0.0 or down[j + 1, i] != 0.0 or (arrives and weights[row, i] > 0.0):
                last = i
        acc = 0.0
        for i in range(last):       # F_r[j, last + 1:] stay zero: the row balances exactly there
            source = S * weights[row, i] if arrives else 0.0
            acc += down[j + 1, i] - down[j, i] + source
            F_r[j, i + 1] = acc
    for j in range(n_z + 1):
        for i in range(n_r):
            F_z[j, i] = -down[j, i]
    return F_r, F_z
