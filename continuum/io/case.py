"""Load and validate a scene file; build the objects the continuum stage needs.

    case = load_case("cases/flat_binary_6_2.yaml")
    case.params        # the fully merged parameters (defaults filled in), as written into results
    case.hopper        # geometry.Hopper
    case.surface       # geometry.FillSurface
    case.flow_rate     # m^3/s (controlled, or from the free-fall correlation)
    case.B             # kinematic constant, m

Validation happens once, up front, and raises `CaseError` naming the field, its value and the
allowed range. Nothing is computed or written before it passes.
"""

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from common import yaml12
from common.fields import fail, merge
from continuum.errors import CaseError
from continuum.hopper.geometry import FillSurface, Hopper
from continuum.io.schema import SCHEMA
from continuum.stagnant.model import free_fall_flow_rate, number_mean_diameter

FRACTION_SUM_TOLERANCE = 1e-6


def _fail(source, path, value, expected):
    fail(source, path, value, expected, CaseError)


def _check_fractions(source, path, fractions, n_species):
    if len(fractions) != n_species:
        _fail(source, path, fractions, f"one value per species ({n_species})")
    total = sum(fractions)
    if abs(total - 1.0) > FRACTION_SUM_TOLERANCE:
        _fail(source, path, fractions, f"weight fractions must sum to 1 (they sum to {total:.8g})")


def _cross_checks(source, p):
    g, m, fill, d = p["geometry"], p["mixture"], p["fill"], p["discharge"]
    if g["outlet_diameter_m"] >= g["cylinder_diameter_m"]:
        _fail(source, "geometry.outlet_diameter_m", g["outlet_diameter_m"],
              f"must be smaller than geometry.cylinder_diameter_m ({g['cylinder_diameter_m']} m)")
    if g["cone_half_angle_deg"] is not None:
        if g["cone_height_m"] == 0.0:
            _fail(source, "geometry.cone_half_angle_deg", g["cone_half_angle_deg"],
                  "only with a conical section (geometry.cone_height_m > 0)")
        bottom = 0.5 * g["cylinder_diameter_m"] - g["cone_height_m"] * math.tan(
            math.radians(g["cone_half_angle_deg"]))
        if bottom < 0.5 * g["outlet_diameter_m"] - 1e-12:
            widest = math.degrees(math.atan((g["cylinder_diameter_m"] - g["outlet_diameter_m"])
                                            / (2.0 * g["cone_height_m"])))
            _fail(source, "geometry.cone_half_angle_deg", g["cone_half_angle_deg"],
                  f"the cone does not close: it would end at radius {bottom:.4g} m, inside the outlet "
                  f"radius {0.5 * g['outlet_diameter_m']:.4g} m; allowed (0, {widest:.4g}] deg")
    n = len(m["species"])
    for key in ("diameters_m", "weight_fractions"):
        if len(m[key]) != n:
            _fail(source, f"mixture.{key}", m[key], f"one value per species in mixture.species ({n})")
    _check_fractions(source, "mixture.weight_fractions", m["weight_fractions"], n)
    top = g["cone_height_m"] + g["cylinder_height_m"]
    if fill["rim_height_m"] is not None and fill["rim_height_m"] > top + 1e-12:
        _fail(source, "fill.rim_height_m", fill["rim_height_m"], f"must lie in (0, {top}] m (the top of the wall)")
    if fill["rim_height_m"] is not None and fill["rim_height_m"] < g["cone_height_m"]:
        _fail(source, "fill.rim_height_m", fill["rim_height_m"],
              f"must lie in [{g['cone_height_m']}, {top}] m: a fill ending inside the cone is not supported")
    if fill["solids_fraction"] is not None and fill["solids_fraction"] > m["max_packing_fraction"]:
        _fail(source, "fill.solids_fraction", fill["solids_fraction"],
              f"must lie in (0, mixture.max_packing_fraction = {m['max_packing_fraction']}]")
    if fill["composition"] == "compartments":
        rows = fill["compartment_weight_fractions"]
        if rows is None:
            _fail(source, "fill.compartment_weight_fractions", rows, "required with fill.composition: compartments")
        for k, row in enumerate(rows):
            _check_fractions(source, f"fill.compartment_weight_fractions[{k}]", row, n)
    if fill["composition"] == "table":
        radii, rows = fill["table_radius_m"], fill["table_weight_fractions"]
        if radii is None or rows is None:
            _fail(source, "fill.table_radius_m", radii, "table_radius_m and table_weight_fractions are "
                  "required with fill.composition: table")
        if len(rows) != len(radii):
            _fail(source, "fill.table_weight_fractions", rows, f"one row per radius ({len(radii)})")
        if any(b <= a for a, b in zip(radii, radii[1:])):
            _fail(source, "fill.table_radius_m", radii, "strictly increasing radii")
        for k, row in enumerate(rows):
            _check_fractions(source, f"fill.table_weight_fractions[{k}]", row, n)
    if d["mode"] == "controlled" and d["flow_rate_m3_s"] is None:
        _fail(source, "discharge.flow_rate_m3_s", None, "required with discharge.mode: controlled, in (0, 10] m3 s-1")
    ph = p["physics"]
    for key in ("diffusion_m2_s", "shear_segregation_m2_s", "percolation_m2_s"):
        if ph[key] is not None and len(ph[key]) != n:
            _fail(source, f"physics.{key}", ph[key], f"one value per species ({n})")


