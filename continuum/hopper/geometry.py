"""Hopper geometry: wall profile R(z), initial fill surface, and axisymmetric volume integrals.

Coordinates: z up from the outlet plane (m), r from the axis (m). The outlet is r <= r_out at z = 0.

Wall profile. A cylinder of radius R_cyl on top of an optional conical section of height H_con:
    R(z) = R_b + (R_cyl - R_b) z / H_con   for 0 <= z < H_con,      R(z) = R_cyl above,
with R_b the radius where the cone meets the outlet plane. Normally the cone closes on the outlet
(R_b = r_out); R_b > r_out is a flat annular ledge (an insert that narrows the outlet, paper
section 3). A flat-bottomed hopper has H_con = 0 and R_b = R_cyl. The hopper half-angle a has
tan a = (R_cyl - R_b) / H_con.

Material regions. Every region this code integrates is a solid of revolution described by an inner
and an outer radius at each height, {r_in(z) < r < r_out(z)}. The initial fill under a surface
S0(r) that does not rise away from the axis (flat, or a heap with its apex on the axis) is
{0 < r < min(R(z), S0^-1(z))}; a crater whose surface is a cone at the angle of repose with its
apex at z_a on the axis, z = z_a + r tan(phi), removes {r < (z - z_a)/tan(phi)}. So one volume
integral, `revolved_volume`, serves the hopper, the fill, the crater balance (paper eqs 4 and 5)
and the retained material, for any wall profile and either fill. It uses composite Gauss-Legendre
quadrature on a fine uniform z partition; the integrand is piecewise quadratic in z with a few
kinks, so the error is O(h^2) at the kinks only (below 1e-8 relative on the paper's hoppers with
the default 20000 intervals, checked in the tests against closed forms).
"""

from dataclasses import dataclass

import numpy as np

from common.jit import njit

GAUSS2_X = np.array([-1.0, 1.0]) / np.sqrt(3.0)   # 2-point Gauss-Legendre nodes on [-1, 1]


@dataclass(frozen=True)
class Hopper:
    """Axisymmetric cylinder-plus-cone hopper. All lengths in m."""

    cylinder_radius: float
    cylinder_height: float
    cone_height: float
    outlet_radius: float
    cone_bottom_radius: float  # R_b: equals outlet_radius when the cone closes on the outlet

    @property
    def top(self):
        """Height of the top of the cylindrical wall above the outlet plane, m."""
        return self.cone_height + self.cylinder_height

    @property
    def half_angle(self):
        """Cone half-angle a from the vertical, rad (pi/2 for a flat bottom)."""
        if self.cone_height == 0.0:
            return 0.5 * np.pi
        return np.arctan((self.cylinder_radius - self.cone_bottom_radius) / self.cone_height)

    def wall_radius(self, z):
        """R(z), m, for heights z (array) in [0, top]; the cylinder radius above."""
        z = np.asarray(z, dtype=float)
        if self.cone_height == 0.0:
            return np.full_like(z, self.cylinder_radius)
        frac = np.clip(z / self.cone_height, 0.0, 1.0)
        return self.cone_bottom_radius + (self.cylinder_radius - self.cone_bottom_radius) * frac

    def height_of_wall_radius(self, r):
        """Lowest z at which the wall radius exceeds r (inverse of R(z)), m; inf where r >= R_cyl."""
        r = np.asarray(r, dtype=float)
        if self.cone_height == 0.0 or self.cone_bottom_radius >= self.cylinder_radius:
            z = np.zeros_like(r)     # flat bottom, or a "cone" with vertical walls
        else:
            span = self.cylinder_radius - self.cone_bottom_radius
            z = self.cone_height * np.clip((r - self.cone_bottom_radius) / span, 0.0, 1.0)
        return np.where(r >= self.cylinder_radius, np.inf, z)

    def volume(self):
        """Exact volume of the hopper up to the top of the cylinder, m^3 (closed form)."""
        R, Rb, Hc = self.cylinder_radius, self.cone_bottom_radius, self.cone_height
        return np.pi * R**2 * self.cylinder_height + np.pi * Hc / 3.0 * (R**2 + R * Rb + Rb**2)


@dataclass(frozen=True)
class FillSurface:
    """Initial top surface of the fill: flat at `rim_height`, or a heap at the angle of repose with
    its rim on the wall at `rim_height` and its apex on the axis (paper section 6.3). Lengths in m."""

    rim_height: float
    heap_angle: float   # rad; 0 for a flat fill
    radius: float       # radius of the wall at the rim, m

    @property
    def apex_height(self):
        return self.rim_height + self.radius * np.tan(self.heap_angle)

    def height(self, r):
        """Surface height S0(r), m."""
        r = np.asarray(r, dtype=float)
        return self.rim_height + (self.radius - r) * np.tan(self.heap_angle)

    def radius_below(self, z):
        """Radius within which height z is below the surface, m: S0^-1(z) (inf below the rim)."""
        z = np.asarray(z, dtype=float)
        if self.heap_angle == 0.0:
            return np.where(z <= self.rim_height, np.inf, 0.0)
        r = self.radius - (z - self.rim_height) / np.tan(self.heap_angle)
        return np.where(z <= self.rim_height, np.inf, np.maximum(r, 0.0))


