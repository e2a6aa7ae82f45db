"""Stagnant-zone model: Nedderman's modified kinematic model as extended by the paper (eqs 3-5).

Every material point (r, z) starts to flow at its critical time T_c(r, z); material with t < T_c
is stagnant. Two mechanisms set T_c, and a point flows as soon as either has reached it:

1. Intermediate heights (paper eq 3): a point sink in a semi-infinite bed, with the outflow
   supplied by the dilation of the growing flowing zone,
       T_sink(r, z) = 2 pi B z^2 (drho/rho_fl) / Q * exp(r^2 / (4 B z)).
   Equivalently T_sink = (drho/rho_fl) z / (2 v) with v = Q/(4 pi B z) exp(-r^2/(4 B z)) the
   kinematic point-sink velocity, and the volume of the paraboloid {T_sink < t} is exactly
   Q t / (drho/rho_fl): eq 3 is the statement that dilation supplies the outflow.

2. Near the free surface (paper eqs 4 and 5): the top of the flow channel is a crater whose
   surface is a cone at the angle of repose phi, z = z_a(t) + r tan(phi), apex z_a on the axis,
   and the discharged volume balance Q t = V_vac(z_a) fixes z_a(t). V_vac is the fill volume
   above the crater surface, integrated exactly for any wall profile R(z) and any initial
   surface (`geometry.remaining_volume`), so eq 4 (flat-bottomed cylinder, crater spanning the
   whole radius: V = pi R^2 h + pi/3 R^3 tan phi), eq 5 (crater rim inside the conical section)
   and a heaped fill are one code path. A point is reached by the crater at
       T_crater(r, z) = V_vac(z - r tan phi) / Q.
   As in the paper (and Nedderman), the volume associated with the density change is omitted
   from this balance.

   T_c = min(T_sink, T_crater).

End of discharge. Material below the repose line through the outlet edge, z = (r - r_out) tan phi,
can never flow out (paper section 3 and Fig 1f): discharge ends when the crater surface reaches
that line, i.e. at apex height z_a,end = -r_out tan phi, and
       t_end = V_vac(z_a,end) / Q,      retained = fill volume - V_vac(z_a,end).
This is our reading of "the straight line at the material angle of repose, which intersects the
plane of the hopper outlet": the line through the edge of the orifice (material over the orifice
itself always drains). It gives retained material in a cone exactly when the paper's conditions
hold: when (pi/2 - a) < phi the line rises above the cone wall, and when the cone ends on a ledge
wider than the outlet (R_b > r_out) the ledge holds material; otherwise the hopper empties.
`retained_material_expected` states the paper's conditions independently for the tests.

Kinematic constant B: the paper takes the lower end of its fitted range, B = one particle
diameter, with the number-mean diameter of the mixture (`number_mean_diameter`).
Flow rate: controlled Q, or the free-fall correlation Q = 0.58 g^0.5 d_out^2.5 (tan a)^-0.35
(`free_fall_flow_rate`; no cone factor for a flat bottom).
"""

import warnings
from dataclasses import dataclass

import numpy as np

from continuum.hopper.geometry import fill_volume, remaining_volume, remaining_volumes

GRAVITY = 9.81  # m/s^2
# Uniform intervals of the crater-volume quadrature. The volumes are exact at any count: the
# quadrature splits at every kink of the integrand (`geometry.remaining_volumes`).
CRATER_INTERVALS = 16


def number_mean_diameter(diameters, weight_fractions):
    """Number-mean diameter (m) of a mixture of spheres given by size classes and weight
    fractions of equal solid density: number fractions are proportional to w_i / d_i^3."""
    d = np.asarray(diameters, dtype=float)
    n = np.asarray(weight_fractions, dtype=float) / d**3
    return float(np.sum(n * d) / np.sum(n))


def free_fall_flow_rate(outlet_diameter, half_angle=None, gravity=GRAVITY):
    """Volumetric free-fall discharge rate, m^3/s: 0.58 g^0.5 d_out^2.5, times (tan a)^-0.35 for
    a conical section of half-angle a (rad); `half_angle` None means flat-bottomed."""
    q = 0.58 * np.sqrt(gravity) * outlet_diameter**2.5
    if half_angle is not None and half_angle < 0.5 * np.pi:
        q *= np.tan(half_angle) ** -0.35
    return float(q)


