"""Shared synthetic trajectories (Ornstein-Uhlenbeck cells of known coefficients), built once."""

import pytest

from coefficients.synthetic import ornstein_uhlenbeck_cell

# A binary cell in DEM-like units: d = 5.2 / 2.6 mm, gamma_dot = 10 1/s,
# D_i = sigma_i^2 tau_i = 9.0e-6 and 3.2e-6 m2/s.
BINARY = dict(n_particles=400, n_frames=2000, dt=1e-3, diameters=(5.2e-3, 2.6e-3),
              fractions=(0.2, 0.8), sigma=(0.03, 0.02), tau=(0.01, 0.008), shear_rate=10.0)


def true_diffusion(kw):
    return [s**2 * t for s, t in zip(kw["sigma"], kw["tau"])]


@pytest.fixture(scope="session")
def binary_shear_cell():
    return ornstein_uhlenbeck_cell(**BINARY, seed=12345)
