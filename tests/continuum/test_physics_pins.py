"""Tests that pin the physics (issue 17, item 8): each against an answer derived by hand or by an
independent method, named in its docstring, so that a plausible bug in a sign, a factor or a term
of the model's equations fails here. The mutants these were written against are listed in
benchmarks/mutation.py (results/benchmarks/mutation.md gives the kill rate)."""

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from common.jit import njit
from continuum.hopper.geometry import FillSurface, Hopper
from continuum.hopper.grid import build_grid
from continuum.io.case import load_case
from continuum.kinematic.velocity import channel_fluxes, virtual_sink_depth
from continuum.momentum.kernels import strain_rate as momentum_strain_rate
from continuum.run import build_model
from continuum.species.advection import flux_divergence
from continuum.species.segregation import (
    GAMMA_DOT_FLOOR,
    segregation_fluxes,
    segregation_fluxes_reference,
    strain_rate,
)
from continuum.stagnant.model import StagnantZoneModel
from continuum.stagnant.stress_at_rest import StressAtRest, janssen
from tests.conftest import scene_path

G = 9.81


# -- segregation fluxes through one face, by hand ---------------------------------------------
def two_cells(vertical):
    """Two full cells of a flat cylinder sharing one face: stacked (vertical) or side by side."""
    n_r, n_z = (1, 2) if vertical else (2, 1)
    g = build_grid(Hopper(0.1, 0.2, 0.0, 0.01, 0.1), FillSurface(0.2, 0.0, 0.1), n_r, n_z)
    return g, np.ones(g.shape, dtype=bool)


def face_flux(g, active, c, gamma, D, S, P, d, vertical):
    """Species fluxes (m^3/s) through the shared face, from the fast and the reference kernel."""
    out = []
    for kernel in (segregation_fluxes, segregation_fluxes_reference):
        J_r, J_z = kernel(c, gamma, active, g.area_r, g.area_z, g.dr, g.dz, D, S, P, d, False)
        out.append(J_z[:, 1, 0] if vertical else J_r[:, 0, 1])
    return out


def test_percolation_sends_fines_down_by_the_hand_computed_flux():
    """Two stacked cells of a 50/50 binary (coarse 2 mm, fines 1 mm, P_fine = 2e-6 m^2/s,
    P_coarse = 0), no shear gradient, no diffusion. By hand (the percolation flux of the module
    docstring, g_hat = -z_hat): d_bar = 1.5e-3 m, the fines' drift relative to the coarse is
    -(P_f - P_c) / d_bar = -1.333e-3 m/s (downward), carried with c_f c_c = 0.25, so the fines'
    flux through the face is -3.333e-4 m/s times its area, the coarse's the opposite."""
    g, active = two_cells(vertical=True)
    c = np.full((2, 2, 1), 0.5)
    gamma = np.full(g.shape, 5.0)
    D, S = np.zeros(2), np.zeros(2)
    P = np.array([0.0, 2e-6])
    d = np.array([2e-3, 1e-3])
    expected_fine = -(2e-6 / 1.5e-3) * 0.25 * g.area_z[1, 0]
    for J in face_flux(g, active, c, gamma, D, S, P, d, vertical=True):
        assert J[1] == pytest.approx(expected_fine, rel=1e-12)
        assert J[0] == pytest.approx(-expected_fine, rel=1e-12)
        assert J[1] < 0.0                                    # fines go down


def test_shear_segregation_sends_the_larger_s_up_the_shear_gradient_by_hand():
    """Two cells side by side, shear rate 1 and 4 1/s (outer higher), S = 1e-6 (coarse) and
    1e-7 m^2/s (fines), composition 0.3 / 0.7 on both sides, no diffusion or percolation. By
    hand (shear flux of the module docstring, ln regularised by GAMMA_DOT_FLOOR): the coarse
    drift relative to the fines is (S_c - S_f) [ln(4 + f) - ln(1 + f)] / dr outward, carried
    with c_c c_f = 0.21. The paper (and PHYSICS.md): coarse particles go to high shear."""
    g, active = two_cells(vertical=False)
    c = np.empty((2, 1, 2))
    c[0], c[1] = 0.3, 0.7
    gamma = np.array([[1.0, 4.0]])
    S = np.array([1e-6, 1e-7])
    d = np.array([2e-3, 1e-3])
    dlng = (np.log(4.0 + GAMMA_DOT_FLOOR) - np.log(1.0 + GAMMA_DOT_FLOOR)) / g.dr
    expected_coarse = (1e-6 - 1e-7) * dlng * 0.21 * g.area_r[0, 1]
    for J in face_flux(g, active, c, gamma, np.zeros(2), S, np.zeros(2), d, vertical=False):
        assert J[0] == pytest.approx(expected_coarse, rel=1e-12)
        assert J[0] > 0.0                                    # coarse outward, to high shear
        assert J[1] == pytest.approx(-expected_coarse, rel=1e-12)


