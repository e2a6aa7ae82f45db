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
and the retained material, for any wall profile and either fill.

Exact volumes. Every radius bounding these regions (the wall, the flat or heaped fill surface,
the crater line) is linear in z between a few kinks: the cone/cylinder junction, the rim of the
fill (a step for a flat fill), the heap apex, the crater apex, and the heights where two of them
cross. Between kinks, the area pi (r_out^2 - r_in^2) of a level is a quadratic in z, so a
2-point Gauss-Legendre rule, exact for cubics, integrates it exactly. The volume integrals
therefore split their quadrature at every kink (`LinearPieces` holds a profile with its kinks)
and are exact to round-off at any number of intervals (checked in the tests against closed forms,
with the kinks inside the intervals of the uniform partition). Integrating through a kink instead
would give an O(h^2) error there and, at a step, O(h): a flat fill whose rim fell inside a grid
row held 2.45e-4 too much (scene 6.2, rim at 0.51 m).
"""

from dataclasses import dataclass

import numpy as np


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


@dataclass(frozen=True)
class LinearPieces:
    """A radius profile r(z) (m) that is linear on each piece [edges[p], edges[p+1]] (m): `lo[p]`
    at the bottom of the piece and `hi[p]` at its top, as limits from inside the piece, so a step
    at an edge is allowed (the rim of a flat fill). Called with heights, it gives the profile;
    at an edge itself the piece below counts. The edges are the profile's kinks."""

    edges: np.ndarray   # (P + 1,) increasing, m
    lo: np.ndarray      # (P,) m
    hi: np.ndarray      # (P,) m

    def piece_of(self, z):
        """Index of the piece holding each height (the lowest or highest piece beyond the ends)."""
        p = np.searchsorted(self.edges, np.asarray(z, dtype=float), side="left") - 1
        return np.clip(p, 0, self.lo.size - 1)

    def line(self, z, p):
        """The line of piece p evaluated at z (beyond the piece too), m."""
        z = np.asarray(z, dtype=float)
        z0, z1 = self.edges[p], self.edges[p + 1]
        return self.lo[p] + (self.hi[p] - self.lo[p]) * (z - z0) / (z1 - z0)

    def __call__(self, z):
        return self.line(z, self.piece_of(z))

    def scaled(self, factor):
        """The profile times `factor`."""
        return LinearPieces(self.edges, factor * self.lo, factor * self.hi)

    def on(self, edges):
        """The same profile on the finer partition `edges` (which holds all of self.edges)."""
        edges = np.asarray(edges, dtype=float)
        p = self.piece_of(0.5 * (edges[1:] + edges[:-1]))
        return LinearPieces(edges, self.line(edges[:-1], p), self.line(edges[1:], p))

    def level_crossings(self, values):
        """Heights strictly inside a piece at which the profile equals one of `values` (m)."""
        v = np.asarray(values, dtype=float)[None, :]
        rise = (self.hi - self.lo)[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (v - self.lo[:, None]) / rise
        z = self.edges[:-1, None] + t * np.diff(self.edges)[:, None]
        return np.unique(z[(rise != 0.0) & (t > 0.0) & (t < 1.0)])

    def crossings(self, other):
        """Heights strictly inside a piece of both at which this profile and `other` cross, m."""
        edges = np.union1d(self.edges, other.edges)
        a, b = self.on(edges), other.on(edges)
        d_lo, d_hi = a.lo - b.lo, a.hi - b.hi
        cross = d_lo * d_hi < 0.0
        t = d_lo[cross] / (d_lo[cross] - d_hi[cross])
        return edges[:-1][cross] + t * np.diff(edges)[cross]

    def minimum(self, other):
        """The pointwise minimum of this profile and `other` (same span), with its kinks."""
        edges = np.union1d(np.union1d(self.edges, other.edges), self.crossings(other))
        a, b = self.on(edges), other.on(edges)
        return LinearPieces(edges, np.minimum(a.lo, b.lo), np.minimum(a.hi, b.hi))


def linear_pieces(radius, edges):
    """`radius(z)` (a function of arrays of heights, m) as LinearPieces on `edges`: each piece's
    line through the values at its quarter points, which is exact when the function is linear
    between consecutive edges. Checked at each piece's midpoint and next to its ends (1e-9 of
    its length in): a function that is not linear there (a kink missing from `edges`) is refused
    with ValueError."""
    edges = np.unique(np.asarray(edges, dtype=float))
    z0, h = edges[:-1], np.diff(edges)
    f1, f3 = (np.asarray(radius(z0 + s * h), dtype=float) for s in (0.25, 0.75))
    piece = LinearPieces(edges, f1 - 0.5 * (f3 - f1), f3 + 0.5 * (f3 - f1))
    scale = np.abs(f1) + np.abs(f3) + np.max(np.abs(edges))
    for s in (1e-9, 0.5, 1.0 - 1e-9):
        z = z0 + s * h
        bent = np.abs(np.asarray(radius(z), dtype=float) - piece.line(z, np.arange(h.size)))
        if np.any(bent > 1e-11 * scale):
            k = int(np.argmax(bent > 1e-11 * scale))
            raise ValueError(f"radius profile is not linear on [{edges[k]:.9g}, {edges[k + 1]:.9g}]"
                             " m: a kink is missing from the edges")
    return piece


def wall_profile(hopper, z_top):
    """R(z) on [0, z_top] as LinearPieces (kink: the cone/cylinder junction)."""
    edges = [0.0, z_top] + ([hopper.cone_height] if 0.0 < hopper.cone_height < z_top else [])
    return linear_pieces(hopper.wall_radius, edges)


def surface_profile(hopper, surface, z_top):
    """S0^-1(z), capped at the cylinder radius (the wall never reaches beyond it), on [0, z_top]
    as LinearPieces: kinks at the rim (a step for a flat fill), the apex and where a heap's
    surface passes the cylinder radius."""
    z = [0.0, z_top, surface.rim_height, surface.apex_height]
    if surface.heap_angle > 0.0:
        z.append(surface.rim_height
                 + (surface.radius - hopper.cylinder_radius) * np.tan(surface.heap_angle))
    z = np.asarray(z)
    return linear_pieces(lambda h: np.minimum(surface.radius_below(h), hopper.cylinder_radius),
                         z[(z >= 0.0) & (z <= z_top)])


def fill_profile(hopper, surface, z_top=None):
    """The fill's outer radius r_out(z) = min(R(z), S0^-1(z)) on [0, z_top] (default: the higher
    of the wall's top and the heap apex) as LinearPieces, with every kink: the wall's, the
    surface's and where the two cross."""
    z_top = max(hopper.top, surface.apex_height) if z_top is None else z_top
    return wall_profile(hopper, z_top).minimum(surface_profile(hopper, surface, z_top))


def partition_nodes(edges):
    """2-point Gauss-Legendre nodes and weights on every interval of the increasing `edges`."""
    edges = np.asarray(edges, dtype=float)
    mid = 0.5 * (edges[1:] + edges[:-1])
    half = 0.5 * (edges[1:] - edges[:-1])
    nodes = (mid[:, None] + half[:, None] * GAUSS2_X[None, :]).ravel()
    weights = np.repeat(half, 2)
    return nodes, weights


def quadrature_nodes(z0, z1, n_intervals, breaks=()):
    """Composite 2-point Gauss-Legendre nodes and weights on [z0, z1]: n_intervals equal
    intervals, each split further at the `breaks` that fall inside it (kinks of the integrand)."""
    edges = np.linspace(z0, z1, n_intervals + 1)
    breaks = np.asarray(breaks, dtype=float)
    edges = np.union1d(edges, breaks[(breaks > z0) & (breaks < z1)])
    return partition_nodes(edges)


def revolved_volume(z0, z1, outer_radius, inner_radius=None, n_intervals=20000, breaks=()):
    """Volume of {z0 < z < z1, inner(z) < r < outer(z)}, m^3. `outer_radius(z)` and
    `inner_radius(z)` take arrays of heights; inner defaults to the axis. The quadrature splits at
    `breaks`: exact to round-off when both radii are linear between breaks and every height
    where they cross, or where the inner one meets the axis, is among them."""
    if z1 <= z0:
        return 0.0
    z, w = quadrature_nodes(z0, z1, n_intervals, breaks)
    outer = np.maximum(outer_radius(z), 0.0)
    inner = np.zeros_like(z) if inner_radius is None else np.clip(inner_radius(z), 0.0, None)
    area = np.pi * np.maximum(outer**2 - np.minimum(inner, outer) ** 2, 0.0)
    return float(np.sum(w * area))


def fill_outer_radius(hopper, surface):
    """r_out(z) of the initial fill: inside the wall and below the fill surface."""
    return lambda z: np.minimum(hopper.wall_radius(z), surface.radius_below(z))


def fill_volume(hopper, surface, n_intervals=20000):
    """Volume of the initial fill, m^3, by quadrature split at the fill's kinks (exact)."""
    if surface.apex_height <= 0.0:
        return 0.0
    return revolved_volume(0.0, surface.apex_height, fill_outer_radius(hopper, surface),
                           n_intervals=n_intervals,
                           breaks=fill_profile(hopper, surface, surface.apex_height).edges)


def exact_fill_volume(hopper, surface):
    """Closed-form fill volume, m^3: the hopper up to the rim (cone frustum and cylinder) plus
    the heap cone over the cylinder. For a flat fill with its rim anywhere, or a heap whose rim
    is at or above the top of the cone (ValueError otherwise)."""
    if surface.heap_angle > 0.0 and surface.rim_height < hopper.cone_height:
        raise ValueError(f"exact_fill_volume: a heap with its rim at {surface.rim_height} m, inside "
                         f"the cone (below {hopper.cone_height} m), has no closed form here")
    return hopper_volume_below(hopper, surface.rim_height) + (
        np.pi / 3.0 * surface.radius**3 * np.tan(surface.heap_angle))


def hopper_volume_below(hopper, height):
    """Closed-form volume of the hopper below `height` (m, at most its top), m^3: the cone
    frustum from the outlet plane (R_b) to min(height, H_con), and the cylinder above."""
    Hc, Rb = hopper.cone_height, hopper.cone_bottom_radius
    zc = min(height, Hc)
    Rz = float(hopper.wall_radius(zc)) if Hc > 0.0 else Rb
    frustum = np.pi * zc / 3.0 * (Rb**2 + Rb * Rz + Rz**2)
    return frustum + np.pi * hopper.cylinder_radius**2 * max(height - Hc, 0.0)


def crater_inner_radius(apex_height, repose_angle):
    """Inner radius r_in(z) of the material left under a repose-angle crater with apex at
    `apex_height` on the axis: the free surface is z = apex_height + r tan(repose_angle)."""
    tan_phi = np.tan(repose_angle)
    return lambda z: (np.asarray(z) - apex_height) / tan_phi


def crater_kinks(profile, apex_height, repose_angle):
    """Heights where the material under a crater of apex `apex_height` has a kink, m: the fill's
    kinks, the apex (the crater line leaves the axis) and where the line meets the fill's outer
    radius."""
    line = crater_inner_radius(apex_height, repose_angle)
    inner = LinearPieces(profile.edges, line(profile.edges[:-1]), line(profile.edges[1:]))
    return np.concatenate([profile.edges, [apex_height], profile.crossings(inner)])


def remaining_volume(hopper, surface, apex_height, repose_angle, n_intervals=20000):
    """Volume of material left in the hopper under a repose-angle crater of apex `apex_height`,
    m^3, exact (quadrature split at every kink, `crater_kinks`)."""
    if surface.apex_height <= 0.0:
        return 0.0
    profile = fill_profile(hopper, surface, surface.apex_height)
    return revolved_volume(0.0, surface.apex_height, fill_outer_radius(hopper, surface),
                           crater_inner_radius(apex_height, repose_angle), n_intervals=n_intervals,
                           breaks=crater_kinks(profile, apex_height, repose_angle))


def remaining_volumes(hopper, surface, apex_heights, repose_angle, n_intervals=20000):
    """`remaining_volume` for each apex height in `apex_heights`, m^3 (array). The fill's outer
    radius is a line on each interval of the uniform partition merged with the fill's kinks; each
    interval is split where the crater line leaves the axis or meets that line, so every piece is
    integrated exactly (`crater_remaining`, numpy arrays over apexes and intervals: the
    stagnant-zone model's 1200-apex table in milliseconds, and no numba kernel, so a scene that
    runs no time loop does not pay numba's first-call set-up). Same volumes as
    `remaining_volume` to round-off (tested)."""
    apex = np.ascontiguousarray(apex_heights, dtype=float)
    if surface.apex_height <= 0.0:
        return np.zeros_like(apex)
    profile = fill_profile(hopper, surface, surface.apex_height)
    edges = np.union1d(np.linspace(0.0, surface.apex_height, n_intervals + 1), profile.edges)
    pieces = profile.on(edges)
    slope = (pieces.hi - pieces.lo) / np.diff(edges)
    return crater_remaining(edges, pieces.lo - slope * edges[:-1], slope, apex,
                            float(np.tan(repose_angle)))


def crater_remaining(edges, c0, c1, apex, tan_phi):
    """Per apex a (m): sum over intervals [e_j, e_j+1] (m) of the integral of
    pi max(o^2 - min(max((z - a)/tan_phi, 0), o)^2, 0) with o = c0_j + c1_j z, m^3, by 2-point
    Gauss on the interval split at z = a and where (z - a)/tan_phi = o (each piece then a
    quadratic). Arrays (apex, interval, piece, node); the terms are summed in order (interval,
    piece, node) by a running sum, so each volume is the same number a loop over them gives
    (tests/continuum/test_volumes.py: equal to the numba loop this replaced)."""
    g = 1.0 / np.sqrt(3.0)
    a = np.asarray(apex, dtype=float)[:, None]                       # (n_a, 1)
    if a.size == 0:
        return np.zeros(0)
    lo, hi = edges[None, :-1], edges[None, 1:]                       # (1, n_j)
    c0, c1 = c0[None, :], c1[None, :]
    inv = 1.0 / tan_phi
    with np.errstate(divide="ignore", invalid="ignore"):
        meet = np.where(inv != c1, (c0 + a / tan_phi) / (inv - c1), np.inf)
    first, second = np.minimum(a, meet), np.maximum(a, meet)
    has_first = (lo < first) & (first < hi)
    has_second = (lo < second) & (second < hi) & (second != first)
    shape = np.broadcast_shapes(a.shape, lo.shape)
    # cut points of each interval: lo, then first and second where inside, then hi (repeated to
    # fill four); piece s is [cuts[s], cuts[s + 1]], one of the interval's for s < pieces
    pieces = 1 + has_first.astype(int) + has_second.astype(int)
    cuts = np.empty(shape + (4,))
    cuts[..., 0] = lo
    cuts[..., 1] = np.where(has_first, first, np.where(has_second, second, hi))
    cuts[..., 2] = np.where(has_first & has_second, second, hi)
    cuts[..., 3] = hi
    terms = np.zeros(shape + (3, 2))
    for s in range(3):
        mid, half = 0.5 * (cuts[..., s] + cuts[..., s + 1]), 0.5 * (cuts[..., s + 1] - cuts[..., s])
        live = s < pieces
        for q, x in enumerate((-g, g)):
            z = mid + half * x
            o = np.maximum(c0 + c1 * z, 0.0)
            inner = np.minimum(np.maximum((z - a) / tan_phi, 0.0), o)
            terms[..., s, q] = np.where(live, half * np.pi * np.maximum(o * o - inner * inner, 0.0),
                                        0.0)
    return np.cumsum(terms.reshape(shape[0], -1), axis=1)[:, -1]
