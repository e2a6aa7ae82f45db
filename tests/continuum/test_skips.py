"""Skips of the kinematic closure (issue 7 item 4): each gives the same answer as not skipping.

- single-size scene: no species equations (`run.needs_transport`); the transport run with one
  species gives the stagnant-zone model's outlet stream, which is what the skip reports;
- a zero coefficient skips its part of the segregation flux kernel (per mechanism); exact;
- all coefficients zero skip the strain-rate and segregation kernels altogether; exact;
- stagnant or empty rows (no flow, no crater cut) are not updated by the species step; exact.
("Exact" is bitwise equality of the arrays; a skipped term is a sum of exact zeros.) Snakemake
rerunning only the stages whose inputs changed is tested in tests/test_workflow.py
(`test_editing_a_scene_reruns_only_that_scene`).
"""

import dataclasses

import numpy as np
import pytest

from continuum.hopper.geometry import FillSurface, Hopper
from continuum.hopper.grid import build_grid
from continuum.io.case import load_case
from continuum.kinematic.discharge import kinematic_step_fields, simulate_kinematic
from continuum.run import build_model, needs_transport
from continuum.species.coefficients import Coefficients, scene_coefficients
from continuum.species.segregation import (
    mechanisms,
    segregation_fluxes,
    segregation_fluxes_reference,
    strain_rate,
)
from continuum.species.transport import (
    compositions_into,
    species_step,
    species_step_into,
)
from tests.conftest import scene_path

MONO = {"mixture.species": ["mono"], "mixture.diameters_m": [0.0039], "mixture.weight_fractions": [1.0],
        "fill.composition": "uniform", "physics.diffusion_m2_s": [4.0e-8],
        "physics.shear_segregation_m2_s": [1.0e-6], "physics.percolation_m2_s": [0.0]}


def setup(name, overrides=None):
    case = load_case(scene_path(name), overrides)
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
    return case, grid, build_model(case)


def test_single_size_scene_runs_no_transport_and_the_transport_would_give_the_model_stream():
    case, grid, model = setup("flat_binary_6_2", MONO)
    assert not needs_transport(case)
    # not skipping: the species equations with one species
    res = simulate_kinematic(case, grid, model, scene_coefficients(case), 1.05 * model.discharge_end_time)
    assert res.stats["segregation_kernels_run"] is False     # one species: no segregation either
    t = np.concatenate([[0.0], res.times])
    vol = np.concatenate([[0.0], np.cumsum(res.outlet_volume[:, 0])])
    # the skip reports the model's stream: Q until the end of discharge, then nothing (to the
    # 1e-6 of the tabulated cell volumes under the crater, as in test_transport)
    assert vol[-1] == pytest.approx(model.end_vacated, rel=1e-6)
    window = (5.0, 0.9 * model.discharge_end_time)
    v0, v1 = np.interp(window, t, vol)
    assert (v1 - v0) / (window[1] - window[0]) == pytest.approx(case.flow_rate, rel=1e-3)
    assert res.final.sum() == pytest.approx(model.fill_volume - model.end_vacated, abs=1e-6 * model.fill_volume)


def random_state(n_k, seed, shape=(30, 40)):
    rng = np.random.default_rng(seed)
    g = build_grid(Hopper(0.2, 0.5, 0.1, 0.02, 0.2), FillSurface(0.5, 0.0, 0.2), *shape)
    c = rng.dirichlet(np.ones(n_k), size=g.shape).transpose(2, 0, 1).copy()
    gamma = rng.uniform(0.0, 20.0, g.shape)
    active = (rng.uniform(size=g.shape) > 0.3) & (g.volume > 0)
    return rng, g, c, gamma, active


@pytest.mark.parametrize("n_k", [2, 3, 4])
@pytest.mark.parametrize("scaled", [False, True])
@pytest.mark.parametrize("zero", ["none", "diffusion", "shear", "percolation", "diffusion+shear",
                                  "shear+percolation", "all"])
