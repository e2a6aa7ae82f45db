"""Running the LIGGGHTS binary (serial or MPI) and surfacing its own error messages.

LIGGGHTS prints ``ERROR: ...`` (or ``ERROR on proc N: ...``) lines to its screen output and then
aborts; under MPI the abort can kill the process before a block-buffered pipe is flushed, so the
binary is started through ``stdbuf -oL`` (line-buffered stdout) and its screen output goes to a
file. After a non-zero exit, or an exit with ERROR lines, `LiggghtsError` carries those lines
verbatim (or the last lines of output when there are none).

MPI: ``mpirun -np N`` with ``--allow-run-as-root`` when running as root and ``--oversubscribe``
(a Snakemake job may be given more slots than Open MPI counts as free); the deck's
``processors N 1 1`` splits the box along x, the only split that keeps every rank busy.
"""

import os
import shutil
import subprocess

LIGGGHTS = "liggghts"


class LiggghtsError(RuntimeError):
    """LIGGGHTS failed; the message holds LIGGGHTS' own ERROR lines."""


def command(deck_name, n_procs):
    """The argument list that runs `deck_name` (relative to the working directory) on n_procs ranks."""
    if shutil.which(LIGGGHTS) is None:
        raise LiggghtsError(f"the '{LIGGGHTS}' binary is not on PATH (apt-get install liggghts)")
    cmd = ["stdbuf", "-oL", LIGGGHTS, "-in", deck_name, "-log", "none"]
    if n_procs > 1:
        mpi = ["mpirun", "-np", str(n_procs), "--oversubscribe"]
        if os.geteuid() == 0:
            mpi.append("--allow-run-as-root")
        cmd = mpi + cmd
    return cmd


def error_lines(text):
    """LIGGGHTS' ERROR lines in its screen output."""
    return [line.strip() for line in text.splitlines() if line.lstrip().startswith("ERROR")]


def run_liggghts(deck_name, workdir, n_procs, screen_path):
    """Run a deck in `workdir`, screen output to `screen_path`. Raises LiggghtsError on failure."""
    with open(screen_path, "w") as screen:
        proc = subprocess.Popen(command(deck_name, n_procs), cwd=workdir, stdout=screen,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        try:
            proc.wait()
        except BaseException:
            # interrupted (Ctrl-C, or SIGTERM turned into SystemExit by dem.__main__): SIGTERM first,
            # which mpirun forwards to its ranks (SIGKILL would orphan them), then SIGKILL
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
            raise
    with open(screen_path, errors="replace") as f:
        text = f.read()
    errors = error_lines(text)
    if proc.returncode != 0 or errors:
        detail = "\n".join(errors) if errors else "\n".join(text.splitlines()[-15:])
        raise LiggghtsError(f"LIGGGHTS exited with status {proc.returncode} ({screen_path}):\n{detail}")
    return text
