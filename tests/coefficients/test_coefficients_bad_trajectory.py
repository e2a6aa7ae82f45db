"""A damaged trajectory given to `python -m coefficients` gets one line naming the file and the
problem, exit status 2, no traceback and no coefficient file: empty, truncated (a real file cut
short), garbage bytes, a compressed chunk overwritten, NaN velocities, a foreign HDF5 file.
The files are made here from a small synthetic trajectory written by `write_trajectory`."""

import contextlib
import io
import subprocess
import sys

import h5py
import numpy as np
import pytest

import coefficients.__main__ as cli
from coefficients.synthetic import ornstein_uhlenbeck_cell
from dem.trajectory import TrajectoryError, read_trajectory, trajectory_frames, write_trajectory
from tests.conftest import REPO

SMALL = dict(n_particles=60, n_frames=120, diameters=(5.2e-3, 2.6e-3), sigma=(0.03, 0.02),
             tau=(0.01, 0.008))


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    path = tmp_path_factory.mktemp("traj") / "good.h5"
    write_trajectory(path, ornstein_uhlenbeck_cell(**SMALL, seed=7))
    return path


def run_cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def refused(path, tmp_path, *extra, shear=None):
    """Exit status and stderr of the command line on `path`; checks that nothing was written."""
    out_json = tmp_path / "c.json"
    code, out, err = run_cli("m", shear or path, out_json, "--no-cost", "--quiet", *extra)
    assert not out_json.exists()
    assert out == ""
    return code, err


def truncated(good, tmp_path, fraction):
    path = tmp_path / "truncated.h5"
    data = good.read_bytes()
    path.write_bytes(data[:int(fraction * len(data))])
    return path


def with_nan_velocity(tmp_path, frame=3, particle=5):
    traj = ornstein_uhlenbeck_cell(**SMALL, seed=7)
    traj.velocity[frame, particle, 2] = np.nan
    path = tmp_path / "nan.h5"
    write_trajectory(path, traj)
    return path


def test_the_good_file_passes(good, tmp_path):
    """The baseline the damaged files are made from runs (so the refusals below are the damage's)."""
    code, out, _ = run_cli("m", good, tmp_path / "c.json", "--no-cost", "--quiet")
    assert code == 0 and (tmp_path / "c.json").exists() and "coefficients m:" in out


@pytest.mark.parametrize("fraction", [0.1, 0.5, 0.99])
def test_truncated_file_names_the_missing_bytes(good, tmp_path, fraction):
    path = truncated(good, tmp_path, fraction)
    code, err = refused(path, tmp_path)
    n = path.stat().st_size
    assert code == 2
    assert err == (f"coefficients: trajectory {path}: truncated: {n} of its "
                   f"{good.stat().st_size} bytes are there (an interrupted write or copy); "
                   "rerun the DEM stage or copy it again\n")


def test_empty_and_garbage_files(tmp_path):
    empty = tmp_path / "empty.h5"
    empty.write_bytes(b"")
    code, err = refused(empty, tmp_path)
    assert code == 2 and err == f"coefficients: trajectory {empty}: the file is empty (0 bytes)\n"
    garbage = tmp_path / "garbage.h5"
    garbage.write_bytes(np.random.default_rng(3).bytes(4096))
    code, err = refused(garbage, tmp_path)
    assert code == 2
    assert err == (f"coefficients: trajectory {garbage}: not an HDF5 file (4096 bytes without "
                   "the HDF5 signature)\n")


def test_overwritten_chunk_is_reported_as_corrupted(good, tmp_path):
    """A compressed velocity chunk overwritten in place: the file opens, the read fails."""
    with h5py.File(good) as f:
        chunk = f["particles/all/velocity/value"].id.get_chunk_info(10)
    data = bytearray(good.read_bytes())
    data[chunk.byte_offset:chunk.byte_offset + chunk.size] = b"\xff" * chunk.size
    path = tmp_path / "corrupted.h5"
    path.write_bytes(bytes(data))
    code, err = refused(path, tmp_path)
    assert code == 2
    assert err.startswith(f"coefficients: trajectory {path}: corrupted, it cannot be read (")
    assert err.count("\n") == 1


def test_nan_velocity_is_named_with_its_frame_and_particle(tmp_path):
    path = with_nan_velocity(tmp_path)
    code, err = refused(path, tmp_path)
    assert code == 2
    assert err == (f"coefficients: trajectory {path}: particles/all/velocity/value holds 1 NaN "
                   "or infinite values (first at frame 3, particle 5)\n")


def test_damaged_cross_check_cells_are_refused_too(good, tmp_path):
    """A truncated shear-gradient cell is refused before any work; a NaN in the gravity cell
    when that cell is read in full."""
    cut = truncated(good, tmp_path, 0.5)
    code, err = refused(good, tmp_path, "--shear-gradient", cut)
    assert code == 2 and err.startswith(f"coefficients: trajectory {cut}: truncated:")
    nan = with_nan_velocity(tmp_path, frame=100, particle=0)
    code, err = refused(good, tmp_path, "--gravity", nan)
    assert code == 2
    assert err.endswith(f"coefficients: trajectory {nan}: particles/all/velocity/value holds 1 NaN "
                        "or infinite values (first at frame 100, particle 0)\n")


def test_foreign_hdf5_file_names_what_is_missing(tmp_path):
    path = tmp_path / "foreign.h5"
    with h5py.File(path, "w") as f:
        f["particles/all/position/value"] = np.zeros((4, 2, 3))
    with pytest.raises(TrajectoryError, match=r"missing particles/all/position/time, .*parameters "
                                              r"\(not a trajectory written by"):
        trajectory_frames(path)


def test_inconsistent_shapes_and_species_are_refused(good, tmp_path):
    path = tmp_path / "shapes.h5"
    path.write_bytes(good.read_bytes())
    with h5py.File(path, "a") as f:
        del f["particles/all/diameter"]
        f["particles/all/diameter"] = np.full(59, 5e-3)
    with pytest.raises(TrajectoryError, match=r"particles/all/diameter has shape \(59,\), expected \(60,\)"):
        read_trajectory(path)
    path.write_bytes(good.read_bytes())
    with h5py.File(path, "a") as f:
        f["particles/all/species"][0] = 2
    with pytest.raises(TrajectoryError, match=r"species holds indices 0\.\.2, but species_names has 2"):
        read_trajectory(path)


def test_no_traceback_from_the_command(good, tmp_path):
    """As a user runs it: a subprocess, one line on stderr, exit status 2."""
    path = truncated(good, tmp_path, 0.5)
    proc = subprocess.run([sys.executable, "-m", "coefficients", "m", str(path),
                           str(tmp_path / "c.json")], cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1
    assert proc.stderr.startswith(f"coefficients: trajectory {path}: truncated:")
