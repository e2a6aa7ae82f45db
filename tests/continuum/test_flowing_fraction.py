"""Sub-cell samples of the stagnant-zone critical time: the flowing fraction of a cell against
the exact volume fraction, cut cone cells, and the onset time."""

import numpy as np

from continuum.hopper.geometry import FillSurface, Hopper
from continuum.hopper.grid import build_grid
from continuum.stagnant.flowing_fraction import sample_critical_time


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


class Crater:
    """T_c = (z_0 - z) / v: the model's surface comes down at v; above it (air) T_c <= t."""

    def __init__(self, hopper, z0=0.6, v=1.0):
        self.hopper, self.z0, self.v = hopper, z0, v

    def critical_time(self, r, z):
        return (self.z0 - np.asarray(z) + 0.0 * np.asarray(r)) / self.v


def exact_material_fraction(grid, field, t, fill, n=4000):
    """Flowing share of the lowest `fill` of each open cell's volume, by fine quadrature."""
    out = np.zeros(grid.shape)
    for j in range(grid.n_z):
        z = grid.z_faces[j] + (np.arange(n) + 0.5) / n * grid.dz
        wall = field.hopper.wall_radius(z)
        for i in range(grid.n_r):
            lo, hi = grid.r_faces[i], np.minimum(grid.r_faces[i + 1], wall)
            area = np.clip(hi**2 - lo**2, 0, None)
            if area.sum() <= 0:
                continue
            a = area / area.sum()
            below = np.cumsum(a) - a                     # open-volume share under each slice
            share = np.clip((fill[j, i] - below) / np.where(a > 0, a, 1.0), 0, 1)
            r = np.sqrt(lo**2 + (np.arange(64)[:, None] + 0.5) / 64 * area[None, :])
            reached = (field.critical_time(r, z[None, :]) <= t).mean(axis=0)
            out[j, i] = np.sum(share * area * reached) / np.sum(share * area)
    return out


def test_material_under_the_crater_does_not_count_as_flowing():
    """A partly filled cell whose material lies below the model's (horizontal) surface has
    f = 0 though its air part has passed T_c; with its material reaching above the surface f
    is the share above; full cells keep the whole-cell fraction."""
    hopper = Hopper(0.4, 0.6, 0.0, 0.05, 0.05)
    grid = build_grid(hopper, FillSurface(0.6, 0.0, 0.4), 2, 6)       # dz = 0.1 m
    ct = sample_critical_time(Crater(hopper), grid)
    t = 0.25                                   # model surface at z = 0.35, in row 3 (0.3-0.4)
    whole = ct.fraction(t)
    assert np.allclose(whole[3], 0.5) and np.all(whole[4:] == 1.0) and np.all(whole[:3] == 0.0)
    assert np.array_equal(ct.fraction(t, np.ones(grid.shape)), whole)
    for c, expected in ((0.25, 0.0), (0.5, 0.0), (0.75, 1.0 / 3.0), (1.0, 0.5)):
        fill = np.ones(grid.shape)
        fill[3] = c
        f = ct.fraction(t, fill)
        assert np.allclose(f[3], expected, atol=1e-12)
        assert np.array_equal(np.delete(f, 3, axis=0), np.delete(whole, 3, axis=0))
    # empty cells above the material: the limit fill -> 0, the bottom sub-row's share
    fill = np.zeros(grid.shape)
    assert np.array_equal(ct.fraction(t, fill), whole)


def test_material_fraction_matches_quadrature_in_a_cone():
    """The slanted boundary of `Field` in cut cone cells, random fills: the flowing share of the
    lowest fill of the open volume, against fine quadrature. Error: the midpoint rule's 1/16
    per sub-row, plus the sub-row the material's top cuts, which counts with its own share
    (at most its weight, 1/8 of the open volume in a full cell, over fill). Measured: max
    0.023, mean 1e-3; the whole-cell fraction (fill ignored) is off by up to 0.15 here."""
    hopper = Hopper(0.4, 0.3, 0.3, 0.05, 0.05)
    grid = build_grid(hopper, FillSurface(0.6, 0.0, 0.4), 8, 12)
    field = Field(hopper)
    ct = sample_critical_time(field, grid)
    open_cell = grid.volume > 0
    # cells the sliver rule keeps at their centroid sample have no sub-rows
    rows = open_cell & (ct.row_weight.sum(axis=2) > 0)
    fill = np.random.default_rng(3).uniform(0.3, 1.0, grid.shape)
    bound = 1.0 / 16 + ct.row_weight.max(axis=2) / fill
    for t in (0.1, 0.2, 0.3):
        f = ct.fraction(t, fill)
        exact = exact_material_fraction(grid, field, t, fill)
        err = np.abs(f - exact)[rows]
        assert np.all(err <= bound[rows] + 1e-12)
        assert err.max() < 1.0 / 16 and err.mean() < 0.005
        assert np.all((f >= 0) & (f <= 1))


