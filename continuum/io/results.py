"""Result files of a scene: one HDF5 file, its XDMF description, outlet.csv and a small
summary.json, written so that a scene's result appears whole or not at all (`publish`).

Each file is written under its final name into a staging folder beside its final place,
`<folder>/.<tag>.partial/` (same file names, so files that refer to each other, the XDMF naming
its HDF5 file, refer to the names they will have); a failure or Ctrl-C while writing removes the
staging folder and leaves any older result untouched. Then the old summary.json is removed
first, the staged files are renamed into place (each rename atomic on POSIX, same file system),
summary.json last: a summary.json is only ever beside the files of its own run. A failure
between the renames removes every file of the result, so an interrupted rename never leaves a new
HDF5 file beside an old summary.json; the result is then absent, and the run can be repeated.
Every HDF5 file carries the merged case parameters (YAML text), the code version, and a unit
attribute on every dataset.
"""

import json
import math
import os
import shutil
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


def summary_scene(path):
    """The scene a summary.json belongs to (its "scene"), or None when it names none (not a
    scene summary, or unreadable)."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    return data.get("scene") if isinstance(data, dict) else None


def results_in_folder(folder):
    """{file name: scene} of the scene results (HDF5 files this stage wrote: a "scene" attribute
    and a /case group) directly in `folder`."""
    found = {}
    for path in sorted(Path(folder).glob("*.h5")) if Path(folder).is_dir() else []:
        try:
            with h5py.File(path, "r") as f:
                if "scene" in f.attrs and "case" in f:
                    found[path.name] = str(f.attrs["scene"])
        except OSError:
            continue              # not HDF5, or not readable: not a result of this stage
    return found


def staging_folder(final, tag):
    """Where `final` is written before `publish` renames it into place."""
    return Path(final).parent / f".{tag}.partial"


def publish(writers, manifest, tag):
    """Write the files of one result so that it appears whole or not at all (module docstring).

    writers: list of (final path, write) with write(path) writing the file at `path`, called in
    order with the staged path (same name, in `staging_folder(final, tag)`); manifest: the final
    path (one of them) that marks the result complete, written into place last; tag: names the
    staging folders (the result's HDF5 stem, so that two results in one folder do not share one).
    """
    finals = [Path(final) for final, _ in writers]
    manifest = Path(manifest)
    stages = sorted({staging_folder(f, tag) for f in finals})
    staged = [staging_folder(f, tag) / f.name for f in finals]
    try:
        for stage in stages:
            shutil.rmtree(stage, ignore_errors=True)      # left over by a killed run
            stage.mkdir(parents=True)
        for (_, write), path in zip(writers, staged):
            write(path)
    except BaseException:
        for stage in stages:
            shutil.rmtree(stage, ignore_errors=True)
        raise
    order = sorted(range(len(finals)), key=lambda k: finals[k] == manifest)   # manifest last
    try:
        manifest.unlink(missing_ok=True)
        for k in order:
            os.replace(staged[k], finals[k])
    except BaseException:
        for final in finals:
            final.unlink(missing_ok=True)
        raise
    finally:
        for stage in stages:
            shutil.rmtree(stage, ignore_errors=True)
    return finals
