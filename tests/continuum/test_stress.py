"""Stability stress tests of the kinematic closure (issue 7 item 5); the full matrix is
`benchmarks/stress_matrix.py` (results/benchmarks/stress.md). Each run must end with bounded
fields and conserved species (the matrix's `check_bounds`: species volumes >= -1e-13 of the
largest cell, compositions in [0, 1], solids fraction <= phi_max, conservation to 1e-10), or
with a clear refusal. The slow group runs a few of the matrix's cases in full."""

import pytest

from benchmarks.stress_matrix import (
    B62,
    B63,
    CASES,
    P63,
    check_bounds,
    run_case,
    times100,
)
from continuum.errors import CaseError
from continuum.hopper.grid import build_grid
from continuum.io.case import load_case
from continuum.kinematic.discharge import simulate_kinematic
from continuum.kinematic.kernel import SEGREGATION_MIN_MATERIAL
from continuum.run import build_model
from continuum.species.coefficients import scene_coefficients
from tests.conftest import scene_path


def test_coefficients_x100_on_6_3_pass_the_nearly_empty_cell():
    # Regression: at t = 28.63 s the axis cell above the channel top held 1e-18 m^3 (1e-15 of a
    # cell) as species volumes of +-1e-16, compositions of +-100; the segregation fluxes they
    # drove broke positivity at every step length and the loop stalled with dt -> 1e-30.
    case = load_case(scene_path(B63), times100(P63))
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
    model = build_model(case)
    res = simulate_kinematic(case, grid, model, scene_coefficients(case), 35.0)
    assert res.times[-1] == pytest.approx(35.0)
    problems, cons, m_min, _, _ = check_bounds(case, grid, res)
    assert problems == []
    assert SEGREGATION_MIN_MATERIAL * grid.volume.max() > 1e-18   # that cell is now left out


def test_cfl_beyond_one_is_refused_at_validation_naming_the_field():
    with pytest.raises(CaseError, match=r"time\.cfl = 1\.5 is not allowed: a number in \(0\.0, 1\.0\]"):
        load_case(scene_path(B62), {"time.cfl": 1.5})


def test_forced_step_far_above_the_courant_limit_is_reduced():
    row = run_case(B62, {"time.cfl": 1.0, "time.max_step_s": 1.0, "time.end_time_s": 20.0})
    assert row["outcome"] == "ok", row["message"]
    assert '"max_step"' not in row["step_limited_by"]        # 1 s never was the active bound


SLOW = ["6.2 cfl 1.0, max_step 1 s", "6.2 coefficients x100, cfl 1.0", "6.2 mesh 4x",
        "tall-narrow (6.2 mixture, 0.15 x 1.5 m, outlet 0.03 m)", "wide-shallow (6.2 mixture, 2.0 x 0.3 m)",
        "outlet 0.54 m in a 0.55 m hopper", "6.3 coefficients x100",
        "steep cone (6.3, cone 2.0 m, half-angle 10 deg)", "shallow cone (6.3, cone 0.1 m, half-angle 74 deg)"]


@pytest.mark.slow
@pytest.mark.parametrize("name", SLOW)
def test_stress_case_bounded_and_conserving(name):
    scene, overrides = next((s, o) for n, s, o, _ in CASES if n == name)
    row = run_case(scene, overrides)
    assert row["outcome"] == "ok", row["message"]
    assert row["conservation_error"] <= 1e-10
    assert row["discharged_fraction_of_model"] == pytest.approx(1.0, rel=1e-5)
