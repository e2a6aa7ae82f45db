"""Axisymmetric r-z finite-volume grid for cylinder-plus-cone hoppers, with cut cells.

A uniform Cartesian grid in (r, z) covers 0 <= r <= R_cyl and 0 <= z <= z_top (the top of the
wall, or the heap apex). The hopper wall cuts through it; rather than stair-stepping the cone,
every cell carries the exact volume of its part inside the hopper and every face its open area:

    volume[j, i]   = integral over the open part of cell (i, j) of 2 pi r dr dz          (m^3)
    area_r[j, i]   = 2 pi r_i * (length of [z_j, z_j+1] inside the wall at r = r_i)     (m^2)
                     for the radial faces i = 0..n_r (i = 0 is the axis: zero area)
    area_z[j, i]   = pi (clip(R(z_j), r_i, r_i+1)^2 - r_i^2)                             (m^2)
                     for the axial faces j = 0..n_z; the bottom row z = 0 is wall except the
                     outlet, whose open area per ring is `outlet_area[i]`
    fill[j, i]     = fraction of the open volume below the initial fill surface         (-)

Volumes, centroids and fill fractions are exact to round-off (`ring_integrals`: the quadrature
splits each row at the kinks of the wall and fill profiles and where they cross a ring face, so a
flat fill's rim inside a row is no error). A finite-volume update is then
dt / volume * sum(flux density * area), and never mentions r. Indexing is [j, i] = [z, r]
throughout, so arrays print with z down the rows.
"""

from dataclasses import dataclass, replace

import numpy as np

from continuum.hopper.geometry import fill_profile, partition_nodes, wall_profile


@dataclass
class AxiGrid:
    r_faces: np.ndarray      # (n_r + 1,) m
    z_faces: np.ndarray      # (n_z + 1,) m
    volume: np.ndarray       # (n_z, n_r) m^3, open volume of each cell
    area_r: np.ndarray       # (n_z, n_r + 1) m^2, open area of radial faces
    area_z: np.ndarray       # (n_z + 1, n_r) m^2, open area of axial faces (row 0: closed wall)
    outlet_area: np.ndarray  # (n_r,) m^2, open area of the outlet in the bottom face of each ring
    fill: np.ndarray         # (n_z, n_r) fraction of the open volume initially filled
    r_centroid: np.ndarray   # (n_z, n_r) m, volume centroid of the open part (r)
    z_centroid: np.ndarray   # (n_z, n_r) m, volume centroid of the open part (z)

    @property
    def shape(self):
        return self.volume.shape

    @property
    def n_r(self):
        return self.volume.shape[1]

    @property
    def n_z(self):
        return self.volume.shape[0]

    @property
    def dr(self):
        return self.r_faces[1] - self.r_faces[0]

    @property
    def dz(self):
        return self.z_faces[1] - self.z_faces[0]

    @property
    def r_centers(self):
        return 0.5 * (self.r_faces[1:] + self.r_faces[:-1])

    @property
    def z_centers(self):
        return 0.5 * (self.z_faces[1:] + self.z_faces[:-1])

    @property
    def is_open(self):
        """Cells with any open volume (inside the hopper)."""
        return self.volume > 0.0


def ring_integrals(r_faces, z_faces, profile):
    """Per-cell volume (m^3), r-moment and z-moment (m^4) of {r < profile(z)}, exact to round-off.
    `profile` is a `geometry.LinearPieces` over [z_faces[0], z_faces[-1]]. The radial integral is
    exact for each ring; in z, the rows are split at the profile's kinks and wherever it crosses a
    ring face, so the clipped ring area pi (clip(r_b, r_i, r_i+1)^2 - r_i^2) is a quadratic, its
    moments cubics, on every piece, and 2-point Gauss integrates each piece exactly. Vectorised
    over all pieces and rings."""
    n_z = len(z_faces) - 1
    breaks = np.concatenate([profile.edges, profile.level_crossings(r_faces)])
    edges = np.union1d(z_faces, breaks[(breaks > z_faces[0]) & (breaks < z_faces[-1])])
    z, w = partition_nodes(edges)
    row = np.clip(np.searchsorted(z_faces, z, side="right") - 1, 0, n_z - 1)
    r_lo, r_hi = r_faces[:-1][None, :], r_faces[1:][None, :]
    rc = np.clip(profile(z)[:, None], r_lo, r_hi)
    area = w[:, None] * np.pi * (rc**2 - r_lo**2)                       # 2 pi int r dr
    first = w[:, None] * 2.0 * np.pi * (rc**3 - r_lo**3) / 3.0          # 2 pi int r^2 dr
    starts = np.searchsorted(row, np.arange(n_z))                       # nodes are sorted in z
    volume = np.add.reduceat(area, starts, axis=0)
    moment_r = np.add.reduceat(first, starts, axis=0)
    moment_z = np.add.reduceat(z[:, None] * area, starts, axis=0)
    return volume, moment_r, moment_z


