"""outlet.csv, the outlet stream as a table (`continuum.io.outlet_table`)."""

import json

import numpy as np
import pytest

from continuum.io.case import load_case
from continuum.io.outlet_table import model_outlet, outlet_columns
from continuum.run import run_scene
from tests.conftest import scene_path


def test_model_outlet_is_q_until_the_end():
    """Q of bulk material until the end and nothing after: the interval the end falls in gets
    the share before it, the total is rho Q t_end."""
    edges, mass = model_outlet(2e-3, 600.0, 7.25, 10.0, 10)
    assert mass.shape == (10, 1)
    assert np.allclose(mass[:7, 0], 2e-3 * 600.0)
    assert mass[7, 0] == pytest.approx(0.25 * 2e-3 * 600.0)
    assert np.all(mass[8:] == 0.0)
    assert mass.sum() == pytest.approx(2e-3 * 600.0 * 7.25)


def test_columns_flow_total_and_fractions():
    edges = np.array([0.0, 1.0, 3.0, 4.0])
    mass = np.array([[1.0, 3.0], [2.0, 2.0], [0.0, 0.0]])
    names, rows = outlet_columns(edges, mass, ["a", "b"])
    assert names == ["t_start_s", "t_end_s", "discharged_mass_kg", "mass_flow_kg_s",
                     "mass_flow_a_kg_s", "mass_flow_b_kg_s", "weight_fraction_a",
                     "weight_fraction_b"]
    assert np.allclose(rows[:, 2], [4.0, 8.0, 8.0])            # running total
    assert np.allclose(rows[:, 3], [4.0, 2.0, 0.0])            # kg / s over each interval
    assert np.allclose(rows[:2, 6], [0.25, 0.5])
    assert np.isnan(rows[2, 6:]).all()                         # nothing left: no composition


def test_single_size_scene_table_holds_what_the_model_discharges(tmp_path):
    """Scene 6.1 with the kinematic closure runs no transport: its table is the stagnant-zone
    model's stream, and its total is the fill less what the model retains (the volume balance
    the model's end of discharge comes from), at the fill's bulk density."""
    summary = run_scene(scene_path("consistency_6_1"), tmp_path / "s.h5")
    table = np.genfromtxt(tmp_path / "outlet.csv", delimiter=",", names=True)
    stored = json.loads((tmp_path / "summary.json").read_text())
    assert stored["discharge_end_s"] == pytest.approx(summary["discharge_end_s"])
    case = load_case(scene_path("consistency_6_1"))
    rho = case.params["mixture"]["solid_density_kg_m3"] * case.fill_solids_fraction
    expected = rho * (summary["fill_volume_m3"] - summary["retained_volume_m3"])
    assert table["discharged_mass_kg"][-1] == pytest.approx(expected, rel=1e-8)   # 9 digits
    assert np.all(table["weight_fraction_mono"][table["mass_flow_kg_s"] > 0] == 1.0)
