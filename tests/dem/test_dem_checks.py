"""The checks a DEM run must pass (dem.analysis.check_run), on measurement dicts: the steadiness
tolerance of a quick-size cell (a machinery test whose narrow box wanders) against the
production one, and the checks that are the same for both sizes."""

import numpy as np
import pytest

from dem import analysis
from dem.analysis import RunCheckError, check_run

PRESSURE = 1000.0   # Pa


def measured(halves=(40.0, 40.0), **changes):
    """A run that passes every check, with the sample halves' shear rates `halves` (1/s)."""
    m = {"solid_fraction": 0.58, "shear_rate_s": float(np.mean(halves)), "profile_max_deviation": 0.03,
         "shear_rate_halves_s": np.array(halves, float), "gap_halves_m": np.array([0.05, 0.05]),
         "wall_stress_Pa": PRESSURE}
    m.update(changes)
    return m


def check(m, size, cell_kind="shear"):
    z = np.full((3, 10), 0.02)
    check_run(m, 10, 10, z, PRESSURE, cell_kind, (0.0, 0.05), size)


def test_production_tolerance_is_unchanged():
    assert analysis.STEADY_TOLERANCE == 0.10
    assert analysis.steady_tolerance("default") == 0.10
    assert analysis.steady_tolerance("quick") == analysis.QUICK_STEADY_TOLERANCE == 0.30


def test_the_quick_chains_2_rank_cell_passes_at_quick_size_only():
    """44.02 / 38.67 1/s: the 2-rank quick lytag_binary cell that failed the README's chain,
    12.9 % apart."""
    m = measured((44.02, 38.67))
    check(m, "quick")
    with pytest.raises(RunCheckError, match=r"not steady: shear rate 44.02 1/s in the first half "
                                            r"of the sample, 38.67 1/s in the second \(allowed "
                                            r"difference 10% for a default-size cell\)"):
        check(m, "default")


@pytest.mark.parametrize("halves, quick_ok", [
    ((40.0, 36.5), True),     # 9.2 %: passes both
    ((40.0, 35.5), True),     # 11.9 %: a quick cell's wander
    ((40.0, 29.0), False),    # 31.9 %: beyond the quick tolerance
    ((40.0, 20.0), False),    # a bed that jammed into a plug in the second half
])
def test_quick_steadiness_boundary(halves, quick_ok):
    rel = abs(halves[0] - halves[1]) / np.mean(halves)
    if quick_ok:
        check(measured(halves), "quick")
    else:
        with pytest.raises(RunCheckError, match="allowed difference 30% for a quick-size cell"):
            check(measured(halves), "quick")
    if rel <= 0.10:
        check(measured(halves), "default")
    else:
        with pytest.raises(RunCheckError, match="not steady"):
            check(measured(halves), "default")


@pytest.mark.parametrize("changes, message", [
    ({"solid_fraction": 0.45}, "core solid fraction 0.450 outside the dense range"),
    ({"profile_max_deviation": 0.2}, "core profile not linear"),
    ({"gap_halves_m": np.array([0.05, 0.052])}, "not steady: wall gap"),
    ({"wall_stress_Pa": 1100.0}, "top-wall normal stress"),
])
def test_other_checks_are_the_same_for_both_sizes(changes, message):
    for size in ("quick", "default"):
        with pytest.raises(RunCheckError, match=message):
            check(measured(**changes), size)


def test_variant_cells_are_not_checked_for_steadiness():
    check(measured((40.0, 20.0)), "default", cell_kind="gravity")
