"""Stress state of the fill at rest (paper section 5, Fig 3): the initial pressure field.

Vertical stress sigma_v (compressive, Pa) by slice balances, as functions of height z:
* cylinder (Janssen), y = depth below the fill surface,
      sigma_v = rho_b g D / (4 K mu_w) (1 - exp(-4 K mu_w y / D));
* cone (Walker-type slice of half-angle a, h = height above the virtual apex),
      d sigma_v / dh = n sigma_v / h - rho_b g,   n = 2 (K (1 + mu_w / tan a) - 1),
  from the vertical balance of a slice with wall normal stress K sigma_v and wall friction
  mu_w K sigma_v; solved in closed form and matched to the Janssen value at the transition:
      sigma_v = rho_b g h / (n - 1) (1 - (h / h_t)^(n - 1)) + sigma_t (h / h_t)^n
  (n = 1: sigma_v = h (sigma_t / h_t + rho_b g ln(h_t / h))).
Full tensor (axisymmetric, r-z plane plus hoop), uniform across each slice except the shear:
    sigma_zz = sigma_v,  sigma_rr = sigma_tt = K sigma_v  (cone_K in the cone),
    tau_rz = (r / R(z)) (R / 2) (rho_b g + d sigma_v / dz),
the shear that makes the axial equilibrium d sigma_zz/dz + (1/r) d(r tau_rz)/dr = -rho_b g hold
exactly (sign: tau_rz > 0 is the wall holding the material up); at the cylinder wall it is the
Janssen wall friction mu_w K sigma_v. Mean normal stress p0 = (sigma_zz + 2 K sigma_v) / 3.
The major and minor principal directions in the r-z plane follow from (sigma_rr, sigma_zz,
tau_rz); in the cone the wall support steepens the vertical-stress gradient, so the shear and
the rotation of the principal axes change where the geometry switches, as in Fig 3.

A heaped fill (paper section 6.3) enters the cylinder as a surcharge: y is measured from the
equivalent flat surface, the rim plus one third of the heap height (same volume).

With a single K the cone exponent n can be negative (K = 0.4, mu_w = 0.3 and a = 29 deg in scene
6.3 give n = -0.77): the walls then support less than the slice weight and sigma_v grows
towards the outlet as h^n. Walker's discharge ("passive") distribution factors, K > 1 in the
cone, give n > 1 and a stress falling to zero at the apex; `cone_K` sets the cone's own ratio.

Defaults, with the case schema: K = 0.4 (lateral pressure ratio, about 1 - sin(phi) for
phi = 32-37 deg), mu_w = 0.3 (wall friction of plastics and lytag on steel). Both are case
inputs. The momentum solver takes p0 as its initial pressure; note that a viscous fluid at rest
carries hydrostatic pressure (eq 2 with u = 0 is grad p = rho g), so p0 is the initial guess of
the flowing law, not a rest state of the momentum equation.
"""

from dataclasses import dataclass

import numpy as np

from continuum.stagnant.model import GRAVITY

DEFAULT_K = 0.4
DEFAULT_WALL_FRICTION = 0.3


def janssen(depth, density, diameter, K, mu_w, gravity=GRAVITY):
    """Janssen vertical stress (Pa) at `depth` (m) below the surface of a cylinder."""
    depth = np.maximum(np.asarray(depth, dtype=float), 0.0)
    c = 4.0 * K * mu_w / diameter
    return density * gravity / c * (1.0 - np.exp(-c * depth))


def cone_slice(h, h_t, sigma_t, density, n, gravity=GRAVITY):
    """Vertical stress (Pa) at height h above the cone's virtual apex for the slice balance
    d sigma/dh = n sigma/h - rho g with sigma(h_t) = sigma_t."""
    h = np.asarray(h, dtype=float)
    x = h / h_t
    if abs(n - 1.0) < 1e-9:
        return h * (sigma_t / h_t + density * gravity * np.log(1.0 / np.maximum(x, 1e-300)))
    return density * gravity * h / (n - 1.0) * (1.0 - x ** (n - 1.0)) + sigma_t * x**n


