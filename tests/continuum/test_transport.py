"""Species transport with segregation (issue 4): conservation, bounds, no new extrema, the
zero-coefficient identity, the analytic 1-D steady state with its convergence order, and
invariance under permutation of the species."""

import numpy as np
import pytest

from common.jit import njit
from continuum.hopper.fill import initial_composition
from continuum.hopper.geometry import FillSurface, Hopper
from continuum.hopper.grid import build_grid
from continuum.io.case import load_case
from continuum.kinematic.discharge import simulate_kinematic
from continuum.run import build_model
from continuum.species.advection import flux_divergence
from continuum.species.coefficients import scene_coefficients
from continuum.species.segregation import segregation_fluxes
from tests.conftest import scene_path


def run(name, overrides=None, end_fraction=1.05, snapshot_times=()):
    case = load_case(scene_path(name), overrides)
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
    model = build_model(case)
    co = scene_coefficients(case)
    res = simulate_kinematic(case, grid, model, co, end_fraction * model.discharge_end_time, snapshot_times)
    return case, grid, model, res


@pytest.fixture(scope="module")
def binary():
    return run("flat_binary_6_2", snapshot_times=(5.0, 20.0, 40.0))


def test_each_species_conserved(binary):
    case, grid, model, res = binary
    initial = res.initial.sum(axis=(1, 2))
    left = res.final.sum(axis=(1, 2))
    out = res.outlet_volume.sum(axis=0)
    assert np.all(np.abs(initial - left - out) / initial < 1e-10)
    # and the bulk discharge is the stagnant-zone model's
    assert out.sum() == pytest.approx(model.end_vacated, rel=1e-6)


def test_fractions_bounded(binary):
    case, grid, model, res = binary
    phi = case.fill_solids_fraction
    assert res.final.min() >= -1e-13 * grid.volume.max()
    with np.errstate(invalid="ignore", divide="ignore"):
        total = phi * res.final.sum(axis=0) / grid.volume
    assert np.nanmax(total[grid.volume > 0]) <= case.params["mixture"]["max_packing_fraction"] * (1 + 1e-12)
    for snap in res.snapshots.values():
        c = snap["composition"]
        assert np.nanmin(c) >= -1e-12 and np.nanmax(c) <= 1 + 1e-12


def test_outlet_rate_equals_q_while_material_remains(binary):
    case, grid, model, res = binary
    t = np.concatenate([[0.0], res.times])
    vol = np.concatenate([[0.0], np.cumsum(res.outlet_volume.sum(axis=1))])
    window = (5.0, 0.9 * model.discharge_end_time)
    v0, v1 = np.interp(window, t, vol)
    assert (v1 - v0) / (window[1] - window[0]) == pytest.approx(case.flow_rate, rel=1e-3)


def test_no_new_extrema_under_pure_advection():
    case, grid, model, res = run("flat_binary_6_2", {"physics.segregation": False},
                                 snapshot_times=(2.0, 10.0, 30.0, 50.0))
    c0 = initial_composition(case, grid)
    lo, hi = c0[0].min(), c0[0].max()
    for snap in res.snapshots.values():
        c = snap["composition"][0]
        assert np.nanmin(c) >= lo - 1e-12 and np.nanmax(c) <= hi + 1e-12
    ok = res.outlet_volume.sum(axis=1) > 0
    w = res.outlet_volume[ok, 0] / res.outlet_volume[ok].sum(axis=1)
    assert w.min() >= lo - 1e-12 and w.max() <= hi + 1e-12


def test_zero_coefficients_uniform_fill_outlet_equals_fill():
    over = {"fill.composition": "uniform", "physics.diffusion_m2_s": [0.0, 0.0, 0.0],
            "physics.shear_segregation_m2_s": [0.0, 0.0, 0.0], "physics.percolation_m2_s": [0.0, 0.0, 0.0],
            "mesh.n_r": 9, "mesh.n_z": 35}
    case, grid, model, res = run("conical_ternary_6_3", over)
    ok = res.outlet_volume.sum(axis=1) > 0
    w = res.outlet_volume[ok] / res.outlet_volume[ok].sum(axis=1, keepdims=True)
    assert np.abs(w - case.weight_fractions[None, :]).max() < 1e-8


def test_permuting_species_changes_nothing():
    base = {"mesh.n_r": 9, "mesh.n_z": 35, "time.end_time_s": 60.0}
    case, grid, model, res = run("conical_ternary_6_3", base)
    order = [2, 0, 1]
    p = case.params
    perm = dict(base)
    for key in ("species", "diameters_m", "weight_fractions"):
        perm[f"mixture.{key}"] = [p["mixture"][key][k] for k in order]
    for key in ("diffusion_m2_s", "shear_segregation_m2_s", "percolation_m2_s"):
        perm[f"physics.{key}"] = [p["physics"][key][k] for k in order]
    perm["fill.compartment_weight_fractions"] = [[row[k] for k in order]
                                                for row in p["fill"]["compartment_weight_fractions"]]
    _, _, _, res2 = run("conical_ternary_6_3", perm)
    assert np.allclose(res2.outlet_volume, res.outlet_volume[:, order], rtol=1e-9, atol=1e-18)
    assert np.allclose(res2.final, res.final[order], rtol=1e-9, atol=1e-18)


