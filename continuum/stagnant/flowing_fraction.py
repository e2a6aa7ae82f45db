"""Flowing fraction of a cell: the share f of its open volume where t >= T_c(r, z).

The stagnant-zone model (`continuum.stagnant.model`) gives a critical time T_c at every point; the
pseudo-viscosity (`continuum.momentum.viscosity`) needs it per cell. Sampling T_c at the cell centroid
makes the whole cell switch from mu_max to the flowing law when the model's boundary passes the
centroid, so the discrete channel boundary jumps by whole cells: on scene 6.1's paper mesh
(dr = 0.023 m) the flowing mask's width at 0.47 m was up to 9.0% off the model's (half a cell
of a 0.26 m width right after the channel reaches the surface). Here each cell carries n x n
sub-cell samples of T_c instead, and

    f(t) = sum_k w_k [T_c(r_k, z_k) <= t],      sum_k w_k = 1,

with w_k the open volume each sample stands for. Positions: n sub-rows at the midpoints
z_l = z_j + (l + 1/2) dz / n; in each, the open radial range [r_i, b_l], b_l = min(r_i+1,
R(z_l)) (R the hopper wall, so cut cone cells sample only their open part), split into n rings of
equal volume, sampled at their midpoints in r^2, r_k = sqrt(r_i^2 + (k + 1/2)(b_l^2 - r_i^2)/n);
weight of a sub-row pi (b_l^2 - r_i^2) dz / n, shared equally by its n samples. f is a
midpoint-rule estimate of the volume fraction of {t >= T_c}: for a boundary crossing the cell
it is within 1/(2n) of the exact fraction in each sub-row (n = 8: 1/16).

The samples of each cell are stored sorted by T_c with their cumulative weights, so f(t) is one
binary search per cell (`fraction_kernel`), and the onset time of a cell (f > 0 from then on,
T_c non-decreasing along the model's flow) is its first sample, `onset`.

Quarters (`quarter_fraction`): the momentum solver's shear stresses live at the cell corners,
and a corner couples the half cells beside it. A cell the boundary crosses gives each of its
four corners the flowing share of its own quarter nearest to it (lower/upper half of the
sub-rows, inner/outer half of the equal-volume sample rings; of the material, as above), so the
discrete boundary sits where the samples put it inside the cell instead of at a corner the
whole cell's fraction decides (`viscosity.quarter_viscosity`, `momentum_kernels.
corner_viscosity_quarters`).

A cell with open volume but no open sample (a sliver of the cone wall thinner than dz / n)
takes its centroid T_c with weight 1; closed cells have f = 0 and onset = inf.

Partly filled cells (`fraction(t, fill)`): the granular viscosity is the viscosity of the
material in the cell (eq 2b blends it with air by phi), so f has to be the flowing share of the
*material*, not of the cell. At the stagnant zone's top surface (the repose-angle crater) a
cell is part material, part air, and the air part is where the model's crater has already
passed (T_c <= t); counting it made the material under the crater slide as a whole. Choice:
the material (volume share `fill` = phi / phi_fill of the open volume) lies at the bottom of
the cell, as it settles under gravity (one horizontal interface per cell, as a VOF fraction
without reconstruction), so f is the flowing share of the lowest `fill` of the open volume,
sub-row by sub-row from the bottom (the sub-row the interface cuts counts in proportion, with
its own flowing share). Full cells (fill >= 1) and the channel (every sample reached) are
unchanged. Measured on scene 6.1 (paper mesh, 1e-3 s cap): the width of the flowing region the
viscosity sees at 0.47 m goes from 2.5% to 0.8% of the model's for t <= 160 s, and the
velocity-defined width's late error (when the crater comes down to 0.47 m) from 18% to 8%.
"""

from dataclasses import dataclass

import numpy as np

from common.jit import njit

SUBSAMPLES = 8       # per direction: 64 samples per cell


