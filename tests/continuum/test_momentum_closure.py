"""Scene-level momentum closure (`continuum.momentum.closure`) on small meshes: species
conservation with segregation, passive transport of a uniform fill, the outlet material rate,
the headroom grid, compaction with species, snapshots and failure reporting."""

import numpy as np
import pytest

from continuum.errors import SolverError
from continuum.hopper.grid import build_grid
from continuum.io.case import load_case
from continuum.momentum.closure import (
    build_momentum_grid,
    build_momentum_solver,
    simulate_momentum,
    step_ladder,
)
from continuum.momentum.transport import settle_species
from continuum.run import build_model
from continuum.species.coefficients import scene_coefficients

CASES = "cases"


def small_case(name, n_r=7, n_z=10, headroom=2, **overrides):
    ov = {"mesh.n_r": n_r, "mesh.n_z": n_z, "mesh.headroom_cells": headroom,
          "physics.flow_closure": "momentum"}
    ov.update(overrides)
    return load_case(f"{CASES}/{name}.yaml", ov)


def run(case, t_end, snapshots=(), coefficients="auto"):
    grid = build_momentum_grid(case)
    model = build_model(case)
    if coefficients == "auto":
        coefficients = scene_coefficients(case) if len(case.species) > 1 else None
    return grid, simulate_momentum(case, grid, model, coefficients, t_end, snapshots)


def balance(res):
    initial = res.initial.sum(axis=(1, 2))
    final = res.final.sum(axis=(1, 2))
    out = res.outlet_volume.sum(axis=0)
    lost = np.asarray(res.stats["lost_through_top_m3"])
    return initial, final, out, lost


def test_species_conserved_with_segregation():
    """Scene 6.2's segregated compartment fill with the paper's coefficients, 1 s."""
    case = small_case("flat_binary_6_2")
    grid, res = run(case, 1.0)
    assert res.stats["segregation_kernels_run"]
    initial, final, out, lost = balance(res)
    assert np.all(np.abs(initial - final - out - lost) / initial < 1e-10)
    assert np.all(out > 0.0)
    assert res.final.min() >= -1e-13 * grid.volume.max()
    # the species stay tied to the solids fraction
    assert res.stats["species_phi_mismatch"] < 1e-12
    assert res.stats["solids_balance_rel_error"] < 1e-12
    # segregation moved the species relative to passive transport
    _, passive = run(case, 1.0, coefficients=None)
    assert np.abs(res.final - passive.final).max() > 1e-9


def test_uniform_fill_without_segregation_leaves_with_fill_composition():
    case = small_case("flat_binary_6_2", **{"fill.composition": "uniform",
                                            "physics.diffusion_m2_s": [0.0, 0.0],
                                            "physics.shear_segregation_m2_s": [0.0, 0.0],
                                            "physics.percolation_m2_s": [0.0, 0.0]})
    _, res = run(case, 2.0)
    assert not res.stats["segregation_kernels_run"]
    w = res.outlet_volume / res.outlet_volume.sum(axis=1, keepdims=True)
    assert np.allclose(w, case.weight_fractions[None], atol=1e-8, rtol=0)
    c = res.final / np.where(res.final.sum(0) > 0, res.final.sum(0), 1.0)[None]
    has = res.final.sum(0) > 1e-12 * res.final.sum(0).max()
    assert np.allclose(c[:, has], case.weight_fractions[:, None], atol=1e-8, rtol=0)


def test_outlet_material_rate_is_q_early():
    """Scene 6.1 (single species) on 7 x 20 (+2 air rows), the first 3 s: the bulk-material
    outflow of every step equals Q within 1%."""
    case = small_case("consistency_6_1", n_z=20)
    _, res = run(case, 3.0, snapshots=(0.0, 1.5, 3.0))
    dt = np.diff(np.concatenate([[0.0], res.times]))
    rate = res.outlet_volume.sum(axis=1) / dt
    assert np.allclose(rate, case.flow_rate, rtol=1e-2)
    assert res.times[-1] == pytest.approx(3.0, abs=1e-12)
    assert res.stats["max_step_s"] <= 1e-3 * (1 + 1e-12)
    assert res.stats["steps"] == len(res.times)
    initial, final, out, lost = balance(res)
    assert abs(initial - final - out - lost)[0] / initial[0] < 1e-10
    # snapshots: the kinematic closure's keys plus pressure and viscosity, at the asked times
    assert sorted(res.snapshots) == [0.0, 1.5, 3.0]
    snap = res.snapshots[1.5]
    for key in ("composition", "material_fraction", "flowing", "u_r", "u_z", "strain_rate",
                "p", "mu"):
        assert key in snap, key
    assert snap["flowing"].any() and np.isfinite(snap["p"]).all() and np.isfinite(snap["mu"]).all()
    assert snap["u_z"][0, 0] < 0.0


