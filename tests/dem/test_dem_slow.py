"""Long DEM runs (marked slow: `pytest -m slow tests/dem`): the default cell under MPI, the variants.

The default cell is the one the coefficients use: it must pass every check on 2 MPI ranks, keep
its fitted core rate within 20 % of the steady value 2U/h (see test_dem_run.py), and resolve the
velocity autocorrelation: dump interval below a tenth of its 1/e decay time.
"""

import shutil
from pathlib import Path

import numpy as np
import pytest

from dem import run_cell
from dem.trajectory import read_trajectory

MATERIALS = Path(__file__).resolve().parents[2] / "dem" / "materials"
pytestmark = [pytest.mark.slow, pytest.mark.liggghts,
              pytest.mark.skipif(shutil.which("liggghts") is None, reason="needs the liggghts binary")]


def _vacf_decay_time(traj):
    """1/e time (s) of the normalised autocorrelation of v_z (mean over grains in the core)."""
    p = traj.parameters
    vz = traj.velocity[:, :, 2]
    z = traj.position[:, :, 2].mean(axis=0)
    core = (z > p["core_z_min_m"]) & (z < p["core_z_max_m"])
    v = vz[:, core] - vz[:, core].mean(axis=0)
    n = len(v)
    c = np.array([np.mean(v[: n - k] * v[k:]) for k in range(min(200, n // 4))])
    below = np.nonzero(c / c[0] < np.exp(-1.0))[0]
    assert below.size, "autocorrelation did not decay within the lags computed"
    return below[0] * p["dump_interval_s"]


def test_default_binary_cell_on_two_ranks(tmp_path):
    out = tmp_path / "trajectory.h5"
    summary = run_cell(MATERIALS / "lytag_binary.yaml", out, size="default", n_procs=2)
    traj = read_trajectory(out)
    p = traj.parameters
    assert summary["n_procs"] == 2
    assert abs(p["shear_rate_s"] - p["apparent_shear_rate_s"]) <= 0.2 * p["apparent_shear_rate_s"]
    assert p["dump_interval_s"] < 0.1 * _vacf_decay_time(traj)


@pytest.mark.parametrize("cell_kind, direction", [("shear_gradient", 0), ("gravity", 2)])
def test_quick_variant_cells(tmp_path, cell_kind, direction):
    out = tmp_path / f"trajectory_{cell_kind}.h5"
    run_cell(MATERIALS / "lytag_binary.yaml", out, size="quick", cell_kind=cell_kind)
    p = read_trajectory(out, frames=slice(0, 1)).parameters
    assert p["cell_kind"] == cell_kind
    g = np.asarray(p["gravity_m_s2"])
    assert np.count_nonzero(g) == 1 and g[direction] != 0
    assert p["shear_rate_s"] > 0
