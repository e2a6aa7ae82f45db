"""Direct (non-equilibrium) segregation drift: species velocity relative to the mixture.

In a cell with a driving gradient, the mean drift of species i relative to the mixture along a
unit direction n is measured frame by frame among the particles in the core,

    r_i(t) = <v . n>_{i, core}(t) - W(t),   W(t) = sum_core V_m v_m . n / sum_core V_m,

(W the solids-volume-weighted mixture velocity, V_m = pi d_m^3 / 6), then averaged over frames;
its standard error comes from B consecutive time blocks (coefficients/greenkubo.py). Unlike the
Green-Kubo sample, every particle in the core on a frame counts on that frame, so particles that
drift out of the core are not selected against.

Inverting the flux forms of coefficients/estimators.py with w_i = r_i:

- cell with an imposed shear-rate gradient (n = z): S_i - S_bar = r_i / G, with
  G = d ln(gamma_dot)/dz averaged over the core (coefficients/profile.py);
- cell with gravity g across the gap (n = g_hat): P_i - P_bar = d_bar r_i, rescaled by
  |g_standard| / |g_cell| (P is linear in the driving force) to compare with the Green-Kubo P at
  standard gravity. Where the gravity cell also has a shear-rate gradient G_g, the shear part
  (S_i - S_bar) G_g measured in the shear-gradient cell is subtracted first when available.

Assumptions and pitfalls: the drift is measured while the composition is still nearly uniform,
so the diffusive counter-flux -D_i grad c_i / c_i is small; a long run towards the segregated
steady state biases r_i towards zero. Block errors assume blocks longer than the velocity
correlation time. Units: r_i in m/s; S and P differences in m2/s.
"""

import numpy as np

from coefficients.greenkubo import block_mean_and_error, block_slices


def core_composition(position, diameter, species, n_species, z_min, z_max):
    """Time-averaged volume fraction of each species among the core's solids, (n_species,)."""
    core = (position[..., 2] >= z_min) & (position[..., 2] <= z_max)
    volume = np.pi * diameter**3 / 6.0
    per_species = np.array([(core[:, species == s] * volume[species == s]).sum()
                            for s in range(n_species)])
    return per_species / per_species.sum()


def relative_drift(position, velocity, diameter, species, n_species, z_min, z_max,
                   direction=(0.0, 0.0, 1.0), n_blocks=8):
    """Mean drift r_i along `direction` relative to the mixture; returns (mean, stderr), (n_species,) m/s."""
    n = np.asarray(direction, dtype=np.float64)
    n = n / np.linalg.norm(n)
    core = (position[..., 2] >= z_min) & (position[..., 2] <= z_max)      # (frames, particles)
    vn = velocity @ n                                                     # (frames, particles)
    volume = np.pi * diameter**3 / 6.0
    mix = (core * volume * vn).sum(axis=1) / (core * volume).sum(axis=1)  # (frames,)
    rel = np.empty((position.shape[0], n_species))
    for s in range(n_species):   # loop over species, each vectorised over frames and particles
        mask = core[:, species == s]
        count = mask.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            rel[:, s] = (mask * vn[:, species == s]).sum(axis=1) / count - mix
    blocks = np.array([np.nanmean(rel[b], axis=0) for b in block_slices(len(rel), n_blocks)])
    return block_mean_and_error(blocks)


def difference_from_mixture(values, errors, composition):
    """X_i - sum_j c_j X_j with its error, errors of the X_j taken as independent."""
    values, errors, c = (np.asarray(x, dtype=np.float64) for x in (values, errors, composition))
    weights = np.eye(len(c)) - c[None, :]             # row i: delta_ij - c_j
    return weights @ values, np.sqrt((weights**2) @ errors**2)


def agreement(a, a_err, b, b_err, n_sigma=2.0):
    """True if |a - b| <= n_sigma * sqrt(a_err^2 + b_err^2) (None if anything is missing)."""
    if any(x is None or not np.isfinite(x) for x in (a, a_err, b, b_err)):
        return None
    return bool(abs(a - b) <= n_sigma * np.hypot(a_err, b_err))