def test_binary_diffusion_uses_the_interpolated_diffusivity_by_hand():
    """Unequal D: for two species the corrected Fickian flux is -(D_1 c_2 + D_2 c_1) grad c_1
    (module docstring), with face-average compositions. By hand for c_1 = 0.2 below, 0.6 above,
    D = 4e-8 and 1e-8 m^2/s: face c_1 = 0.4, c_2 = 0.6, so D_eff = 4e-8 0.6 + 1e-8 0.4 = 2.8e-8
    and the flux of species 1 is -2.8e-8 (0.4 / dz) times the area (downward)."""
    g, active = two_cells(vertical=True)
    c = np.empty((2, 2, 1))
    c[0, :, 0] = [0.2, 0.6]
    c[1] = 1.0 - c[0]
    D = np.array([4e-8, 1e-8])
    expected = -2.8e-8 * 0.4 / g.dz * g.area_z[1, 0]
    for J in face_flux(g, active, c, np.ones(g.shape), D, np.zeros(2), np.zeros(2),
                       np.array([2e-3, 1e-3]), vertical=True):
        assert J[0] == pytest.approx(expected, rel=1e-12)
        assert J[1] == pytest.approx(-expected, rel=1e-12)


# -- a radial column under a shear-rate gradient: the closed-form steady state -----------------
@njit
def relax(c, gamma, active, area_r, area_z, volume, dr, dz, D, S, P, d, dt, n_steps):
    for _ in range(n_steps):
        J_r, J_z = segregation_fluxes(c, gamma, active, area_r, area_z, dr, dz, D, S, P, d, False)
        for k in range(c.shape[0]):
            c[k] -= dt * flux_divergence(J_r[k], J_z[k]) / volume
    return c


R_COL, D_COL, DS_COL, K_COL, MEAN_COL = 0.5, 1e-4, 5e-4, 2.0, 0.5


def radial_steady_state(n_r):
    """Binary (coarse first) in one row of rings of a flat cylinder of radius R_COL, shear rate
    gamma(r) = exp(K_COL r) 1/s, S_coarse - S_fine = DS_COL, equal D = D_COL, relaxed from a
    uniform MEAN_COL for 8 R^2 / D. Returns ring centres, ring volumes, coarse composition."""
    g = build_grid(Hopper(R_COL, 0.05, 0.0, 0.01, R_COL), FillSurface(0.05, 0.0, R_COL), n_r, 1)
    c = np.empty((2, 1, n_r))
    c[0], c[1] = MEAN_COL, 1.0 - MEAN_COL
    gamma = np.exp(K_COL * g.r_centers)[None, :]
    dt = 0.2 * g.dr**2 / D_COL
    n_steps = int(8 * R_COL**2 / D_COL / dt)
    c = relax(c, gamma, np.ones(g.shape, dtype=np.bool_), g.area_r, g.area_z, g.volume, g.dr,
              g.dz, np.array([D_COL, D_COL]), np.array([DS_COL, 0.0]), np.zeros(2),
              np.array([2e-3, 1e-3]), dt, n_steps)
    return g.r_centers, g.volume[0], c[0, 0]


def radial_closed_form(r, weights):
    """Zero net flux on every face (1-D, closed): c (1 - c) dS d ln(gamma + f)/dr = D dc/dr, so
    logit(c) = (dS / D) ln(gamma + f) + a exactly (any gamma(r)); a from the inventory (the
    volume-weighted mean stays MEAN_COL: the fluxes conserve each species)."""
    def c_of(a, rr):
        return 1.0 / (1.0 + np.exp(-(DS_COL / D_COL * np.log(np.exp(K_COL * rr) + GAMMA_DOT_FLOOR) + a)))
    rr = np.linspace(0.0, R_COL, 200001)
    w = 2 * np.pi * rr
    a = brentq(lambda a: np.trapezoid(c_of(a, rr) * w, rr) / np.trapezoid(w, rr) - MEAN_COL,
               -50.0, 50.0)
    return c_of(a, r)


