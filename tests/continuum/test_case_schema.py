"""Scene validation: every kind of bad input fails before any work, naming the field, the value
and the allowed range; the CLI then writes nothing."""

import copy
import subprocess
import sys

import numpy as np
import pytest
import yaml

from continuum.errors import CaseError
from continuum.io.case import case_files, case_warnings, fill_mean_composition, load_case, validate_case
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


# --- scenes that run but must not run silently: refused or warned about ------------------------

def warnings_of(name="flat_binary_6_2", **overrides):
    return case_warnings(load_case(scene_path(name), overrides))


@pytest.mark.parametrize("name", SCENES + [f"{s}_momentum" for s in SCENES] + ["quick_binary_dem"])
def test_the_shipped_scenes_have_no_warnings(name):
    assert warnings_of(name) == []


def test_a_controlled_rate_above_free_fall_is_warned_about():
    """6.2's outlet lets 2.798e-3 m3/s fall out (0.58 g^0.5 d^2.5 with d = 0.075 m, g = 9.81);
    10.7 x that ran to the end without a word."""
    q_ff = 0.58 * 9.81**0.5 * 0.075**2.5
    assert warnings_of(**{"discharge.flow_rate_m3_s": 1.04 * q_ff}) == []     # within 5%
    [text] = warnings_of(**{"discharge.flow_rate_m3_s": 10.7 * q_ff})
    assert text.startswith(f"discharge.flow_rate_m3_s = {10.7 * q_ff:.4g} m3 s-1 is 10.7 x the "
                           f"free-fall rate {q_ff:.4g} m3 s-1 of this outlet (warned above 1.05 x)")
    # free fall asks for no rate of its own
    assert warnings_of(**{"discharge.mode": "free_fall", "discharge.flow_rate_m3_s": 1.0}) == []


def test_an_outlet_under_six_grain_diameters_is_warned_about_and_under_one_refused():
    # 6.2's coarse grains are 5.2 mm: 6 d = 31.2 mm; the rate scaled with the outlet (no
    # free-fall warning) and the mesh fine enough for it (no cell warning)
    small = {"geometry.outlet_diameter_m": 0.03, "discharge.flow_rate_m3_s": 2.5e-4,
             "mesh.refinement": 2}
    [text] = warnings_of(**small)
    assert text.startswith("geometry.outlet_diameter_m = 0.03 m is 5.77 largest grain diameters "
                           "(mixture.diameters_m up to 0.0052 m), fewer than 6: an outlet this "
                           "small may arch")
    assert warnings_of(**{**small, "geometry.outlet_diameter_m": 0.0313}) == []
    raw = copy.deepcopy(raw_scene())
    raw["geometry"]["outlet_diameter_m"] = 0.005
    with pytest.raises(CaseError, match=r"geometry\.outlet_diameter_m = 0\.005 is not allowed: "
                                        r"wider than the largest grain \(mixture\.diameters_m up "
                                        r"to 0\.0052 m\)"):
        validate_case(raw, "test.yaml")


def test_an_outlet_narrower_than_a_cell_names_the_refinement_needed():
    # 6.2: R = 0.275 m on 14 rings (dr = 19.6 mm), r_out = 37.5 mm spans 1.91 rings; on 6 rings
    # 0.82: one ring needs 0.275 / 6 / 0.0375 = 1.22 -> refinement 2, two rings 2.44 -> 3
    [text] = warnings_of(**{"mesh.n_r": 6})
    assert text == ("geometry.outlet_diameter_m = 0.075 m: its radius spans 0.82 grid cells of "
                    "dr = 0.04583 m (mesh.n_r = 6 x mesh.refinement = 1), fewer than 1: the "
                    "outlet is not resolved and the outlet curves depend on the mesh; "
                    "mesh.refinement = 2 gives at least one cell across the outlet radius, 3 at "
                    "least two (or mesh.n_r = 12, 18).")
    assert warnings_of(**{"mesh.n_r": 6, "mesh.refinement": 2}) == []
    assert warnings_of(**{"mesh.n_r": 8}) == []                 # 1.09 cells


def test_weight_fractions_that_contradict_the_fill_are_warned_about():
    [text] = warnings_of(**{"mixture.weight_fractions": [0.5, 0.5]})
    B_fill = 1.0 / (0.4 / 5.2e-3**3 + 0.6 / 2.6e-3**3) * (0.4 / 5.2e-3**2 + 0.6 / 2.6e-3**2)
    B_file = 1.0 / (0.5 / 5.2e-3**3 + 0.5 / 2.6e-3**3) * (0.5 / 5.2e-3**2 + 0.5 / 2.6e-3**2)
    assert text == ("mixture.weight_fractions = [0.5, 0.5] differ from the mean composition of "
                    "the fill (fill.composition: compartments, [0.4, 0.6]) by 0.1, more than "
                    "0.01: the fill ignores mixture.weight_fractions, but the kinematic constant "
                    f"B is computed from them ({B_file:.4g} m, against {B_fill:.4g} m from the "
                    "fill's mean).")
    assert warnings_of(**{"mixture.weight_fractions": [0.409, 0.591]}) == []
    [text] = warnings_of(**{"mixture.weight_fractions": [0.5, 0.5],
                            "discharge.kinematic_constant_m": 3e-3})
    assert text.endswith("they describe another mixture than the fill (B is set by "
                         "discharge.kinematic_constant_m).")
    # a uniform fill is mixture.weight_fractions itself
    assert warnings_of(**{"mixture.weight_fractions": [0.5, 0.5], "fill.composition": "uniform"}) == []


