"""The one field validator (common/fields.py) of scene files and material files: every kind, the
merge over defaults, and the one message format."""

import pytest

from common.fields import REQUIRED, Field, FieldError, merge

SCHEMA = {
    "name": Field("str", "-", REQUIRED, "a name"),
    "length_m": Field("float", "m", 1.0, "a length", 0.0, 10.0, "(]"),
    "count": Field("int", "", 3, "a count", 1, 9, "[]"),
    "flag": Field("bool", "-", False, "a switch"),
    "shape": Field("choice", "-", "flat", "a shape", choices=("flat", "heap")),
    "sizes_m": Field("floats", "m", None, "sizes", 0.0, 1.0, "(]", nullable=True),
    "rows": Field("float_lists", "-", None, "rows", 0.0, 1.0, "[]", nullable=True),
    "names": Field("strs", "-", None, "names", nullable=True),
    "items": Field("mappings", "", None, "entries", nullable=True,
                   items={"label": Field("str", "", REQUIRED, "its label"),
                          "mass_kg": Field("float", "kg", REQUIRED, "its mass", 0.0, None, "()")}),
    "inner": {"speed_m_s": Field("float", "m s-1", 2.0, "a speed", 0.0, 5.0, "[]")},
}


class MyError(ValueError):
    pass


def message(raw):
    with pytest.raises(MyError) as err:
        merge("f.yaml", raw, SCHEMA, error=MyError)
    return str(err.value)


def test_defaults_filled_and_numbers_converted():
    out = merge("f.yaml", {"name": "a", "length_m": 2, "inner": {}}, SCHEMA)
    assert out == {"name": "a", "length_m": 2.0, "count": 3, "flag": False, "shape": "flat",
                   "sizes_m": None, "rows": None, "names": None, "items": None,
                   "inner": {"speed_m_s": 2.0}}
    assert isinstance(out["length_m"], float)
    out = merge("f.yaml", {"name": "a", "sizes_m": [1, 0.5], "rows": [[0, 1]], "names": ["x"],
                           "items": [{"label": "p", "mass_kg": 3}]}, SCHEMA)
    assert out["sizes_m"] == [1.0, 0.5] and out["rows"] == [[0.0, 1.0]]
    assert out["items"] == [{"label": "p", "mass_kg": 3.0}]


@pytest.mark.parametrize("raw, expected", [
    ({"name": "a", "length_m": 0.0}, "f.yaml: length_m = 0.0 is not allowed: a number in (0.0, 10.0] m"),
    ({"name": "a", "length_m": "2"}, "f.yaml: length_m = '2' is not allowed: a number in (0.0, 10.0] m"),
    ({"name": "a", "length_m": True}, "f.yaml: length_m = True is not allowed: a number in (0.0, 10.0] m"),
    ({"name": "a", "length_m": float("nan")},
     "f.yaml: length_m = nan is not allowed: a number in (0.0, 10.0] m"),
    ({"name": "a", "count": 2.0}, "f.yaml: count = 2.0 is not allowed: an integer in [1, 9]"),
    ({"name": "a", "count": 10}, "f.yaml: count = 10 is not allowed: an integer in [1, 9]"),
    ({"name": 3}, "f.yaml: name = 3 is not allowed: a string"),
    ({"name": "a", "flag": "yes"}, "f.yaml: flag = 'yes' is not allowed: true or false"),
    ({"name": "a", "shape": "dome"}, "f.yaml: shape = 'dome' is not allowed: one of 'flat', 'heap'"),
    ({"name": "a", "sizes_m": [0.5, 2.0]},
     "f.yaml: sizes_m[1] = 2.0 is not allowed: a number in (0.0, 1.0] m"),
    ({"name": "a", "sizes_m": []},
     "f.yaml: sizes_m = [] is not allowed: a non-empty list of numbers in (0.0, 1.0] m, or null"),
    ({"name": "a", "rows": [[0.5], [2]]}, "f.yaml: rows[1][0] = 2 is not allowed: a number in [0.0, 1.0]"),
    ({"name": "a", "names": ["x", "x"]},
     "f.yaml: names = ['x', 'x'] is not allowed: a non-empty list of unique names, or null"),
    ({"name": "a", "items": [{"label": "p", "mass_kg": -1}]},
     "f.yaml: items[0].mass_kg = -1 is not allowed: a number in (0.0, inf) kg"),
    ({"name": "a", "items": [{"label": "p"}]},
     "f.yaml: items[0].mass_kg is missing: required, a number in (0.0, inf) kg (its mass)"),
    ({"name": "a", "inner": {"speed_m_s": 6}},
     "f.yaml: inner.speed_m_s = 6 is not allowed: a number in [0.0, 5.0] m s-1"),
    ({"name": "a", "inner": 3}, "f.yaml: inner = 3 is not allowed: a mapping of keys to values"),
    ({"name": "a", "inner": {"sped_m_s": 1}},
     "f.yaml: inner.sped_m_s = 1 is not allowed: unknown key; allowed keys here: speed_m_s"),
    ({"length_m": 1.0}, "f.yaml: name is missing: required, a string (a name)"),
    ({"name": None}, "f.yaml: name = None is not allowed: a value is required: a string"),
    ([1, 2], "f.yaml: <file> = [1, 2] is not allowed: a mapping of keys to values"),
])
def test_one_message_format(raw, expected):
    assert message(raw) == expected


def test_unknown_kind_is_a_programming_error():
    with pytest.raises(ValueError, match="kind 'number'"):
        Field("number", "m", 0.0, "x")


def test_default_error_class():
    with pytest.raises(FieldError, match="length_m = -1"):
        merge("f.yaml", {"name": "a", "length_m": -1}, SCHEMA)
