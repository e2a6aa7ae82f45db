"""Command line of the DEM stage: run one shear cell and write its HDF5 trajectory.

    python -m dem MATERIAL.yaml OUT.h5 [--size default|quick] [--cell-kind shear|shear_gradient|gravity]
                  [--procs N] [--liggghts-log FILE] [--quiet] [--json]

Progress is read from LIGGGHTS' screen output as it runs (the `Step` column of its thermo table,
against the step counts of the run schedule, dem.deck.schedule): a bar on a terminal, a line every
10% in a log (stderr), nothing with --quiet. At the end a summary of the run (shear rate, solid
fraction, wall stress, cost) goes to stdout; --json prints the summary dict instead.
"""

import argparse
import json
import os
import signal
import sys
import tempfile
import threading
import time
from pathlib import Path

from common.progress import ProgressBar
from dem import LiggghtsError, MaterialError, RunCheckError, run_cell
from dem.deck import CELL_KINDS, SIZES

PHASES = (("compaction", "n_compact"), ("shearing", "n_steady"), ("sampling", "n_sample"))
POLL_S = 0.5   # s between reads of the screen file


class ThermoParser:
    """Steps of LIGGGHTS' thermo table from its screen output, one line at a time.

    A table starts at a header line whose first word is `Step` and ends at `Loop time of ...`;
    inside it, a line starting with an integer is a thermo row (other lines, e.g. WARNING, are
    skipped). The step count is cumulative over the deck's runs."""

    def __init__(self):
        self.in_table = False
        self.step = None
        self.runs_done = 0

    def feed(self, line):
        """The step of a thermo row, else None."""
        words = line.split()
        if not words:
            return None
        if words[0] == "Step":
            self.in_table = True
        elif words[0] == "Loop" and line.lstrip().startswith("Loop time of"):
            self.in_table = False
            self.runs_done += 1
        elif self.in_table and words[0].isdigit():
            self.step = int(words[0])
            return self.step
        return None


class LogFollower:
    """The complete lines added to a growing text file since the last call (a partial last line
    waits for its end; a file that was truncated or replaced is read again from its start)."""

    def __init__(self, path):
        self.path, self.pos, self.partial = Path(path), 0, ""

    def new_lines(self):
        try:
            with open(self.path, errors="replace") as f:
                if os.fstat(f.fileno()).st_size < self.pos:
                    self.pos, self.partial = 0, ""
                f.seek(self.pos)
                chunk = f.read()
                self.pos = f.tell()
        except FileNotFoundError:
            return []
        *lines, self.partial = (self.partial + chunk).split("\n")
        return lines


class StepBar:
    """Progress of a LIGGGHTS run on stderr (`common.progress`): steps done of the run's total,
    and the phase they are in. `phases`: [(name, n_steps)] in run order."""

    def __init__(self, label, phases, width=40, stream=None):
        self.bar = ProgressBar(label, width, stream)
        self.bounds, total = [], 0
        for name, n in phases:
            total += n
            self.bounds.append((total, name))
        self.total = total

    def phase(self, step):
        return next((name for bound, name in self.bounds if step <= bound), self.bounds[-1][1])

    def __call__(self, step):
        frac = min(step / self.total, 1.0) if self.total else 0.0
        self.bar(frac, f"step {step:>{len(str(self.total))}d} / {self.total}  {self.phase(step)}")


class LogWatcher:
    """Follows a LIGGGHTS screen file in a background thread and feeds the bar."""

    def __init__(self, log_path, bar, n_runs=len(PHASES)):
        self.follower, self.parser, self.bar = LogFollower(log_path), ThermoParser(), bar
        self.n_runs, self.interval = n_runs, POLL_S
        self.finished = threading.Event()
        self.stop_event = threading.Event()
        self.thread = threading.Thread(target=self._loop, daemon=True)

    def _drain(self):
        for line in self.follower.new_lines():
            if self.parser.feed(line) is not None:
                self.bar(self.parser.step)
            if self.parser.runs_done >= self.n_runs and not self.finished.is_set():
                self.finished.set()
                self.bar.bar.note("LIGGGHTS finished; reading the dump, checking the run, "
                                  "writing the trajectory")

    def _loop(self):
        while not self.stop_event.wait(self.interval):
            self._drain()

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop_event.set()
        self.thread.join()
        if exc[0] is None:
            self._drain()


