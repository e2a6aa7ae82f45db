"""Result files of a scene: one HDF5 file and a small summary.json beside it.

Both are written under temporary names and renamed only when complete, so an interrupted or failed
run never leaves a file that looks finished. Every HDF5 file carries the merged case parameters
(YAML text), the code version, and a unit attribute on every dataset.
"""

import json
import math
from datetime import datetime, timezone
from pathlib import Path

import h5py
import numpy as np
import yaml

from common.atomic import atomic_path, write_text
from common.versioning import code_version


def _write_group(group, data):
    """Write a nested dict {name: (array, unit) | dict | scalar-attr} into an HDF5 group."""
    for name, value in data.items():
        if isinstance(value, dict):
            _write_group(group.require_group(name), value)
        elif isinstance(value, tuple):
            array, unit = value
            ds = group.create_dataset(name, data=np.asarray(array))
            ds.attrs["unit"] = unit
        else:
            group.attrs[name] = value


def write_result(path, case, groups, attrs=None):
    """Write a scene result. `groups` is {group: {dataset: (array, unit), attr: scalar, ...}}."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["scene"] = case.name
        f.attrs["code_version"] = code_version()
        f.attrs["created_utc"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
        f.attrs["units"] = "SI: m, s, kg, Pa; each dataset has a 'unit' attribute"
        for key, value in (attrs or {}).items():
            f.attrs[key] = value
        f.create_group("case").attrs["parameters_yaml"] = yaml.safe_dump(case.params, sort_keys=False)
        f["case"].attrs["source"] = case.source
        _write_group(f, groups)


def finite_or_null(value):
    """NaN and infinities as None: JSON has no NaN (Python writes a bare `NaN` that strict
    readers refuse); in a summary they mean "not defined for this run"."""
    if isinstance(value, dict):
        return {k: finite_or_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_null(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_summary(path, summary):
    """Write the headline numbers as JSON (keys name quantity and unit; null: not defined for
    this run)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, json.dumps(finite_or_null(summary), indent=2, sort_keys=False,
                                allow_nan=False) + "\n")
