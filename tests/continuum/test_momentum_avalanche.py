"""Surface avalanche of the momentum closure (`continuum.momentum.avalanche`) on small meshes: a
steep-walled crater relaxes to the repose slope, conserving solids and every species to
round-off, bounded, with held material (the dead zone) kept and material never passing through
full cells;
and in a short momentum run of scene 6.2 the avalanche runs and keeps the balances."""

import numpy as np
import pytest

from common.jit import njit
from continuum.hopper.geometry import FillSurface, Hopper
from continuum.hopper.grid import build_grid
from continuum.io.case import load_case
from continuum.momentum.avalanche import avalanche, column_height
from continuum.momentum.closure import build_momentum_grid, simulate_momentum
from continuum.run import build_model

PACK = 0.66
TAN = np.tan(np.radians(34.0))


def cylinder(n_r=12, n_z=24):
    hopper = Hopper(0.3, 0.6, 0.0, 0.05, 0.3)
    return build_grid(hopper, FillSurface(0.6, 0.0, 0.3), n_r, n_z)


def cone(n_r=12, n_z=24):
    hopper = Hopper(0.3, 0.3, 0.3, 0.05, 0.05)
    return build_grid(hopper, FillSurface(0.6, 0.0, 0.3), n_r, n_z)


def crater(grid, radius=0.1, depth_z=0.15, n_k=3, seed=0):
    """Full fill with a vertical-walled hole on the axis (r < radius, z > depth_z), random
    species compositions."""
    phi = PACK * (grid.volume > 0)
    phi = phi.astype(float)
    phi[(grid.r_centroid < radius) & (grid.z_centroid > depth_z)] = 0.0
    rng = np.random.default_rng(seed)
    c = rng.uniform(size=(n_k,) + grid.shape)
    c /= c.sum(axis=0)
    return phi, c * (phi * grid.volume / PACK)[None]


def heights(grid, phi):
    return np.array([column_height(phi, grid.volume, grid.z_faces, grid.dz, PACK, i)[0]
                     for i in range(grid.n_r)])


def relax(grid, phi, m, movable=None, sweeps=0):
    movable = np.ones(grid.shape, bool) if movable is None else movable
    return avalanche(phi, m, grid.volume, grid.z_faces, grid.dz, grid.dr, movable, PACK, TAN,
                     1e-6, sweeps)


@pytest.mark.parametrize("make", [cylinder, cone])
def test_steep_crater_relaxes_to_repose_conserving_and_bounded(make):
    grid = make()
    phi, m = crater(grid)
    solids0, species0 = (phi * grid.volume).sum(), m.sum(axis=(1, 2))
    drop0 = np.max(np.abs(np.diff(heights(grid, phi)))) / grid.dr
    assert drop0 > 3 * TAN                                     # the crater wall is steep
    moved, sweeps, excess = relax(grid, phi, m, sweeps=10000)
    assert moved > 0.0
    assert abs((phi * grid.volume).sum() - solids0) / solids0 < 1e-12
    assert np.all(np.abs(m.sum(axis=(1, 2)) - species0) / species0 < 1e-12)
    assert phi.min() >= 0.0 and phi.max() <= PACK
    assert m.min() >= 0.0
    # species stay tied to phi: sum_k m = phi V / phi_fill
    assert np.abs(m.sum(axis=0) - phi * grid.volume / PACK).max() < 1e-12 * grid.volume.max()
    # the surface is at (not above) the repose slope everywhere
    slope = np.abs(np.diff(heights(grid, phi))) / grid.dr
    assert slope.max() <= TAN * (1 + 1e-4)
    assert excess < 1e-4


def test_slope_below_repose_does_not_move():
    grid = cylinder()
    phi = np.zeros(grid.shape)
    # a conical crater at 20 deg, below the 34 deg repose angle
    surface = 0.3 + np.tan(np.radians(20.0)) * grid.r_centers
    for i in range(grid.n_r):                          # partly filled top cell per ring
        fill = np.clip((surface[i] - grid.z_faces[:-1]) / grid.dz, 0.0, 1.0)
        phi[:, i] = PACK * fill
    assert np.allclose(heights(grid, phi), surface, atol=1e-12)
    m = (phi * grid.volume / PACK)[None].copy()
    before = phi.copy()
    moved, _, _ = relax(grid, phi, m)
    assert moved == 0.0
    assert np.array_equal(phi, before)


def test_held_material_does_not_avalanche():
    grid = cylinder()
    phi, m = crater(grid)
    before, m_before = phi.copy(), m.copy()
    moved, _, excess = relax(grid, phi, m, movable=np.zeros(grid.shape, bool))
    assert moved == 0.0 and np.array_equal(phi, before) and np.array_equal(m, m_before)
    assert excess > 1.0                                  # reported: the wall stays steep
    # movable only near the axis (r < 0.15): the outer material is held
    movable = grid.r_centroid < 0.15
    moved, _, _ = relax(grid, phi, m, movable=movable, sweeps=10000)
    assert moved > 0.0
    held = ~movable
    assert np.all(phi[held] >= before[held])              # held cells only receive