def test_headroom_grid_adds_air_rows():
    case = small_case("consistency_6_1", n_z=20, headroom=3)
    plain = build_grid(case.hopper, case.surface, 7, 20)
    tall = build_momentum_grid(case)
    assert tall.shape == (23, 7)
    assert tall.dz == pytest.approx(plain.dz, rel=1e-12)
    assert np.allclose(tall.volume[:20], plain.volume, rtol=1e-12)
    assert np.allclose(tall.fill[:20], plain.fill) and np.all(tall.fill[20:] == 0.0)
    assert np.all(tall.volume[20:] > 0.0)
    none = build_momentum_grid(small_case("consistency_6_1", n_z=20, headroom=0))
    assert none.shape == (20, 7)


def test_settle_species_conserves_each_species_and_is_bounded():
    rng = np.random.default_rng(3)
    case = small_case("consistency_6_1", n_z=20)
    grid = build_momentum_grid(case)
    packing = 0.66
    phi = rng.uniform(0.0, packing, grid.shape)
    c = rng.uniform(0.0, 1.0, (3,) + grid.shape)
    c /= c.sum(axis=0)
    m = c * phi * grid.volume / packing
    before = m.sum(axis=(1, 2))
    flowing = np.ones(grid.shape, dtype=bool)
    for _ in range(500):
        settle_species(m, phi, grid.volume, grid.area_z, flowing, packing, 0.2, 1e-2)
    assert np.allclose(m.sum(axis=(1, 2)), before, rtol=1e-13)
    assert m.min() >= 0.0 and phi.min() >= 0.0 and phi.max() <= packing * (1 + 1e-12)
    assert np.allclose(m.sum(axis=0), phi * grid.volume / packing, rtol=0,
                       atol=1e-13 * grid.volume.max())
    assert np.all(phi[0] > 0.98 * packing)


def test_divergence_raises_solver_error_naming_time_and_cell():
    case = small_case("consistency_6_1", n_z=20)
    grid = build_momentum_grid(case)
    model = build_model(case)
    solver = build_momentum_solver(case, grid, model)
    solver.u_z[5, 1] = np.nan
    with pytest.raises(SolverError, match=r"t = [0-9.e-]+ s: u_[rz] is not finite at \(j=\d+, i=\d+\)"):
        simulate_momentum(case, grid, model, None, 0.01, solver=solver)


def test_step_ladder_stays_within_half_an_octave_of_the_bound():
    rng = np.random.default_rng(5)
    for bound in np.exp(rng.uniform(np.log(1e-6), np.log(2.0), 2000)):
        dt = step_ladder(1.0, bound)
        assert dt <= min(bound, 1.0) * (1 + 1e-12)
        assert dt > min(bound, 1.0) * 2.0 ** -0.5 * (1 - 1e-12)
        n = 2.0 * np.log2(1.0 / dt)
        assert abs(n - round(n)) < 1e-9                   # on a rung: few distinct steps
    assert step_ladder(1e-3, 5e-3) == 1e-3
    assert step_ladder(1.0, 0.5) == 0.5 and step_ladder(1.0, 2 ** -0.5) == pytest.approx(2 ** -0.5)


def test_lagged_viscosity_skip_converges_to_renewing_every_step():
    """Issue 7 item 4, the momentum closure's skip: the viscosity and the LU factorisation are
    renewed every `momentum.viscosity_interval` steps (default 20) instead of every step (the
    paper's mode, interval 1), or at once when a cell starts to flow or dt changes. Against not
    skipping, on scene 6.2's small mesh over 3 s at dt = 1e-3 s, the coarse outlet volume (the
    smaller species, the more sensitive) differs by 0.23% at interval 20 and 0.06% at interval 5
    (measured): first order in the lag, like any lagged coefficient. Stated tolerance: 0.5% at the
    default interval, and at least 2x closer at interval 5. (On the paper's mesh, full discharge,
    the outlet curves of the default and the paper mode differ by L2 5.8e-3, an eighth of the
    1x-2x mesh difference: results/benchmarks/flow_ladder.md.)"""
    outlet = {}
    for interval in (1, 5, 20):
        case = small_case("flat_binary_6_2", **{"momentum.viscosity_interval": interval})
        _, res = run(case, 3.0)
        outlet[interval] = res.outlet_volume.sum(axis=0)
        if interval == 20:
            assert res.stats["factorisations"] < 3000 / 10      # the skip skips
    err = {k: np.abs(outlet[k] / outlet[1] - 1.0) for k in (5, 20)}
    assert err[20][0] < 5e-3 and err[20][1] < 5e-3
    assert err[5][0] < 0.5 * err[20][0]


