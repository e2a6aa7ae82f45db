"""Sub-cell samples of the stagnant-zone critical time: the flowing fraction of a cell against
the exact volume fraction, cut cone cells, and the onset time."""

import numpy as np

from continuum.flowing_fraction import sample_critical_time
from continuum.geometry import FillSurface, Hopper
from continuum.grid import build_grid


class Field:
    """T_c = (r + c z) / v: the boundary r_b = v t - c z moves outwards at v, slope -c."""

    def __init__(self, hopper, v=1.0, c=0.3):
        self.hopper, self.v, self.c = hopper, v, c

    def critical_time(self, r, z):
        return (np.asarray(r) + self.c * np.asarray(z)) / self.v


def exact_fraction(grid, field, t, n=4000):
    """Volume fraction of r < v t - c z in each open cell, by fine midpoint quadrature."""
    out = np.zeros(grid.shape)
    for j in range(grid.n_z):
        z = grid.z_faces[j] + (np.arange(n) + 0.5) / n * grid.dz
        wall = field.hopper.wall_radius(z)
        rb = field.v * t - field.c * z
        for i in range(grid.n_r):
            lo, hi = grid.r_faces[i], np.minimum(grid.r_faces[i + 1], wall)
            top = np.clip(rb, lo, hi)
            vol = np.sum(np.clip(hi**2 - lo**2, 0, None))
            if vol > 0:
                out[j, i] = np.sum(np.clip(top**2 - lo**2, 0, None)) / vol
    return out


def test_fraction_matches_the_volume_fraction_in_a_cone():
    hopper = Hopper(0.4, 0.3, 0.3, 0.05, 0.05)          # cut cells along the cone wall
    grid = build_grid(hopper, FillSurface(0.6, 0.0, 0.4), 8, 12)
    field = Field(hopper)
    ct = sample_critical_time(field, grid)
    open_cell = grid.volume > 0
    assert np.all(ct.cumulative[open_cell][:, -1] == 1.0)
    assert np.all(ct.cumulative[~open_cell] == 0.0) and np.all(np.isinf(ct.onset[~open_cell]))
    for t in (0.1, 0.2, 0.3):
        f = ct.fraction(t)
        exact = exact_fraction(grid, field, t)
        # midpoint rule in r^2 with 8 samples per sub-row: within 1/16 per sub-row
        assert np.abs(f - exact)[open_cell].max() <= 1.0 / 16 + 1e-12
        assert np.abs(f - exact)[open_cell].mean() < 0.01
        assert np.all((f > 0) == (ct.onset <= t))
    # monotone in time
    assert np.all(ct.fraction(0.25) >= ct.fraction(0.2))