def test_zero_coefficient_skips_its_flux_part_exactly(n_k, scaled, zero):
    rng, g, c, gamma, active = random_state(n_k, 7 + n_k)
    D, S, P = rng.uniform(0, 1e-7, n_k), rng.uniform(0, 1e-6, n_k), rng.uniform(0, 1e-9, n_k)
    if "diffusion" in zero or zero == "all":
        D[:] = 0.0
    if "shear" in zero or zero == "all":
        S[:] = 0.0
    if "percolation" in zero or zero == "all":
        P[:] = 0.0
    assert mechanisms(D, S, P) == (bool(D.any()), bool(S.any()), bool(P.any()))
    d = rng.uniform(1e-3, 8e-3, n_k)
    fast = segregation_fluxes(c, gamma, active, g.area_r, g.area_z, g.dr, g.dz, D, S, P, d, scaled)
    reference = segregation_fluxes_reference(c, gamma, active, g.area_r, g.area_z, g.dr, g.dz,
                                             D, S, P, d, scaled)
    for a, b in zip(fast, reference):
        assert np.array_equal(a, b)
    if zero != "all":
        assert max(np.abs(fast[0]).max(), np.abs(fast[1]).max()) > 0.0   # something to compare


class Forced(Coefficients):
    """Coefficients that claim not to be all zero: the segregation kernels run on zeros."""
    all_zero = False


def test_all_zero_coefficients_skip_the_segregation_kernels_exactly():
    over = {"physics.diffusion_m2_s": [0.0, 0.0], "physics.shear_segregation_m2_s": [0.0, 0.0],
            "physics.percolation_m2_s": [0.0, 0.0]}
    case, grid, model = setup("flat_binary_6_2", over)
    co = scene_coefficients(case)
    assert co.all_zero
    end = 0.5 * model.discharge_end_time
    skipped = simulate_kinematic(case, grid, model, co, end)
    forced = Forced(**{f.name: getattr(co, f.name) for f in dataclasses.fields(co)})
    run = simulate_kinematic(case, grid, model, forced, end)
    assert skipped.stats["segregation_kernels_run"] is False and run.stats["segregation_kernels_run"] is True
    assert np.array_equal(skipped.times, run.times)
    assert np.array_equal(skipped.outlet_volume, run.outlet_volume)
    assert np.array_equal(skipped.final, run.final)


def discharge_state(name, fraction, overrides=None):
    """The inputs of one species step at `fraction` of the discharge, as the time loop builds them."""
    case, grid, model = setup(name, overrides)
    co = scene_coefficients(case)
    t = fraction * model.discharge_end_time
    m = simulate_kinematic(case, grid, model, co, t).final
    dt = 0.01
    f = kinematic_step_fields(case, grid, model, t, dt)
    M, M_new, loss, flowing = f["M"], f["M_new"], f["loss"], f["flowing"]
    F_r, F_z, target, weights = f["F_r"], f["F_z"], f["target"], f["weights"]
    gamma = strain_rate(F_r, F_z, grid.area_r, grid.area_z, grid.r_centers, grid.dr, grid.dz, flowing)
    active = flowing & (M > 0.0) & (M_new > 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(M > 0.0, m / np.where(M > 0.0, M, 1.0), 0.0)
    d = np.asarray(case.params["mixture"]["diameters_m"], float)
    J_r, J_z = segregation_fluxes(c, gamma, active, grid.area_r, grid.area_z, grid.dr, grid.dz,
                                  co.diffusion, co.shear_segregation, co.percolation, d, co.scaled)
    moving = flowing | (loss > 0.0)
    rows = max(int(np.nonzero(moving.any(axis=1))[0].max()) + 1, target + 1)
    return m, M, loss, F_r, F_z, J_r, J_z, target, weights, dt, rows


@pytest.mark.parametrize("name,fraction", [("flat_binary_6_2", 0.5), ("flat_binary_6_2", 0.9),
                                           ("conical_ternary_6_3", 0.7)])
def test_stagnant_and_empty_rows_are_not_updated_and_that_changes_nothing(name, fraction):
    m, M, loss, F_r, F_z, J_r, J_z, target, weights, dt, rows = discharge_state(name, fraction)
    n_k, n_z, n_r = m.shape
    assert rows < n_z                      # the state has rows above the flow to skip
    every_row, outlet = species_step(m, M, loss, F_r, F_z, J_r, J_z, target, weights, dt)
    c, has = np.zeros(m.shape), np.zeros((n_z, n_r), dtype=np.bool_)
    compositions_into(m, M, c, has)
    m_new, out_k = np.full(m.shape, np.nan), np.zeros(n_k)
    species_step_into(m, c, has, loss, F_r, F_z, J_r, J_z, target, weights, dt, rows,
                      np.zeros((n_k, n_z, n_r + 1)), np.zeros((n_k, n_z + 1, n_r)), m_new, out_k,
                      np.zeros(n_k))
    assert np.array_equal(m_new, every_row)
    assert np.array_equal(out_k, outlet)
    assert np.array_equal(m_new[:, rows:], m[:, rows:])   # the skipped rows kept their volumes
