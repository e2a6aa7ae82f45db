"""Result files that appear whole or not at all.

`atomic_path(path)` gives a temporary name beside `path` (same folder, so the final rename is
atomic on POSIX) to write to; on success it is renamed over `path`, on any error (Ctrl-C
included) it is removed and the error goes on, so an interrupted or failed run never leaves a
half-written file, nor a stray partial one.
"""

import os
from contextlib import contextmanager
from pathlib import Path

PARTIAL_SUFFIX = ".partial"


@contextmanager
def atomic_path(path):
    """Context manager: yields the temporary Path to write; renames it to `path` on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + PARTIAL_SUFFIX)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path, text):
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="") as f:
            f.write(text)
    return Path(path)


def write_bytes(path, data):
    """Write a binary file atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)
    return Path(path)
