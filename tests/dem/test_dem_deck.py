"""Cell geometry and deck rendering (no LIGGGHTS needed)."""

import functools
from pathlib import Path

import numpy as np
import pytest

from dem import cell as cellmod
from dem import deck
from dem.material_file import load_material

MATERIALS = Path(__file__).resolve().parents[2] / "dem" / "materials"
NAMES = ["polypropylene", "lytag_binary", "lytag_ternary", "glass_beads"]


def test_species_counts_exact_and_by_number():
    # 40/60 wt% of 5.2/2.6 mm: number ratio fine/coarse = (0.6/0.4) * 2^3 = 12
    counts = cellmod.species_counts([5.2e-3, 2.6e-3], [0.4, 0.6], 1300)
    assert counts.sum() == 1300 and counts.tolist() == [100, 1200]
    counts = cellmod.species_counts([7.8e-3, 5.5e-3, 2.6e-3], [1 / 3, 1 / 3, 1 / 3], 1001)
    assert counts.sum() == 1001


def test_rayleigh_time_hand_value():
    # d = 2.6 mm, rho = 825, E = 5 MPa, nu = 0.25: G = 2 MPa,
    # T_R = pi * 1.3e-3 * sqrt(825 / 2e6) / (0.1631 * 0.25 + 0.8766) = 8.2948e-5 / 0.91738 = 9.0419e-5 s
    assert cellmod.rayleigh_time(2.6e-3, 825.0, 5.0e6, 0.25) == pytest.approx(9.0419e-5, rel=1e-4)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("size", ["quick", "default"])
def test_cell_packing_has_no_overlaps(name, size):
    material = load_material(MATERIALS / f"{name}.yaml")
    cond = deck.run_conditions(material, size)
    cell = cellmod.build_cell(material, cond["particle_count"], cond["gap_m"], material["conditions"]["seed"])
    assert cell.counts.sum() == cond["particle_count"]
    pos, d = cell.positions, cell.diameters
    if len(d) <= 1500:  # full pair check (quick sizes and small defaults)
        delta = pos[:, None, :] - pos[None, :, :]
        delta[..., :2] -= cell.side * np.round(delta[..., :2] / cell.side)
        dist = np.sqrt((delta**2).sum(-1)) + np.eye(len(d)) * 1.0
        assert np.all(dist >= 0.5 * (d[:, None] + d[None, :]) * (1 - 1e-12))
    assert np.all(pos[:, 2] - 0.5 * d >= cell.z_bottom_wall + cell.mobile_clearance - 1e-12)
    assert np.all(pos[:, 2] + 0.5 * d <= cell.z_top_wall - cell.mobile_clearance + 1e-12)
    assert cell.timestep == pytest.approx(0.2 * cellmod.rayleigh_time(
        cell.seal_diameter, material["solid_density_kg_m3"], material["youngs_modulus_Pa"], material["poisson_ratio"]))


@pytest.mark.parametrize("name", NAMES)
def test_rough_wall_is_a_random_layer_of_the_mixture(name, tmp_path):
    # a disordered, bumpy layer of the bed's own sizes on the sealing layer: no overlaps
    # (periodic, 3-d), each coarser species covering its volume fraction of the area (Delesse),
    # bottoms spread over the rough depth, and the walls' centre-of-mass offset as the data
    # file's atoms give it
    material = load_material(MATERIALS / f"{name}.yaml")
    cond = deck.run_conditions(material, "default")
    cell = cellmod.build_cell(material, cond["particle_count"], cond["gap_m"], material["conditions"]["seed"])
    d = cell.rough_d
    xyz = np.column_stack([cell.rough_xy, cell.z_bottom_wall - cell.rough_z_offsets()])
    delta = xyz[:, None, :] - xyz[None, :, :]
    delta[..., :2] -= cell.side * np.round(delta[..., :2] / cell.side)
    dist = np.sqrt((delta**2).sum(-1)) + np.eye(len(d))
    assert np.all(dist >= 0.5 * (d[:, None] + d[None, :]) * (1 - 1e-12))
    d_species = np.array([s["diameter_m"] for s in material["species"]])
    volume = cell.counts * d_species**3
    for i in np.argsort(-d_species)[:-1]:          # all but the finest, which fills the rest
        covered = np.sum(np.pi / 4 * d[d == d_species[i]] ** 2) / cell.wall_area
        target = cellmod.ROUGH_COVERAGE * volume[i] / volume.sum()
        assert target <= covered <= target + np.pi / 4 * d_species[i] ** 2 / cell.wall_area + 1e-12
    bottoms = xyz[:, 2] - 0.5 * d - cell.seal_diameter       # above the sealing layer's top
    depth = cellmod.ROUGH_DEPTH_DIAMETERS * cell.rough_diameter
    assert bottoms.min() >= -1e-12 and bottoms.max() <= depth + 1e-12
    assert bottoms.std() > 0.2 * depth                        # spread, not one plane
    cellmod.write_data_file(tmp_path / "cell.data", cell, material["solid_density_kg_m3"])
    atoms = np.loadtxt(tmp_path / "cell.data", skiprows=11)
    bottom = atoms[atoms[:, 1] == len(d_species) + 1]
    assert len(bottom) == cell.n_wall_atoms
    assert cell.z_bottom_wall - bottom[:, 6].mean() == pytest.approx(cell.xcm_offset, abs=1e-9)  # data file: 10 digits
    top = atoms[atoms[:, 1] == len(d_species) + 2]
    assert top[:, 6].mean() - cell.z_top_wall == pytest.approx(cell.xcm_offset, abs=1e-9)  # data file: 10 digits


