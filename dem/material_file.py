"""Material files: schema, loading and validation (SI units throughout).

A material file (``dem/materials/<name>.yaml``) describes one granular mixture and the process
conditions of the flowing zone it is sheared at. Every key is listed in ``SCHEMA`` (top level),
``SPECIES_SCHEMA`` (one entry per size class) and ``CONDITIONS_SCHEMA`` (the run conditions) with
its type, unit, default (``REQUIRED`` when it has none) and allowed range. Validation happens once,
up front, before any file is written or LIGGGHTS is started; every message names the field, the
value given and what is allowed, e.g.::

    species[1].diameter_m = -0.0026: must be in [1e-05, 0.1] m

Numbers like ``5.0e6`` (which PyYAML's YAML 1.1 reads as strings) are accepted for float keys.
Checks beyond single keys: species names unique, weight fractions summing to 1 within 1e-6.
The loaded material is a plain dict with the defaults filled in, plus ``yaml_text`` (the file
verbatim, recorded in every trajectory) and ``sha256`` (its hash).
"""

import hashlib
import math

import yaml

from common import yaml12

REQUIRED = object()


class MaterialError(ValueError):
    """A material file that does not satisfy the schema. The message names the field."""


# key: (type, unit, default, (min, max) or None, description)
SCHEMA = {
    "name": (str, "", REQUIRED, None, "material name, the file's stem"),
    "description": (str, "", "", None, "what the material is and where its numbers come from"),
    "solid_density_kg_m3": (float, "kg m-3", REQUIRED, (100.0, 20000.0), "particle solid density"),
    "youngs_modulus_Pa": (float, "Pa", REQUIRED, (1.0e5, 1.0e12), "(softened) Young's modulus"),
    "poisson_ratio": (float, "", REQUIRED, (0.0, 0.499), "Poisson ratio"),
    "restitution": (float, "", REQUIRED, (0.05, 0.99), "normal coefficient of restitution"),
    "friction": (float, "", REQUIRED, (0.0, 2.0), "sliding (Coulomb) friction coefficient"),
    "rolling_friction": (float, "", 0.0, (0.0, 1.0), "rolling friction coefficient (CDT model)"),
    "species": (list, "", REQUIRED, None, "size classes, coarse to fine, see SPECIES_SCHEMA"),
    "conditions": (dict, "", REQUIRED, None, "run conditions, see CONDITIONS_SCHEMA"),
}

SPECIES_SCHEMA = {
    "name": (str, "", REQUIRED, None, "species name used by the continuum scenes"),
    "diameter_m": (float, "m", REQUIRED, (1.0e-5, 0.1), "particle diameter"),
    "weight_fraction": (float, "", REQUIRED, (0.0, 1.0), "mass fraction of this class"),
}

CONDITIONS_SCHEMA = {
    "pressure_Pa": (float, "Pa", REQUIRED, (10.0, 1.0e7), "confining normal stress on the walls"),
    "wall_speed_m_s": (float, "m s-1", REQUIRED, (1.0e-4, 10.0), "speed U of each wall (+U, -U)"),
    "gap_m": (float, "m", REQUIRED, (1.0e-3, 1.0), "target gap between wall-band centres"),
    "particle_count": (int, "", REQUIRED, (50, 10_000_000), "mobile particles, default size"),
    "quick_gap_m": (float, "m", REQUIRED, (1.0e-3, 1.0), "target gap, quick size"),
    "quick_particle_count": (int, "", REQUIRED, (50, 10_000_000), "mobile particles, quick size"),
    "gravity_m_s2": (float, "m s-2", 9.81, (0.0, 100.0),
                     "gravity across the gap (component along -z), 'gravity' cell"),
    "gravity_tilt_friction": (float, "", REQUIRED, (0.0, 2.0),
                              "'gravity' cell: along-flow body acceleration / gravity across the gap "
                              "(set to the flow's friction tau/p so tau/p stays uniform; dem/deck.py)"),
    "gradient_accel_m_s2": (float, "m s-2", REQUIRED, (0.0, 100.0),
                            "uniform body acceleration along +x, 'shear_gradient' cell"),
    "seed": (int, "", 10007, (10001, 2**31 - 1), "random seed (a prime above 10000)"),
}

FRACTION_TOLERANCE = 1.0e-6


def _is_prime(n):
    if n < 2:
        return False
    for k in range(2, int(math.isqrt(n)) + 1):
        if n % k == 0:
            return False
    return True


def _check_section(data, schema, where):
    """Validate one mapping against its schema; return a copy with defaults filled in."""
    if not isinstance(data, dict):
        raise MaterialError(f"{where or 'file'}: must be a mapping of keys to values, got {data!r}")
    unknown = sorted(set(data) - set(schema))
    if unknown:
        raise MaterialError(f"{where}{unknown[0]}: unknown key (allowed: {', '.join(schema)})")
    out = {}
    for key, (kind, unit, default, limits, _) in schema.items():
        field = f"{where}{key}"
        if key not in data:
            if default is REQUIRED:
                raise MaterialError(f"{field}: missing (required; {schema[key][4]})")
            out[key] = default
            continue
        value = data[key]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is float and isinstance(value, str):
            # YAML 1.1 (PyYAML) reads 5.0e6 (no exponent sign) as a string; accept it as a number
            try:
                value = float(value)
            except ValueError:
                pass
        if not isinstance(value, kind) or isinstance(value, bool):
            raise MaterialError(f"{field} = {value!r}: must be of type {kind.__name__}")
        if limits is not None and not (limits[0] <= value <= limits[1]):
            raise MaterialError(f"{field} = {value!r}: must be in [{limits[0]}, {limits[1]}] {unit}".rstrip())
        out[key] = value
    return out


def validate(data):
    """Validate a parsed material mapping; return it with defaults filled in (raises MaterialError)."""
    material = _check_section(data, SCHEMA, "")
    species = material["species"]
    if not species:
        raise MaterialError("species: must list at least one size class")
    material["species"] = [_check_section(s, SPECIES_SCHEMA, f"species[{i}].") for i, s in enumerate(species)]
    names = [s["name"] for s in material["species"]]
    if len(set(names)) != len(names):
        raise MaterialError(f"species names = {names}: must be unique")
    total = sum(s["weight_fraction"] for s in material["species"])
    if abs(total - 1.0) > FRACTION_TOLERANCE:
        raise MaterialError(f"species[*].weight_fraction sum = {total!r}: must be 1 (within {FRACTION_TOLERANCE})")
    material["conditions"] = _check_section(material["conditions"], CONDITIONS_SCHEMA, "conditions.")
    seed = material["conditions"]["seed"]
    if not _is_prime(seed):
        raise MaterialError(f"conditions.seed = {seed}: must be a prime above 10000")
    return material


def load_material(path):
    """Read and validate a material file. Returns the material dict plus `yaml_text` and `sha256`."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    try:
        data = yaml12.load(text)
    except yaml.YAMLError as err:
        raise MaterialError(f"{path}: not valid YAML: {err}") from err
    try:
        material = validate(data)
    except MaterialError as err:
        raise MaterialError(f"{path}: {err}") from None
    material["yaml_text"] = text
    material["sha256"] = hashlib.sha256(text.encode("utf-8")).hexdigest()
    return material
