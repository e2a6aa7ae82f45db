"""Transport step of the momentum closure (`momentum.transport.transport_step`,
`limited_species_step`) and the solids-controlled outlet of `MomentumSolver`, on small meshes
against conservation, positivity and hand-computed outlet rates."""

import numpy as np
import pytest

from continuum.hopper.geometry import FillSurface, Hopper
from continuum.hopper.grid import build_grid
from continuum.momentum.faces import limited_faces
from continuum.momentum.kernels import cfl_time_step
from continuum.momentum.solver import MomentumSolver
from continuum.momentum.transport import (
    negative_species,
    positive_compositions,
    tie_fraction,
    transport_step,
)
from continuum.momentum.viscosity import ViscosityParams
from continuum.species.advection import composition_faces
from continuum.species.transport import species_step
from continuum.stagnant.model import StagnantZoneModel

PACK = 0.66


def cylinder(n_r=8, n_z=12):
    hopper = Hopper(0.3, 0.6, 0.0, 0.05, 0.3)
    return build_grid(hopper, FillSurface(0.6, 0.0, 0.3), n_r, n_z)


def stream_fluxes(grid, rng):
    """Divergence-free face fluxes from a random Stokes stream function psi at the corners
    (psi = 0 on the axis, the walls, the bottom and the top: closed box):
    F_r = 2 pi (psi[j+1, i] - psi[j, i]), F_z = -2 pi (psi[j, i+1] - psi[j, i])."""
    n_z, n_r = grid.shape
    psi = np.zeros((n_z + 1, n_r + 1))
    psi[1:-1, 1:-1] = rng.normal(size=(n_z - 1, n_r - 1)) * 1e-4
    F_r = 2 * np.pi * (psi[1:, :] - psi[:-1, :])
    F_z = -2 * np.pi * (psi[:, 1:] - psi[:, :-1])
    return F_r, F_z


def adversarial_state(grid, rng, n_k=3):
    """Partly filled and empty cells next to full ones, species absent from some cells."""
    phi = PACK * rng.choice([0.0, 1e-9, 0.02, 0.3, 1.0, 1.0], size=grid.shape)
    c = rng.uniform(0.0, 1.0, (n_k,) + grid.shape) * (rng.uniform(size=(n_k,) + grid.shape) > 0.4)
    c[0] += 1e-3
    c /= c.sum(axis=0)
    return phi, c * (phi * grid.volume / PACK)[None]


def step(phi, m, F_r, F_z, grid, dt, segregating=False, flowing=None, settling=0.0):
    n_k = m.shape[0]
    flowing = np.ones(grid.shape, bool) if flowing is None else flowing
    gamma = np.full(grid.shape, 1.0)
    D = np.full(n_k, 1e-4)
    S = np.linspace(0.0, 5e-4, n_k)
    P = np.linspace(0.0, 2e-3, n_k)
    d = np.linspace(5e-3, 2e-3, n_k)
    return transport_step(phi, m, F_r, F_z, grid.volume, grid.volume > 0, grid.area_r,
                          grid.area_z, grid.dr, grid.dz, PACK, gamma, flowing, D, S, P, d,
                          False, segregating, settling, dt)


@pytest.mark.parametrize("segregating", [False, True])
def test_species_stay_non_negative_conserved_and_tied_to_phi(segregating):
    rng = np.random.default_rng(7)
    grid = cylinder()
    phi, m = adversarial_state(grid, rng)
    before = m.sum(axis=(1, 2))
    for n in range(200):
        F_r, F_z = stream_fluxes(grid, np.random.default_rng(100 + n))
        dt = cfl_time_step(F_r, F_z, grid.volume, 0.5)
        phi, m, out, top, s_out, limited = step(phi, m, F_r, F_z, grid, dt, segregating,
                                                settling=0.2 if n % 2 else 0.0)
        assert m.min() >= -1e-15 * m.max(), (n, m.min())
        assert phi.min() >= -1e-15 and phi.max() <= PACK * (1 + 1e-12)
    assert np.allclose(m.sum(axis=(1, 2)), before, rtol=1e-12, atol=0)   # closed box
    assert np.abs(m.sum(axis=0) - phi * grid.volume / PACK).max() < 1e-12 * grid.volume.max()


