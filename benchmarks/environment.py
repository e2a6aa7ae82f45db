"""Where a benchmark number was measured: date, CPU, thread count and versions, for every row."""

import datetime
import platform

import numba
import numpy as np

from common.atomic import write_text  # noqa: F401  (the benchmarks' writer: one atomic writer)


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


def write_table(path, rows, restval=None):
    """Write benchmark rows (dicts) as a CSV file, atomically: a run that is interrupted leaves
    the previous table, never half of a new one. Columns: the first row's keys, or with
    `restval` (the value of a missing key) those of the row with the most keys."""
    import csv
    import io
    fields = list(rows[0]) if restval is None else list(max(rows, key=len))
    buf = io.StringIO(newline="")
    writer = csv.DictWriter(buf, fieldnames=fields, restval="" if restval is None else restval)
    writer.writeheader()
    writer.writerows(rows)
    write_text(path, buf.getvalue())


