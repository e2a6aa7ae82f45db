"""The continuum command line end to end on a paper scene: result files complete, self-describing,
atomic; the closing summary printed."""

import json
import subprocess
import sys

import h5py
import numpy as np
import pytest
import yaml

from continuum.io.outlet_table import read_outlet_csv
from tests.conftest import REPO, scene_path


def test_run_writes_complete_self_describing_results(tmp_path):
    out = tmp_path / "flat_binary_6_2.h5"
    proc = subprocess.run([sys.executable, "-m", "continuum", "run", str(scene_path("flat_binary_6_2")),
                           "--out", str(out), "--quiet"], cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "discharge ends at" in proc.stdout and "outlet composition" in proc.stdout
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in ("discharge_end_s", "channel_reaches_surface_s", "retained_mass_kg",
                "outlet_crossing_times_s", "outlet_segregation_index", "coefficients"):
        assert key in summary
    assert summary["species_conservation_max_relative_error"] < 1e-10
    assert summary["warnings"] == []              # always there, empty for the paper's scene
    assert (tmp_path / "flat_binary_6_2.xdmf").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [      # no partial file or folder
        "flat_binary_6_2.h5", "flat_binary_6_2.xdmf", "outlet.csv", "summary.json"]
    # the XDMF names the HDF5 file by its final name, not the staged one
    assert 'flat_binary_6_2.h5:/' in (tmp_path / "flat_binary_6_2.xdmf").read_text()
    assert "partial" not in (tmp_path / "flat_binary_6_2.xdmf").read_text()
    # before the run: the cost estimate on stderr
    assert "flat_binary_6_2: mesh 14 x 20 = 280 cells, about" in proc.stderr
    table = np.genfromtxt(tmp_path / "outlet.csv", delimiter=",", names=True)
    assert table.dtype.names == ("t_start_s", "t_end_s", "discharged_mass_kg", "mass_flow_kg_s",
                                 "mass_flow_coarse_kg_s", "mass_flow_fine_kg_s",
                                 "weight_fraction_coarse", "weight_fraction_fine", "scene")
    assert read_outlet_csv(tmp_path / "outlet.csv")[0] == "flat_binary_6_2"
    with h5py.File(out) as f:
        # the table is the HDF5 outlet record: the same intervals, flows and fractions
        assert np.allclose(table["t_end_s"], f["outlet/sample_edges"][1:], rtol=1e-8)
        assert np.allclose(table["mass_flow_coarse_kg_s"], f["outlet/mass_flow"][:, 0], rtol=1e-8)
        w = f["outlet/weight_fraction"][:, 1]
        assert np.array_equal(np.isnan(table["weight_fraction_fine"]), np.isnan(w))
        assert np.allclose(table["weight_fraction_fine"], w, rtol=1e-8, equal_nan=True)
    # its running total is what the summary says left the hopper
    assert table["discharged_mass_kg"][-1] == pytest.approx(summary["discharged_mass_kg"], rel=1e-8)
    assert np.allclose(np.cumsum(table["mass_flow_kg_s"] * (table["t_end_s"] - table["t_start_s"])),
                       table["discharged_mass_kg"], rtol=1e-7)
    with h5py.File(out) as f:
        params = yaml.safe_load(f["case"].attrs["parameters_yaml"])
        assert params["name"] == "flat_binary_6_2" and params["mesh"]["n_r"] == 14
        assert f.attrs["code_version"]
        for name in ("stagnant/critical_time", "outlet/mass_flow", "outlet/weight_fraction",
                     "grid/volume", "inventory/initial_mass"):
            assert "unit" in f[name].attrs, name
        assert len(f["snapshots"]) == 10
        assert json.loads(f["solver"].attrs["statistics_json"])["steps"] > 0
        assert json.loads(f["coefficients"].attrs["provenance_json"])["mode"] == "paper"
        assert json.loads(f["timing"].attrs["timing_json"])["wall_time_s"] > 0
        assert json.loads(f.attrs["warnings_json"]) == []
    # same input, same summary file: it is kept in git, so it holds no wall times
    again = tmp_path / "again"
    proc = subprocess.run([sys.executable, "-m", "continuum", "run", str(scene_path("flat_binary_6_2")),
                           "--out", str(again / "flat_binary_6_2.h5"), "--quiet"], cwd=REPO,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert (again / "summary.json").read_bytes() == (tmp_path / "summary.json").read_bytes()


def test_momentum_closure_runs_through_the_same_pipeline(tmp_path):
    out = tmp_path / "m.h5"
    proc = subprocess.run([sys.executable, "-m", "continuum", "run", str(scene_path("flat_binary_6_2")),
                           "--out", str(out), "--quiet", "--set", "physics.flow_closure=momentum",
                           "--set", "time.end_time_s=1.0", "--set", "report.boundary_times_s=[0.5, 1.0]",
                           "--set", "mesh.headroom_cells=2"],
                          cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["flow_closure"] == "momentum"
    # one second of a 57 s discharge: pulled at Q throughout, not stopped
    assert summary["flow_discharge_end_s"] is None
    assert summary["flow_outlet_rate_within_1pct_of_Q_until_s"] == 1.0
    assert "momentum flow has not stopped by the end of the run" in proc.stdout
    # the flow's own width at the tracked level, sampled over the run: the channel reaches the
    # surface at 0.37 s, so the model's width is defined and compared over the last 0.6 s
    assert summary["flow_width_compared_until_s"] > 0.9
    assert summary["flow_width_rel_error_max"] < 1.0
    assert 0.0 <= summary["flow_stagnant_speed_ratio_max"] < 1e-2
    assert summary["species_conservation_max_relative_error"] < 1e-10
    assert summary["lost_through_top_mass_kg"] < 1e-6 * summary["retained_mass_kg"]
    with h5py.File(out) as f:
        assert f["solver"].attrs["closure"] == "momentum"
        snap = f["snapshots/000"]
        assert {"p", "mu", "u_r", "u_z", "composition"} <= set(snap)
        assert f["snapshots/000/p"].attrs["unit"] == "Pa"
        assert f["flow/width"].attrs["unit"] == "m" and len(f["flow/time"]) > 100
        assert np.all(np.diff(f["flow/time"][()]) > 0.0)


def test_flow_results_read_the_end_and_the_rate_off_the_outlet_series():
    from types import SimpleNamespace

    from continuum.run import flow_results
    Q, dt = 2e-3, 0.5
    edges = np.arange(0.0, 30.0 + dt / 2, dt)                 # 60 intervals
    rate = np.full(60, Q)
    rate[40] = 0.995 * Q                                      # within 1%
    rate[44] = 0.98 * Q                                       # leaves 1% at 22 s
    rate[48:] = np.linspace(0.6, 0.0, 12) * Q                 # last above Q/2: [24.5, 25)
    case = SimpleNamespace(flow_rate=Q)
    model = SimpleNamespace(discharge_end_time=25.0)
    out = flow_results(case, edges, rate * dt, model)
    assert out["flow_discharge_end_s"] == 25.5                # the end of the first interval below
    assert out["flow_discharge_end_rel_to_model"] == pytest.approx(0.02)
    assert out["flow_outlet_rate_within_1pct_of_Q_until_s"] == 22.0


def test_summary_writes_undefined_numbers_as_null(tmp_path):
    from continuum.io.results import write_summary
    path = tmp_path / "summary.json"
    write_summary(path, {"a": float("nan"), "b": [1.0, float("inf")], "c": {"d": np.float64("nan")}})
    assert json.loads(path.read_text()) == {"a": None, "b": [1.0, None], "c": {"d": None}}
    assert "NaN" not in path.read_text()


def test_a_hopper_that_drains_completely_has_no_retained_composition(tmp_path):
    """6.3's cone closes on the outlet: everything leaves (the round-off left behind gave weight
    fractions 1.37, -0.70, 0.33 of 7e-17 kg before)."""
    from continuum.run import run_scene
    summary = run_scene(scene_path("conical_ternary_6_3"), tmp_path / "r.h5")
    assert summary["retained_mass_kg"] < 1e-9 * summary["discharged_mass_kg"]
    assert set(summary["retained_weight_fractions"].values()) == {None}
    fill = summary["fill_weight_fractions"]
    assert sum(fill.values()) == pytest.approx(1.0) and min(fill.values()) > 0.3