def test_material_lands_on_the_first_full_cell_not_below():
    """A diluted cell under a full one is not filled through the full cell (compaction's job)."""
    grid = cylinder()
    phi, m = crater(grid)
    j_hole = 3                                           # under the crater floor, on the axis
    phi[j_hole, 0] = 0.1 * PACK
    m[:, j_hole, 0] *= 0.1
    relax(grid, phi, m, sweeps=10000)
    assert phi[j_hole, 0] == pytest.approx(0.1 * PACK, rel=1e-12)


def test_diluted_axis_column_is_refilled():
    """The failure of scene 6.1: a diluted axis column under a crater steeper than the repose
    angle; the avalanche fills it from the slopes, to phi_fill at the bottom of the column."""
    grid = cylinder()
    phi, m = crater(grid, radius=0.05, depth_z=0.0)     # axis column empty to the bottom
    phi[:8, :2] = 0.2 * PACK                              # diluted, as over rows 4-8 in 6.1
    m[:] = (phi * grid.volume / PACK)[None] / m.shape[0]
    relax(grid, phi, m, sweeps=10000)
    assert np.all(phi[:8, 0] == PACK)


def test_closure_holds_the_dead_zone():
    """The closure's donors: every open cell the stagnant-zone model discharges (T_c up to its
    end of discharge), not the heap it leaves (scene 6.1: the corner below the repose line from
    the outlet edge)."""
    case = load_case("cases/consistency_6_1.yaml", {"mesh.headroom_cells": 4,
                                                    "physics.flow_closure": "momentum"})
    grid, model = build_momentum_grid(case), build_model(case)
    tc = model.critical_time(grid.r_centroid, grid.z_centroid)
    held = (grid.volume > 0) & (tc > model.discharge_end_time * (1 + 1e-9))
    below = grid.z_centroid < (grid.r_centroid - case.hopper.outlet_radius) * np.tan(
        case.repose_angle)
    assert np.array_equal(held, (grid.volume > 0) & below)


def test_momentum_run_with_avalanche_keeps_balances():
    """Scene 6.2 (binary, segregating) on 7 x 10 + 2 air rows, 2 s: the avalanche moves
    material and the species and solids balances hold to round-off."""
    from continuum.species.coefficients import scene_coefficients
    case = load_case("cases/flat_binary_6_2.yaml", {"mesh.n_r": 7, "mesh.n_z": 10,
                                                    "mesh.headroom_cells": 2,
                                                    "physics.flow_closure": "momentum"})
    grid, model = build_momentum_grid(case), build_model(case)
    res = simulate_momentum(case, grid, model, scene_coefficients(case), 2.0)
    st = res.stats
    assert st["avalanche"] and st["avalanche_moved_m3"] > 0.0 and st["steps_with_avalanche"] > 0
    initial, final = res.initial.sum(axis=(1, 2)), res.final.sum(axis=(1, 2))
    out, lost = res.outlet_volume.sum(axis=0), np.asarray(st["lost_through_top_m3"])
    assert np.all(np.abs(initial - final - out - lost) / initial < 1e-10)
    assert st["species_phi_mismatch"] < 1e-12
    assert st["solids_balance_rel_error"] < 1e-12
    assert res.final.min() >= -1e-13 * grid.volume.max()
    off = simulate_momentum(load_case("cases/flat_binary_6_2.yaml", {
        "mesh.n_r": 7, "mesh.n_z": 10, "mesh.headroom_cells": 2,
        "physics.flow_closure": "momentum", "momentum.avalanche": False}),
        grid, model, scene_coefficients(case), 2.0)
    assert off.stats["avalanche_moved_m3"] == 0.0 and not off.stats["avalanche"]


# -- the whole-column implementation the kernel replaced, kept as the reference of its results --
@njit
def _ref_height(phi, volume, z_faces, dz, packing, i):
    n_z = phi.shape[0]
    total = 0.0
    for j in range(n_z):
        total += phi[j, i] * volume[j, i] / packing
    first, last = -1, -1
    for j in range(n_z):
        if volume[j, i] > 0.0:
            if first < 0:
                first = j
            last = j
    if first < 0:
        return np.inf, 0.0
    left = total
    for j in range(first, n_z):
        v = volume[j, i]
        if v <= 0.0:
            continue
        if left < v or j == last:
            return z_faces[j] + dz * left / v, v / dz
        left -= v
    return z_faces[last + 1], volume[last, i] / dz