def test_same_seed_same_cell():
    material = load_material(MATERIALS / "lytag_binary.yaml")
    a = cellmod.build_cell(material, 300, 0.04, 10007)
    b = cellmod.build_cell(material, 300, 0.04, 10007)
    c = cellmod.build_cell(material, 300, 0.04, 10009)
    assert np.array_equal(a.positions, b.positions) and not np.array_equal(a.positions, c.positions)


@functools.lru_cache(maxsize=None)
def _quick_cell(name):
    material = load_material(MATERIALS / f"{name}.yaml")
    cond = deck.run_conditions(material, "quick")
    return material, cond, cellmod.build_cell(material, cond["particle_count"], cond["gap_m"],
                                              material["conditions"]["seed"])


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("cell_kind", deck.CELL_KINDS)
def test_deck_renders(name, cell_kind, tmp_path):
    material, cond, cell = _quick_cell(name)
    steps = deck.schedule(cell, cond, "quick", cell_kind)
    text = deck.render_deck(material, cell, cond, steps, cell_kind, 2, "cell.data", "traj.dump", "walls.txt")
    assert "$" not in text.replace("${", "")  # every template field filled, only LIGGGHTS ${var} left
    n_types = len(material["species"]) + 2
    assert f"coefficientFriction peratomtypepair {n_types} " in text
    assert "processors      2 1 1" in text
    assert f"fix bmove  bottom move linear {cond['wall_speed_m_s']:.9g} 0.0 0.0" in text
    assert f"run             {steps['n_sample']}" in text
    assert ("fix body mobile gravity" in text) == (cell_kind != "shear")
    if cell_kind == "gravity":
        # tilted like a chute: (-mu_t g, 0, -g), so that tau/p stays uniform across the gap
        words = text.split("fix body mobile gravity ")[1].split()
        mag, unit = float(words[0]), np.array([float(w) for w in words[2:5]])
        g, mu_t = material["conditions"]["gravity_m_s2"], material["conditions"]["gravity_tilt_friction"]
        assert words[1] == "vector"
        assert mag * unit == pytest.approx([-mu_t * g, 0.0, -g], rel=1e-5)
    if cell_kind == "shear_gradient":
        assert f"gravity {material['conditions']['gradient_accel_m_s2']:.6g} vector 1 0 0" in text
    # the confining force per wall atom times the wall atoms is p * A
    force = float(text.split("aveforce NULL NULL ")[1].split()[0])
    assert -force * cell.n_wall_atoms == pytest.approx(material["conditions"]["pressure_Pa"] * cell.wall_area, rel=1e-6)
    cellmod.write_data_file(tmp_path / "cell.data", cell, material["solid_density_kg_m3"])
    head = (tmp_path / "cell.data").read_text().splitlines()
    assert head[2] == f"{cell.counts.sum() + 2 * cell.n_wall_atoms} atoms"
    assert len(head) == 11 + cell.counts.sum() + 2 * cell.n_wall_atoms


def test_schedule_in_strain_units():
    material = load_material(MATERIALS / "lytag_binary.yaml")
    cond = deck.run_conditions(material, "default")
    assert cond["nominal_shear_rate_s"] == pytest.approx(40.0)
    quick = deck.run_conditions(material, "quick")
    assert quick["nominal_shear_rate_s"] == pytest.approx(40.0)  # U scales with the quick gap
    cell = cellmod.build_cell(material, 200, 0.04, 10007)
    steps = deck.schedule(cell, cond, "default")
    strain_per_step = cond["nominal_shear_rate_s"] * cell.timestep
    # the dump interval is 0.003 strain units rounded to whole steps
    assert abs(steps["dump_every"] * strain_per_step - 0.003) <= 0.5 * strain_per_step
    assert steps["n_sample"] % steps["dump_every"] == 0


def test_bad_size_and_cell_kind():
    material = load_material(MATERIALS / "lytag_binary.yaml")
    with pytest.raises(ValueError, match="size = 'huge'"):
        deck.run_conditions(material, "huge")
    with pytest.raises(ValueError, match="cell_kind = 'vortex'"):
        deck.body_acceleration(material, "vortex")
