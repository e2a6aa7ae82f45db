"""Material files: the shipped ones load, broken ones fail naming the field, value and range."""

from pathlib import Path

import pytest
import yaml

from dem.material_file import MaterialError, load_material

MATERIALS = Path(__file__).resolve().parents[2] / "dem" / "materials"
SPECIES_ORDER = {
    "polypropylene": ["mono"],
    "lytag_binary": ["coarse", "fine"],
    "lytag_ternary": ["coarse", "intermediate", "fine"],
    "glass_beads": ["coarse", "fine"],
}


@pytest.mark.parametrize("name", sorted(SPECIES_ORDER))
def test_shipped_material_loads_with_species_in_order(name):
    material = load_material(MATERIALS / f"{name}.yaml")
    assert material["name"] == name
    assert [s["name"] for s in material["species"]] == SPECIES_ORDER[name]
    assert len(material["sha256"]) == 64 and material["yaml_text"].startswith("#")


def test_paper_values():
    binary = load_material(MATERIALS / "lytag_binary.yaml")
    assert [(s["diameter_m"], s["weight_fraction"]) for s in binary["species"]] == [(5.2e-3, 0.4), (2.6e-3, 0.6)]
    assert binary["solid_density_kg_m3"] == 825.0
    ternary = load_material(MATERIALS / "lytag_ternary.yaml")
    assert [s["diameter_m"] for s in ternary["species"]] == [7.8e-3, 5.5e-3, 2.6e-3]
    assert load_material(MATERIALS / "polypropylene.yaml")["solid_density_kg_m3"] == 900.0


def _broken(tmp_path, edit, text=None):
    """The message of a broken copy of lytag_binary.yaml (`edit` of its data, or `text`)."""
    data = yaml.safe_load((MATERIALS / "lytag_binary.yaml").read_text())
    edit(data)
    path = tmp_path / "broken.yaml"
    path.write_text(text if text is not None else yaml.safe_dump(data))
    with pytest.raises(MaterialError) as err:
        load_material(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: "), msg          # every message names the file first
    return msg.removeprefix(f"{path}: ")


def test_unknown_key_names_the_key(tmp_path):
    msg = _broken(tmp_path, lambda d: d.update(youngs_modulus=1e6))
    assert msg.startswith("youngs_modulus = 1000000.0 is not allowed: unknown key; allowed keys "
                          "here: name, description, solid_density_kg_m3, youngs_modulus_Pa")


def test_unknown_condition_key(tmp_path):
    msg = _broken(tmp_path, lambda d: d["conditions"].update(shear_rate=3.0))
    assert msg.startswith("conditions.shear_rate = 3.0 is not allowed: unknown key")


def test_missing_key(tmp_path):
    msg = _broken(tmp_path, lambda d: d.pop("friction"))
    assert msg == ("friction is missing: required, a number in [0.0, 2.0] "
                   "(sliding (Coulomb) friction coefficient)")


def test_missing_species_key(tmp_path):
    msg = _broken(tmp_path, lambda d: d["species"][0].pop("diameter_m"))
    assert msg.startswith("species[0].diameter_m is missing: required, a number in [1e-05, 0.1] m")


def test_negative_diameter_names_field_value_and_range(tmp_path):
    msg = _broken(tmp_path, lambda d: d["species"][1].update(diameter_m=-2.6e-3))
    assert msg == "species[1].diameter_m = -0.0026 is not allowed: a number in [1e-05, 0.1] m"


def test_fractions_not_summing_to_one(tmp_path):
    msg = _broken(tmp_path, lambda d: d["species"][0].update(weight_fraction=0.5))
    assert msg == ("species[*].weight_fraction = [0.5, 0.6] is not allowed: weight fractions "
                   "that sum to 1 within 1e-06 (these sum to 1.1)")


def test_wrong_type(tmp_path):
    msg = _broken(tmp_path, lambda d: d["conditions"].update(particle_count="many"))
    assert msg == "conditions.particle_count = 'many' is not allowed: an integer in [50, 10000000]"


def test_a_quoted_number_is_text_as_in_a_scene_file(tmp_path):
    """Strings are handled as in scene files: a quoted number is text, refused for a number."""
    text = (MATERIALS / "lytag_binary.yaml").read_text().replace(
        "youngs_modulus_Pa: 5.0e6", 'youngs_modulus_Pa: "5.0e6"')
    msg = _broken(tmp_path, lambda d: None, text)
    assert msg == ("youngs_modulus_Pa = '5.0e6' is not allowed: a number in "
                   "[100000.0, 1000000000000.0] Pa")


def test_empty_species_list(tmp_path):
    msg = _broken(tmp_path, lambda d: d.update(species=[]))
    assert msg == ("species = [] is not allowed: a non-empty list of mappings with the keys "
                   "name, diameter_m, weight_fraction")


def test_seed_must_be_prime(tmp_path):
    msg = _broken(tmp_path, lambda d: d["conditions"].update(seed=10011))  # 10011 = 3 * 47 * 71
    assert msg == "conditions.seed = 10011 is not allowed: a prime above 10000"


def test_duplicate_species_names(tmp_path):
    msg = _broken(tmp_path, lambda d: d["species"][1].update(name="coarse"))
    assert msg == ("species[*].name = ['coarse', 'coarse'] is not allowed: unique names, one "
                   "per size class")


def test_yaml_exponent_without_sign_is_a_number(tmp_path):
    text = (MATERIALS / "lytag_binary.yaml").read_text().replace("youngs_modulus_Pa: 5.0e6", "youngs_modulus_Pa: 7.0e6")
    path = tmp_path / "m.yaml"
    path.write_text(text)
    assert load_material(path)["youngs_modulus_Pa"] == 7.0e6
