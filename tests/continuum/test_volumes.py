"""Exact volumes (issue 17 item 4): cut-cell volumes, fill fractions and the fill's composition
against closed forms integrated by hand, with the rim of the fill inside a grid row; and the
scenes' own balance, discharged + retained = fill, to 1e-8.

The reference for one cell is the volume under a line r = a + b z in one ring over a height
range, from the antiderivative of pi ((a + b z)^2 - r_i^2): no quadrature. A region (hopper,
fill, compartment) is a list of such straight segments written out by hand for each geometry.
"""

import numpy as np
import pytest

from continuum.hopper.fill import initial_composition
from continuum.hopper.geometry import (
    FillSurface,
    Hopper,
    exact_fill_volume,
    fill_volume,
    remaining_volume,
    remaining_volumes,
)
from continuum.hopper.grid import build_grid
from continuum.io.case import load_case
from continuum.run import bulk_density, run_scene
from tests.conftest import scene_path


def ring_volume_below_line(a, b, z0, z1, r0, r1):
    """Volume of {z0 < z < z1, r0 < r < min(r1, a + b z)}, m^3, in closed form."""
    if z1 <= z0:
        return 0.0
    if b == 0.0:
        return np.pi * (np.clip(a, r0, r1) ** 2 - r0**2) * (z1 - z0)
    cuts = sorted({z0, z1} | {z for z in ((r0 - a) / b, (r1 - a) / b) if z0 < z < z1})
    total = 0.0
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        mid = a + b * 0.5 * (lo + hi)
        if mid >= r1:
            total += np.pi * (r1**2 - r0**2) * (hi - lo)
        elif mid > r0:   # (a + b z)^3 / (3 b) is an antiderivative of (a + b z)^2
            total += np.pi * (((a + b * hi) ** 3 - (a + b * lo) ** 3) / (3.0 * b) - r0**2 * (hi - lo))
    return total


def hand_cells(segments, r_faces, z_faces):
    """(n_z, n_r) volumes of the region r < a + b z on each segment (z_start, z_end, a, b)."""
    out = np.zeros((len(z_faces) - 1, len(r_faces) - 1))
    for j in range(out.shape[0]):
        for i in range(out.shape[1]):
            out[j, i] = sum(ring_volume_below_line(a, b, max(z_faces[j], zs), min(z_faces[j + 1], ze),
                                                   r_faces[i], r_faces[i + 1])
                            for zs, ze, a, b in segments)
    return out


def wall_segments(hopper, top):
    """The hopper below `top` as straight segments of its wall: cone, then cylinder."""
    R, Rb, Hc = hopper.cylinder_radius, hopper.cone_bottom_radius, hopper.cone_height
    cone = [(0.0, min(Hc, top), Rb, (R - Rb) / Hc)] if Hc > 0.0 else []
    return cone + [(Hc, top, R, 0.0)]


def heap_segment(surface):
    """The heap above the rim: r < R - (z - rim) / tan(theta), up to the apex."""
    t = np.tan(surface.heap_angle)
    return [(surface.rim_height, surface.apex_height, surface.radius + surface.rim_height / t, -1.0 / t)]


CYLINDER = Hopper(0.275, 0.77, 0.0, 0.0375, 0.275)              # scene 6.2's flat-bottomed hopper
CONE = Hopper(0.4, 0.75, 0.65, 0.0375, 0.0375)                   # scene 6.3's conical hopper


@pytest.mark.parametrize("n_r, n_z", [(7, 9), (14, 20), (28, 40)])
@pytest.mark.parametrize("hopper, rim, heap", [
    (CYLINDER, 0.51, 0.0), (CYLINDER, 0.3333, 0.0), (CYLINDER, 0.6, np.radians(32.0)),
    (CONE, 0.51, 0.0), (CONE, 0.2718, 0.0), (CONE, 1.0123, 0.0), (CONE, 0.8, np.radians(32.0))])
