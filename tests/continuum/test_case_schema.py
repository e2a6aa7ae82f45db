"""Scene validation: every kind of bad input fails before any work, naming the field, the value
and the allowed range; the CLI then writes nothing."""

import copy
import subprocess
import sys

import pytest
import yaml

from continuum.case import CaseError, load_case, validate_case
from continuum.case_schema import REQUIRED, SCHEMA
from tests.conftest import REPO, SCENES, scene_path


def raw_scene(name="flat_binary_6_2"):
    return yaml.safe_load(scene_path(name).read_text())


@pytest.mark.parametrize("name", SCENES)
def test_paper_scenes_validate(name):
    case = load_case(scene_path(name))
    assert case.name == name


def test_every_schema_entry_is_documented():
    def walk(schema):
        for key, f in schema.items():
            if isinstance(f, dict):
                yield from walk(f)
            else:
                yield key, f
    for key, f in walk(SCHEMA):
        assert f.doc and f.unit, key
        if f.kind in ("float", "int", "floats") and f.default is not REQUIRED:
            assert f.low is not None or f.high is not None, key


def broken(edit, name="flat_binary_6_2"):
    raw = copy.deepcopy(raw_scene(name))
    edit(raw)
    with pytest.raises(CaseError) as err:
        validate_case(raw, "test.yaml")
    return str(err.value)


def test_missing_key():
    msg = broken(lambda r: r["geometry"].pop("outlet_diameter_m"))
    assert "geometry.outlet_diameter_m" in msg and "missing" in msg


def test_unknown_key():
    msg = broken(lambda r: r["geometry"].update(outlet_radius_m=0.03))
    assert "geometry.outlet_radius_m" in msg and "unknown key" in msg and "outlet_diameter_m" in msg


@pytest.mark.parametrize("value", [0.0, -0.5])
def test_zero_or_negative_length(value):
    msg = broken(lambda r: r["geometry"].update(cylinder_height_m=value))
    assert "geometry.cylinder_height_m" in msg and repr(value) in msg and "(0.0, 100.0]" in msg


def test_outlet_wider_than_hopper():
    msg = broken(lambda r: r["geometry"].update(outlet_diameter_m=0.6))
    assert "geometry.outlet_diameter_m" in msg and "0.55" in msg


def test_weight_fractions_not_summing_to_one():
    msg = broken(lambda r: r["mixture"].update(weight_fractions=[0.4, 0.5]))
    assert "mixture.weight_fractions" in msg and "sum to 1" in msg and "0.9" in msg


def test_compartment_fractions_not_summing_to_one():
    def edit(r):
        r["fill"]["compartment_weight_fractions"][2] = [0.5, 0.6]
    msg = broken(edit)
    assert "fill.compartment_weight_fractions[2]" in msg and "sum to 1" in msg


@pytest.mark.parametrize("value", [0.0, 90.0, 95.0, -10.0])
def test_angle_of_repose_outside_open_interval(value):
    msg = broken(lambda r: r["mixture"].update(angle_of_repose_deg=value))
    assert "mixture.angle_of_repose_deg" in msg and "(0.0, 90.0)" in msg


@pytest.mark.parametrize("value", [1.0, 1.2])
def test_max_packing_fraction_not_below_one(value):
    msg = broken(lambda r: r["mixture"].update(max_packing_fraction=value))
    assert "mixture.max_packing_fraction" in msg and "(0.0, 1.0)" in msg


def test_cone_that_does_not_close():
    # 0.4 m cylinder radius over a 0.65 m cone: a 40 deg half-angle would end at r < 0 (the
    # widest angle that still reaches the outlet is 29.15 deg)
    msg = broken(lambda r: r["geometry"].update(cone_half_angle_deg=40.0), "conical_ternary_6_3")
    assert "geometry.cone_half_angle_deg" in msg and "does not close" in msg and "29.15" in msg


def test_wrong_types_and_list_lengths():
    assert "mesh.n_r" in broken(lambda r: r["mesh"].update(n_r=14.5))
    assert "mixture.diameters_m" in broken(lambda r: r["mixture"].update(diameters_m=[0.005]))
    assert "mixture.diameters_m[1]" in broken(lambda r: r["mixture"].update(diameters_m=[0.005, -1e-3]))
    assert "fill.surface" in broken(lambda r: r["fill"].update(surface="dome"))


def test_bad_case_on_the_command_line_writes_nothing(tmp_path):
    raw = raw_scene()
    raw["mixture"]["weight_fractions"] = [0.5, 0.6]
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(raw))
    out = tmp_path / "results" / "continuum" / "bad" / "bad.h5"
    proc = subprocess.run([sys.executable, "-m", "continuum", "run", str(bad), "--out", str(out)],
                          cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 2
    assert "mixture.weight_fractions" in proc.stderr
    assert not (tmp_path / "results").exists()