def build_grid(hopper, surface, n_r, n_z):
    """Grid of n_r x n_z cells over the hopper (to the heap apex when the fill is heaped)."""
    z_top = max(hopper.top, surface.apex_height)
    r_faces = np.linspace(0.0, hopper.cylinder_radius, n_r + 1)
    z_faces = np.linspace(0.0, z_top, n_z + 1)

    wall = hopper.wall_radius
    volume, moment_r, moment_z = ring_integrals(r_faces, z_faces, wall_profile(hopper, z_top))
    filled, _, _ = ring_integrals(r_faces, z_faces, fill_profile(hopper, surface, z_top))

    # Radial faces: open where the wall at that height lies outside r_i.
    z_open_from = hopper.height_of_wall_radius(r_faces)                 # (n_r + 1,)
    lo = np.maximum(z_faces[:-1, None], z_open_from[None, :])
    open_length = np.clip(z_faces[1:, None] - lo, 0.0, None)
    area_r = 2.0 * np.pi * r_faces[None, :] * open_length

    # Axial faces: the open annulus at each face height; the bottom is the outlet only.
    rc = np.clip(wall(z_faces)[:, None], r_faces[None, :-1], r_faces[None, 1:])
    area_z = np.pi * (rc**2 - r_faces[None, :-1] ** 2)
    rc_out = np.clip(hopper.outlet_radius, r_faces[:-1], r_faces[1:])
    outlet_area = np.pi * (rc_out**2 - r_faces[:-1] ** 2)
    area_z[0] = 0.0

    with np.errstate(invalid="ignore", divide="ignore"):
        fill = np.where(volume > 0.0, filled / volume, 0.0)
        r_centroid = np.where(volume > 0.0, moment_r / volume, 0.0)
        z_centroid = np.where(volume > 0.0, moment_z / volume, 0.0)
    return AxiGrid(r_faces, z_faces, volume, area_r, area_z, outlet_area,
                   np.clip(fill, 0.0, 1.0), r_centroid, z_centroid)


def without_small_cells(grid, min_fraction):
    """Copy of `grid` with the cut cells whose open volume is below `min_fraction` of a full cell
    of their ring closed: volume, fill and the open areas of their faces set to zero (a face
    they share with an open cell becomes wall). Cells over the outlet are kept. Repeated until no
    open cell is left without an open face. Returns (grid, closed mask (n_z, n_r)).

    Why (used by the momentum closure, `momentum.closure.build_momentum_grid`): a sliver of a
    cell where the cone wall clips a corner holds a hundredth of a cell's material or less, but
    the transport's Courant bound (outflow dt / V <= cfl) is set by its tiny V. In scene 6.3
    four such cells (0.2% and less of a full cell) set the step of almost every step of the
    discharge: mean bound 0.019 s with them, 0.029 s without."""
    full = np.pi * (grid.r_faces[1:] ** 2 - grid.r_faces[:-1] ** 2) * grid.dz      # (n_r,)
    volume, area_r, area_z = grid.volume.copy(), grid.area_r.copy(), grid.area_z.copy()
    fill = grid.fill.copy()
    over_outlet = np.zeros(grid.shape, dtype=bool)
    over_outlet[0] = grid.outlet_area > 0.0
    closed = (volume > 0.0) & (volume < min_fraction * full[None, :]) & ~over_outlet
    while True:
        volume[closed] = 0.0
        fill[closed] = 0.0
        j, i = np.nonzero(closed)
        area_r[j, i] = area_r[j, i + 1] = 0.0
        area_z[j, i] = area_z[j + 1, i] = 0.0
        faces = (area_r[:, :-1] + area_r[:, 1:] + area_z[:-1] + area_z[1:]
                 + np.where(over_outlet, 1.0, 0.0))
        stranded = (volume > 0.0) & (faces <= 0.0)
        if not stranded.any():
            break
        closed = closed | stranded
    return replace(grid, volume=volume, area_r=area_r, area_z=area_z, fill=fill), closed