@njit
def _ref_transfer(phi, m, volume, z_faces, movable, packing, donor, receiver, x, z_limit):
    n_k, n_z, n_r = m.shape
    land = 0
    for j in range(n_z - 1, -1, -1):
        if volume[j, receiver] > 0.0 and phi[j, receiver] >= (1.0 - 1e-9) * packing:
            land = j + 1
            break
    room = 0.0
    for j in range(land, n_z):
        if volume[j, receiver] > 0.0 and z_faces[j] < z_limit:
            room += max(packing - phi[j, receiver], 0.0) * volume[j, receiver]
    avail = 0.0
    for j in range(n_z - 1, -1, -1):
        if volume[j, donor] <= 0.0 or phi[j, donor] <= 0.0:
            continue
        if not movable[j, donor]:
            break
        avail += phi[j, donor] * volume[j, donor]
    g = min(x, room, avail)
    if g <= 0.0:
        return 0.0
    taken = np.zeros(n_k)
    left = g
    for j in range(n_z - 1, -1, -1):
        if left <= 0.0:
            break
        v = volume[j, donor]
        if v <= 0.0 or phi[j, donor] <= 0.0:
            continue
        if not movable[j, donor]:
            break
        have = phi[j, donor] * v
        if have <= left:
            for k in range(n_k):
                taken[k] += m[k, j, donor]
                m[k, j, donor] = 0.0
            phi[j, donor] = 0.0
            left -= have
        else:
            frac = left / have
            for k in range(n_k):
                dm = m[k, j, donor] * frac
                taken[k] += dm
                m[k, j, donor] -= dm
            phi[j, donor] -= left / v
            left = 0.0
    moved = g - max(left, 0.0)
    put = moved
    for j in range(land, n_z):
        if put <= 0.0:
            break
        v = volume[j, receiver]
        if v <= 0.0 or z_faces[j] >= z_limit:
            continue
        space = max(packing - phi[j, receiver], 0.0) * v
        if space <= 0.0:
            continue
        y = min(space, put)
        for k in range(n_k):
            m[k, j, receiver] += taken[k] * (y / moved)
        phi[j, receiver] = min(phi[j, receiver] + y / v, packing) if y < space else packing
        put -= y
    return moved


@njit
def _ref_avalanche(phi, m, volume, z_faces, dz, dr, movable, packing, tan_repose, tolerance,
                   max_sweeps):
    n_z, n_r = phi.shape
    H, A = np.empty(n_r), np.empty(n_r)
    for i in range(n_r):
        H[i], A[i] = _ref_height(phi, volume, z_faces, dz, packing, i)
    drop = tan_repose * dr
    moved, sweeps = 0.0, 0
    for s in range(max_sweeps):
        sweeps += 1
        changed = False
        for n in range(n_r - 1):
            i = n if s % 2 == 0 else n_r - 2 - n
            a, b = H[i], H[i + 1]
            if not (np.isfinite(a) and np.isfinite(b)):
                continue
            if b - a > drop:
                donor, receiver, d = i + 1, i, b - a - drop
            elif a - b > drop:
                donor, receiver, d = i, i + 1, a - b - drop
            else:
                continue
            if d <= tolerance * dz or A[donor] <= 0.0 or A[receiver] <= 0.0:
                continue
            x = packing * d / (1.0 / A[donor] + 1.0 / A[receiver])
            g = _ref_transfer(phi, m, volume, z_faces, movable, packing, donor, receiver, x,
                              H[donor])
            if g > 0.0:
                moved += g
                changed = True
                H[donor], A[donor] = _ref_height(phi, volume, z_faces, dz, packing, donor)
                H[receiver], A[receiver] = _ref_height(phi, volume, z_faces, dz, packing, receiver)
        if not changed:
            break
    return moved, sweeps


@pytest.mark.parametrize("make", [cylinder, cone])
@pytest.mark.parametrize("sweeps", [0, 10000])
def test_kernel_matches_the_whole_column_reference_to_round_off(make, sweeps):
    """The kernel (scans near the surfaces, heights by bisection on running totals) gives the
    results of the whole-column implementation it replaced to round-off, with the same number
    of sweeps: craters, held regions, crumbs of material above the surface, sweeps cut short
    (0: the default 4 n_r) or run to convergence."""
    grid = make()
    rng = np.random.default_rng(5)
    for n in range(12):
        phi, m = crater(grid, radius=rng.uniform(0.05, 0.2), depth_z=rng.uniform(0.0, 0.4),
                        seed=n)
        air = (phi == 0.0) & (grid.volume > 0) & (rng.uniform(size=grid.shape) < 0.1)
        phi[air] = PACK * 1e-3                       # diluted crumbs in the crater's air
        c = rng.uniform(size=(m.shape[0],) + grid.shape)
        m = c / c.sum(axis=0) * (phi * grid.volume / PACK)[None]
        movable = rng.uniform(size=grid.shape) < (0.8 if n % 2 else 1.0)
        p1, m1, p2, m2 = phi.copy(), m.copy(), phi.copy(), m.copy()
        n_sweeps = sweeps or 4 * grid.n_r
        ref_moved, ref_sweeps = _ref_avalanche(p1, m1, grid.volume, grid.z_faces, grid.dz,
                                               grid.dr, movable, PACK, TAN, 1e-6, n_sweeps)
        moved, got_sweeps, _ = avalanche(p2, m2, grid.volume, grid.z_faces, grid.dz, grid.dr,
                                         movable, PACK, TAN, 1e-6, sweeps)
        assert got_sweeps == ref_sweeps
        assert moved == pytest.approx(ref_moved, rel=1e-10, abs=1e-18)
        assert np.abs(p2 - p1).max() <= 1e-12 * PACK
        assert np.abs(m2 - m1).max() <= 1e-12 * grid.volume.max()