def planned_phases(material_path, size, cell_kind):
    """[(phase, steps)] of the run, from the driver's own preparation (cell and schedule; about a
    second); None when the material file is bad (run_cell then reports it)."""
    from dem.driver import prepare
    from dem.material_file import load_material
    try:
        material = load_material(material_path)
    except MaterialError:
        return None
    with tempfile.TemporaryDirectory() as scratch:
        steps = prepare(material, size, cell_kind, 1, scratch)[2]
    return [(name, int(steps[key])) for name, key in PHASES]


def closing_summary(s, out, wall_time):
    """The run's headline numbers, as text."""
    ranks = f"{s['n_procs']} MPI rank{'s' if s['n_procs'] > 1 else ''}"
    return "\n".join([
        f"dem {s['material_name']}, {s['cell_kind']} cell ({s['size']} size): trajectory {out}",
        f"  grains                  {s['n_particles']} ({s['n_atoms']} atoms with the walls), "
        f"{s['n_steps']} steps, {s['n_frames']} frames sampled",
        f"  core shear rate         {s['shear_rate_s']:.2f} 1/s (nominal {s['nominal_shear_rate_s']:.2f}, "
        f"2U/gap {s['apparent_shear_rate_s']:.2f}); sample halves "
        + ", ".join(f"{v:.2f}" for v in s["shear_rate_halves_s"]) + " 1/s",
        f"  sampled strain          {s['sampled_strain']:.1f}",
        f"  solid fraction          {s['solid_fraction']:.3f}",
        f"  wall stress             {s['wall_stress_Pa']:.0f} Pa, gap {1e3 * s['gap_m']:.1f} mm",
        f"  core profile            within {s['profile_max_deviation']:.1%} of linear (largest deviation, "
        "of the core velocity difference)",
        f"  LIGGGHTS                {s['liggghts_wall_time_s']:.1f} s on {ranks}, "
        f"{s['particle_steps_per_s']:.3g} particle-steps/s",
        f"  wall time               {wall_time:.1f} s",
    ])


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m dem", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("material", help="material file, dem/materials/<name>.yaml")
    parser.add_argument("out", help="trajectory to write (.h5)")
    parser.add_argument("--size", default="default", choices=list(SIZES),
                        help="default: Green-Kubo statistics (minutes); quick: tests (seconds)")
    parser.add_argument("--cell-kind", default="shear", choices=list(CELL_KINDS))
    parser.add_argument("--procs", type=int, default=1, help="MPI ranks (1 = serial)")
    parser.add_argument("--liggghts-log", default=None, help="keep LIGGGHTS' screen output here")
    parser.add_argument("--quiet", action="store_true", help="no progress")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = parser.parse_args(argv)
    # a cancelled Snakemake job sends SIGTERM: exit through Python so that LIGGGHTS is stopped and
    # the scratch directory with the raw dump is removed
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    t0 = time.perf_counter()
    phases = None if args.quiet else planned_phases(args.material, args.size, args.cell_kind)
    log_path, scratch_log = args.liggghts_log, None
    if phases and not log_path:   # the progress needs the screen output in a file we know
        fd, scratch_log = tempfile.mkstemp(prefix="dem-screen-", suffix=".txt")
        os.close(fd)
        log_path = scratch_log
    try:
        if phases:
            Path(log_path).parent.mkdir(parents=True, exist_ok=True)
            Path(log_path).write_text("")   # an old log must not show as progress
            label = f"{Path(args.material).stem} {args.cell_kind}"
            with LogWatcher(log_path, StepBar(label, phases)):
                summary = run_cell(args.material, args.out, size=args.size, cell_kind=args.cell_kind,
                                   n_procs=args.procs, log_path=log_path)
        else:
            summary = run_cell(args.material, args.out, size=args.size, cell_kind=args.cell_kind,
                               n_procs=args.procs, log_path=args.liggghts_log)
    except (MaterialError, LiggghtsError, RunCheckError) as err:
        if isinstance(err, LiggghtsError):
            scratch_log = None   # its message names the screen file: keep it
        if phases and sys.stderr.isatty():
            sys.stderr.write("\n")   # end the bar's line
        print(f"dem: {type(err).__name__}: {err}", file=sys.stderr)
        return 1
    finally:
        if scratch_log:
            Path(scratch_log).unlink(missing_ok=True)
    if args.json:
        print(json.dumps(summary, indent=1, default=float))
    else:
        print(closing_summary(summary, args.out, time.perf_counter() - t0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
