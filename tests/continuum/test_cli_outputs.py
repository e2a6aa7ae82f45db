"""The continuum command line end to end on a paper scene: result files complete, self-describing,
atomic; the closing summary printed."""

import json
import subprocess
import sys

import h5py
import yaml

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
    assert (tmp_path / "flat_binary_6_2.xdmf").exists()
    assert not list(tmp_path.glob("*.partial"))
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
    assert summary["species_conservation_max_relative_error"] < 1e-10
    assert summary["lost_through_top_mass_kg"] < 1e-6 * summary["retained_mass_kg"]
    with h5py.File(out) as f:
        assert f["solver"].attrs["closure"] == "momentum"
        snap = f["snapshots/000"]
        assert {"p", "mu", "u_r", "u_z", "composition"} <= set(snap)
        assert f["snapshots/000/p"].attrs["unit"] == "Pa"
