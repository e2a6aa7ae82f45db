"""Pseudo-viscosity of the granular bulk (paper section 4, eq 2b).

Granular pseudo-viscosity mu_gran per cell, in Pa s:

* stagnant, t < T_c (T_c the critical time of the stagnant-zone model at the cell centroid):
      mu_gran = mu_max                                   (paper: 1e6 Pa s, found by trial and error)
* flowing, t >= T_c: the Drucker-Prager / Schaeffer viscoplastic law
      mu_fl = p sin(phi_r) / (phi_max * 2 sqrt(I2D)),        2 sqrt(I2D) = |gamma_dot|,
  regularised and bounded,
      mu_fl = clip( p+ sin(phi_r) / (phi_max sqrt(|gamma_dot|^2 + gamma_reg^2)), mu_min, mu_max ),
  with p+ = max(p, 0) the bulk pressure (Pa), phi_r the angle of repose, |gamma_dot| the
  strain-rate magnitude sqrt(2 D':D') (1/s, D' the deviatoric strain-rate tensor).
* transition band: stagnant cells within `band_cells` face-neighbour steps of a flowing cell;
  in layer k = 1..n (k = 1 touches the flowing region) mu varies linearly from the mean flowing
  value to mu_max, mu = mu_mean + k/(n+1) (mu_max - mu_mean); mu_mean is the volume-weighted mean
  of mu_fl over the flowing cells holding material.

Bulk viscosity (paper eq 2b): mu_b = phi mu_gran + (1 - phi) mu_air, phi the solids fraction.

Choices the paper leaves open, and why:
* The factor 1/phi_max in mu_fl makes the *bulk* viscosity of packed flowing material,
  phi_max mu_fl, the Drucker-Prager value, so the bulk shear stress at yield is p sin(phi_r); eq 2b
  weights mu_gran by the solids fraction, and without the factor packed material would yield at
  phi_max sin(phi_r).
* gamma_reg (default 0.1 1/s) bounds mu_fl where the flowing material barely shears (the plug in
  the channel, the first step when u = 0), so that flowing cells stay much more fluid than
  stagnant ones; with gamma_reg -> 0 the cap mu_max alone would let a rigid plug form and the
  lagged (Picard-in-time) viscosity could lock the channel at t = 0.
* mu_min (default 1 Pa s) is a floor where p -> 0 at the free surface; there the material is
  liquid-like and avalanches into the channel, as the paper describes; the floor only keeps the
  momentum matrix well scaled.
* The band lies on the stagnant side of the T_c boundary, so the flowing region is exactly the
  T_c <= t region of the stagnant-zone model; the paper says only "thin"; one cell is the default.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class ViscosityParams:
    """Parameters of the pseudo-viscosity. Units: Pa s, rad, 1/s."""

    repose_angle: float            # rad, phi_r
    max_packing: float = 0.66      # phi_max
    mu_max: float = 1.0e6          # Pa s, stagnant material (paper section 4)
    mu_min: float = 1.0            # Pa s, floor of the flowing law
    mu_air: float = 1.8e-5         # Pa s
    gamma_reg: float = 0.1         # 1/s, strain-rate regularisation
    band_cells: int = 1            # width of the linear transition band, cells


@njit(cache=True)
def drucker_prager(p, gamma_dot, sin_phi, max_packing, gamma_reg, mu_min, mu_max):
    """Regularised, bounded Drucker-Prager pseudo-viscosity of flowing material, Pa s.
    p in Pa (negative values count as zero), gamma_dot = |gamma_dot| in 1/s."""
    pp = p if p > 0.0 else 0.0
    mu = pp * sin_phi / (max_packing * np.sqrt(gamma_dot * gamma_dot + gamma_reg * gamma_reg))
    if mu < mu_min:
        return mu_min
    if mu > mu_max:
        return mu_max
    return mu


@njit(cache=True)
def granular_viscosity(critical_time, t, phi, volume, p, gamma_dot, sin_phi, max_packing,
                       gamma_reg, mu_min, mu_max, band_cells, mu_gran, flowing):
    """Fill mu_gran (Pa s) and the flowing mask (1 where t >= T_c) of every cell; returns the
    volume-weighted mean flowing viscosity (Pa s; mu_max when nothing flows)."""
    n_z, n_r = phi.shape
    total = 0.0
    weight = 0.0
    for j in range(n_z):
        for i in range(n_r):
            if volume[j, i] > 0.0 and t >= critical_time[j, i]:
                flowing[j, i] = 1
                mu = drucker_prager(p[j, i], gamma_dot[j, i], sin_phi, max_packing, gamma_reg,
                                    mu_min, mu_max)
                mu_gran[j, i] = mu
                w = volume[j, i] * phi[j, i]
                total += w * mu
                weight += w
            else:
                flowing[j, i] = 0
                mu_gran[j, i] = mu_max
    mean = total / weight if weight > 0.0 else mu_max
    # Transition band: layers of stagnant cells at 1..band_cells steps from the flowing region.
    layer = np.zeros((n_z, n_r), dtype=np.int64)
    for j in range(n_z):
        for i in range(n_r):
            if flowing[j, i] == 1:
                layer[j, i] = -1          # flowing; 0 = stagnant, not yet reached
    for k in range(1, band_cells + 1):
        for j in range(n_z):
            for i in range(n_r):
                if layer[j, i] != 0 or volume[j, i] <= 0.0:
                    continue
                reached = False
                for dj, di in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                    jj, ii = j + dj, i + di
                    if 0 <= jj < n_z and 0 <= ii < n_r:
                        prev = layer[jj, ii]
                        if prev == -1 and k == 1:
                            reached = True
                        elif prev == k - 1 and prev > 0:
                            reached = True
                if reached:
                    layer[j, i] = -(k + 1)    # marked this pass; fixed below
        for j in range(n_z):
            for i in range(n_r):
                if layer[j, i] == -(k + 1):
                    layer[j, i] = k
                    mu_gran[j, i] = mean + k / (band_cells + 1.0) * (mu_max - mean)
    return mean


@njit(cache=True)
def bulk_viscosity(phi, mu_gran, mu_air, mu_b):
    """Paper eq 2b: mu_b = phi mu_gran + (1 - phi) mu_air, Pa s."""
    n_z, n_r = phi.shape
    for j in range(n_z):
        for i in range(n_r):
            mu_b[j, i] = phi[j, i] * mu_gran[j, i] + (1.0 - phi[j, i]) * mu_air


def pseudo_viscosity(params, critical_time, t, phi, volume, p, gamma_dot):
    """Cell fields (mu_gran, mu_b, flowing, mu_mean) at time t (s) for solids fraction phi, bulk
    pressure p (Pa) and strain-rate magnitude gamma_dot (1/s), all (n_z, n_r) arrays."""
    mu_gran = np.empty_like(phi)
    mu_b = np.empty_like(phi)
    flowing = np.zeros(phi.shape, dtype=np.int64)
    mean = granular_viscosity(critical_time, float(t), phi, volume, p, gamma_dot,
                              np.sin(params.repose_angle), params.max_packing, params.gamma_reg,
                              params.mu_min, params.mu_max, int(params.band_cells), mu_gran,
                              flowing)
    bulk_viscosity(phi, mu_gran, params.mu_air, mu_b)
    return mu_gran, mu_b, flowing.astype(bool), mean


def critical_time_field(model, grid):
    """T_c (s) of the stagnant-zone `model` that the momentum solver's pseudo-viscosity reads:
    at the cell centroids, (n_z, n_r), inf where the model never sets the material flowing."""
    return model.critical_time(grid.r_centroid, grid.z_centroid)