def test_cell_volumes_and_fill_against_hand_closed_forms(hopper, rim, heap, n_r, n_z):
    """Every cell's open volume (cylinder, cone frustum with cut cells) and filled volume (flat
    rim inside a row, in the cylinder or in the cone; heap cone), and their totals against the
    closed forms pi R^2 h, pi h/3 (R_b^2 + R_b R + R^2) and pi/3 R^3 tan(theta)."""
    surface = FillSurface(rim, heap, hopper.cylinder_radius)
    grid = build_grid(hopper, surface, n_r, n_z)
    z_top = grid.z_faces[-1]
    assert 1e-3 < (rim / grid.dz) % 1.0 < 1.0 - 1e-3              # the rim lies inside a row
    wall = hand_cells(wall_segments(hopper, z_top), grid.r_faces, grid.z_faces)
    fill_segments = wall_segments(hopper, rim) + (heap_segment(surface) if heap > 0.0 else [])
    filled = hand_cells(fill_segments, grid.r_faces, grid.z_faces)
    scale = wall.max()
    np.testing.assert_allclose(grid.volume, wall, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(grid.volume * grid.fill, filled, rtol=0, atol=1e-12 * scale)

    R, Rb, Hc = hopper.cylinder_radius, hopper.cone_bottom_radius, hopper.cone_height
    zc = min(rim, Hc)
    Rz = Rb + (R - Rb) * zc / Hc if Hc > 0.0 else R
    by_hand = (np.pi * zc / 3.0 * (Rb**2 + Rb * Rz + Rz**2) + np.pi * R**2 * max(rim - Hc, 0.0)
               + np.pi / 3.0 * R**3 * np.tan(heap))
    assert (grid.volume * grid.fill).sum() == pytest.approx(by_hand, rel=1e-12)
    assert fill_volume(hopper, surface) == pytest.approx(by_hand, rel=1e-12)
    assert fill_volume(hopper, surface, n_intervals=1) == pytest.approx(by_hand, rel=1e-12)
    if heap == 0.0 or rim >= Hc:
        assert exact_fill_volume(hopper, surface) == pytest.approx(by_hand, rel=1e-13)


@pytest.mark.parametrize("heap", [0.0, np.radians(32.0)])
def test_crater_volumes_are_exact_at_any_partition(heap):
    """The material left under a crater (paper eqs 4 and 5 and the heap crater) does not depend
    on the quadrature's partition: one interval or 20000 give the same volume to round-off, and
    the numba table gives the one-at-a-time values, with the rim of the fill inside the cone."""
    phi = np.radians(30.0)
    surface = FillSurface(0.9, heap, CONE.cylinder_radius)
    apex = np.linspace(surface.apex_height + 0.05, -CONE.cylinder_radius * np.tan(phi) - 0.05, 41)
    one = np.array([remaining_volume(CONE, surface, a, phi, 1) for a in apex])
    fine = np.array([remaining_volume(CONE, surface, a, phi) for a in apex])
    table = remaining_volumes(CONE, surface, apex, phi, 1)
    v = fill_volume(CONE, surface)
    np.testing.assert_allclose(fine, one, rtol=0, atol=1e-13 * v)
    np.testing.assert_allclose(table, one, rtol=0, atol=1e-13 * v)
    np.testing.assert_allclose(remaining_volumes(CONE, surface, apex, phi, 777), one, rtol=0,
                               atol=1e-13 * v)


def test_flat_cylinder_crater_is_eq4_to_round_off():
    """Eq 4 of the paper (a crater spanning the radius of a flat-bottomed cylinder) from a single
    quadrature interval: the split at the kinks makes it exact, to 1e-12 (a uniform rule of 20000
    intervals through the kinks was good to about 1e-7)."""
    R, H, phi = 0.275, 0.51, np.radians(32.0)
    hopper, surface = Hopper(R, 0.77, 0.0, 0.0375, R), FillSurface(H, 0.0, R)
    for drop in (0.05, 0.15, 0.3):       # apex above the floor
        apex = H - drop - R * np.tan(phi)
        vacated = np.pi * R**2 * H - remaining_volume(hopper, surface, apex, phi, 1)
        assert vacated == pytest.approx(np.pi * R**2 * drop + np.pi / 3 * R**3 * np.tan(phi),
                                        rel=1e-12)


def scene_balance(tmp_path, name, overrides):
    """(discharged + retained mass) / (rho * fill volume) - 1 of a full kinematic run."""
    summary = run_scene(scene_path(name), tmp_path / f"{name}.h5", overrides=overrides)
    rho = bulk_density(load_case(scene_path(name), overrides))
    return (summary["discharged_mass_kg"] + summary["retained_mass_kg"]) / (
        rho * summary["fill_volume_m3"]) - 1.0, summary


def test_flat_hopper_with_rim_mid_row_conserves_the_fill(tmp_path):
    """Scene 6.2 filled to 0.51 m (13.25 rows of its 20): discharged + retained = fill to 1e-8,
    and the fill is pi R^2 h (was 2.45e-4 too much when the rim's step fell inside a Gauss
    interval of the grid's quadrature)."""
    balance, summary = scene_balance(tmp_path, "flat_binary_6_2", {"fill.rim_height_m": 0.51})
    assert abs(balance) < 1e-8
    assert summary["fill_volume_m3"] == pytest.approx(np.pi * 0.275**2 * 0.51, rel=1e-12)


def test_conical_hopper_with_flat_rim_mid_row_conserves_the_fill(tmp_path):
    """Scene 6.3's conical hopper with a flat fill to 1.0 m on a coarse 9 x 20 mesh (the rim at
    14.29 rows): discharged + retained = fill to 1e-8; the fill is the cone frustum and the
    cylinder up to the rim."""
    overrides = {"fill.surface": "flat", "fill.rim_height_m": 1.0, "mesh.n_r": 9, "mesh.n_z": 20}
    balance, summary = scene_balance(tmp_path, "conical_ternary_6_3", overrides)
    assert abs(balance) < 1e-8
    frustum = np.pi * 0.65 / 3 * (0.4**2 + 0.4 * 0.0375 + 0.0375**2)
    assert summary["fill_volume_m3"] == pytest.approx(frustum + np.pi * 0.16 * 0.35, rel=1e-12)


def compartment_case(level, rows=None, widths="equal_radius", extra=None):
    overrides = {"mesh.refinement": level, **(extra or {})}
    if rows is not None:
        overrides.update({"fill.compartment_weight_fractions": rows,
                          "fill.compartment_widths": widths})
    return load_case(scene_path("flat_binary_6_2"), overrides)


def fill_mean(case):
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
    c = initial_composition(case, grid)
    material = grid.volume * grid.fill
    return (c * material[None]).sum(axis=(1, 2)) / material.sum(), c, grid


@pytest.mark.parametrize("level", [1, 2, 4])
def test_compartment_fill_mean_is_exact_on_every_mesh(level):
    """Scene 6.2's five equal-width compartments in its cylinder: compartment k holds the ring
    share (2k - 1)/25 of the fill, so the fill's mean coarse fraction is
    sum_k c_k (2k - 1)/25 = 0.4 (the rows as the scene writes them) on 1x, 2x and 4x. By cell
    centre it was 0.4054, 0.4049, 0.3986."""
    case = compartment_case(level)
    coarse = np.array(case.params["fill"]["compartment_weight_fractions"])[:, 0]
    exact = float(np.sum(coarse * (2 * np.arange(1, 6) - 1)) / 25.0)
    assert exact == pytest.approx(0.4, abs=1e-12)
    assert fill_mean(case)[0][0] == pytest.approx(exact, rel=1e-8)
    # the same with the rim inside a row (0.51 m) and with equal-area compartments (mean of rows)
    rim = compartment_case(level, extra={"fill.rim_height_m": 0.51})
    assert fill_mean(rim)[0][0] == pytest.approx(exact, rel=1e-8)
    equal_area = compartment_case(level, case.params["fill"]["compartment_weight_fractions"],
                                  "equal_area")
    assert fill_mean(equal_area)[0][0] == pytest.approx(coarse.mean(), rel=1e-8)


def test_straddling_cell_gets_the_overlap_blend():
    """Two compartments split at r = R/2 on 5 rings: the middle ring [0.4 R, 0.6 R] straddles the
    boundary and holds ((R/2)^2 - (0.4 R)^2) / ((0.6 R)^2 - (0.4 R)^2) = 0.45 of the axis
    compartment (all coarse) in every row, the rim's row too; the other rings are pure."""
    case = compartment_case(1, [[1.0, 0.0], [0.0, 1.0]], extra={
        "mesh.n_r": 5, "mesh.n_z": 7, "fill.rim_height_m": 0.51})
    _, c, grid = fill_mean(case)
    filled = grid.volume * grid.fill > 0.0
    assert filled[:, 2].sum() == 5                             # rows 0-3 full, row 4 holds the rim
    np.testing.assert_allclose(c[0][filled[:, 2], 2], 0.45, rtol=1e-12)
    assert np.all(c[0][:, :2][filled[:, :2]] == 1.0) and np.all(c[0][:, 3:][filled[:, 3:]] == 0.0)


def test_straddling_cell_in_a_cone_gets_the_overlap_blend():
    """In scene 6.3's cone, the compartment boundary r = R(z)/2 slants through the cells: each
    cell's coarse share is the volume under that line in the cell (closed form) over the cell's
    filled volume, for a flat fill whose rim lies in a row."""
    case = load_case(scene_path("conical_ternary_6_3"), {
        "mesh.n_r": 6, "mesh.n_z": 11, "fill.surface": "flat", "fill.rim_height_m": 0.9,
        "fill.composition": "compartments",
        "fill.compartment_weight_fractions": [[1.0, 0.0, 0.0], [0.0, 0.5, 0.5]]})
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
    c = initial_composition(case, grid)
    half = [(zs, ze, 0.5 * a, 0.5 * b) for zs, ze, a, b in wall_segments(case.hopper, 0.9)]
    inner = hand_cells(half, grid.r_faces, grid.z_faces)
    filled = hand_cells(wall_segments(case.hopper, 0.9), grid.r_faces, grid.z_faces)
    some = filled > 1e-9 * filled.max()
    straddle = some & (inner > 1e-6 * filled) & (inner < (1 - 1e-6) * filled)
    assert straddle.sum() >= 8
    np.testing.assert_allclose(c[0][some], (inner / np.where(some, filled, 1.0))[some], atol=1e-11)
    np.testing.assert_allclose(c[1][some], 0.5 * (1.0 - c[0][some]), atol=1e-12)


@pytest.mark.parametrize("level", [1, 2])
def test_conical_heap_fill_mean_is_hand_computed(level):
    """Scene 6.3: equal-width compartments r < s R(z) in the cone and the cylinder hold s^2 of
    each level, so s^2 V_below of the fill below the rim; in the heap (a cone of radius R and
    height H = R tan(phi)) the part inside s R is pi R^2 H (s^2 - 2 s^3 / 3) by hand. The fill's
    mean is the compartments' mean weighted by those volumes: 0.33107, 0.33331, 0.33562 (not the
    1/3 of a cylinder's ring areas that the scene's rows were chosen for)."""
    case = load_case(scene_path("conical_ternary_6_3"), {"mesh.refinement": level})
    R, Hc, Hcyl, rb = 0.4, 0.65, 0.75, 0.0375
    H = R * np.tan(case.repose_angle)
    below = np.pi * Hc / 3 * (R**2 + R * rb + rb**2) + np.pi * R**2 * Hcyl
    s = np.arange(6) / 5.0
    volumes = np.diff(s**2 * below + np.pi * R**2 * H * (s**2 - 2 * s**3 / 3))
    rows = np.array(case.params["fill"]["compartment_weight_fractions"])
    exact = volumes @ rows / volumes.sum()
    np.testing.assert_allclose(fill_mean(case)[0], exact, rtol=1e-8)
