"""Scene validation: every kind of bad input fails before any work, naming the field, the value
and the allowed range; the CLI then writes nothing."""

import copy
import subprocess
import sys

import pytest
import yaml

from continuum.errors import CaseError
from continuum.io.case import case_files, load_case, validate_case
from common.fields import REQUIRED
from continuum.io.schema import SCHEMA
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
    assert msg == ("test.yaml: geometry.outlet_diameter_m is missing: required, a number in "
                   "(0.0, 100.0] m (Diameter of the central circular outlet.)")


def test_unknown_key():
    msg = broken(lambda r: r["geometry"].update(outlet_radius_m=0.03))
    assert msg.startswith("test.yaml: geometry.outlet_radius_m = 0.03 is not allowed: unknown "
                          "key; allowed keys here: cylinder_height_m, cylinder_diameter_m")


def test_the_message_format_of_material_files():
    """One format for scene and material files (common.fields): <file>: <path> = <value> is not
    allowed: <what is allowed, with unit>."""
    msg = broken(lambda r: r["geometry"].update(outlet_diameter_m=-0.075))
    assert msg == "test.yaml: geometry.outlet_diameter_m = -0.075 is not allowed: a number in (0.0, 100.0] m"
    msg = broken(lambda r: r["mesh"].update(n_r=14.5))
    assert msg == "test.yaml: mesh.n_r = 14.5 is not allowed: an integer in [2, 4000]"


def test_a_quoted_number_is_text_as_in_a_material_file():
    msg = broken(lambda r: r["discharge"].update(flow_rate_m3_s="3e-3"))
    assert msg == ("test.yaml: discharge.flow_rate_m3_s = '3e-3' is not allowed: a number in "
                   "(0.0, 10.0] m3 s-1, or null")
    msg = broken(lambda r: r.update(material=5))
    assert msg == "test.yaml: material = 5 is not allowed: a string"


def test_every_float_spelling_in_a_scene_file(tmp_path):
    """YAML 1.1 (PyYAML) reads 3e-3 as text; scene files are read as YAML 1.2 (common.yaml12)."""
    text = scene_path("flat_binary_6_2").read_text()
    for spelling in ("3e-3", "3E-3", "3.0e-3", "0.3e-2", "30e-4", ".003"):
        path = tmp_path / "s.yaml"
        path.write_text(text.replace("flow_rate_m3_s: 2.8e-3", f"flow_rate_m3_s: {spelling}"))
        assert load_case(path).flow_rate == pytest.approx(0.003, rel=1e-15), spelling


def test_every_float_spelling_on_the_command_line(capsys):
    from continuum.__main__ import main
    assert main(["check", str(scene_path("flat_binary_6_2")),
                 "--set", "discharge.flow_rate_m3_s=3e-3", "--set", "time.max_step_s=1e-2"]) == 0
    params = yaml.safe_load(capsys.readouterr().out)
    assert params["discharge"]["flow_rate_m3_s"] == 0.003
    assert params["time"]["max_step_s"] == 0.01


@pytest.mark.parametrize("command", ["check", "run"])
def test_set_without_equals_says_key_value_is_expected(tmp_path, command):
    proc = subprocess.run([sys.executable, "-m", "continuum", command, str(scene_path("flat_binary_6_2")),
                           "--set", "foo"], cwd=tmp_path, capture_output=True, text=True,
                          env={**__import__("os").environ, "PYTHONPATH": str(REPO)})
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: --set 'foo': expected KEY=VALUE")
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert list(tmp_path.iterdir()) == []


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


# --- variants: a scene file with `base:` ------------------------------------------------------