def column_state(grid, n_k=2):
    """Plug flow down a cylinder (F_z = -w A on every axial face, Courant number 1/2 per row)
    through geometric ramps: phi and the composition of species 0 both grow tenfold per row
    downwards. On each face the shared van Leer limiter gives r = 0.1, psi = 0.2 / 1.1, so
    phi_f = 1.82 phi_U and c_f = 1.82 c_U: the product scheme takes 3.3 times the species the
    upwind cell holds times the Courant number, 1.66 m_k at Courant number 1/2."""
    n_z, n_r = grid.shape
    level = np.arange(n_z)[:, None] * np.ones((1, n_r))
    phi = PACK * 10.0 ** -level
    c0 = 0.5 * 10.0 ** -level
    m = np.stack([c0, 1.0 - c0]) * (phi * grid.volume / PACK)[None]
    A = grid.area_z[1]
    F_r = np.zeros((n_z, n_r + 1))
    F_z = -np.ones((n_z + 1, 1)) * A[None] * 1e-3
    dt = 0.5 * grid.volume[0, 0] / (1e-3 * A[0])
    return phi, m, F_r, F_z, dt


def test_unlimited_product_scheme_goes_negative_where_the_limiter_stays_positive():
    """The hand-built column: the product of two TVD face values, F phi_f c_f (the kinematic
    closure's `transport.species_step` fed the limited phi fluxes), drives species 0 to about
    -0.66 of what a cell holds; the limited step keeps every species volume >= 0, conserves each
    species (outlet included) and keeps sum_k m = phi V / phi_fill."""
    grid = cylinder(n_r=3, n_z=8)
    phi, m, F_r, F_z, dt = column_state(grid)
    q_r, q_z = composition_faces(phi[None], grid.volume > 0, F_r, F_z)
    n_k = m.shape[0]
    m_prod, _ = species_step(m, m.sum(axis=0), np.zeros(grid.shape), F_r * q_r[0] / PACK,
                             F_z * q_z[0] / PACK, np.zeros((n_k,) + F_r.shape),
                             np.zeros((n_k,) + F_z.shape), -1, np.zeros(grid.n_r), dt)
    interior = slice(1, grid.n_z - 1)          # rows with both neighbours on the ramp
    ratio = m_prod[0, interior] / m[0, interior]
    assert np.all(ratio < -0.5), ratio
    phi_new, m_new, out, top, s_out, limited = step(phi, m, F_r, F_z, grid, dt)
    assert limited > 0
    assert m_new.min() >= 0.0
    assert np.allclose(m_new.sum(axis=(1, 2)) + out, m.sum(axis=(1, 2)), rtol=1e-13, atol=0)
    assert np.abs(m_new.sum(axis=0) - phi_new * grid.volume / PACK).max() < 1e-13 * grid.volume.max()


def test_positive_compositions_ignore_round_off_negatives():
    m = np.array([[[1e-3, -1e-19, 0.0]], [[1e-3, 2e-19, 0.0]]])
    c, has = positive_compositions(m)
    assert np.allclose(c[:, 0, 0], 0.5) and np.allclose(c[:, 0, 1], [0.0, 1.0])
    assert has.tolist() == [[True, True, False]] and np.all(c[:, 0, 2] == 0.0)


def small_solver(outlet_control="solids"):
    hopper = Hopper(0.325, 0.94 + 2 * 0.047, 0.0, 0.0325, 0.325)
    surface = FillSurface(0.94, 0.0, 0.325)
    grid = build_grid(hopper, surface, 7, 22)
    repose = np.radians(34.0)
    model = StagnantZoneModel.build(hopper, surface, repose, 0.005, 0.98e-3, 0.1)
    tc = model.critical_time(grid.r_centroid, grid.z_centroid)
    solver = MomentumSolver(grid, 900.0, ViscosityParams(repose, PACK), tc, 0.98e-3,
                            outlet_control=outlet_control)
    return grid, solver, PACK * grid.fill


@pytest.mark.parametrize("dilution, expected", [(1.0, 1.0), (0.8, 1.25), (0.5, 2.0), (0.2, 2.0)])
def test_solids_controlled_outlet_pulls_q_of_material(dilution, expected):
    """Bottom cells diluted to phi = dilution * phi_fill: the bulk outflow is s Q with
    s = 1 / dilution up to the bound 2, so the solids outflow is phi_fill Q until the bound."""
    grid, solver, phi = small_solver()
    phi = phi.copy()
    phi[0] *= dilution
    solver.step(phi, 0.0, 1e-3)
    assert solver.outlet_speedup == pytest.approx(expected, rel=1e-12)
    bulk = -solver.F_z[0].sum()
    assert bulk == pytest.approx(expected * 0.98e-3, rel=1e-12)
    solids = -np.dot(solver.F_z[0], phi[0])
    assert solids == pytest.approx(min(1.0, 2.0 * dilution) * PACK * 0.98e-3, rel=1e-12)
    net = solver.F_r[:, 1:] - solver.F_r[:, :-1] + solver.F_z[1:] - solver.F_z[:-1]
    assert np.abs(net).max() < 1e-12 * bulk