@dataclass(frozen=True)
class SubcellCriticalTime:
    """Sorted sub-cell samples of T_c. times, cumulative: (n_z, n_r, n_s); onset: (n_z, n_r).
    times in s (inf: never flows, or padding of closed cells), cumulative volume fractions."""

    times: np.ndarray
    cumulative: np.ndarray
    onset: np.ndarray
    row_times: np.ndarray = None   # (n_z, n_r, n, n): T_c by sub-row (bottom up) and ring, s
    row_weight: np.ndarray = None  # (n_z, n_r, n): open-volume share of each sub-row

    @property
    def shape(self):
        return self.onset.shape

    def quarter_fraction(self, t, fill, cell_fraction):
        """(n_z, n_r, 2, 2): the flowing share of the material in each quarter of every cell at
        time t, s (lower/upper, inner/outer; module docstring "Quarters"); `fill` as in
        `fraction`, `cell_fraction` the cells' own f (`fraction(t, fill)`)."""
        if self.row_times is None:
            raise ValueError("quarter_fraction needs the samples by sub-row (row_times, "
                             "row_weight), as sample_critical_time builds them")
        out = np.empty(self.onset.shape + (2, 2))
        quarter_fraction_kernel(self.row_times, self.row_weight, float(t),
                                np.ascontiguousarray(fill, dtype=float),
                                np.ascontiguousarray(cell_fraction, dtype=float), out)
        return out

    def fraction(self, t, fill=None):
        """Flowing fraction f (n_z, n_r) at time t, s: of the open volume, or with `fill`
        ((n_z, n_r), the material's share of each cell's open volume) of the material, which
        lies at the bottom of the cell (module docstring)."""
        out = np.zeros(self.onset.shape)
        fraction_kernel(self.times, self.cumulative, float(t), out)
        if fill is not None:
            if self.row_times is None:
                raise ValueError("fraction(t, fill) needs the samples by sub-row (row_times, "
                                 "row_weight), as sample_critical_time builds them")
            material_fraction_kernel(self.row_times, self.row_weight, float(t),
                                     np.ascontiguousarray(fill, dtype=float), out)
        return out


def sample_critical_time(model, grid, n=SUBSAMPLES):
    """SubcellCriticalTime of the stagnant-zone `model` (its `critical_time(r, z)` and
    `hopper.wall_radius(z)`) on `grid`, n x n samples per cell (module docstring)."""
    n_z, n_r = grid.shape
    rf, zf = grid.r_faces, grid.z_faces
    s = (np.arange(n) + 0.5) / n
    z_sub = zf[:-1, None] + s[None, :] * grid.dz                     # (n_z, n)
    wall = np.asarray(model.hopper.wall_radius(z_sub.ravel()), float).reshape(n_z, n)
    lo = rf[:-1][None, :, None]                                       # (1, n_r, 1)
    b = np.clip(np.minimum(rf[1:][None, :, None], wall[:, None, :]), lo, None)   # (n_z, n_r, n)
    span = b * b - lo * lo                                            # open r^2 range per sub-row
    r = np.sqrt(lo[..., None] ** 2 + s[None, None, None, :] * span[..., None])   # (n_z,n_r,n,n)
    z = np.broadcast_to(z_sub[:, None, :, None], r.shape)
    w = np.broadcast_to(span[..., None] / n, r.shape)
    tc = np.asarray(model.critical_time(r.ravel(), np.ascontiguousarray(z).ravel()),
                    float).reshape(n_z, n_r, n * n)
    w = w.reshape(n_z, n_r, n * n)
    total = w.sum(axis=2)
    open_cell = grid.volume > 0.0
    sliver = open_cell & (total <= 0.0)
    if sliver.any():
        centroid = np.asarray(model.critical_time(grid.r_centroid[sliver],
                                                  grid.z_centroid[sliver]), float)
        tc[sliver] = np.inf
        tc[sliver, 0] = centroid
        w = w.copy()
        w[sliver] = 0.0
        w[sliver, 0] = 1.0
        total = w.sum(axis=2)
    w = np.where(open_cell[..., None], w / np.where(total > 0.0, total, 1.0)[..., None], 0.0)
    tc = np.where(open_cell[..., None] & (w > 0.0), tc, np.inf)
    order = np.argsort(tc, axis=2, kind="stable")
    times = np.ascontiguousarray(np.take_along_axis(tc, order, axis=2))
    cum = np.ascontiguousarray(np.cumsum(np.take_along_axis(w, order, axis=2), axis=2))
    # exactly 1 once every sample is reached (x / x = 1 in floating point)
    cum = np.where(open_cell[..., None], cum / np.where(open_cell, cum[..., -1], 1.0)[..., None],
                   0.0)
    # by sub-row for partly filled cells; slivers (centroid sample only) keep the whole-cell f
    rows = np.where(open_cell & ~sliver, span.sum(axis=2), 1.0)
    row_weight = np.where((open_cell & ~sliver)[..., None], span / rows[..., None], 0.0)
    return SubcellCriticalTime(times, cum, np.ascontiguousarray(times[..., 0]),
                               np.ascontiguousarray(tc.reshape(n_z, n_r, n, n)),
                               np.ascontiguousarray(row_weight))