def test_radial_column_under_a_shear_gradient_reaches_the_closed_form_profile():
    """Coarse (larger S) gathers at the outer, high-shear rings; the relaxed profile matches the
    closed form of `radial_closed_form` (derived by hand: 0.034 at the axis, 0.83 at the wall)
    within 1.5% at 60 rings (measured 0.95%), and the error falls at first order (drift upwinded)
    from 30 to 60 rings (1.8% to 0.95%)."""
    errors = []
    for n in (30, 60):
        r, vol, c = radial_steady_state(n)
        assert np.sum(c * vol) / np.sum(vol) == pytest.approx(MEAN_COL, rel=1e-10)
        errors.append(np.abs(c - radial_closed_form(r, vol)).max())
        assert c[-1] > 0.75 and c[0] < 0.1                 # coarse outward, where shear is high
    assert errors[-1] < 0.015
    assert np.log2(errors[0] / errors[1]) > 0.8


# -- strain rate of analytic axisymmetric velocity fields --------------------------------------
N_R, N_Z, RAD, HEIGHT = 16, 12, 0.4, 0.3


def cylinder_grid():
    return build_grid(Hopper(RAD, HEIGHT, 0.0, 0.05, RAD), FillSurface(HEIGHT, 0.0, RAD), N_R, N_Z)


def interior(shape):
    """Cells away from the bottom row and the outer ring (where the kernels impose the wall's
    no-slip on the finite differences) and from the axis ring."""
    m = np.zeros(shape, dtype=bool)
    m[1:-1, 1:-1] = True
    return m


def test_species_strain_rate_of_a_straining_flow_includes_the_hoop_rate():
    """u_r = a r, u_z = -2 a z: divergence-free, E = diag(a, a, -2a) in (r, theta, z), so
    |gamma_dot| = sqrt(2 E:E) = a sqrt(12) by hand; without the hoop rate u_r / r it would be
    a sqrt(10). Face fluxes F = u A of the exact field on the grid's faces."""
    a = 0.7
    g = cylinder_grid()
    F_r = a * g.r_faces[None, :] * g.area_r
    F_z = -2.0 * a * g.z_faces[:, None] * g.area_z
    gam = strain_rate(F_r, F_z, g.area_r, g.area_z, g.r_centers, g.dr, g.dz,
                      np.ones(g.shape, dtype=np.bool_))
    assert np.allclose(gam[interior(g.shape)], a * np.sqrt(12.0), rtol=1e-12)


def test_species_strain_rate_of_a_simple_shear():
    """u_z = c r (a column sliding past itself), u_r = 0: E_rz = c / 2, |gamma_dot| = c by hand.
    Face velocities are the field at each ring's centre radius."""
    c = 3.0
    g = cylinder_grid()
    F_z = c * g.r_centers[None, :] * g.area_z
    gam = strain_rate(np.zeros_like(g.area_r), F_z, g.area_r, g.area_z, g.r_centers, g.dr, g.dz,
                      np.ones(g.shape, dtype=np.bool_))
    assert np.allclose(gam[interior(g.shape)], c, rtol=1e-12)


def test_momentum_strain_rate_of_a_straining_flow_includes_the_hoop_rate():
    """The momentum solver's |gamma_dot| = sqrt(2 D':D') of u_r = a r, u_z = -2 a z (face
    velocities of the exact field): a sqrt(12) by hand. Its hoop rate takes u_r at the ring
    centre over the volume-centroid radius r_c (documented), so d_tt = a r_mid / r_c; the
    invariant then moves by at most |r_mid / r_c - 1| relative (a one-component change of the
    deviator), the bound each cell is held to. Without the hoop rate: a sqrt(28/3), 12% off."""
    a = 0.7
    g = cylinder_grid()
    u_r = a * g.r_faces[None, :] * np.ones((N_Z, 1))
    u_r[:, -1] = 0.0                              # the wall (not in the interior cells' stencils)
    u_z = -2.0 * a * g.z_faces[:, None] * np.ones((1, N_R))
    gam = momentum_strain_rate(u_r, u_z, g.r_centroid, g.volume, g.dr, g.dz, np.zeros(N_R))
    m = interior(g.shape)
    m[:, -1] = False
    bound = np.abs(g.r_centers[None, :] / g.r_centroid - 1.0) + 1e-12
    err = np.abs(gam / (a * np.sqrt(12.0)) - 1.0)
    assert np.all(err[m] <= bound[m])
    outer = m & (g.r_centers[None, :] > 0.5 * RAD)
    assert err[outer].max() < 2e-4                # dr^2 / r^2: exact as r grows


def test_momentum_strain_rate_of_a_simple_shear():
    """u_z = c r, u_r = 0: the corner shear rates are c / 2 and |gamma_dot| = c by hand."""
    c = 3.0
    g = cylinder_grid()
    u_z = c * g.r_centers[None, :] * np.ones((N_Z + 1, 1))
    gam = momentum_strain_rate(np.zeros((N_Z, N_R + 1)), u_z, g.r_centroid, g.volume, g.dr, g.dz,
                               u_z[0].copy())
    assert np.allclose(gam[interior(g.shape)], c, rtol=1e-12)