def validate_case(raw, source="<case>"):
    """Merge `raw` (a dict from a scene file) over the schema defaults and validate it.
    Returns the merged parameters; raises CaseError on the first problem."""
    merged = merge(source, raw, SCHEMA, error=CaseError)
    _cross_checks(source, merged)
    return merged


@dataclass
class Case:
    params: dict
    source: str
    hopper: Hopper = field(init=False)
    surface: FillSurface = field(init=False)

    def __post_init__(self):
        g, fill = self.params["geometry"], self.params["fill"]
        R = 0.5 * g["cylinder_diameter_m"]
        r_out = 0.5 * g["outlet_diameter_m"]
        if g["cone_height_m"] == 0.0:
            bottom = R
        elif g["cone_half_angle_deg"] is None:
            bottom = r_out
        else:
            bottom = R - g["cone_height_m"] * math.tan(math.radians(g["cone_half_angle_deg"]))
        self.hopper = Hopper(R, g["cylinder_height_m"], g["cone_height_m"], r_out, max(bottom, r_out))
        rim = fill["rim_height_m"] if fill["rim_height_m"] is not None else self.hopper.top
        heap = self.repose_angle if fill["surface"] == "heap" else 0.0
        self.surface = FillSurface(rim, heap, R)

    @property
    def name(self):
        return self.params["name"]

    @property
    def species(self):
        return self.params["mixture"]["species"]

    @property
    def repose_angle(self):
        """Angle of repose, rad."""
        return math.radians(self.params["mixture"]["angle_of_repose_deg"])

    @property
    def fill_solids_fraction(self):
        m, fill = self.params["mixture"], self.params["fill"]
        return fill["solids_fraction"] if fill["solids_fraction"] is not None else m["max_packing_fraction"]

    @property
    def B(self):
        """Kinematic constant, m: the case's value or the number-mean diameter (paper section 3)."""
        d = self.params["discharge"]
        if d["kinematic_constant_m"] is not None:
            return d["kinematic_constant_m"]
        m = self.params["mixture"]
        return number_mean_diameter(m["diameters_m"], m["weight_fractions"])

    @property
    def free_fall_flow_rate(self):
        half = None if self.hopper.cone_height == 0.0 else self.hopper.half_angle
        return free_fall_flow_rate(2 * self.hopper.outlet_radius, half,
                                   self.params["discharge"]["gravity_m_s2"])

    @property
    def flow_rate(self):
        """Volumetric discharge rate Q, m^3/s."""
        d = self.params["discharge"]
        return d["flow_rate_m3_s"] if d["mode"] == "controlled" else self.free_fall_flow_rate

    @property
    def mesh_shape(self):
        """(n_r, n_z) after refinement."""
        mesh = self.params["mesh"]
        return mesh["n_r"] * mesh["refinement"], mesh["n_z"] * mesh["refinement"]

    @property
    def weight_fractions(self):
        return np.asarray(self.params["mixture"]["weight_fractions"])


def _read_scene_file(path):
    source = str(path)
    try:
        raw = yaml12.load(Path(path).read_text())
    except yaml.YAMLError as err:
        raise CaseError(f"{source}: not valid YAML: {err}") from None
    except OSError as err:
        raise CaseError(f"{source}: cannot read the scene file: {err}") from None
    raw = {} if raw is None else raw
    if not isinstance(raw, dict):
        _fail(source, "<file>", raw, "a mapping of keys to values")
    return raw


def _scene_chain(path):
    """[(path, raw)] of a scene file and the files it is a variant of (`base`), nearest first."""
    chain = [(Path(path), _read_scene_file(path))]
    while chain[-1][1].get("base") is not None:
        here, raw = chain[-1]
        base = raw["base"]
        if not isinstance(base, str) or not base or Path(base).name != base or base.endswith(".yaml"):
            _fail(str(here), "base", base, "the name of a scene file beside this one "
                  "(<base> for <base>.yaml, no folder, no extension)")
        if "name" not in raw:
            _fail(str(here), "name", None, "a variant names itself: required when base is set")
        target = here.parent / f"{base}.yaml"
        seen = [p.resolve() for p, _ in chain]
        if target.resolve() in seen:
            loop = " -> ".join([p.stem for p, _ in chain] + [base])
            _fail(str(here), "base", base, f"a chain of bases must not loop ({loop})")
        if not target.is_file():
            _fail(str(here), "base", base, f"no scene file {target}")
        chain.append((target, _read_scene_file(target)))
    return chain


def _overlay(base, top):
    """`top`'s keys over `base`'s: mappings are merged key by key, anything else is replaced."""
    out = dict(base)
    for key, value in top.items():
        both = isinstance(value, dict) and isinstance(base.get(key), dict)
        out[key] = _overlay(base[key], value) if both else value
    return out


def case_files(path):
    """The files a scene is read from: the scene file, then its base chain (Snakemake inputs:
    editing a base reruns its variants)."""
    return [p for p, _ in _scene_chain(path)]


def load_case(path, overrides=None):
    """Read, merge and validate a scene file (over its `base` chain, if it has one).
    `overrides` (dict of dotted keys) patch the result, e.g. {"mesh.refinement": 2}."""
    chain = _scene_chain(path)
    raw = {}
    for _, layer in reversed(chain):
        raw = _overlay(raw, layer)
    source = str(path) if len(chain) == 1 else \
        f"{path} (base {', '.join(str(p) for p, _ in chain[1:])})"
    for dotted, value in (overrides or {}).items():
        node = raw
        *parents, leaf = dotted.split(".")
        for key in parents:
            node = node.setdefault(key, {})
        node[leaf] = value
    return Case(validate_case(raw, source), source)
