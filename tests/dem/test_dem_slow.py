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


def _third_rates(traj):
    """Fitted shear rate (1/s) in the lower, middle and upper third of the core."""
    p = traj.parameters
    z, ux = traj.position[:, :, 2].ravel(), traj.velocity[:, :, 0].ravel()
    edges = np.linspace(p["core_z_min_m"], p["core_z_max_m"], 4)
    return [-np.polyfit(z[(z >= a) & (z < b)], ux[(z >= a) & (z < b)], 1)[0] for a, b in zip(edges[:-1], edges[1:])]


@pytest.mark.parametrize("cell_kind", ["shear_gradient", "gravity"])
def test_quick_variant_cells_flow_everywhere(tmp_path, cell_kind):
    # the variant cells must shear across the whole core (no plug riding with the bottom wall):
    # before the gravity cell was tilted, its lower half moved with the wall; a gradient cell with
    # a stress-ratio span of 0.1 jammed its low-stress side
    out = tmp_path / f"trajectory_{cell_kind}.h5"
    run_cell(MATERIALS / "lytag_binary.yaml", out, size="quick", cell_kind=cell_kind)
    traj = read_trajectory(out)
    p = traj.parameters
    assert p["cell_kind"] == cell_kind
    g = np.asarray(p["gravity_m_s2"])
    material = p["material_yaml"]
    rates = _third_rates(traj)
    assert min(rates) > 0.5 * p["shear_rate_s"], rates
    if cell_kind == "shear_gradient":
        assert g[0] > 0 and g[1] == g[2] == 0
        assert rates[2] > rates[0]          # the high-stress (top) side shears faster
    else:
        assert g[2] < 0 and g[0] == pytest.approx(-float(material.split("gravity_tilt_friction:")[1].split()[0]) * -g[2])
        # tilted so that tau/p is the same on both walls: bottom wall p + rho_b g_z gap
        rho_b = p["solid_fraction"] * p["solid_density_kg_m3"]
        mu_top = p["shear_stress_top_Pa"] / p["pressure_Pa"]
        mu_bottom = p["shear_stress_bottom_Pa"] / (p["pressure_Pa"] + rho_b * -g[2] * p["gap_m"])
        assert mu_bottom == pytest.approx(mu_top, rel=0.1)
