"""Readers for the raw LIGGGHTS text output of a shear-cell run (SI units).

* the custom dump ``id type diameter xu yu zu vx vy vz`` sorted by id (``dump_modify sort id``),
  one frame per dump interval, mobile grains only;
* the wall file written by ``fix print``: step, top and bottom wall-layer centre heights (m) and
  the normal stress the bed exerts on the top wall (Pa), at the dump steps.

This LIGGGHTS build has no HDF5 or compressed dump styles, so the text dump is the only route; it
is parsed in one pass with numpy and deleted by the driver once the HDF5 trajectory is written.
"""

import numpy as np

DUMP_COLUMNS = ("id", "type", "diameter", "xu", "yu", "zu", "vx", "vy", "vz")
HEADER_LINES = 9


class DumpError(RuntimeError):
    """A dump that is not what the deck asked for (truncated, wrong columns, changing count)."""


def read_dump(path):
    """Parse a text dump. Returns dict of steps (n_frames,), ids, types (n,), diameter (n,) m,
    position, velocity (n_frames, n, 3) in m and m/s. Requires a constant, id-sorted atom set."""
    with open(path, "rb") as f:
        lines = f.read().split(b"\n")
    if lines and lines[-1] == b"":
        lines.pop()
    if len(lines) < HEADER_LINES or lines[0] != b"ITEM: TIMESTEP":
        raise DumpError(f"{path}: not a LIGGGHTS text dump")
    n = int(lines[3])
    columns = tuple(lines[8].decode().split()[2:])
    if columns != DUMP_COLUMNS:
        raise DumpError(f"{path}: columns {columns}, expected {DUMP_COLUMNS}")
    frame_len = HEADER_LINES + n
    if len(lines) % frame_len:
        raise DumpError(f"{path}: {len(lines)} lines is not a whole number of {n}-atom frames (truncated?)")
    n_frames = len(lines) // frame_len
    steps = np.empty(n_frames, dtype=np.int64)
    chunks = []
    for k in range(n_frames):
        head = lines[k * frame_len: k * frame_len + HEADER_LINES]
        if head[0] != b"ITEM: TIMESTEP" or int(head[3]) != n:
            raise DumpError(f"{path}: frame {k} is malformed or has a different atom count")
        steps[k] = int(head[1])
        chunks.append(b" ".join(lines[k * frame_len + HEADER_LINES:(k + 1) * frame_len]))
    data = np.fromstring(b" ".join(chunks), sep=" ")  # C-speed text parsing
    if data.size != n_frames * n * len(DUMP_COLUMNS):
        raise DumpError(f"{path}: expected {n_frames * n * len(DUMP_COLUMNS)} numbers, read {data.size}")
    data = data.reshape(n_frames, n, len(DUMP_COLUMNS))
    ids = data[0, :, 0].astype(np.int64)
    if np.any(data[:, :, 0] != data[0:1, :, 0]) or np.any(np.diff(ids) <= 0):
        raise DumpError(f"{path}: atom ids are not sorted or not the same in every frame")
    return {
        "steps": steps, "ids": ids, "types": data[0, :, 1].astype(np.int64),
        "diameter": data[0, :, 2].copy(),
        "position": np.ascontiguousarray(data[:, :, 3:6]),
        "velocity": np.ascontiguousarray(data[:, :, 6:9]),
    }


def read_wall_file(path):
    """Wall history: dict of steps, z_top_m, z_bottom_m, wall_stress_Pa (arrays)."""
    table = np.loadtxt(path, comments="step", ndmin=2)
    return {"steps": table[:, 0].astype(np.int64), "z_top_m": table[:, 1], "z_bottom_m": table[:, 2],
            "wall_stress_Pa": table[:, 3]}