def outlet_flow_rate(mode, hopper, flow_rate=None, gravity=GRAVITY):
    """Outlet volume rate, m^3/s: `controlled` returns `flow_rate` (warning if it exceeds the
    free-fall rate), `free_fall` the correlation, `closed` zero."""
    cone = None if hopper.cone_height == 0.0 else hopper.half_angle
    q_ff = free_fall_flow_rate(2.0 * hopper.outlet_radius, cone, gravity)
    if mode == "free_fall":
        return q_ff
    if mode == "closed":
        return 0.0
    if mode != "controlled":
        raise ValueError(f"outlet mode {mode!r}: expected controlled, free_fall or closed")
    if flow_rate is None or flow_rate < 0.0:
        raise ValueError("controlled outlet needs flow_rate >= 0 (m^3/s)")
    if flow_rate > q_ff:
        warnings.warn(f"controlled flow rate {flow_rate:.4g} m^3/s exceeds the free-fall rate "
                      f"{q_ff:.4g} m^3/s of this outlet", stacklevel=2)
    return float(flow_rate)


def sink_critical_time(r, z, B, flow_rate, dilation):
    """T_sink(r, z) of paper eq 3, s. `dilation` is drho/rho_fl. Infinite at z <= 0 except on
    the axis (the outlet plane only flows at the orifice)."""
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        t = 2.0 * np.pi * B * z**2 * dilation / flow_rate * np.exp(r**2 / (4.0 * B * z))
    return np.where(z > 0.0, t, np.where(r <= 0.0, 0.0, np.inf))


def sink_velocity(r, z, B, flow_rate):
    """Downward speed of the kinematic point sink, m/s: v = Q/(4 pi B z) exp(-r^2/(4 B z))."""
    return flow_rate / (4.0 * np.pi * B * z) * np.exp(-np.asarray(r) ** 2 / (4.0 * B * z))


def retained_material_expected(half_angle, repose_angle, cylinder_radius, outlet_radius,
                               cone_height, is_flat):
    """The paper's conditions (section 3) for material to be left when discharge ends: always
    for a flat bottom; for a cone, if (pi/2 - a) < phi or if (R_cyl - r_out) > H_con tan a (a
    ledge between the cone and a narrower outlet)."""
    if is_flat:
        return True
    steep_enough = (0.5 * np.pi - half_angle) < repose_angle
    ledge = (cylinder_radius - outlet_radius) > cone_height * np.tan(half_angle) * (1 + 1e-12)
    return bool(steep_enough or ledge)