def test_outlet_speedup_needs_no_refactorisation_and_bulk_mode_keeps_q():
    counts = []
    for dilution in (1.0, 0.8):
        grid, solver, phi = small_solver()
        diluted = phi.copy()
        diluted[0] *= dilution
        for k in range(5):
            solver.step(phi if k < 2 else diluted, k * 1e-3, 1e-3)
        counts.append(solver.n_factorisations)
    assert counts[0] == counts[1] and solver.outlet_speedup == pytest.approx(1.25)
    _, bulk, phi_b = small_solver("bulk")
    phi_b = phi_b.copy()
    phi_b[0] *= 0.5
    bulk.step(phi_b, 0.0, 1e-3)
    assert bulk.outlet_speedup == 1.0 and -bulk.F_z[0].sum() == pytest.approx(0.98e-3, rel=1e-12)


def test_species_lagging_phi_go_negative_and_the_tie_keeps_them_positive():
    """The limiter's positivity needs the upwind outflow computed from phi not to exceed the
    species a cell holds, i.e. sum_k m = phi V / phi_fill. A near-empty cell whose species have
    drifted below phi V / phi_fill (scene 6.1 at the Courant-limited step: 2.8e-17 m^3 against
    1.4e-15 m^3, accumulated round-off of the volume that passed through it) is driven negative
    by one step; after `tie_fraction` the same step keeps every species >= 0 and the identity."""
    grid = cylinder(n_r=3, n_z=8)
    phi, m, F_r, F_z, dt = column_state(grid)
    j = 3                                           # interior row of the plug-flow ramp
    m[:, j] *= 1e-3                                 # species lag phi there by 99.9%
    _, m_new, *_ = step(phi, m, F_r, F_z, grid, dt)
    assert m_new[:, j].min() < -0.1 * m[:, j].sum(axis=0).max() / 1e-3
    drift = tie_fraction(phi, m, grid.volume, PACK)
    assert drift > 0.1 * PACK * 1e-3                # the removed deviation is reported
    assert np.abs(m.sum(axis=0) - phi * grid.volume / PACK).max() < 1e-15 * grid.volume.max()
    phi_new, m_new, out, top, s_out, _ = step(phi, m, F_r, F_z, grid, dt)
    assert m_new.min() >= 0.0
    assert negative_species(m_new, grid.volume, F_r, F_z, dt, 1e-13) == (-1, -1, -1)


def test_negative_species_bound_is_per_cell_volume_and_throughput():
    """Round-off bound of the positivity check: -tol (V + dt sum_faces |F|) of each cell, so a
    small axis cell is held to its own scale, not to the largest cell's."""
    grid = cylinder(n_r=4, n_z=3)
    V = grid.volume
    F_r, F_z = np.zeros((3, 5)), np.zeros((4, 4))
    m = np.zeros((2, 3, 4))
    m[1, 1, 0] = -2e-13 * V[1, 0]                   # above the bound of the big cell, below its own
    assert -2e-13 * V[1, 0] > -1e-13 * V.max()
    assert negative_species(m, V, F_r, F_z, 1e-2, 1e-13) == (1, 1, 0)
    F_z[2, 0] = -200.0 * V[1, 0]                   # ... unless 2 V of bulk passed through it
    assert negative_species(m, V, F_r, F_z, 1e-2, 1e-13) == (-1, -1, -1)
    m[0, 2, 3] = np.nan
    assert negative_species(m, V, F_r, F_z, 1e-2, 1e-13) == (0, 2, 3)


@pytest.mark.parametrize("n_k", [1, 3])
def test_limited_faces_are_bitwise_the_advection_face_values(n_k):
    """`momentum.faces.limited_faces` (scalar indexing) returns bitwise the face values of
    `advection.composition_faces`, on adversarial states with both flux signs, the outlet and
    the open top."""
    rng = np.random.default_rng(11)
    grid = cylinder()
    for n in range(20):
        phi, m = adversarial_state(grid, rng, n_k=max(n_k, 2))
        c, has = positive_compositions(m[:n_k])
        F_r, F_z = stream_fluxes(grid, np.random.default_rng(200 + n))
        F_z[0] = rng.normal(size=grid.n_r) * 1e-4          # out of and into the outlet and top
        F_z[-1] = rng.normal(size=grid.n_r) * 1e-4
        F_r[rng.uniform(size=F_r.shape) < 0.2] = 0.0
        for field, mask in ((phi[None], grid.volume > 0), (c, has)):
            a = composition_faces(field, mask, F_r, F_z)
            b = limited_faces(field, mask, F_r, F_z)
            assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