# --- quarters: what each corner of a partly flowing cell sees ---------------------------------

def test_quarter_fractions_of_a_vertical_boundary():
    """T_c = r / v: the boundary r_b = v t inside a ring. Each quarter gets the volume fraction
    of r < r_b in its half of the ring's volume (inner: lo < r < r_h, r_h^2 = (lo^2 + hi^2) / 2)
    to the midpoint rule of its 4 sample rings (within 1/8), lower and upper alike; the two
    halves average to the cell's own fraction exactly (equal volumes)."""
    hopper = Hopper(0.4, 0.6, 0.0, 0.05, 0.05)
    grid = build_grid(hopper, FillSurface(0.6, 0.0, 0.4), 8, 6)       # dr = 0.05 m
    ct = sample_critical_time(Field(hopper, v=1.0, c=0.0), grid)
    full = np.ones(grid.shape)
    for t in (0.105, 0.12, 0.13, 0.145):               # r_b inside ring 2 (0.10 - 0.15 m)
        f = ct.fraction(t, full)
        q = ct.quarter_fraction(t, full, f)
        lo, hi = grid.r_faces[2], grid.r_faces[3]
        r_h = np.sqrt(0.5 * (lo**2 + hi**2))
        inner = (np.clip(t, lo, r_h) ** 2 - lo**2) / (r_h**2 - lo**2)
        outer = (np.clip(t, r_h, hi) ** 2 - r_h**2) / (hi**2 - r_h**2)
        assert np.allclose(q[:, 2, :, 0], inner, atol=1 / 8) and np.allclose(q[:, 2, :, 1], outer, atol=1 / 8)
        assert np.allclose(0.5 * (q[:, 2, :, 0] + q[:, 2, :, 1]), f[:, 2, None], atol=1e-12)
        assert np.array_equal(q[:, 2, 0], q[:, 2, 1])                  # lower = upper
        # cells that are not partly flowing give all four quarters their own fraction
        others = np.delete(np.arange(grid.n_r), 2)
        assert np.array_equal(q[:, others], np.broadcast_to(f[:, others, None, None], q[:, others].shape))
    # the boundary in the outer half: the inner quarters flow whole
    q = ct.quarter_fraction(0.145, full, ct.fraction(0.145, full))
    assert np.all(q[:, 2, :, 0] == 1.0) and np.all(q[:, 2, :, 1] < 1.0)


def test_quarter_fractions_of_the_material_under_the_crater():
    """The crater surface at z = 0.35 m halfway up row 3 (0.3 - 0.4 m); the material fills the
    lowest `fill` of the row's cells. Full: lower quarters 0, upper 1 (cell 0.5). fill 0.75
    (material to 0.375 m): cell 1/3, lower quarters 0, upper 1 (their material, 0.35 - 0.375 m,
    is all above the surface). Where the material stays below the surface the cell is stagnant
    and so are its quarters; a quarter without material takes the cell's fraction."""
    hopper = Hopper(0.4, 0.6, 0.0, 0.05, 0.05)
    grid = build_grid(hopper, FillSurface(0.6, 0.0, 0.4), 2, 6)
    ct = sample_critical_time(Crater(hopper), grid)
    t = 0.25
    for c, cell, lower, upper in ((1.0, 0.5, 0.0, 1.0), (0.75, 1.0 / 3.0, 0.0, 1.0),
                                  (0.5, 0.0, 0.0, 0.0), (0.25, 0.0, 0.0, 0.0)):
        fill = np.ones(grid.shape)
        fill[3] = c
        f = ct.fraction(t, fill)
        q = ct.quarter_fraction(t, fill, f)
        assert np.allclose(f[3], cell, atol=1e-12)
        assert np.allclose(q[3, :, 0], lower, atol=1e-12) and np.allclose(q[3, :, 1], upper, atol=1e-12)
    # a partly flowing cell whose material is all in its lower half: the upper quarters, which
    # hold none, take the cell's fraction
    vertical = sample_critical_time(Field(hopper, v=1.0, c=0.0), grid)
    fill = np.full(grid.shape, 0.25)
    f = vertical.fraction(0.1, fill)                   # r_b = 0.1 m inside ring 0 (0 - 0.2 m)
    q = vertical.quarter_fraction(0.1, fill, f)
    assert 0.0 < f[0, 0] < 1.0
    assert np.allclose(q[:, 0, 1], f[:, 0, None], atol=1e-12)
    assert np.allclose(0.5 * (q[:, 0, 0, 0] + q[:, 0, 0, 1]), f[:, 0], atol=1e-12)
