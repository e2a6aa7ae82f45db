"""Surface avalanche of the momentum closure: material at the free surface that stands steeper
than the angle of repose slides down the slope, towards the channel (a closure of ours, after
the paper's description of core flow, not a term of its equations).

Why. The paper: in core flow "the top surface remains at the angle of repose, with material
avalanching into the central channel", which keeps the channel "maintained filled" (its Fig 2).
The one-fluid bulk of `continuum.momentum.solver` has no such mechanism: the free surface moves only
with the bulk velocity, and the channel, fastest on the axis, draws the crater's apex ahead of
the repose line. Late in scene 6.1 the crater near the outlet grows steeper than the repose
angle and a diluted column on the axis links the crater's air to the outlet; air (0.1-1 Pa s
in the bulk law) is far less viscous than the material around the channel base (1e2-1e3 Pa s),
so the outlet draws air (the outlet material rate fell to 0.66-0.84 Q after 228.7 s; with the
avalanche it is Q to 2e-11 until 270.5 s, after the model's crater apex reaches the outlet). A granular
surface cannot stand steeper than the repose angle: the excess slides off within a time of order
sqrt(d / g) (ms), far below the discharge's time scales, so it is applied at once, once per step,
after the transport (as the kinematic closure's avalanche of `continuum.species.transport`).

Surface height of a column (ring) i: the material it holds, sum_j phi V / phi_fill (bulk volume
at the fill packing), stacked from its lowest open cell upwards in its open cells,
    H_i = z_face[j*] + dz (remaining / V[j*, i])
(j* the cell where the stack ends). The slope between neighbouring rings is
(H_{i+1} - H_i) / dr (ring centres dr apart). Where it exceeds tan(repose) by more than
`tolerance` dz (either way), the volume x that brings the pair back to the repose slope,
    x = phi_fill (|H_donor - H_receiver| - tan(repose) dr) / (1 / A_donor + 1 / A_receiver)
(m^3 of solids; A = V / dz at the stack tops) moves from the higher (donor) to the lower (receiver) ring:
* taken from the donor's top downwards, from `movable` cells only: a held cell ends the donor's
  removable part. The closure holds the dead zone, T_c beyond the model's end of discharge
  (`momentum.closure`): the heap the
  stagnant-zone model leaves behind, whose surface is at the repose angle in the model and
  steeper only by its cell staircase (a step of dz between rings is a slope dz / dr ~ 1 > tan
  34 deg), which the avalanche would otherwise erode. Stagnant cells that will flow later
  (t < T_c <= end) are movable at the free surface: a cohesionless free surface cannot stand
  steeper than the repose angle whether or not the material under it flows, and the
  stagnant-zone model's own surface never does (its crater is at the repose angle, the rest
  flat); on the mesh, T_c at cell centroids leaves whole cells stagnant where the model's
  boundary crosses the surface within the cell, and the momentum crater's rim against such a
  cell stood at twice the repose slope in scene 6.1, starving the channel (outlet air at 256 s).
  Only material above the repose line of the lower neighbour moves (x above), so the bulk of a
  stagnant region is never touched;
* landing in the receiver on the first full cell (phi >= phi_fill (1 - 1e-9)) below its air,
  searched from the top: the cells above it are filled from the bottom up to phi_fill (never
  above: 0 <= phi <= phi_fill). Material does not pass through full cells; a diluted cell
  under full ones is compaction's business (`momentum.transport.settle_species`);
* each donor cell gives its own composition (the species volumes m[k] in proportion), and the
  receivers take the mix of what was removed, so every species is conserved to round-off and
  the identity sum_k m[k] = phi V / phi_fill of `momentum.closure` is kept.
Gauss-Seidel sweeps over the ring pairs, alternating direction, until no pair exceeds the
tolerance or `max_sweeps` (default 4 n_r) is reached (what is left is taken up next step). With
cut cells (cones) A is the open area of the stack's top cell; the sweeps absorb the error of that
linearisation.

API:
    moved, sweeps, excess = avalanche(phi, m, volume, z_faces, dz, dr, movable, packing,
                                      tan_repose, tolerance=1e-6, max_sweeps=0)
phi (n_z, n_r) and m (n_k, n_z, n_r) in place; moved: solids volume moved (m^3); excess: largest
slope excess left, in units of dz.
"""

import numpy as np

from common.jit import njit

FULL = 1.0 - 1e-9        # phi / phi_fill at and above which a cell is full