@pytest.mark.slow
def test_scene_6_2_full_discharge_conserves_species():
    """Scene 6.2 on the paper's 14 x 20 mesh (+4 air rows) with the paper's coefficients, to the
    end of the stagnant-zone model's discharge (about 45 s on one core). It stopped at 19.7 s on
    a negative species volume before the positivity-preserving species limiter."""
    case = load_case(f"{CASES}/flat_binary_6_2.yaml", {"mesh.headroom_cells": 4})
    grid = build_momentum_grid(case)
    model = build_model(case)
    res = simulate_momentum(case, grid, model, scene_coefficients(case),
                            model.discharge_end_time, (10.0, 30.0))
    initial, final, out, lost = balance(res)
    assert res.times[-1] == pytest.approx(model.discharge_end_time, abs=1e-9)
    assert np.all(np.abs(initial - final - out - lost) / initial < 1e-10)
    assert lost.sum() < 1e-6 * initial.sum()
    assert res.stats["species_phi_mismatch"] < 1e-10
    # bounded species: non-negative up to round-off of the cell volume (measured -1.6e-19 m^3
    # in cells emptied to round-off, 1e-16 of a cell), no clipping anywhere
    assert res.final.min() >= -1e-15 * grid.volume.max()
    dt = np.diff(np.concatenate([[0.0], res.times]))
    rate = res.outlet_volume.sum(axis=1) / dt
    early = res.times < 5.0
    assert np.allclose(rate[early], case.flow_rate, rtol=1e-2)


@pytest.mark.slow
def test_scene_6_1_courant_limited_full_discharge_runs_to_the_end():
    """Scene 6.1 on the paper's mesh with the step limited only by the Courant number
    (time.max_step_s = 1, about 12 s on one core). It stopped at t = 269 s on a species volume
    of -1.8e-16 m^3 in the axis cell above the outlet before phi was tied to the species every
    step (`tie_fraction`): the two had drifted apart by the round-off of the volume that had
    passed through that cell."""
    case = load_case(f"{CASES}/consistency_6_1.yaml", {"physics.flow_closure": "momentum",
                                                         "mesh.headroom_cells": 4,
                                                         "time.max_step_s": 1.0})
    grid = build_momentum_grid(case)
    model = build_model(case)
    end = 1.1 * model.discharge_end_time
    res = simulate_momentum(case, grid, model, None, end)
    initial, final, out, lost = balance(res)
    assert res.times[-1] == pytest.approx(end, abs=1e-9)
    assert res.stats["max_step_s"] > 4e-3                 # the Courant number, not 1e-3 s, limits
    assert np.all(np.abs(initial - final - out - lost) / initial < 1e-10)
    # the stagnant-zone model discharges 0.2707 of the 0.3119 m^3 fill (86.8%)
    assert out.sum() / initial.sum() == pytest.approx(0.2707 / 0.3119, rel=0.02)
    assert res.stats["species_phi_mismatch"] < 1e-12
    assert res.final.min() >= -1e-13 * grid.volume.max()


def test_two_rate_step_halves_the_momentum_solves_and_keeps_the_outlet():
    """momentum.cfl = 1 (the velocity field updated at Courant number 1, the transport in
    sub-steps at 1/2, `momentum.closure` "Time step") against 1/2, scene 6.3 on a 9 x 35 mesh
    (cut cells) over 60 s at the Courant-limited step: about half the momentum steps, sub-steps
    in almost all of them, every species conserved, and the outlet volume of each species the
    same to 1e-3 (measured 7.7e-5)."""
    runs = {}
    for cfl in (0.5, 1.0):
        case = small_case("conical_ternary_6_3", n_r=9, n_z=35,
                          **{"time.max_step_s": 1.0, "momentum.cfl": cfl})
        _, res = run(case, 60.0)
        initial, final, out, lost = balance(res)
        assert np.all(np.abs(initial - final - out - lost) < 1e-12 * initial)
        runs[cfl] = (res.stats, out)
    fast, slow = runs[1.0][0], runs[0.5][0]
    assert fast["steps"] < 0.6 * slow["steps"]
    assert fast["steps_with_transport_substeps"] > 0.8 * fast["steps"]
    assert fast["linear_solve"] == slow["linear_solve"] == "null-space band Cholesky"
    assert np.all(np.abs(runs[1.0][1] / runs[0.5][1] - 1.0) < 1e-3)
