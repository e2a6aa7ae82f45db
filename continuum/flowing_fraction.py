"""Flowing fraction of a cell: the share f of its open volume where t >= T_c(r, z).

The stagnant-zone model (`continuum.stagnant`) gives a critical time T_c at every point; the
pseudo-viscosity (`continuum.viscosity`) needs it per cell. Sampling T_c at the cell centroid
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

A cell with open volume but no open sample (a sliver of the cone wall thinner than dz / n)
takes its centroid T_c with weight 1; closed cells have f = 0 and onset = inf.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit

SUBSAMPLES = 8       # per direction: 64 samples per cell


@dataclass(frozen=True)
class SubcellCriticalTime:
    """Sorted sub-cell samples of T_c. times, cumulative: (n_z, n_r, n_s); onset: (n_z, n_r).
    times in s (inf: never flows, or padding of closed cells), cumulative volume fractions."""

    times: np.ndarray
    cumulative: np.ndarray
    onset: np.ndarray

    @property
    def shape(self):
        return self.onset.shape

    def fraction(self, t):
        """Flowing fraction f (n_z, n_r) at time t, s."""
        out = np.zeros(self.onset.shape)
        fraction_kernel(self.times, self.cumulative, float(t), out)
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
    return SubcellCriticalTime(times, cum, np.ascontiguousarray(times[..., 0]))


@njit(cache=True)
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
