"""Shared synthetic trajectories (Ornstein-Uhlenbeck cells of known coefficients), built once."""

import pytest

from coefficients.synthetic import ornstein_uhlenbeck_cell
from dem.trajectory import write_trajectory

# A binary cell in DEM-like units: d = 5.2 / 2.6 mm, gamma_dot = 10 1/s,
# D_i = sigma_i^2 tau_i = 9.0e-6 and 3.2e-6 m2/s.
BINARY = dict(n_particles=400, n_frames=2000, dt=1e-3, diameters=(5.2e-3, 2.6e-3),
              fractions=(0.2, 0.8), sigma=(0.03, 0.02), tau=(0.01, 0.008), shear_rate=10.0)


def true_diffusion(kw):
    return [s**2 * t for s, t in zip(kw["sigma"], kw["tau"])]


@pytest.fixture(scope="session")
def binary_shear_cell():
    return ornstein_uhlenbeck_cell(**BINARY, seed=12345)


def write_synthetic_cells(d, shear_cell):
    """The three trajectory files of a material into folder d: the plain shear cell, a cell with a
    known drift of the coarse species up a ln(gamma_dot) gradient of 10 1/m, and one with a known
    downward drift of the fines under gravity. Returns d."""
    write_trajectory(d / "shear.h5", shear_cell)
    write_trajectory(d / "grad.h5", ornstein_uhlenbeck_cell(
        **BINARY, log_shear_gradient=10.0, drift=[[0, 0, 4e-3], [0, 0, 0]],
        cell_kind="shear_gradient", seed=31))
    write_trajectory(d / "grav.h5", ornstein_uhlenbeck_cell(
        **BINARY, gravity=(0, 0, -9.80665), drift=[[0, 0, 0], [0, 0, -3e-3]],
        cell_kind="gravity", seed=32))
    return d
