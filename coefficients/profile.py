"""Mean velocity profile, shear rate and fluctuating velocities in a sheared DEM cell.

Geometry (see dem/trajectory.py): flow along x, velocity gradient along z, walls normal to z.

Mean profile. The core [z_min, z_max] is split into bins of width ~ one mean diameter. In each
bin the mixture's mean velocity is the particle-volume-weighted average over all frames and all
particles whose centre is in the bin,

    U(z_b) = sum_n V_n v_n / sum_n V_n,   V_n = pi d_n^3 / 6,

which is the solids-volume-flux velocity the continuum calls the bulk velocity u_b. The profile is
evaluated at any height by linear interpolation between bin centres (constant beyond the outer
centres). A steady state is assumed: the profile is one time average over the trajectory.

Fluctuating velocity: v'_n(t) = v_n(t) - U(z_n(t)), all three components, the profile taken at the
particle's current height. Taking the profile at the current height (not at the time origin)
keeps v'_x free of the mean shear advection that would otherwise make <v'_x v'_x> grow without
bound (Taylor dispersion).

Shear rate: gamma_dot = dU_x/dz from a least-squares polynomial fit of the binned U_x(z) in the
core, weighted by the sampled volume per bin. Degree 1 (a single shear rate) for the plain
shear cell; degree 3 for the cells with a shear-rate gradient, whose mean log-gradient
G = d ln(gamma_dot)/dz is the least-squares slope of ln(gamma_dot(z)) from the same fit. The shear rate
is fitted from the measured profile, never taken from the wall speeds: the wall bands slip.

Wall bands: particles within ~2 diameters of a wall are layered and slower; they are excluded by
keeping only particles whose centre lies in the core. The trajectory's /parameters attributes
core_z_min_m, core_z_max_m define the core when present; otherwise it is the span of particle
centres minus `wall_band_diameters` largest diameters at each end.

Pitfalls: bins with no samples are dropped from the interpolation and the fit; a profile from a
short trajectory carries noise that ends up in v' (a small bias in <v'^2>, of order the
profile's standard error squared).
"""

import numpy as np

WALL_BAND_DIAMETERS = 2.0


def core_bounds(position, diameter, parameters, wall_band_diameters=WALL_BAND_DIAMETERS):
    """(z_min, z_max) of the analysed core in m (see the module docstring)."""
    if "core_z_min_m" in parameters and "core_z_max_m" in parameters:
        return float(parameters["core_z_min_m"]), float(parameters["core_z_max_m"])
    z = position[..., 2]
    band = wall_band_diameters * float(np.max(diameter))
    z_lo, z_hi = float(np.min(z.mean(axis=0))), float(np.max(z.mean(axis=0)))
    if z_hi - z_lo <= 2 * band:
        raise ValueError("the cell is too thin to leave a core after removing the wall bands")
    return z_lo + band, z_hi - band


def in_core(z, z_min, z_max):
    """Boolean mask of samples whose height is in the core."""
    return (z >= z_min) & (z <= z_max)


def binned_profile(position, velocity, diameter, z_min, z_max, bin_width=None):
    """Volume-weighted mean velocity per z bin over all frames.

    Returns (z_centres (n_bins,) m, u (n_bins, 3) m/s, weight (n_bins,) m3 sampled volume).
    Bins without samples are dropped.
    """
    if bin_width is None:
        bin_width = float(np.mean(diameter))
    n_bins = max(2, int(round((z_max - z_min) / bin_width)))
    edges = np.linspace(z_min, z_max, n_bins + 1)
    z = position[..., 2].ravel()
    volume = np.broadcast_to(np.pi * diameter**3 / 6.0, position.shape[:2]).ravel()
    index = np.searchsorted(edges, z, side="right") - 1
    keep = (index >= 0) & (index < n_bins)
    index, volume = index[keep], volume[keep]
    weight = np.bincount(index, weights=volume, minlength=n_bins)
    u = np.empty((n_bins, 3))
    for a in range(3):   # three components, not a loop over particles
        u[:, a] = np.bincount(index, weights=volume * velocity[..., a].ravel()[keep],
                              minlength=n_bins)
    filled = weight > 0
    centres = 0.5 * (edges[:-1] + edges[1:])
    return centres[filled], u[filled] / weight[filled, None], weight[filled]


def profile_at(z, z_centres, u):
    """Mean velocity (..., 3) at heights z by linear interpolation of the binned profile."""
    out = np.empty(np.shape(z) + (3,))
    for a in range(3):
        out[..., a] = np.interp(z, z_centres, u[:, a])
    return out


def fluctuating_velocity(position, velocity, z_centres, u):
    """v' = v - U(z(t)), shape (n_frames, n_particles, 3), m/s."""
    return velocity - profile_at(position[..., 2], z_centres, u)


def fit_shear_rate(z_centres, u_x, weight, degree=1):
    """Polynomial fit of U_x(z); returns numpy Polynomial p with p.deriv() = gamma_dot(z) (1/s)."""
    if len(z_centres) < degree + 1:
        raise ValueError("too few filled bins to fit the shear-rate profile")
    z_ref = 0.5 * (z_centres[0] + z_centres[-1])
    fit = np.polynomial.Polynomial.fit(z_centres - z_ref, u_x, degree, w=np.sqrt(weight))
    poly = fit.convert()
    # shift back to absolute z: p(z) = q(z - z_ref)
    return poly(np.polynomial.Polynomial([-z_ref, 1.0]))


def mean_shear_rate(poly, z_min, z_max):
    """Core-averaged shear rate (U_x(z_max) - U_x(z_min)) / (z_max - z_min), 1/s."""
    return float((poly(z_max) - poly(z_min)) / (z_max - z_min))


def mean_log_shear_gradient(poly, z_min, z_max, n=201):
    """Mean d ln(gamma_dot)/dz over the core, 1/m: the least-squares slope of ln|gamma_dot(z)|
    against z on a uniform grid (exact for an exponential shear-rate profile). None if the
    shear rate changes sign in the core (no logarithm)."""
    z = np.linspace(z_min, z_max, n)
    rate = poly.deriv(1)(z)
    if np.any(rate <= 0) and np.any(rate >= 0):
        return None
    return float(np.polyfit(z, np.log(np.abs(rate)), 1)[0])