def write_scene(folder, name, raw):
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_variant_replaces_only_the_keys_it_names(tmp_path):
    base = raw_scene()
    write_scene(tmp_path, "flat_binary_6_2", base)
    variant = write_scene(tmp_path, "fine_mesh", {
        "name": "fine_mesh", "base": "flat_binary_6_2",
        "mesh": {"n_r": 28}, "mixture": {"weight_fractions": [0.5, 0.5]},
        "physics": {"flow_closure": "momentum"}})
    case = load_case(variant)
    plain = load_case(scene_path("flat_binary_6_2"))
    assert case.name == "fine_mesh" and case.params["base"] == "flat_binary_6_2"
    # named keys replaced (a list whole), their siblings kept from the base
    assert case.params["mesh"]["n_r"] == 28 and case.params["mesh"]["n_z"] == base["mesh"]["n_z"]
    assert case.params["mixture"]["weight_fractions"] == [0.5, 0.5]
    assert case.params["mixture"]["diameters_m"] == base["mixture"]["diameters_m"]
    assert case.params["physics"]["flow_closure"] == "momentum"
    assert case.params["physics"]["diffusion_m2_s"] == base["physics"]["diffusion_m2_s"]
    # everything else is the base's
    for key in ("geometry", "fill", "discharge", "report"):
        assert case.params[key] == plain.params[key], key


def test_variant_of_a_variant_and_its_files(tmp_path):
    write_scene(tmp_path, "flat_binary_6_2", raw_scene())
    write_scene(tmp_path, "momentum", {"name": "momentum", "base": "flat_binary_6_2",
                                       "physics": {"flow_closure": "momentum"}})
    top = write_scene(tmp_path, "momentum_2x", {"name": "momentum_2x", "base": "momentum",
                                                "mesh": {"refinement": 2}})
    case = load_case(top)
    assert case.params["physics"]["flow_closure"] == "momentum"
    assert case.params["mesh"]["refinement"] == 2
    assert [p.name for p in case_files(top)] == ["momentum_2x.yaml", "momentum.yaml",
                                                 "flat_binary_6_2.yaml"]
    assert case_files(scene_path("flat_binary_6_2")) == [scene_path("flat_binary_6_2")]


def test_bad_value_from_the_base_names_both_files(tmp_path):
    base = raw_scene()
    base["mesh"]["n_r"] = 0
    write_scene(tmp_path, "flat_binary_6_2", base)
    variant = write_scene(tmp_path, "v", {"name": "v", "base": "flat_binary_6_2"})
    with pytest.raises(CaseError, match=r"v\.yaml \(base .*flat_binary_6_2\.yaml\): mesh\.n_r = 0"):
        load_case(variant)


@pytest.mark.parametrize("layout, message", [
    ({"v": {"name": "v", "base": "missing"}}, r"base = 'missing' .*no scene file"),
    ({"v": {"name": "v", "base": "w"}, "w": {"name": "w", "base": "v"}},
     r"base = 'v' .*must not loop \(v -> w -> v\)"),
    ({"v": {"name": "v", "base": "v"}}, r"must not loop \(v -> v\)"),
    ({"v": {"name": "v", "base": "../flat_binary_6_2"}}, r"no folder, no extension"),
    ({"v": {"name": "v", "base": "flat_binary_6_2.yaml"}}, r"no folder, no extension"),
    ({"v": {"name": "v", "base": 3}}, r"base = 3 is not allowed"),
    ({"v": {"base": "flat_binary_6_2"}}, r"v\.yaml: name = None .*a variant names itself"),
])
def test_bad_base_fails_naming_the_field(tmp_path, layout, message):
    write_scene(tmp_path, "flat_binary_6_2", raw_scene())
    for name, raw in layout.items():
        write_scene(tmp_path, name, raw)
    with pytest.raises(CaseError, match=message):
        load_case(tmp_path / "v.yaml")


@pytest.mark.parametrize("name", SCENES)
def test_momentum_variant_of_each_paper_scene_differs_only_in_the_closure(name):
    variant = load_case(scene_path(f"{name}_momentum")).params
    plain = load_case(scene_path(name)).params
    assert variant["physics"]["flow_closure"] == "momentum"
    assert plain["physics"]["flow_closure"] == "kinematic"
    differ = {k for k in plain if plain[k] != variant[k]}
    assert differ == {"name", "base", "description", "physics"}
    assert {k for k in plain["physics"] if plain["physics"][k] != variant["physics"][k]} == \
        {"flow_closure"}