@njit
def fraction_kernel(times, cumulative, t, out):
    """out[j, i] = cumulative weight of the sorted samples with T_c <= t (binary search)."""
    n_z, n_r, n_s = times.shape
    for j in range(n_z):
        for i in range(n_r):
            lo, hi = 0, n_s                  # count of samples with T_c <= t, in [lo, hi]
            while lo < hi:
                mid = (lo + hi) // 2
                if times[j, i, mid] <= t:
                    lo = mid + 1
                else:
                    hi = mid
            out[j, i] = cumulative[j, i, lo - 1] if lo > 0 else 0.0


@njit
def material_fraction_kernel(row_times, row_weight, t, fill, out):
    """Where 0 < fill < 1 in a cell with sub-rows: out = the flowing share of the lowest `fill`
    of its open volume (module docstring); other cells keep out."""
    n_z, n_r, n, m = row_times.shape
    for j in range(n_z):
        for i in range(n_r):
            c = fill[j, i]
            if c >= 1.0 or c <= 0.0 or row_weight[j, i].sum() <= 0.0:
                continue
            left, flowing, taken = c, 0.0, 0.0
            for l in range(n):
                w = row_weight[j, i, l]
                if w <= 0.0:
                    continue
                take = min(w, left)
                reached = 0
                for q in range(m):
                    if row_times[j, i, l, q] <= t:
                        reached += 1
                flowing += take * reached / m
                taken += take
                left -= take
                if left <= 0.0:
                    break
            out[j, i] = flowing / taken


@njit
def quarter_fraction_kernel(row_times, row_weight, t, fill, cell_fraction, out):
    """out[j, i, a, b]: the flowing share of the material in the lower (a = 0) or upper (a = 1)
    half of cell (j, i)'s sub-rows and the inner (b = 0) or outer (b = 1) half of its
    equal-volume sample rings, the material lying at the bottom of the cell (the lowest `fill`
    of its open volume, as `material_fraction_kernel`). Cells that are not partly flowing
    (cell_fraction 0 or 1), cells without sub-rows, and quarters that hold no material take the
    cell's fraction."""
    n_z, n_r, n, m = row_times.shape
    h, hm = n // 2, m // 2
    for j in range(n_z):
        for i in range(n_r):
            f_cell = cell_fraction[j, i]
            for a in range(2):
                for b in range(2):
                    out[j, i, a, b] = f_cell
            if f_cell <= 0.0 or f_cell >= 1.0 or row_weight[j, i].sum() <= 0.0:
                continue
            c = min(max(fill[j, i], 0.0), 1.0)
            below = 0.0                        # open volume share of the sub-rows below
            for a in range(2):
                inner, outer, taken = 0.0, 0.0, 0.0
                for l in range(a * h, h if a == 0 else n):
                    w = row_weight[j, i, l]
                    take = min(w, max(c - below, 0.0))
                    below += w
                    if take <= 0.0:
                        continue
                    n_in = 0
                    n_out = 0
                    for q in range(m):
                        if row_times[j, i, l, q] <= t:
                            if q < hm:
                                n_in += 1
                            else:
                                n_out += 1
                    inner += take * n_in / hm
                    outer += take * n_out / (m - hm)
                    taken += take
                if taken > 0.0:
                    out[j, i, a, 0] = inner / taken
                    out[j, i, a, 1] = outer / taken