def quadrature_nodes(z0, z1, n_intervals):
    """Composite 2-point Gauss-Legendre nodes and weights on [z0, z1]."""
    edges = np.linspace(z0, z1, n_intervals + 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    half = 0.5 * (edges[1:] - edges[:-1])
    nodes = (mid[:, None] + half[:, None] * GAUSS2_X[None, :]).ravel()
    weights = np.repeat(half, 2)
    return nodes, weights


def revolved_volume(z0, z1, outer_radius, inner_radius=None, n_intervals=20000):
    """Volume of {z0 < z < z1, inner(z) < r < outer(z)}, m^3. `outer_radius(z)` and
    `inner_radius(z)` take arrays of heights; inner defaults to the axis."""
    if z1 <= z0:
        return 0.0
    z, w = quadrature_nodes(z0, z1, n_intervals)
    outer = np.maximum(outer_radius(z), 0.0)
    inner = np.zeros_like(z) if inner_radius is None else np.clip(inner_radius(z), 0.0, None)
    area = np.pi * np.maximum(outer**2 - np.minimum(inner, outer) ** 2, 0.0)
    return float(np.sum(w * area))


def fill_outer_radius(hopper, surface):
    """r_out(z) of the initial fill: inside the wall and below the fill surface."""
    return lambda z: np.minimum(hopper.wall_radius(z), surface.radius_below(z))


def fill_volume(hopper, surface, n_intervals=20000):
    """Volume of the initial fill, m^3, by quadrature."""
    return revolved_volume(0.0, surface.apex_height, fill_outer_radius(hopper, surface),
                           n_intervals=n_intervals)


def exact_fill_volume(hopper, surface):
    """Closed-form fill volume, m^3: the hopper up to the rim (cylinder above the cone) plus the
    heap cone. Valid when the rim is at or above the top of the cone (the scenes' case)."""
    R = hopper.cylinder_radius
    below_rim = hopper.volume() - np.pi * R**2 * (hopper.top - surface.rim_height)
    heap = np.pi / 3.0 * R**3 * np.tan(surface.heap_angle)
    return below_rim + heap


def crater_inner_radius(apex_height, repose_angle):
    """Inner radius r_in(z) of the material left under a repose-angle crater with apex at
    `apex_height` on the axis: the free surface is z = apex_height + r tan(repose_angle)."""
    tan_phi = np.tan(repose_angle)
    return lambda z: (np.asarray(z) - apex_height) / tan_phi


def remaining_volume(hopper, surface, apex_height, repose_angle, n_intervals=20000):
    """Volume of material left in the hopper under a repose-angle crater of apex `apex_height`, m^3."""
    return revolved_volume(0.0, surface.apex_height, fill_outer_radius(hopper, surface),
                           crater_inner_radius(apex_height, repose_angle), n_intervals=n_intervals)


def remaining_volumes(hopper, surface, apex_heights, repose_angle, n_intervals=20000):
    """`remaining_volume` for each apex height in `apex_heights`, m^3 (array). The fill's outer
    radius at the quadrature nodes does not depend on the apex, so it is evaluated once and the
    crater's inner radius, plain arithmetic, in a numba loop: the stagnant-zone model's 1200-apex
    table in ~10 ms instead of ~0.3 s of numpy calls. Same nodes, weights and integrand as
    `revolved_volume`; the sums differ from numpy's pairwise sums by round-off (tested)."""
    apex = np.ascontiguousarray(apex_heights, dtype=float)
    if surface.apex_height <= 0.0:
        return np.zeros_like(apex)
    z, w = quadrature_nodes(0.0, surface.apex_height, n_intervals)
    outer = np.maximum(fill_outer_radius(hopper, surface)(z), 0.0)
    return _crater_remaining(z, w, outer, apex, float(np.tan(repose_angle)))


@njit
def _crater_remaining(z, w, outer, apex, tan_phi):
    """sum_j w_j pi max(outer_j^2 - min(max((z_j - a)/tan_phi, 0), outer_j)^2, 0) per apex a."""
    out = np.empty(apex.size)
    for k in range(apex.size):
        total = 0.0
        for j in range(z.size):
            inner = min(max((z[j] - apex[k]) / tan_phi, 0.0), outer[j])
            total += w[j] * np.pi * max(outer[j] ** 2 - inner ** 2, 0.0)
        out[k] = total
    return out