def brute_force_fill_mean(case, n=1500):
    """The fill's mean composition by a midpoint sum over (r, z) of 2 pi r dr dz inside the hopper
    and under the fill surface, each point taking the row of its relative radius r / R(z) as
    `hopper.fill` lays it down: an independent check of the closed form."""
    h, surface, fill = case.hopper, case.surface, case.params["fill"]
    z = (np.arange(n) + 0.5) / n * surface.apex_height
    s = (np.arange(n) + 0.5) / n
    wall = h.wall_radius(z)
    r = s[None, :] * wall[:, None]                                  # (z, s)
    inside = z[:, None] <= surface.height(r)
    weight = np.where(inside, r * wall[:, None], 0.0)               # 2 pi r dr dz, up to constants
    if fill["composition"] == "compartments":
        rows = np.asarray(fill["compartment_weight_fractions"])
        share = s**2 if fill["compartment_widths"] == "equal_area" else s
        c = rows[np.minimum((share * len(rows)).astype(int), len(rows) - 1)]   # (s, k)
        c = np.broadcast_to(c[None], r.shape + (rows.shape[1],))
    else:
        radii, rows = np.asarray(fill["table_radius_m"]), np.asarray(fill["table_weight_fractions"])
        c = np.stack([np.interp(s * h.cylinder_radius, radii, rows[:, k]) for k in range(rows.shape[1])], -1)
        c = np.broadcast_to(c[None], r.shape + (rows.shape[1],))
    return np.einsum("zs,zsk->k", weight, c) / weight.sum()


@pytest.mark.parametrize("name, overrides", [
    ("flat_binary_6_2", {}),
    ("conical_ternary_6_3", {}),                                   # a heap on a cone
    ("conical_ternary_6_3", {"fill.compartment_widths": "equal_area"}),
    ("flat_binary_6_2", {"fill.surface": "heap", "fill.rim_height_m": 0.5}),
    ("flat_binary_6_2", {"fill.composition": "table", "fill.table_radius_m": [0.0, 0.275],
                         "fill.table_weight_fractions": [[0.1, 0.9], [0.7, 0.3]]}),
])
def test_fill_mean_composition_against_a_quadrature_of_the_fill(name, overrides):
    case = load_case(scene_path(name), overrides)
    assert fill_mean_composition(case) == pytest.approx(brute_force_fill_mean(case), abs=1e-4)


def test_fill_mean_composition_of_the_paper_fills():
    """6.2's compartments average 40/60 over the cross-section (its composition_source); 6.3's
    heap adds fines-rich material near the axis to its ring-area mean of 1/3 each."""
    assert fill_mean_composition(load_case(scene_path("flat_binary_6_2"))) == pytest.approx(
        [0.4, 0.6], abs=1e-12)
    coarse = fill_mean_composition(load_case(scene_path("conical_ternary_6_3")))[0]
    assert 0.325 < coarse < 1.0 / 3.0


def test_check_prints_the_warnings_and_exits_0(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "continuum", "check",
                           str(scene_path("flat_binary_6_2")), "--set", "mesh.n_r=6"],
                          cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert yaml.safe_load(proc.stdout)["mesh"]["n_r"] == 6
    assert proc.stderr.startswith("warning: geometry.outlet_diameter_m = 0.075 m: its radius "
                                  "spans 0.82 grid cells")


def test_check_reads_the_coefficient_file_a_scene_needs(tmp_path):
    """physics.coefficients: file -- check reads results/coefficients/<material>.json (relative
    to where it runs) as a run would: missing or broken, exit 2 naming the file, no traceback."""
    args = [sys.executable, "-m", "continuum", "check", str(scene_path("flat_binary_6_2")),
            "--set", "physics.coefficients=file"]
    env = {**__import__("os").environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, env=env)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "results/coefficients/lytag_binary.json, which does not exist" in proc.stderr
    folder = tmp_path / "results" / "coefficients"
    folder.mkdir(parents=True)
    (folder / "lytag_binary.json").write_text('{"species": {"coarse": ')       # truncated
    proc = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, env=env)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith("error: ") and "lytag_binary.json" in proc.stderr
    assert proc.stdout == ""


def test_a_scene_name_must_be_a_plain_name():
    msg = broken(lambda r: r.update(name="../x"))
    assert msg.startswith("test.yaml: name = '../x' is not allowed: a plain name")
