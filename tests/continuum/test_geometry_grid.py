"""Geometry and grid: volumes against closed forms (hand-computed), face areas against their
definitions, and the paper's meshes against the exact hopper and fill volumes (issue: within 0.5%)."""

import numpy as np
import pytest

from continuum.hopper.geometry import (
    FillSurface,
    Hopper,
    exact_fill_volume,
    fill_volume,
    remaining_volume,
    remaining_volumes,
)
from continuum.hopper.grid import build_grid, without_small_cells
from continuum.io.case import load_case
from tests.conftest import SCENES, scene_path


def cone_hopper():
    return Hopper(cylinder_radius=0.4, cylinder_height=0.75, cone_height=0.65,
                  outlet_radius=0.0375, cone_bottom_radius=0.0375)


def test_hopper_volume_closed_forms():
    flat = Hopper(0.3, 1.0, 0.0, 0.03, 0.3)
    assert flat.volume() == pytest.approx(np.pi * 0.09 * 1.0, rel=1e-14)
    h = cone_hopper()
    frustum = np.pi * 0.65 / 3 * (0.4**2 + 0.4 * 0.0375 + 0.0375**2)
    assert h.volume() == pytest.approx(np.pi * 0.16 * 0.75 + frustum, rel=1e-14)


@pytest.mark.parametrize("heap", [0.0, np.radians(32.0)])
def test_fill_volume_quadrature_matches_closed_form(heap):
    h = cone_hopper()
    s = FillSurface(h.top, heap, h.cylinder_radius)
    assert fill_volume(h, s) == pytest.approx(exact_fill_volume(h, s), rel=1e-12)


def test_crater_volume_flat_cylinder_is_paper_eq4():
    """Eq 4: once the crater spans the radius, vacated = pi R^2 h + pi/3 R^3 tan(phi), with h the
    drop of the surface at the wall."""
    R, H, phi = 0.325, 0.94, np.radians(34.0)
    h = Hopper(R, H, 0.0, 0.0325, R)
    s = FillSurface(H, 0.0, R)
    total = np.pi * R**2 * H
    for drop in (0.05, 0.3, 0.6):
        apex = H - drop - R * np.tan(phi)
        vacated = total - remaining_volume(h, s, apex, phi)
        assert vacated == pytest.approx(np.pi * R**2 * drop + np.pi / 3 * R**3 * np.tan(phi), rel=1e-12)


def test_crater_volume_in_cone_is_paper_eq5():
    """Eq 5: crater rim at radius r_c inside the conical section (h measured down to the rim)."""
    h = cone_hopper()
    phi = np.radians(32.0)
    s = FillSurface(h.top, 0.0, h.cylinder_radius)
    R, Hcyl, Hcon = h.cylinder_radius, h.cylinder_height, h.cone_height
    tan_a = (R - h.outlet_radius) / Hcon
    total = fill_volume(h, s)
    for depth in (0.80, 1.0, 1.2):            # h: depth of the rim below the top, > H_cyl
        rim_z = h.top - depth
        r_c = R - (depth - Hcyl) * tan_a
        apex = rim_z - r_c * np.tan(phi)
        vacated = total - remaining_volume(h, s, apex, phi)
        eq5 = (np.pi * R**2 * Hcyl + np.pi * (depth - Hcyl) / 3 * (R**2 + R * r_c + r_c**2)
               + np.pi / 3 * r_c**3 * np.tan(phi))
        assert vacated == pytest.approx(eq5, rel=1e-12)


def test_crater_volume_in_heap_hand_computed():
    """Crater inside a heap (rim of the crater within the heap): the removed solid is bounded by
    two cones of slope tan(phi); hand integration gives pi A^3 / (12 tan^2 phi) with
    A = H + R tan(phi) - z_a."""
    R, H, phi = 0.4, 1.4, np.radians(32.0)
    t = np.tan(phi)
    h = Hopper(R, 0.75, 0.65, 0.0375, 0.0375)
    s = FillSurface(H, phi, R)
    total = fill_volume(h, s)
    for A in (0.1, 0.3, 0.45):                 # r_x = A / (2 tan phi) < R
        apex = H + R * t - A
        vacated = total - remaining_volume(h, s, apex, phi)
        assert vacated == pytest.approx(np.pi * A**3 / (12 * t**2), rel=1e-12)