@njit
def open_range(volume, i):
    """(first, last): the lowest and highest open cells of ring i, (-1, -1) if none."""
    first = -1
    last = -1
    for j in range(volume.shape[0]):
        if volume[j, i] > 0.0:
            if first < 0:
                first = j
            last = j
    return first, last


@njit
def column_height(phi, volume, z_faces, dz, packing, i):
    """(H, A): surface height (m) of ring i's material stacked from its lowest open cell, and
    the open area V / dz (m^2) of the cell where the stack ends (its top open cell if full)."""
    first, last = open_range(volume, i)
    return _column_height(phi, volume, z_faces, dz, packing, i, first, last)


@njit
def _column_height(phi, volume, z_faces, dz, packing, i, first, last):
    """`column_height` with the ring's open range known (closed cells hold nothing)."""
    if first < 0:
        return np.inf, 0.0
    total = 0.0
    for j in range(first, last + 1):
        total += phi[j, i] * volume[j, i] / packing
    left = total
    for j in range(first, last + 1):
        v = volume[j, i]
        if v <= 0.0:
            continue
        if left < v or j == last:
            return z_faces[j] + dz * left / v, v / dz
        left -= v
    return z_faces[last + 1], volume[last, i] / dz


@njit
def _stack_height(total, volume, z_faces, dz, cum, first, last, i):
    """(H, A) of `column_height` for ring i holding `total` (bulk m^3) from the cumulative open
    volumes cum[:, i] (cum[first] = 0, cum[j + 1] = cum[j] + V[j]): the stack ends in the
    lowest open cell j with cum[j + 1] > total (the last open cell if none), found by bisection.
    The same height as `column_height`'s walk to round-off (it subtracts the volumes one by
    one)."""
    lo, hi = first, last                       # smallest j in [lo, hi] with cum[j + 1] > total
    while lo < hi:
        mid = (lo + hi) // 2
        if cum[mid + 1, i] > total:
            hi = mid
        else:
            lo = mid + 1
    v = volume[lo, i]
    return z_faces[lo] + dz * (total - cum[lo, i]) / v, v / dz


@njit
def _transfer(phi, m, volume, z_faces, movable, packing, donor, receiver, x, z_limit, first,
              top, taken):
    """Move up to x (m^3 of solids) from ring `donor`'s top movable cells into ring `receiver`'s
    landing cells (module docstring) that start below z_limit (the donor's surface height: the
    avalanche runs down the slope, never builds above where it came from). Returns the solids
    volume moved.
    first: the rings' lowest open cells; top: their highest cells holding material (phi > 0;
    first - 1 if none), updated here; taken (n_k,): work array. The scans start at `top` and
    stop where their answer is settled (at z_limit, or once the donor's material covers what
    can move): the same arithmetic as scanning whole columns, without their air."""
    n_k = m.shape[0]
    # room in the receiver: cells above its highest full cell, up to phi_fill
    lo = first[receiver]
    land = 0
    for j in range(top[receiver], lo - 1, -1):
        if volume[j, receiver] > 0.0 and phi[j, receiver] >= FULL * packing:
            land = j + 1
            break
    n_z = phi.shape[0]
    room = 0.0
    for j in range(max(land, lo), n_z):
        if z_faces[j] >= z_limit:                 # z_faces increase: no room above
            break
        if volume[j, receiver] > 0.0:
            room += max(packing - phi[j, receiver], 0.0) * volume[j, receiver]
    # removable material of the donor: from its top down to its first held cell, as far as it
    # can matter (g = min(x, room, avail))
    need = min(x, room)
    if need <= 0.0:
        return 0.0
    lo, hi = first[donor], top[donor]
    avail = 0.0
    for j in range(hi, lo - 1, -1):
        if volume[j, donor] <= 0.0 or phi[j, donor] <= 0.0:
            continue
        if not movable[j, donor]:
            break
        avail += phi[j, donor] * volume[j, donor]
        if avail >= need:
            break
    g = min(x, room, avail)
    if g <= 0.0:
        return 0.0
    taken[:] = 0.0
    left = g
    for j in range(hi, lo - 1, -1):
        if left <= 0.0:
            break
        v = volume[j, donor]
        if v <= 0.0 or phi[j, donor] <= 0.0:
            continue
        if not movable[j, donor]:
            break
        have = phi[j, donor] * v
        total = 0.0
        for k in range(n_k):
            total += m[k, j, donor]
        if have <= left:
            for k in range(n_k):
                taken[k] += m[k, j, donor]
                m[k, j, donor] = 0.0
            phi[j, donor] = 0.0
            left -= have
        else:
            frac = left / have
            if total > 0.0:
                for k in range(n_k):
                    dm = m[k, j, donor] * frac
                    taken[k] += dm
                    m[k, j, donor] -= dm
            phi[j, donor] -= left / v
            left = 0.0
    while top[donor] >= lo and (volume[top[donor], donor] <= 0.0
                                or phi[top[donor], donor] <= 0.0):
        top[donor] -= 1
    moved = g - max(left, 0.0)
    # land in the receiver from the bottom of its landing cells up, at the mix of `taken`
    put = moved
    for j in range(max(land, first[receiver]), n_z):
        if put <= 0.0:
            break
        v = volume[j, receiver]
        if v <= 0.0:
            continue
        if z_faces[j] >= z_limit:
            break
        space = max(packing - phi[j, receiver], 0.0) * v
        if space <= 0.0:
            continue
        y = min(space, put)
        share = y / moved
        for k in range(n_k):
            m[k, j, receiver] += taken[k] * share
        phi[j, receiver] = min(phi[j, receiver] + y / v, packing) if y < space else packing
        put -= y
        if phi[j, receiver] > 0.0 and j > top[receiver]:
            top[receiver] = j
    return moved