# -- stress at rest in a cone --------------------------------------------------------------------
def cone_hopper():
    """Cone of tan a = 0.5 (0.25 m over 0.5 m height, closing on a 0.05 m outlet radius)."""
    return Hopper(0.3, 0.4, 0.5, 0.05, 0.05)


def test_cone_stress_equals_the_hand_integrated_slice_balance_for_n_2():
    """With mu_w = 0.3, tan a = 0.5 and a cone ratio K_c = 1.25, n = 2 (K_c (1 + mu_w / tan a)
    - 1) = 2 exactly. The slice ODE d sigma/dh = 2 sigma / h - rho g integrates by hand:
    (sigma / h^2)' = -rho g / h^2, so sigma = rho g h (1 - h / h_t) + sigma_t (h / h_t)^2, with
    h from the virtual apex (0.1 m below the outlet), h_t = 0.6 m, and sigma_t Janssen's value at
    the transition (depth 0.4 m, D = 0.6 m, K = 0.4)."""
    rho, mu_w = 600.0, 0.3
    hopper = cone_hopper()
    assert np.tan(hopper.half_angle) == pytest.approx(0.5, rel=1e-14)
    rest = StressAtRest.build(hopper, FillSurface(0.9, 0.0, 0.3), np.radians(32.0), rho, K=0.4,
                              wall_friction=mu_w, gravity=G, cone_K=1.25)
    sigma_t = rho * G * 0.6 / (4 * 0.4 * mu_w) * (1.0 - np.exp(-4 * 0.4 * mu_w * 0.4 / 0.6))
    z = np.linspace(0.0, 0.49, 12)
    h, h_t = z + 0.1, 0.6
    expected = rho * G * h * (1.0 - h / h_t) + sigma_t * (h / h_t) ** 2
    assert np.allclose(rest.sigma_v(z), expected, rtol=1e-12)


def test_cone_stress_equals_a_numerical_force_balance_of_the_slice():
    """Independent of the exponent formula: the vertical forces on a slice of the cone at height
    h above the apex (radius R = h tan a, area A = pi R^2), integrated numerically from the
    transition down. Wall support per height: the wall's normal stress K sigma acts on the area
    2 pi R dh / cos a along the inward normal (-cos a, sin a), the friction mu_w K sigma along the
    wall, up (sin a, cos a); their upward part is 2 pi R K sigma (tan a + mu_w) dh. So
    d(sigma A)/dh = 2 pi R K sigma (tan a + mu_w) - rho g A (the slice's balance: pushed up by
    sigma A from below, down by sigma A from above and by its weight, up by the wall). Scene
    6.3's cone (a = 29.2 deg) with K = 0.4, mu_w = 0.3."""
    rho, K, mu_w = 528.0, 0.4, 0.3
    hopper = Hopper(0.4, 0.75, 0.65, 0.0375, 0.0375)
    rest = StressAtRest.build(hopper, FillSurface(1.4, 0.0, 0.4), np.radians(32.0), rho, K=K,
                              wall_friction=mu_w, gravity=G)
    ta = (0.4 - 0.0375) / 0.65
    apex = 0.0375 / ta
    h_t = 0.65 + apex
    sigma_t = janssen(1.4 - 0.65, rho, 0.8, K, mu_w, G)

    def force(h, F):
        R = h * ta
        A = np.pi * R**2
        return [2 * np.pi * R * K * (F[0] / A) * (ta + mu_w) - rho * G * A]

    z = np.linspace(0.6, 0.02, 8)
    sol = solve_ivp(force, (h_t, z[-1] + apex), [sigma_t * np.pi * (h_t * ta) ** 2],
                    t_eval=z + apex, rtol=1e-11, atol=1e-12)
    sigma = sol.y[0] / (np.pi * ((z + apex) * ta) ** 2)
    assert np.allclose(rest.sigma_v(z), sigma, rtol=1e-7)


