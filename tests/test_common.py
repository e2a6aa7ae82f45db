"""Shared plumbing (common/): YAML 1.2 numbers, atomic files, the kernel cache keyed to the code."""

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from common import yaml12
from common.atomic import atomic_path, write_text
from common.progress import ProgressBar

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("text, value", [("3e-3", 3e-3), ("1e6", 1e6), ("5.0e6", 5e6),
                                         ("1.0e+6", 1e6), (".5", 0.5), ("-2.5E-4", -2.5e-4)])
def test_every_float_spelling_is_a_float(text, value):
    parsed = yaml12.scalar(text)
    assert isinstance(parsed, float) and parsed == value


@pytest.mark.parametrize("text, value", [("7", 7), ("-3", -3), ("true", True), ("flat", "flat"),
                                         ("1e", "1e"), ("[1e-3, 2]", [1e-3, 2])])
def test_other_scalars_keep_their_yaml_meaning(text, value):
    parsed = yaml12.scalar(text)
    assert parsed == value and type(parsed) is type(value)


def test_a_failed_write_leaves_neither_the_file_nor_a_partial(tmp_path):
    target = tmp_path / "out" / "result.txt"
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise KeyboardInterrupt
    assert not target.exists() and list(target.parent.iterdir()) == []


def test_a_failed_rewrite_keeps_the_old_file(tmp_path):
    target = write_text(tmp_path / "result.txt", "old\n")
    with pytest.raises(ValueError):
        with atomic_path(target) as tmp:
            tmp.write_text("new\n")
            raise ValueError("disk full")
    assert target.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["result.txt"]


def test_progress_in_a_log_writes_a_line_per_tenth(tmp_path):
    log = tmp_path / "log.txt"
    with open(log, "w") as stream:
        bar = ProgressBar("scene", stream=stream)
        for k in range(101):
            bar(k / 100, f"t = {k} s")
    lines = log.read_text().splitlines()
    assert len(lines) == 11 and lines[-1] == "scene: 100.0%  t = 100 s"


KERNELS = {
    "a.py": """
        from common.jit import njit

        @njit
        def f(x):
            return x + {increment}
        """,
    "b.py": """
        from common.jit import njit
        from pkg.a import f

        @njit
        def g(x):
            return 2.0 * f(x)
        """,
}


def _write_package(root, increment):
    (root / "pkg").mkdir(exist_ok=True)
    (root / "pkg" / "__init__.py").write_text("")
    for name, text in KERNELS.items():
        (root / "pkg" / name).write_text(textwrap.dedent(text).format(increment=increment))


def _g_of_one(root, cache):
    """g(1.0) computed in a fresh process, with the kernel cache in `cache`."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(root))
    env.pop("NUMBA_DISABLE_JIT", None)
    out = subprocess.run([sys.executable, "-c", "from pkg.b import g; print(g(1.0))"], cwd=root,
                         env=env, capture_output=True, text=True, check=True).stdout
    return float(out)


def test_an_edit_to_a_called_kernel_takes_effect_through_the_cache(tmp_path):
    """numba's own cache keeps g's machine code when f, in another file, changes; ours does not."""
    shutil.copytree(REPO / "common", tmp_path / "common",
                    ignore=shutil.ignore_patterns("__pycache__"))
    jit = tmp_path / "common" / "jit.py"             # the key: this tree's packages
    jit.write_text(jit.read_text().replace(
        'KEYED_PACKAGES = ("common", "continuum", "coefficients", "dem")',
        'KEYED_PACKAGES = ("common", "pkg")'))
    cache = tmp_path / "cache"
    _write_package(tmp_path, 1.0)
    assert _g_of_one(tmp_path, cache) == 4.0
    assert _g_of_one(tmp_path, cache) == 4.0          # from the cache
    assert any(cache.rglob("*.nbi"))
    _write_package(tmp_path, 10.0)
    assert _g_of_one(tmp_path, cache) == 22.0