@dataclass
class StressAtRest:
    """Stress at rest in a hopper; `sigma_v(z)` and the tensor fields at (r, z). Pa, m."""

    hopper: object
    surface_height: float     # equivalent flat surface, m
    density: float            # bulk density rho_b, kg/m^3
    K: float
    mu_w: float
    gravity: float
    cone_K: float = None      # lateral ratio in the cone; None: K

    @classmethod
    def build(cls, hopper, surface, repose_angle, bulk_density, K=DEFAULT_K,
              wall_friction=DEFAULT_WALL_FRICTION, gravity=GRAVITY, cone_K=None):
        heap = surface.radius * np.tan(surface.heap_angle)
        return cls(hopper, surface.rim_height + heap / 3.0, float(bulk_density), float(K),
                   float(wall_friction), float(gravity), cone_K)

    @property
    def cone_exponent(self):
        a = self.hopper.half_angle
        k = self.K if self.cone_K is None else self.cone_K
        return 2.0 * (k * (1.0 + self.mu_w / np.tan(a)) - 1.0)

    def sigma_v(self, z):
        """Vertical stress (Pa) at heights z (m); zero above the surface."""
        z = np.asarray(z, dtype=float)
        h = self.hopper
        D = 2.0 * h.cylinder_radius
        sig = janssen(self.surface_height - z, self.density, D, self.K, self.mu_w, self.gravity)
        if h.cone_height > 0.0:
            apex = h.cone_bottom_radius / np.tan(h.half_angle)       # below z = 0
            h_t = h.cone_height + apex
            sig_t = janssen(self.surface_height - h.cone_height, self.density, D, self.K,
                            self.mu_w, self.gravity)
            in_cone = z < h.cone_height
            sig = np.where(in_cone, cone_slice(np.maximum(z, 0.0) + apex, h_t, sig_t,
                                               self.density, self.cone_exponent, self.gravity),
                           sig)
        return np.where(z < self.surface_height, np.maximum(sig, 0.0), 0.0)

    def tensor(self, r, z, dz=1e-4):
        """(sigma_rr, sigma_zz, sigma_tt, tau_rz) in Pa at points (r, z), compression positive."""
        r = np.asarray(r, dtype=float)
        z = np.asarray(z, dtype=float)
        sv = self.sigma_v(z)
        dsv = (self.sigma_v(z + dz) - self.sigma_v(z - dz)) / (2.0 * dz)
        R = self.hopper.wall_radius(z)
        tau = 0.5 * r * (self.density * self.gravity + dsv)
        tau = np.where(z < self.surface_height, tau, 0.0)
        k_cone = self.K if self.cone_K is None else self.cone_K
        k = np.where(z < self.hopper.cone_height, k_cone, self.K)
        return k * sv, sv, k * sv, np.where(R > 0, tau, 0.0)

    def mean_stress(self, r, z):
        """Mean normal stress (sigma_rr + sigma_zz + sigma_tt) / 3, Pa."""
        srr, szz, stt, _ = self.tensor(r, z)
        return (srr + szz + stt) / 3.0

    def mean_stress_on(self, grid):
        """Mean normal stress at the grid's cell centroids (0 in closed cells), Pa."""
        p0 = self.mean_stress(grid.r_centroid, grid.z_centroid)
        return np.where(grid.volume > 0.0, p0, 0.0)

    def principal(self, r, z):
        """Major and minor principal stresses in the r-z plane (Pa) and the angle of the major
        direction from the vertical (rad)."""
        srr, szz, _, tau = self.tensor(r, z)
        centre = 0.5 * (srr + szz)
        radius = np.sqrt((0.5 * (szz - srr)) ** 2 + tau**2)
        angle = 0.5 * np.arctan2(2.0 * tau, szz - srr)
        return centre + radius, centre - radius, angle


def figure_stress_at_rest(rest, grid, path=None):
    """Analog of the paper's Fig 3: (a) mean normal stress at rest, (b) major (long) and minor
    (short) principal stress directions. Returns the matplotlib figure; saves it if `path`."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r, z = grid.r_centroid, grid.z_centroid
    filled = (grid.volume > 0.0) & (grid.fill > 0.5)
    p0 = np.where(filled, rest.mean_stress(r, z), np.nan)
    s1, s3, ang = rest.principal(r, z)
    fig, axes = plt.subplots(1, 2, figsize=(8, 6), sharey=True)
    R, Z = np.meshgrid(grid.r_faces, grid.z_faces)
    m = axes[0].pcolormesh(R, Z, p0 / 1e3, cmap="Greys", shading="flat")
    fig.colorbar(m, ax=axes[0], label="mean normal stress (kPa)")
    axes[0].set_title("(a) mean normal stress at rest")
    # glyphs: the major axis at a fixed length (0.8 cell), the minor axis scaled by s3 / s1
    cell = 0.8 * min(grid.dr, grid.dz)
    ratio = np.where(s1 > 0, s3 / np.where(s1 > 0, s1, 1.0), 0.0)
    for (a, f, w) in ((ang, np.ones_like(s1), 1.6), (ang + 0.5 * np.pi, ratio, 1.0)):
        L = np.where(filled, f * cell, 0.0)
        dx, dy = 0.5 * L * np.sin(a), 0.5 * L * np.cos(a)
        axes[1].quiver(r - dx, z - dy, 2 * dx, 2 * dy, angles="xy", scale_units="xy", scale=1,
                       headwidth=0, headlength=0, headaxislength=0, width=0.004 * w / 1.6)
    axes[1].set_title("(b) major / minor principal directions")
    zw = np.linspace(0.0, rest.hopper.top, 200)
    for ax in axes:
        ax.plot(rest.hopper.wall_radius(zw), zw, "k-", lw=1.5)
        ax.set_xlabel("r (m)")
        ax.set_aspect("equal")
    axes[0].set_ylabel("z (m)")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
