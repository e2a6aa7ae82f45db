"""Tests that pin the numerics (issue 17, item 8), each against an answer derived by hand or by
an independent method named in its docstring: the observed order of the advection scheme, a
cut cell of the grid computed by hand, and the outlet table against the HDF5 record."""

import csv

import h5py
import numpy as np
import pytest

from continuum.hopper.geometry import FillSurface, Hopper
from continuum.hopper.grid import build_grid
from continuum.io.case import load_case
from continuum.run import run_scene
from continuum.species.advection import advect_fraction
from tests.conftest import scene_path

# -- observed order of the advection scheme ------------------------------------------------------
H_COL, WIDTH, Z_START, SHIFT, SPEED = 1.0, 0.08, 0.7, 0.3, 1e-2


def front_average(z_faces, centre):
    """Exact cell averages of the smooth monotone front q = (1 - tanh((z - centre) / WIDTH)) / 2,
    from its antiderivative (z - WIDTH ln cosh((z - centre) / WIDTH)) / 2 (by hand)."""
    F = 0.5 * (z_faces - WIDTH * np.log(np.cosh((z_faces - centre) / WIDTH)))
    return np.diff(F) / np.diff(z_faces)


def upwind_step(q, volume, F_z, dt):
    """First-order upwind for a downward flow in a column (the face takes the cell above it;
    nothing enters at the top): the reference scheme the order measurement must reject."""
    above = np.append(q[1:], 0.0)
    G = F_z * np.concatenate(([q[0]], above))
    return q - dt * np.diff(G) / volume


def front_error(n_z, scheme):
    """L1 error (mean over cells) of the front carried down SHIFT m at SPEED m/s through a
    column of n_z cells, against the exact translated cell averages. The Courant number falls
    with h (0.4 at 50 cells), so dt ~ h^2 and the forward-Euler time error, O(dt), is of the
    order of the spatial error under test."""
    g = build_grid(Hopper(0.05, H_COL, 0.0, 0.05, 0.05), FillSurface(H_COL, 0.0, 0.05), 1, n_z)
    F_z = np.full((n_z + 1, 1), -SPEED * g.area_z[1, 0])
    F_r = np.zeros((n_z, 2))
    courant = 0.4 * 50 / n_z
    n_steps = int(np.ceil(SHIFT / (courant * g.dz)))
    dt = SHIFT / SPEED / n_steps
    q = front_average(g.z_faces, Z_START)[:, None]
    for _ in range(n_steps):
        if scheme == "tvd":
            q, _ = advect_fraction(q, g.volume > 0, g.volume, F_r, F_z, dt)
        else:
            q = upwind_step(q[:, 0], g.volume[:, 0], F_z[:, 0], dt)[:, None]
    return np.abs(q[:, 0] - front_average(g.z_faces, Z_START - SHIFT)).mean()


def observed_orders(scheme):
    errors = np.array([front_error(n, scheme) for n in (50, 100, 200)])
    return errors, np.log2(errors[:-1] / errors[1:])


def test_tvd_advection_is_second_order_in_space_on_a_smooth_front():
    """The van Leer scheme on a smooth monotone front (r -> 1 everywhere, no extremum for the
    limiter to clip) converges at second order in space: measured 2.09 and 1.99 over 50, 100,
    200 cells (L1 errors 1.6e-2, 3.8e-3, 9.6e-4). First-order upwind, measured the same way,
    gives 0.52 and 0.75, and must fail the test (shown here, so the measurement can tell them
    apart). Note: at a fixed Courant number the time step's error, first order in dt, dominates:
    0.98-1.06 at Courant 0.4, and at the default 0.5 the L1 error is that of upwind (2.4e-3
    against 2.3e-3 at 400 cells); see the report of issue 17, item 8."""
    errors, orders = observed_orders("tvd")
    assert np.all(orders > 1.8), (errors, orders)
    up_errors, up_orders = observed_orders("upwind")
    assert np.all(up_orders < 1.2), (up_errors, up_orders)
    assert errors[-1] < 0.25 * up_errors[-1]


# -- a cut cell by hand ---------------------------------------------------------------------
def cut_cell_grid():
    """Cone R(z) = 0.03 + 0.9 z (0.3 m high, closing on a 0.03 m outlet radius) under a 0.3 m
    cylinder of radius 0.3 m; 10 x 20 cells of 0.03 m. The wall crosses cell (j=1, i=2),
    z in [0.03, 0.06], r in [0.06, 0.09]: it enters through the inner face r = 0.06 at
    z = 1/30 and leaves through the top face at R(0.06) = 0.084."""
    h = Hopper(0.3, 0.3, 0.3, 0.03, 0.03)
    return build_grid(h, FillSurface(0.6, 0.0, 0.3), 10, 20)


