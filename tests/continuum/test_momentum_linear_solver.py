"""The coupled momentum solve by band LU and by SuperLU gives the same flow, and the default
"auto" takes SuperLU when the band would be large (`momentum.BANDED_MAX_BYTES`)."""

import numpy as np

import continuum.momentum as momentum
from continuum.momentum import MomentumSolver
from continuum.viscosity import ViscosityParams
from tests.continuum.test_momentum_flow import PHI_MAX, Q, REPOSE, RHO_S, scene_6_1


def run(linear_solver, steps=40):
    grid, model, _, phi = scene_6_1()
    tc = model.critical_time(grid.r_centroid, grid.z_centroid)
    solver = MomentumSolver(grid, RHO_S, ViscosityParams(REPOSE, PHI_MAX), tc, Q,
                            linear_solver=linear_solver)
    for k in range(steps):
        F_r, F_z, *_ = solver.step(phi, k * 1e-3, 1e-3)
    return solver, F_r, F_z


def test_band_lu_and_superlu_agree():
    _, F_r_band, F_z_band = run("banded")
    _, F_r_lu, F_z_lu = run("splu")
    assert np.allclose(F_r_band, F_r_lu, rtol=1e-8, atol=1e-12 * Q)
    assert np.allclose(F_z_band, F_z_lu, rtol=1e-8, atol=1e-12 * Q)


def test_auto_switches_to_superlu_for_a_large_band(monkeypatch):
    small, *_ = run("auto", steps=2)
    assert small.linear_solver == "auto"           # kept the band LU
    monkeypatch.setattr(momentum, "BANDED_MAX_BYTES", 1.0)
    large, F_r, F_z = run("auto")
    assert large.linear_solver == "splu"
    _, F_r_band, F_z_band = run("banded")
    assert np.allclose(F_r, F_r_band, rtol=1e-8, atol=1e-12 * Q)
    assert np.allclose(F_z, F_z_band, rtol=1e-8, atol=1e-12 * Q)