def test_segregation_fluxes_sum_to_zero_and_vanish_outside_flow():
    rng = np.random.default_rng(20261213)
    h = Hopper(0.2, 0.5, 0.0, 0.02, 0.2)
    g = build_grid(h, FillSurface(0.5, 0.0, 0.2), 8, 12)
    c = rng.dirichlet([1, 1, 1], size=g.shape).transpose(2, 0, 1).copy()
    gamma = rng.uniform(0.0, 20.0, g.shape)
    active = rng.uniform(size=g.shape) > 0.3
    D = np.array([2e-8, 1e-10, 1e-8]); S = np.array([1e-6, 1e-10, 1e-7]); P = np.array([0.0, 0.0, 1e-10])
    d = np.array([7.8e-3, 5.5e-3, 2.6e-3])
    J_r, J_z = segregation_fluxes(c, gamma, active, g.area_r, g.area_z, g.dr, g.dz, D, S, P, d, False)
    scale = max(np.abs(J_r).max(), np.abs(J_z).max())
    assert scale > 0
    assert np.abs(J_r.sum(axis=0)).max() < 1e-14 * scale
    assert np.abs(J_z.sum(axis=0)).max() < 1e-14 * scale
    for j in range(g.n_z):
        for i in range(1, g.n_r):
            if not (active[j, i - 1] and active[j, i]):
                assert np.all(J_r[:, j, i] == 0.0)


# -- 1-D column: constant percolation drift against diffusion -------------------------------------
@njit
def _relax_column(c, active, area_r, area_z, volume, dr, dz, D, S, P, d, dt, n_steps):
    gamma = np.ones(active.shape)
    for _ in range(n_steps):
        J_r, J_z = segregation_fluxes(c, gamma, active, area_r, area_z, dr, dz, D, S, P, d, False)
        for k in range(c.shape[0]):
            c[k] -= dt * flux_divergence(J_r[k], J_z[k]) / volume
    return c


def column_profile(n_z, H=1.0, D=1e-4, drift=1e-3, mean=0.5):
    """Binary column, equal sizes, fines percolating down at `drift` (m/s) against diffusion D;
    returns cell centres and the relaxed fines composition."""
    h = Hopper(0.05, H, 0.0, 0.01, 0.05)
    g = build_grid(h, FillSurface(H, 0.0, 0.05), 1, n_z)
    d = np.array([1e-3, 1e-3])
    P = np.array([drift * d[0], 0.0])       # fines: v = -(P_f - P_c) / d_bar = -drift
    c = np.empty((2, n_z, 1))
    c[0], c[1] = mean, 1 - mean
    dt = 0.2 * g.dz**2 / D
    n_steps = int(8 * H**2 / D / dt)
    c = _relax_column(c, np.ones((n_z, 1), dtype=np.bool_), g.area_r, g.area_z, g.volume,
                      g.dr, g.dz, np.array([D, D]), np.zeros(2), P, d, dt, n_steps)
    return g.z_centers, c[0, :, 0]


def logistic(z, H, D, drift, mean):
    """Steady fines profile: flux drift c (1 - c) + D dc/dz = 0, so c = 1 / (1 + exp((z - z0) drift / D)),
    with z0 fixed by the inventory (mean composition)."""
    from scipy.optimize import brentq
    k = drift / D
    def inventory(z0):
        zz = np.linspace(0, H, 20001)
        return np.trapezoid(1 / (1 + np.exp((zz - z0) * k)), zz) / H - mean
    z0 = brentq(inventory, -H, 2 * H)
    return 1 / (1 + np.exp((z - z0) * k))


def test_column_reaches_logistic_steady_state_with_measured_order():
    errors = []
    sizes = [25, 50, 100, 200]
    for n in sizes:
        z, c = column_profile(n)
        errors.append(np.abs(c - logistic(z, 1.0, 1e-4, 1e-3, 0.5)).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 0.01                   # within 1% on the finest grid
    assert np.all(orders > 0.8)                # first order (upwinded drift), measured


def test_cone_cut_cells_never_exceed_max_packing():
    """The material tables hold exactly the grid's fill: phi <= phi_max at t = 0 in every cut cell."""
    from continuum.kinematic.velocity import build_material_tables
    case = load_case(scene_path("conical_ternary_6_3"))
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
    tables = build_material_tables(grid, case.hopper, case.surface, case.repose_angle)
    open_cells = grid.volume > 0
    phi = case.fill_solids_fraction * tables.full[open_cells] / grid.volume[open_cells]
    assert phi.max() <= case.params["mixture"]["max_packing_fraction"] * (1 + 1e-12)
    assert np.all(np.diff(tables.table, axis=2) >= -1e-18)      # still monotone in the apex height


def test_result_does_not_depend_on_showing_progress():
    """Same input, same output: the progress callback must not change the step sequence."""
    case = load_case(scene_path("flat_binary_6_2"), {"time.end_time_s": 20.0})
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
    model = build_model(case)
    co = scene_coefficients(case)
    quiet = simulate_kinematic(case, grid, model, co, 20.0)
    shown = simulate_kinematic(case, grid, model, co, 20.0, progress=lambda t, end: None)
    assert np.array_equal(quiet.times, shown.times)
    assert np.array_equal(quiet.outlet_volume, shown.outlet_volume)