@dataclass
class StagnantZoneModel:
    """Critical-time field of a scene. Build with `StagnantZoneModel.build(...)`."""

    hopper: object
    surface: object
    repose_angle: float   # rad
    B: float              # m
    flow_rate: float      # m^3/s
    dilation: float       # drho / rho_fl
    apex_table: np.ndarray    # crater apex heights z_a, decreasing, m
    vacated_table: np.ndarray # V_vac(z_a), increasing, m^3
    fill_volume: float        # m^3
    end_apex: float           # z_a at the end of discharge, m
    end_vacated: float        # V_vac at the end of discharge, m^3

    @classmethod
    def build(cls, hopper, surface, repose_angle, B, flow_rate, dilation, n_table=1200):
        v_fill = fill_volume(hopper, surface)
        tan_phi = np.tan(repose_angle)
        end_apex = -hopper.outlet_radius * tan_phi
        lowest = -hopper.cylinder_radius * tan_phi - 1e-9   # crater empties every r below this
        apex = np.linspace(surface.apex_height, lowest, n_table)
        remaining = remaining_volumes(hopper, surface, apex, repose_angle, CRATER_INTERVALS)
        vacated = np.maximum.accumulate(np.clip(v_fill - remaining, 0.0, v_fill))
        end_vacated = v_fill - remaining_volume(hopper, surface, end_apex, repose_angle,
                                                CRATER_INTERVALS)
        return cls(hopper, surface, repose_angle, B, flow_rate, dilation, apex, vacated,
                   v_fill, end_apex, end_vacated)

    # -- times --------------------------------------------------------------------------------
    @property
    def discharge_end_time(self):
        """Time at which no more material can leave, s."""
        return self.end_vacated / self.flow_rate

    @property
    def retained_volume(self):
        """Material volume left in the hopper when discharge ends, m^3."""
        return self.fill_volume - self.end_vacated

    @property
    def channel_reaches_surface_time(self):
        """Time at which the eq-3 paraboloid first reaches the initial free surface (on the axis), s."""
        return float(sink_critical_time(0.0, self.surface.apex_height, self.B, self.flow_rate,
                                        self.dilation))

    def crater_apex(self, t):
        """Crater apex height z_a(t), m, from Q t = V_vac(z_a); clipped at the end of discharge."""
        vac = np.minimum(np.asarray(t, dtype=float) * self.flow_rate, self.end_vacated)
        return np.interp(vac, self.vacated_table, self.apex_table)

    def crater_critical_time(self, r, z):
        """T_crater(r, z), s: when the repose-angle crater surface passes through (r, z).
        Infinite for points below the final repose line (never discharged)."""
        apex = np.asarray(z, dtype=float) - np.asarray(r, dtype=float) * np.tan(self.repose_angle)
        # apex_table decreases: interpolate on the reversed arrays
        vac = np.interp(apex, self.apex_table[::-1], self.vacated_table[::-1])
        return np.where(apex >= self.end_apex, vac / self.flow_rate, np.inf)

    def critical_time(self, r, z):
        """T_c(r, z) = min(T_sink, T_crater), s."""
        return np.minimum(sink_critical_time(r, z, self.B, self.flow_rate, self.dilation),
                          self.crater_critical_time(r, z))

    # -- boundaries ---------------------------------------------------------------------------
    def free_surface(self, r, t):
        """Height of the material-air interface at radius r and time t, m."""
        crater = self.crater_apex(t) + np.asarray(r, dtype=float) * np.tan(self.repose_angle)
        return np.minimum(self.surface.height(r), crater)

    def boundary_radius(self, z, t, n_r=2001):
        """Radius of the stagnant-zone boundary at heights z and time t, m: material at r below it
        flows (or has left), material beyond it is stagnant. T_c increases with r at fixed z, so
        this is the largest of n_r radii sampled evenly from the axis to the wall with T_c <= t.
        Equals the wall radius when the whole level flows or has emptied; 0 where nothing flows
        yet. One time; `boundary_radii` for many."""
        return self.boundary_radii(z, [t], n_r)[0]

    def boundary_radii(self, z, times, n_r=2001):
        """`boundary_radius` at heights z (m) for each of `times` (s): array (times, heights), m.
        T_c(r, z) is nondecreasing in r at fixed z (T_sink grows as exp(r^2/4Bz); the crater's
        apex z - r tan(phi) falls, and the vacated volume grows as it falls), so the moving samples
        are a prefix of the n_r radii: its end is found by bisection over the sample index (about
        log2(n_r) = 11 evaluations of T_c per height and time, vectorised over all of them),
        the same sample a scan of all n_r would give (tests/continuum/test_boundary_radii.py: equal
        to the scan on the paper scenes)."""
        z = np.atleast_1d(np.asarray(z, dtype=float))
        times = np.atleast_1d(np.asarray(times, dtype=float))
        s = np.linspace(0.0, 1.0, n_r)
        wall = np.broadcast_to(self.hopper.wall_radius(z)[None, :], (times.size, z.size))
        zz = np.broadcast_to(z[None, :], wall.shape)
        tt = np.broadcast_to(times[:, None], wall.shape)
        lo = np.full(wall.shape, -1)    # last sample known to move (-1: none known)
        hi = np.full(wall.shape, n_r)   # first sample known to be stagnant (n_r: none known)
        while True:
            open_ = np.nonzero(hi - lo > 1)
            if open_[0].size == 0:
                break
            mid = (lo[open_] + hi[open_]) // 2
            moving = self.critical_time(wall[open_] * s[mid], zz[open_]) <= tt[open_]
            lo[open_] = np.where(moving, mid, lo[open_])
            hi[open_] = np.where(moving, hi[open_], mid)
        return np.where(lo >= 0, wall * s[np.maximum(lo, 0)], 0.0)

    def level_width(self, height, times):
        """Flowing-zone width 2 r_b at `height` over `times`, m; NaN once the free surface at the
        wall has dropped below that height (the level no longer holds a stagnant annulus)."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        widths = 2.0 * self.boundary_radii(height, times)[:, 0]
        wall_r = float(self.hopper.wall_radius(height))
        below = self.free_surface(wall_r, times) < height
        return np.where(below, np.nan, widths)