@njit
def avalanche(phi, m, volume, z_faces, dz, dr, movable, packing, tan_repose, tolerance=1e-6,
              max_sweeps=0):
    """Relax the free surface to the repose slope in place (module docstring).
    Returns (solids volume moved m^3, sweeps run, largest slope excess left / dz).
    Cost: a transfer touches only the cells near the two rings' surfaces; the columns' heights
    follow from their material totals (updated by what moved) and the cumulative open volumes,
    by bisection."""
    n_z, n_r = phi.shape
    if max_sweeps <= 0:
        max_sweeps = 4 * n_r
    first = np.empty(n_r, dtype=np.int64)
    last = np.empty(n_r, dtype=np.int64)
    top = np.empty(n_r, dtype=np.int64)
    total = np.zeros(n_r)                       # bulk material of each ring, m^3
    cum = np.zeros((n_z + 1, n_r))
    H = np.empty(n_r)
    A = np.empty(n_r)
    for i in range(n_r):
        first[i], last[i] = open_range(volume, i)
        top[i] = first[i] - 1
        if first[i] < 0:
            H[i], A[i] = np.inf, 0.0
            continue
        for j in range(first[i], last[i] + 1):
            v = volume[j, i]
            total[i] += phi[j, i] * v / packing
            cum[j + 1, i] = cum[j, i] + v
            if v > 0.0 and phi[j, i] > 0.0:
                top[i] = j
        H[i], A[i] = _stack_height(total[i], volume, z_faces, dz, cum, first[i], last[i], i)
    taken = np.empty(m.shape[0])
    drop = tan_repose * dr
    moved = 0.0
    sweeps = 0
    excess = 0.0
    for s in range(max_sweeps):
        sweeps += 1
        changed = False
        for n in range(n_r - 1):
            i = n if s % 2 == 0 else n_r - 2 - n          # alternate the sweep direction
            a, b = H[i], H[i + 1]
            if not (np.isfinite(a) and np.isfinite(b)):
                continue
            if b - a > drop:
                donor, receiver, d = i + 1, i, b - a - drop
            elif a - b > drop:
                donor, receiver, d = i, i + 1, a - b - drop
            else:
                continue
            if d <= tolerance * dz:
                continue
            if A[donor] <= 0.0 or A[receiver] <= 0.0:
                continue
            x = packing * d / (1.0 / A[donor] + 1.0 / A[receiver])   # m^3 of solids
            g = _transfer(phi, m, volume, z_faces, movable, packing, donor, receiver, x,
                          H[donor], first, top, taken)
            if g > 0.0:
                moved += g
                changed = True
                total[donor] -= g / packing
                total[receiver] += g / packing
                H[donor], A[donor] = _stack_height(total[donor], volume, z_faces, dz, cum,
                                                   first[donor], last[donor], donor)
                H[receiver], A[receiver] = _stack_height(total[receiver], volume, z_faces, dz,
                                                         cum, first[receiver], last[receiver],
                                                         receiver)
        if not changed:
            break
    for i in range(n_r - 1):                     # largest slope excess left (stagnant donors,
        if np.isfinite(H[i]) and np.isfinite(H[i + 1]):   # full receivers, sweeps cut short)
            excess = max(excess, (abs(H[i + 1] - H[i]) - drop) / dz)
    return moved, sweeps, excess