@pytest.mark.parametrize("heap", [0.0, np.radians(32.0)])
def test_remaining_volumes_table_matches_one_at_a_time(heap):
    """The numba table of the stagnant-zone model against `remaining_volume` apex by apex (the
    same quadrature, sequential instead of pairwise sums: round-off), from above the heap to a
    crater below the outlet plane that has emptied everything it can."""
    h = cone_hopper()
    phi = np.radians(32.0)
    s = FillSurface(h.top, heap, h.cylinder_radius)
    apex = np.linspace(s.apex_height + 0.1, -h.cylinder_radius * np.tan(phi) - 0.1, 37)
    one = np.array([remaining_volume(h, s, a, phi, 4000) for a in apex])
    table = remaining_volumes(h, s, apex, phi, 4000)
    assert np.all(np.diff(table) <= 1e-15)           # less is left as the apex drops
    np.testing.assert_allclose(table, one, rtol=0, atol=1e-12 * fill_volume(h, s))
    assert table[0] == pytest.approx(fill_volume(h, s, 4000), rel=1e-12)   # no crater yet


@pytest.mark.parametrize("name", SCENES)
def test_paper_meshes_hold_exact_volumes(name):
    case = load_case(scene_path(name))
    n_r, n_z = case.mesh_shape
    flat_to_top = FillSurface(case.hopper.top, 0.0, case.hopper.cylinder_radius)
    hopper_volume = build_grid(case.hopper, flat_to_top, n_r, n_z).volume.sum()
    assert hopper_volume == pytest.approx(case.hopper.volume(), rel=5e-3)
    assert hopper_volume == pytest.approx(case.hopper.volume(), rel=1e-12)  # what we achieve
    grid = build_grid(case.hopper, case.surface, n_r, n_z)
    fill = (grid.volume * grid.fill).sum()
    assert fill == pytest.approx(exact_fill_volume(case.hopper, case.surface), rel=1e-12)


def test_face_areas_match_their_definitions():
    h = cone_hopper()
    s = FillSurface(h.top, 0.0, h.cylinder_radius)
    g = build_grid(h, s, 18, 70)
    # Full cylinder rows: radial faces 2 pi r dz, axial faces pi (r_i+1^2 - r_i^2).
    j = g.n_z - 1
    assert np.allclose(g.area_r[j], 2 * np.pi * g.r_faces * g.dz * (g.r_faces < h.cylinder_radius))
    assert np.allclose(g.area_z[-1], np.pi * (g.r_faces[1:] ** 2 - g.r_faces[:-1] ** 2))
    assert g.area_r[:, 0].max() == 0.0                       # the axis carries no flux
    assert g.outlet_area.sum() == pytest.approx(np.pi * h.outlet_radius**2, rel=1e-14)
    # divergence theorem on each cell for a uniform vertical field u_z = 1: net flux = 0 for full
    # cells; for cut cells the wall takes up the difference, so check full cells only.
    full = np.isclose(g.volume, np.pi * (g.r_faces[1:] ** 2 - g.r_faces[:-1] ** 2)[None, :] * g.dz)
    net = g.area_z[1:] - g.area_z[:-1]
    full[0] = False                                          # bottom row: the floor is wall
    assert full.sum() > 100
    assert np.abs(net[full]).max() < 1e-12


def test_without_small_cells_closes_only_slivers_and_keeps_the_outlet():
    """Scene 6.3's cone on its paper mesh: the cells closed are exactly the open cut cells below
    1% of a full ring cell (none over the outlet), their faces become wall, nothing else
    changes, no open cell is left without an open face, and the volume lost is theirs."""
    h = cone_hopper()
    s = FillSurface(h.top, np.radians(32.0), h.cylinder_radius)
    grid = build_grid(h, s, 18, 70)
    small, closed = without_small_cells(grid, 0.01)
    full = np.pi * (grid.r_faces[1:] ** 2 - grid.r_faces[:-1] ** 2) * grid.dz
    sliver = (grid.volume > 0) & (grid.volume < 0.01 * full[None, :])
    sliver[0] &= grid.outlet_area <= 0.0
    assert sliver.any() and np.array_equal(closed, sliver)
    assert np.all(small.volume[closed] == 0.0) and np.all(small.fill[closed] == 0.0)
    assert np.array_equal(small.volume[~closed], grid.volume[~closed])
    assert np.array_equal(small.outlet_area, grid.outlet_area)
    j, i = np.nonzero(closed)
    for faces in (small.area_r[j, i], small.area_r[j, i + 1], small.area_z[j, i],
                  small.area_z[j + 1, i]):
        assert np.all(faces == 0.0)
    changed_r = small.area_r != grid.area_r
    changed_z = small.area_z != grid.area_z
    assert changed_r.sum() + changed_z.sum() <= 4 * closed.sum()
    open_faces = small.area_r[:, :-1] + small.area_r[:, 1:] + small.area_z[:-1] + small.area_z[1:]
    assert np.all(open_faces[small.volume > 0] > 0)
    lost = grid.volume.sum() - small.volume.sum()
    assert lost == pytest.approx(grid.volume[closed].sum(), rel=1e-12)
    assert lost < 1e-4 * grid.volume.sum()
