"""Where a benchmark number was measured: date, CPU, thread count and versions, for every row."""

import datetime
import platform

import numba
import numpy as np


def environment():
    cpu = platform.processor() or "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"date": datetime.date.today().isoformat(), "cpu": cpu,
            "numba_threads": numba.config.NUMBA_NUM_THREADS, "numpy": np.__version__,
            "numba": numba.__version__, "python": platform.python_version()}


def write_table(path, rows):
    """Write benchmark rows (dicts with the same keys) as a CSV file, atomically: a run that is
    interrupted leaves the previous table, never half of a new one."""
    import csv
    from pathlib import Path
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    tmp.replace(path)
