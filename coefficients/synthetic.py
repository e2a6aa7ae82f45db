"""Synthetic shear-cell trajectories with known transport coefficients (tests, benchmarks).

Each particle's fluctuating velocity is an isotropic Ornstein-Uhlenbeck process,

    du' = -u'/tau_i dt + sqrt(2 sigma_i^2 / tau_i) dW,

sampled exactly at spacing dt: u'(t + dt) = a u'(t) + sqrt(1 - a^2) sigma_i xi, a = exp(-dt/tau_i).
Its autocorrelation is sigma_i^2 exp(-|t|/tau_i), so the diffusion coefficient of species i is
D_i = sigma_i^2 tau_i (m2/s) in every direction, and the Einstein MSD tends to 2 D_i t.

The particle velocity adds a mean shear profile along x and an optional constant drift w_i per
species: v = (U_x(z), 0, 0) + w_i + u'. With gamma_dot(z) = gamma_0 exp(k (z - z_c)),

    U_x(z) = gamma_0 (exp(k (z - z_c)) - 1) / k      (U_x = gamma_0 (z - z_c) for k = 0),

so d ln(gamma_dot)/dz = k exactly: the "shear_gradient" cell. Positions are integrated with the
trapezoid rule from the sampled velocities (x with the profile at the current height).
Particles move freely in z (no walls); the analysis keeps those that stay in the core.

Same seed, same trajectory.
"""

import numpy as np

from common.jit import njit
from dem.trajectory import Trajectory


@njit
def _integrate(u0, noise, a, b, drift, z0, x0, y0, dt, gamma0, k, z_c):
    """OU recursion and trapezoid positions; loops over frames and particles in compiled code."""
    n_frames, n, _ = noise.shape
    vel = np.empty((n_frames, n, 3))
    pos = np.empty((n_frames, n, 3))
    for p in range(n):
        u = u0[p].copy()
        x, y, z = x0[p], y0[p], z0[p]
        prev = np.zeros(3)
        for f in range(n_frames):
            if f > 0:
                for c in range(3):
                    u[c] = a[p] * u[c] + b[p] * noise[f, p, c]
            if k == 0.0:
                ux = gamma0 * (z - z_c)
            else:
                ux = gamma0 * (np.exp(k * (z - z_c)) - 1.0) / k
            v = np.empty(3)
            v[0] = ux + drift[p, 0] + u[0]
            v[1] = drift[p, 1] + u[1]
            v[2] = drift[p, 2] + u[2]
            if f > 0:
                x += 0.5 * dt * (prev[0] + v[0])
                y += 0.5 * dt * (prev[1] + v[1])
                z += 0.5 * dt * (prev[2] + v[2])
                # re-evaluate the profile at the new height for the stored velocity
                if k == 0.0:
                    ux = gamma0 * (z - z_c)
                else:
                    ux = gamma0 * (np.exp(k * (z - z_c)) - 1.0) / k
                v[0] = ux + drift[p, 0] + u[0]
            for c in range(3):
                vel[f, p, c] = v[c]
                prev[c] = v[c]
            pos[f, p, 0], pos[f, p, 1], pos[f, p, 2] = x, y, z
    return pos, vel


def ornstein_uhlenbeck_cell(n_particles=400, n_frames=2000, dt=1e-3, diameters=(5e-3,),
                            fractions=None, sigma=(0.03,), tau=(0.01,), drift=None,
                            shear_rate=10.0, log_shear_gradient=0.0, gap_diameters=20.0,
                            gravity=(0.0, 0.0, 0.0), cell_kind="shear", seed=12345):
    """A synthetic trajectory (dem.trajectory.Trajectory) with D_i = sigma_i^2 tau_i.

    diameters, sigma (m/s), tau (s), drift ((n_species, 3) m/s) are per species; fractions are
    number fractions (equal by default). Units SI throughout.
    """
    rng = np.random.default_rng(seed)
    n_species = len(diameters)
    fractions = np.full(n_species, 1.0 / n_species) if fractions is None else np.asarray(fractions)
    counts = np.floor(fractions * n_particles).astype(int)
    counts[0] += n_particles - counts.sum()
    species = np.repeat(np.arange(n_species), counts).astype(np.int32)
    diameter = np.asarray(diameters, dtype=float)[species]
    d_ref = max(diameters)
    lz = gap_diameters * d_ref
    box = np.array([10 * d_ref, 10 * d_ref, lz])
    sig = np.asarray(sigma, dtype=float)[species]
    a = np.exp(-dt / np.asarray(tau, dtype=float))[species]
    b = np.sqrt(1.0 - a**2) * sig
    w = np.zeros((n_species, 3)) if drift is None else np.asarray(drift, dtype=float)
    u0 = rng.standard_normal((n_particles, 3)) * sig[:, None]
    noise = rng.standard_normal((n_frames, n_particles, 3))
    x0, y0 = rng.uniform(0, box[0], n_particles), rng.uniform(0, box[1], n_particles)
    z0 = rng.uniform(3 * d_ref, lz - 3 * d_ref, n_particles)
    pos, vel = _integrate(u0, noise, a, b, w[species], z0, x0, y0, dt, float(shear_rate),
                          float(log_shear_gradient), 0.5 * lz)
    params = {
        "species_names": [f"s{i}" for i in range(n_species)] if n_species > 1 else ["mono"],
        "species_diameters_m": np.asarray(diameters, dtype=float),
        "solid_density_kg_m3": 2500.0, "shear_rate_s": float(shear_rate), "pressure_Pa": 1000.0,
        "solid_fraction": 0.58, "core_z_min_m": 2 * d_ref, "core_z_max_m": lz - 2 * d_ref,
        "gravity_m_s2": np.asarray(gravity, dtype=float), "dem_timestep_s": dt / 100,
        "dump_interval_s": dt, "material_yaml": "synthetic", "material_sha256": "0" * 64,
        "cell_kind": cell_kind,
    }
    return Trajectory(time=np.arange(n_frames) * dt, step=np.arange(n_frames) * 100,
                      position=pos, velocity=vel, species=species, diameter=diameter,
                      box_edges=box, parameters=params)
