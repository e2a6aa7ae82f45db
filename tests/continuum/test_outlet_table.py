"""outlet.csv, the outlet stream as a table (`continuum.io.outlet_table`)."""

import json

import numpy as np
import pytest

from continuum.io.case import load_case
from continuum.io.outlet_table import model_outlet, outlet_columns, read_outlet_csv, write_outlet_csv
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
    assert read_outlet_csv(tmp_path / "outlet.csv")[0] == "consistency_6_1"


EDGES = np.array([0.0, 1.0, 3.0, 4.0])
MASS = np.array([[1.0, 3.0], [2.0, 2.0], [0.0, 0.0]])


def test_the_table_names_its_scene_and_reads_back(tmp_path):
    path = tmp_path / "outlet.csv"
    write_outlet_csv(path, EDGES, MASS, ["a", "b"], "my_scene")
    lines = path.read_text().splitlines()
    assert lines[0].endswith(",weight_fraction_b,scene")
    assert all(line.endswith(",my_scene") for line in lines[1:]) and len(lines) == 4
    scene, columns = read_outlet_csv(path)
    names, rows = outlet_columns(EDGES, MASS, ["a", "b"])
    assert scene == "my_scene" and list(columns) == names
    for k, name in enumerate(names):
        assert np.allclose(columns[name], rows[:, k], rtol=1e-8, equal_nan=True), name
    assert np.isnan(columns["weight_fraction_a"][2])              # an empty cell


def test_numpy_pandas_and_the_csv_module_read_it_as_they_are(tmp_path):
    """The scene is a column, not a comment line: a comment before the header would be taken for
    the header by genfromtxt(names=True) and by pandas' read_csv without options."""
    path = tmp_path / "outlet.csv"
    write_outlet_csv(path, EDGES, MASS, ["a", "b"], "my_scene")
    table = np.genfromtxt(path, delimiter=",", names=True)
    assert table.dtype.names[:3] == ("t_start_s", "t_end_s", "discharged_mass_kg")
    assert np.allclose(table["mass_flow_b_kg_s"], [3.0, 1.0, 0.0])
    strings = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert list(strings["scene"]) == ["my_scene"] * 3
    pandas = pytest.importorskip("pandas")
    frame = pandas.read_csv(path)
    assert list(frame["scene"]) == ["my_scene"] * 3
    assert np.allclose(frame["discharged_mass_kg"], [4.0, 8.0, 8.0])


def test_a_table_from_before_the_scene_column_reads_without_a_scene(tmp_path):
    path = tmp_path / "outlet.csv"
    path.write_text("t_start_s,t_end_s,mass_flow_kg_s\n0,1,2.5\n1,2,\n")
    scene, columns = read_outlet_csv(path)
    assert scene is None and list(columns) == ["t_start_s", "t_end_s", "mass_flow_kg_s"]
    assert columns["mass_flow_kg_s"][0] == 2.5 and np.isnan(columns["mass_flow_kg_s"][1])
