"""Fill compositions: the two ways segregation-tester compartments map onto the hopper radius.
Checked against the exact ring areas of a cylinder (pi r^2 shares), not against the code's own
arithmetic. Each cell takes the overlap-weighted blend of the compartments it spans, so the shares
are exact on any mesh (tests/continuum/test_volumes.py checks single cells and the scenes)."""

import pytest

from continuum.hopper.fill import initial_composition
from continuum.hopper.grid import build_grid
from continuum.io.case import load_case
from tests.conftest import scene_path


def coarse_share(widths, n_r=200):
    """Share of the fill volume holding the axis compartment of a two-compartment fill."""
    case = load_case(scene_path("flat_binary_6_2"), {
        "mesh.n_r": n_r, "mesh.n_z": 2, "fill.compartment_widths": widths,
        "fill.compartment_weight_fractions": [[1.0, 0.0], [0.0, 1.0]]})
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
    c = initial_composition(case, grid)
    material = grid.volume * grid.fill
    return float((c[0] * material).sum() / material.sum())


@pytest.mark.parametrize("n_r", [7, 200])
@pytest.mark.parametrize("widths, exact", [("equal_radius", 0.25), ("equal_area", 0.5)])
def test_compartment_widths_match_ring_areas(widths, exact, n_r):
    # two compartments split at r/R = 1/2 (equal radius: a quarter of the area inside) or at
    # r/R = 1/sqrt(2) (equal area: half); exact on a coarse mesh as on a fine one
    assert coarse_share(widths, n_r) == pytest.approx(exact, rel=1e-12)


def test_equal_area_fill_mean_is_the_compartment_mean():
    # equal shares of the cross-section: the fill's mean composition is the plain mean of the
    # compartments (as the tester's equal compartments hold equal masses)
    rows = [[0.1, 0.9], [0.2, 0.8], [0.4, 0.6], [0.6, 0.4], [0.7, 0.3]]
    case = load_case(scene_path("flat_binary_6_2"), {
        "mesh.n_r": 9, "mesh.n_z": 2, "fill.compartment_widths": "equal_area",
        "fill.compartment_weight_fractions": rows})
    grid = build_grid(case.hopper, case.surface, *case.mesh_shape)
    c = initial_composition(case, grid)
    material = grid.volume * grid.fill
    assert (c[0] * material).sum() / material.sum() == pytest.approx(0.4, rel=1e-12)
