"""One field validator for the input files of every stage: scene files (`continuum.io.schema`)
and material files (`dem.material_file`).

A schema is a mapping of keys to `Field` entries (or to a nested schema, for a nested mapping).
Each Field names the key's kind, unit, default (`REQUIRED` when it has none), meaning and allowed
range. `merge(source, raw, schema)` fills in the defaults, converts the numbers and refuses, on
the first problem, with one message format:

    <file>: <path> = <value> is not allowed: <what is allowed, with unit>
    <file>: <path> is missing: required, <what is allowed, with unit> (<meaning>)

e.g. ``cases/x.yaml: geometry.outlet_diameter_m = -0.075 is not allowed: a number in (0.0, 100.0] m``
or ``dem/materials/y.yaml: species[1].diameter_m = -0.0026 is not allowed: a number in
[1e-05, 0.1] m``. An unknown key is refused the same way, with the keys allowed there.

Values are taken as the YAML 1.2 reader (`common.yaml12`) gives them: a number is an int or a
float (an int is accepted where a float is asked for; a bool never is), and a string is never a
number, quoted or not (`"5e6"` in quotes is text, refused for a float key in every file).
"""

import math
from dataclasses import dataclass

REQUIRED = object()

KINDS = ("float", "int", "str", "bool", "choice", "floats", "strs", "float_lists", "mappings")


class FieldError(ValueError):
    """An input file that does not satisfy its schema (the stages raise their own subclass of
    ValueError through the `error` argument)."""


@dataclass(frozen=True)
class Field:
    """One key of an input file.

    kind: "float", "int", "str", "bool", "choice" (one of `choices`), "floats" / "strs" (non-empty
    lists), "float_lists" (a non-empty list of lists of floats), "mappings" (a non-empty list of
    mappings, each validated against the schema `items`). low / high bound numbers (and the
    numbers of the lists), open `(` or closed `[` as written in `bounds`. nullable: null is
    allowed (and means "use the documented fallback"). unit: SI, "-" or "" for none."""

    kind: str
    unit: str
    default: object
    doc: str
    low: float = None
    high: float = None
    bounds: str = "()"     # "()" open, "[]" closed, "[)" or "(]"
    choices: tuple = ()
    nullable: bool = False
    items: dict = None     # kind "mappings": the schema of each entry

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"Field kind {self.kind!r}: expected one of {', '.join(KINDS)}")

    def range_text(self):
        """The allowed range as written in messages: "(0.0, 100.0]", "one of 'a', 'b'", "any"."""
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.low is None and self.high is None:
            return "any"
        lo = "-inf" if self.low is None else repr(self.low)
        hi = "inf" if self.high is None else repr(self.high)
        return f"{self.bounds[0]}{lo}, {hi}{self.bounds[1]}"

    @property
    def unit_text(self):
        return "" if self.unit in ("", "-") else f" {self.unit}"

    def allowed(self):
        """What is allowed, in words, with the unit."""
        rng = "" if self.range_text() == "any" else f" in {self.range_text()}"
        text = {
            "float": f"a number{rng}{self.unit_text}",
            "int": f"an integer{rng}",
            "str": "a string",
            "bool": "true or false",
            "choice": self.range_text(),
            "floats": f"a non-empty list of numbers{rng}{self.unit_text}",
            "strs": "a non-empty list of unique names",
            "float_lists": f"a non-empty list of lists of numbers{rng}{self.unit_text}",
            "mappings": "a non-empty list of mappings with the keys "
                        + ", ".join(self.items or {}),
        }[self.kind]
        return text + (", or null" if self.nullable else "")

    def element(self):
        """The Field of one number of a "floats" / "float_lists" entry."""
        return Field("float", self.unit, None, self.doc, self.low, self.high, self.bounds)


def fail(source, path, value, allowed, error=FieldError):
    """Raise `error` in the one format: <source>: <path> = <value> is not allowed: <allowed>."""
    raise error(f"{source}: {path} = {value!r} is not allowed: {allowed}")


def is_number(x):
    """A finite int or float, not a bool."""
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def in_range(x, f):
    lo_ok = f.low is None or (x >= f.low if f.bounds[0] == "[" else x > f.low)
    hi_ok = f.high is None or (x <= f.high if f.bounds[1] == "]" else x < f.high)
    return lo_ok and hi_ok


def check_value(source, path, value, f, error=FieldError):
    """The value of one key, checked against its Field and converted (floats to float)."""
    if value is None:
        if f.nullable:
            return None
        fail(source, path, value, f"a value is required: {f.allowed()}", error)
    kind = f.kind
    if kind == "str":
        if not isinstance(value, str):
            fail(source, path, value, f.allowed(), error)
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            fail(source, path, value, f.allowed(), error)
        return value
    if kind == "choice":
        if isinstance(value, bool) or value not in f.choices:
            fail(source, path, value, f.allowed(), error)
        return value
    if kind in ("float", "int"):
        whole = isinstance(value, int) and not isinstance(value, bool)
        if not is_number(value) or (kind == "int" and not whole) or not in_range(value, f):
            fail(source, path, value, f.allowed(), error)
        return float(value) if kind == "float" else int(value)
    if kind == "strs":
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value) \
                or len(set(value)) != len(value):
            fail(source, path, value, f.allowed(), error)
        return list(value)
    if kind == "floats":
        if not isinstance(value, list) or not value:
            fail(source, path, value, f.allowed(), error)
        return [check_value(source, f"{path}[{k}]", v, f.element(), error)
                for k, v in enumerate(value)]
    if kind == "float_lists":
        if not isinstance(value, list) or not value:
            fail(source, path, value, f.allowed(), error)
        row = Field("floats", f.unit, None, f.doc, f.low, f.high, f.bounds)
        return [check_value(source, f"{path}[{k}]", v, row, error) for k, v in enumerate(value)]
    # kind == "mappings"
    if not isinstance(value, list) or not value:
        fail(source, path, value, f.allowed(), error)
    return [merge(source, v, f.items, f"{path}[{k}].", error) for k, v in enumerate(value)]


def merge(source, raw, schema, prefix="", error=FieldError):
    """`raw` (a mapping read from a file) over the defaults of `schema`, every key checked.
    Returns the merged mapping (nested schemas give nested mappings); raises `error` naming
    `source` (the file), the dotted path of the key, its value and what is allowed."""
    if not isinstance(raw, dict):
        fail(source, prefix.rstrip(".") or "<file>", raw, "a mapping of keys to values", error)
    unknown = sorted(set(raw) - set(schema), key=str)
    if unknown:
        key = unknown[0]
        fail(source, f"{prefix}{key}", raw[key],
             "unknown key; allowed keys here: " + ", ".join(schema), error)
    merged = {}
    for key, f in schema.items():
        path = prefix + key
        if isinstance(f, dict):
            merged[key] = merge(source, raw.get(key, {}), f, path + ".", error)
        elif key in raw:
            merged[key] = check_value(source, path, raw[key], f, error)
        elif f.default is REQUIRED:
            raise error(f"{source}: {path} is missing: required, {f.allowed()} ({f.doc})")
        else:
            merged[key] = f.default
    return merged