# -- the kinematic constant and the channel ------------------------------------------------------
def test_channel_reaches_the_top_of_6_2_at_the_time_with_b_by_hand():
    """Scene 6.2: 40/60 wt% of 5.2/2.6 mm. Number fractions are proportional to w / d^3:
    0.4 / 5.2^3 : 0.6 / 2.6^3 = 1 : 12, so B = (5.2 + 12 x 2.6) / 13 mm = 2.8 mm (the mass mean
    would be 3.64 mm). Paper eq 3 on the axis at the surface: T = 2 pi B H^2 (drho/rho) / Q
    = 2 pi 2.8e-3 0.77^2 0.1 / 2.8e-3 = 0.3725 s."""
    case = load_case(scene_path("flat_binary_6_2"))
    model = build_model(case)
    assert case.B == pytest.approx(2.8e-3, rel=1e-12)
    assert model.B == pytest.approx(2.8e-3, rel=1e-12)
    assert model.channel_reaches_surface_time == pytest.approx(
        2 * np.pi * 2.8e-3 * 0.77**2 * 0.1 / 2.8e-3, rel=1e-12)


def test_stagnant_boundary_is_the_closed_form_paraboloid():
    """At intermediate heights the boundary of paper eq 3 solves T_sink(r, z) = t by hand:
    r^2 = 4 B z ln(Q t / (2 pi B z^2 drho/rho)). Checked where the crater is still far above."""
    B, Q, dil, t = 3e-3, 1.4e-3, 0.1, 4.0
    hopper = Hopper(0.4, 2.0, 0.0, 0.0375, 0.4)
    model = StagnantZoneModel.build(hopper, FillSurface(2.0, 0.0, 0.4), np.radians(32.0), B, Q, dil)
    z = np.array([0.2, 0.4, 0.6])
    expected = np.sqrt(4 * B * z * np.log(Q * t / (2 * np.pi * B * z**2 * dil)))
    got = model.boundary_radius(z, t, n_r=400001)
    assert np.allclose(got, expected, atol=0.4 / 400000)


def test_channel_profile_is_nedderman_point_sink_by_quadrature():
    """The kinematic channel shares the flow Q through each face as Nedderman's point sink
    v = Q / (4 pi B z') exp(-r^2 / (4 B z')) (z' above the virtual sink): each ring's share is
    the integral of 2 pi r v over the ring, here by numerical quadrature of v itself (scipy
    quad), normalised over the open width. Every face fully open, the source in the top row."""
    n_r, n_z, R, H = 12, 6, 0.12, 0.3
    r_faces = np.linspace(0.0, R, n_r + 1)
    z_faces = np.linspace(0.0, H, n_z + 1)
    B, Q, z_v = 2.8e-3, 1e-3, 0.02
    outlet = np.zeros(n_r)
    outlet[0] = np.pi * r_faces[1] ** 2
    weights = np.zeros((2, n_r))
    weights[0, 0] = 1.0
    opening = np.ones((n_z + 1, n_r))
    _, F_z = channel_fluxes(Q, n_z - 1, weights, opening, r_faces, z_faces, outlet, B, z_v)

    def v(r, z):
        return Q / (4 * np.pi * B * z) * np.exp(-r**2 / (4 * B * z))

    for j in range(1, n_z):
        zp = z_faces[j] + z_v
        ring = np.array([quad(lambda r, zp=zp: 2 * np.pi * r * v(r, zp), r_faces[i], r_faces[i + 1],
                              epsabs=0.0, epsrel=1e-12)[0] for i in range(n_r)])
        assert np.allclose(-F_z[j], Q * ring / ring.sum(), rtol=1e-9, atol=1e-15 * Q)


def test_virtual_sink_makes_the_profile_as_wide_as_the_orifice():
    """The virtual sink's depth is chosen so that the point-sink profile is as wide as the
    orifice where it meets the outlet plane (kinematic.velocity docstring): its 1/e radius
    sqrt(4 B z_v) is r_out there. So, just above the outlet plane, the rings inside r_out carry
    1 - exp(-1) = 0.632 of the flow (by hand, integrating the Gaussian profile in a bed much
    wider than it). Twice the depth would give 1 - exp(-1/2) = 0.393."""
    r_out, B, Q = 0.0375, 2.8e-3, 2.8e-3
    n_in, n_r = 6, 60                               # rings of r_out / 6 out to 10 r_out
    r_faces = np.linspace(0.0, 10 * r_out, n_r + 1)
    z_faces = np.array([0.0, 1e-7, 0.05, 0.1])
    outlet = np.zeros(n_r)
    outlet[:n_in] = np.pi * (r_faces[1:n_in + 1] ** 2 - r_faces[:n_in] ** 2)
    weights = np.zeros((2, n_r))
    weights[0, 0] = 1.0
    _, F_z = channel_fluxes(Q, 2, weights, np.ones((4, n_r)), r_faces, z_faces, outlet, B,
                            virtual_sink_depth(r_out, B))
    assert -F_z[1, :n_in].sum() / Q == pytest.approx(1.0 - np.exp(-1.0), rel=1e-5)
