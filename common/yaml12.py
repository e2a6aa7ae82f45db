"""YAML with the numbers of YAML 1.2.

PyYAML implements YAML 1.1, whose float pattern needs a dot and a signed exponent: `3e-3`, `1e6`
and `5.0e6` are read as strings, so a scene with `flow_rate_m3_s: 3e-3` would be refused as "not a
number". YAML 1.2's core schema reads them all as floats. `load` is `yaml.safe_load` with the 1.2
float pattern added (every 1.1 float still parses the same); `scalar` reads one command-line value
(`--set key=3e-3`) the same way.
"""

import re

import yaml


class Loader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 floats (`1e6`, `3e-3`, `.5`, `-.inf`, `.nan`)."""


# the YAML 1.2 core schema's float: digits with an optional dot and an optional exponent of
# either sign, or the special values; an integer without dot or exponent stays an int
_FLOAT_12 = re.compile(r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
                          |[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""", re.X)
_INT = re.compile(r"^[-+]?[0-9]+$")


class _Float12:
    """Matches floats but not plain integers (those keep the int resolver)."""

    @staticmethod
    def match(text):
        return _FLOAT_12.match(text) is not None and _INT.match(text) is None


Loader.add_implicit_resolver("tag:yaml.org,2002:float", _Float12, list("-+0123456789."))


def load(text):
    """Parse YAML text (a str or an open file) with YAML 1.2 floats."""
    return yaml.load(text, Loader=Loader)


def scalar(text):
    """One value as written on a command line (`3e-3`, `true`, `[1, 2]`, `flat`)."""
    return load(text)