def test_cut_cell_face_areas_by_hand():
    """Open areas of the faces of the cut cell (j=1, i=2), by hand: the inner radial face is
    open from z = 1/30 (where the wall passes r = 0.06) to 0.06, area 2 pi 0.06 (0.06 - 1/30);
    the outer one (r = 0.09, reached by the wall at z = 1/15) is closed; the face one ring in
    (r = 0.03) is open over the whole row; the top face is the annulus 0.06 < r < 0.084, the
    bottom face (R(0.03) = 0.057 < 0.06) closed."""
    g = cut_cell_grid()
    z1 = (0.06 - 0.03) / 0.9
    assert g.area_r[1, 2] == pytest.approx(2 * np.pi * 0.06 * (0.06 - z1), rel=1e-12)
    assert g.area_r[1, 3] == 0.0
    assert g.area_r[1, 1] == pytest.approx(2 * np.pi * 0.03 * 0.03, rel=1e-12)
    assert g.area_z[2, 2] == pytest.approx(np.pi * (0.084**2 - 0.06**2), rel=1e-12)
    assert g.area_z[1, 2] == 0.0


def test_cut_cell_volume_and_centroid_by_hand():
    """Open volume and centroid of the cut cell by hand: over z in [1/30, 0.06] the open part
    is the annulus 0.06 < r < R(z), so V = pi [(R(0.06)^3 - 0.06^3) / (3 x 0.9)
    - 0.06^2 (0.06 - 1/30)] (R linear in z, dR/dz = 0.9), and the r-moment
    2 pi / 3 [(R(0.06)^4 - 0.06^4) / (4 x 0.9) - 0.06^3 (0.06 - 1/30)]. Exact to 1e-8
    (issue 17, item 4: every volume)."""
    g = cut_cell_grid()
    t, r0, z1, z2 = 0.9, 0.06, (0.06 - 0.03) / 0.9, 0.06
    R2 = 0.03 + t * z2
    V = np.pi * ((R2**3 - r0**3) / (3 * t) - r0**2 * (z2 - z1))
    M = 2 * np.pi / 3 * ((R2**4 - r0**4) / (4 * t) - r0**3 * (z2 - z1))
    assert g.volume[1, 2] == pytest.approx(V, rel=1e-8)
    assert g.r_centroid[1, 2] == pytest.approx(M / V, rel=1e-8)
    full = np.pi * (0.09**2 - 0.06**2) * 0.03
    assert g.volume[3, 2] == pytest.approx(full, rel=1e-12)      # R >= 0.09 from z = 1/15 up


# -- outlet.csv against the HDF5 record --------------------------------------------------------
def read_outlet_csv(path):
    """{column: values} of outlet.csv: '#' comment lines skipped, numbers as floats (an empty
    cell as NaN), a column of text (such as the scene's name) kept as strings."""
    lines = [ln for ln in path.read_text().splitlines() if ln and not ln.startswith("#")]
    rows = list(csv.reader(lines))
    header, body = rows[0], rows[1:]
    table = {}
    for k, name in enumerate(header):
        cells = [r[k] for r in body]
        try:
            table[name] = np.array([float(x) if x != "" else np.nan for x in cells])
        except ValueError:
            table[name] = cells
    return table


@pytest.fixture(scope="module")
def ternary_outlet(tmp_path_factory):
    d = tmp_path_factory.mktemp("outlet63")
    run_scene(scene_path("conical_ternary_6_3"), d / "s.h5",
              overrides={"mesh.n_r": 9, "mesh.n_z": 35, "time.end_time_s": 60.0})
    with h5py.File(d / "s.h5") as f:
        names = [s.decode() if isinstance(s, bytes) else str(s) for s in f["outlet"].attrs["species"]]
        record = {k: f["outlet"][k][()] for k in ("mass_flow", "weight_fraction", "sample_edges")}
        record["initial_mass"] = f["inventory/initial_mass"][()]
        record["final_mass"] = f["inventory/final_mass"][()]
    return read_outlet_csv(d / "outlet.csv"), names, record


def test_each_species_column_of_outlet_csv_is_that_species_record(ternary_outlet):
    """Scene 6.3 (three species, 9 x 35 cells, first 60 s): every species' mass-flow and
    weight-fraction column of outlet.csv is the HDF5 record of the species of that name
    (/outlet, species named in its attribute), to the table's 9 digits."""
    table, names, rec = ternary_outlet
    assert names == load_case(scene_path("conical_ternary_6_3")).species
    assert np.allclose(table["t_end_s"], rec["sample_edges"][1:], rtol=1e-8)
    for k, name in enumerate(names):
        assert np.allclose(table[f"mass_flow_{name}_kg_s"], rec["mass_flow"][:, k],
                           rtol=1e-8, atol=1e-12)
        w = table[f"weight_fraction_{name}"]
        ok = ~np.isnan(rec["weight_fraction"][:, k])
        assert np.allclose(w[ok], rec["weight_fraction"][ok, k], rtol=1e-8, atol=1e-12)


def test_outlet_csv_species_follow_the_fill(ternary_outlet):
    """Independent of the HDF5 layout: the channel opens over the axis, whose compartment holds
    47 wt% fines and 20 wt% coarse (the scene file), so the first samples are fines-rich and
    coarse-poor; and each species' column integrated over time (sum of rate x interval) is the
    mass of that species the inventory says left (initial - final)."""
    table, names, rec = ternary_outlet
    dt = table["t_end_s"] - table["t_start_s"]
    first = slice(0, 5)
    assert np.all(table["weight_fraction_fine"][first] > table["weight_fraction_coarse"][first])
    for k, name in enumerate(names):
        left = rec["initial_mass"][k] - rec["final_mass"][k]
        assert np.sum(table[f"mass_flow_{name}_kg_s"] * dt) == pytest.approx(left, rel=1e-7)
