"""Benchmark: what a user waits for, whole processes (issue 22, item 1).

Each measurement is a fresh process, `python -m continuum run CASE --out <tmp>/<scene>/<scene>.h5
--quiet`, timed from launch to exit (interpreter start, imports, kernel loading, the run and the
result files), for each paper scene (6.1, 6.2, 6.3) and closure (kinematic; momentum: the
*_momentum scenes):

- warm: the user's kernel cache (common.jit, keyed to the sources) already holds the kernels: one
        untimed run first fills it (the momentum closure's with a short run), then N runs;
- cold: NUMBA_CACHE_DIR set to a fresh empty folder for each run, so every kernel compiles.
Kinematic scenes run whole. Momentum scenes run only their first second of discharge, warm and
cold (`--set time.end_time_s=1`; `--momentum-end 0` for whole runs): a whole momentum run is its
time loop (6.1/6.2/6.3 at the 1e-3 s step: about 250/80/560 s on this machine, issue 22 item 4),
so the first second measures what the process adds to it (imports, kernel loading or
compilation, stress at rest, the first factorisation) plus one simulated second.

Beside each run, in the same loop (alternating with it, so both see the same load), the floor: a
fresh interpreter that imports numpy, numba and h5py and exits. And a second floor, "numba
ready": the same imports and one call of a trivial cached @njit kernel (cache filled first),
which is what any process that calls a cached kernel pays on top (numba builds its typing and
target registries on the first call, and its array maths imports scipy.linalg to check for BLAS).

Medians of the repeats, with the spread, the machine, date and load average (1 min, at the start
and end of each row: above 1.5 the row is marked `busy`), written to
results/benchmarks/user_wait.csv and a short user_wait.md. The .md also lists where a warm
kinematic process spends its time: `python -X importtime` (the largest imports) and cProfile of
`continuum.run.run_scene` (the largest cumulative items), for each kinematic scene.

`--code DIR` (repeatable) times the code in another checkout (e.g. `git archive <commit> | tar -x
-C DIR`) with this interpreter, warm only, interleaved scene by scene with this checkout, for
before/after comparisons; the `code` column names each by its git commit (or the folder's name).

    nice -n 10 .venv/bin/python benchmarks/user_wait.py [--warm 5] [--cold 1]
        [--scenes consistency_6_1 ...] [--closures kinematic momentum] [--no-cold] [--code DIR]
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
OUT = REPO / "results" / "benchmarks" / "user_wait.csv"
SCENES = ("consistency_6_1", "flat_binary_6_2", "conical_ternary_6_3")
MOMENTUM_END_S = 1.0           # simulated seconds of a momentum run (0: the whole run)
BUSY_LOAD = 1.5                # 1-min load average above which a row is marked busy (2 cores)
TARGET_RATIO = 2.0             # issue 22 item 2: warm kinematic process within 2x the floor

FLOOR = "import numpy, numba, h5py"
NUMBA_READY = ("import numpy, numba, h5py\n"
               "@numba.njit(cache=True)\n"
               "def one(x):\n"
               "    return x + 1.0\n"
               "one(1.0)\n")
PROFILE = r"""
import cProfile, io, pstats, sys
from continuum.run import run_scene
profile = cProfile.Profile()
profile.enable()
run_scene(sys.argv[1], sys.argv[2])
profile.disable()
out = io.StringIO()
pstats.Stats(profile, stream=out).sort_stats("cumulative").print_stats(60)
print(out.getvalue())
"""


def child_env(cache_dir=None):
    env = {**os.environ, "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS", "1")}
    env.pop("NUMBA_CACHE_DIR", None)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = str(cache_dir)
    return env


def timed(argv, cwd, env):
    """(wall s from launch to exit, stdout) of one process; raises on a failed run."""
    start = time.perf_counter()
    done = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, argv))} exited {done.returncode}:\n{done.stderr[-2000:]}")
    return wall, done.stdout


def numba_ready_argv(folder):
    """The numba-ready floor's command: its script lives in `folder` (numba caches only kernels
    defined in a file), its kernel cache in folder/cache."""
    script = Path(folder) / "numba_ready.py"
    if not script.exists():
        script.write_text(NUMBA_READY)
    return [sys.executable, str(script)]


def run_argv(code, scene, out_dir, overrides=()):
    argv = [sys.executable, "-m", "continuum", "run", str(Path(code) / "cases" / f"{scene}.yaml"),
            "--out", str(Path(out_dir) / scene / f"{scene}.h5"), "--quiet"]
    for item in overrides:
        argv += ["--set", item]
    return argv


def run_wall(stdout):
    """The closing summary's own wall time (run_scene, s), or None."""
    m = re.search(r"wall time\s+([0-9.]+) s", stdout)
    return float(m.group(1)) if m else None


def code_label(code):
    """The checkout's commit, with '+edits' when its code (common, continuum, cases) differs from
    it; the folder's name when it is not a git checkout."""
    try:
        git = ["git", "-C", str(code)]
        head = subprocess.run(git + ["rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
        edits = subprocess.run(git + ["status", "--porcelain", "--", "common", "continuum",
                                      "cases"], capture_output=True, text=True, check=True).stdout
        return head + ("+edits" if edits.strip() else "")
    except (subprocess.CalledProcessError, OSError):
        return Path(code).name


def measure(code, scene, closure, mode, repeats, numba_ready_cache, momentum_end):
    """One row: `repeats` runs of the scene alternating with the two floors."""
    name = scene if closure == "kinematic" else f"{scene}_momentum"
    overrides = ()
    if closure == "momentum" and momentum_end > 0.0:
        overrides = (f"time.end_time_s={momentum_end:g}",)
    load_start = os.getloadavg()[0]
    walls, inner, floors, readies = [], [], [], []
    with tempfile.TemporaryDirectory(prefix="user_wait_") as tmp:
        if mode == "warm":        # fill the user's cache for this code (untimed)
            warmup = (f"time.end_time_s={MOMENTUM_END_S:g}",) if closure == "momentum" else ()
            timed(run_argv(code, name, Path(tmp) / "warmup", warmup), code, child_env())
        for k in range(repeats):
            floors.append(timed([sys.executable, "-c", FLOOR], code, child_env())[0])
            readies.append(timed(numba_ready_argv(numba_ready_cache), code,
                                 child_env(Path(numba_ready_cache) / "cache"))[0])
            if mode == "cold":
                cache = Path(tmp) / f"cache{k}"
                cache.mkdir()
                env = child_env(cache)
            else:
                env = child_env()
            wall, out = timed(run_argv(code, name, Path(tmp) / f"run{k}", overrides), code, env)
            walls.append(wall)
            inner.append(run_wall(out))
    load_end = os.getloadavg()[0]
    med = statistics.median
    floor = med(floors)
    row = {"code": code_label(code), "scene": name, "closure": closure, "mode": mode,
           "run": ("whole run" if not overrides else
                   f"first {momentum_end:g} s of discharge (time.end_time_s)"),
           "repeats": repeats,
           "process_median_s": round(med(walls), 3), "process_min_s": round(min(walls), 3),
           "process_max_s": round(max(walls), 3),
           "run_scene_median_s": round(med([w for w in inner if w is not None]), 3)
           if any(w is not None for w in inner) else "",
           "floor_median_s": round(floor, 3),
           "numba_ready_floor_median_s": round(med(readies), 3),
           "process_over_floor": round(med(walls) / floor, 2),
           "load_1min_start": round(load_start, 2), "load_1min_end": round(load_end, 2),
           "busy": max(load_start, load_end) > BUSY_LOAD}
    print(row, flush=True)
    return row


def import_profile(code, scene, top=12):
    """The largest imports of a warm run (python -X importtime: cumulative us), as rows."""
    with tempfile.TemporaryDirectory(prefix="user_wait_") as tmp:
        argv = run_argv(code, scene, tmp)
        argv.insert(1, "-X")
        argv.insert(2, "importtime")
        done = subprocess.run(argv, cwd=code, env=child_env(), capture_output=True, text=True,
                              check=True)
    entries = []
    for line in done.stderr.splitlines():
        m = re.match(r"import time:\s+(\d+) \|\s+(\d+) \| ( *)(\S+)", line)
        if m:
            entries.append((int(m.group(2)) / 1e6, len(m.group(3)) // 2, m.group(4)))
    total = sum(s for s, depth, _ in entries if depth == 0)
    first_level = sorted((e for e in entries if e[1] <= 1), reverse=True)[:top]
    return total, first_level


def run_profile(code, scene, top=15):
    """The largest cumulative items of cProfile over run_scene of a warm run, as text lines."""
    with tempfile.TemporaryDirectory(prefix="user_wait_") as tmp:
        done = subprocess.run([sys.executable, "-c", PROFILE,
                               str(Path(code) / "cases" / f"{scene}.yaml"),
                               str(Path(tmp) / scene / f"{scene}.h5")],
                              cwd=code, env=child_env(), capture_output=True, text=True, check=True)
    lines, seen = [], False
    for line in done.stdout.splitlines():
        if line.strip().startswith("ncalls"):
            seen = True
            continue
        if seen and line.strip():
            parts = line.split(None, 5)
            if len(parts) == 6:
                where = parts[5].replace(str(code) + "/", "").replace(
                    str(Path(sys.prefix)) + "/lib/python3.11/site-packages/", "")
                lines.append((float(parts[3]), parts[0], where))
    total = lines[0][0] if lines else 0.0
    return total, lines[:top]


def write_md(path, rows, profiles, env, momentum_end):
    from benchmarks.environment import write_text
    head = ["code", "scene", "mode", "run", "repeats", "process_median_s", "process_min_s",
            "process_max_s", "run_scene_median_s", "floor_median_s", "numba_ready_floor_median_s",
            "process_over_floor", "load_1min_start", "load_1min_end", "busy"]
    text = ["# What the user waits for: whole processes (benchmarks/user_wait.py)", "",
            f"{env['date']}, {env['cpu']}, Python {env['python']}, numpy {env['numpy']}, numba "
            f"{env['numba']}; medians of fresh processes; floor: `python -c \"{FLOOR}\"`; numba "
            "ready: the same and one call of a cached trivial @njit kernel. Momentum runs simulate "
            f"only the first {momentum_end:g} s (time.end_time_s) when that column says so. Target (issue "
            f"22 item 2): warm kinematic process at most {TARGET_RATIO:g}x the floor.", "",
            "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    text += ["| " + " | ".join(str(r[h]) for h in head) + " |" for r in rows]
    checks = [f"{r['scene']} ({r['code']}) {float(r['process_over_floor']):.2f}x: "
              + ("met" if float(r["process_over_floor"]) <= TARGET_RATIO else "missed")
              + (", busy machine" if str(r["busy"]) == "True" else "")
              for r in rows if r["mode"] == "warm" and r["closure"] == "kinematic"]
    text += ["", f"Warm kinematic process over the floor (target {TARGET_RATIO:g}x): "
             + "; ".join(checks) + ".", "",
             "The numba-ready floor is what any process that calls one cached kernel pays (numba "
             "builds its typing and target registries on the first call, and imports scipy.linalg "
             "to check for BLAS): where it is above the target, a scene that runs a numba time "
             "loop cannot meet it; a scene with no time loop (6.1) calls no kernel."]
    for (code, scene), (imports, prof) in profiles.items():
        total, top = imports
        text += ["", f"## Warm {scene} ({code}): largest imports (python -X importtime)", "",
                 f"All imports: {total:.3f} s (the top-level imports' cumulative times summed); below, "
                 "the largest of the first two levels of the tree.", "",
                 "| cumulative s | module |", "|---|---|"]
        text += [f"| {s:.3f} | {'  ' * depth}{name} |" for s, depth, name in top]
        total, top = prof
        text += ["", f"## Warm {scene} ({code}): cProfile of run_scene, top cumulative", "",
                 f"run_scene under the profiler: {total:.3f} s.", "",
                 "| cumulative s | calls | function |", "|---|---|---|"]
        text += [f"| {c:.3f} | {n} | {where} |" for c, n, where in top]
    write_text(path, "\n".join(text) + "\n")


def main():
    from benchmarks.environment import environment, write_table
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--warm", type=int, default=5, help="warm repeats (default 5)")
    ap.add_argument("--cold", type=int, default=1, help="cold repeats (default 1)")
    ap.add_argument("--no-cold", action="store_true", help="warm runs only")
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), choices=SCENES)
    ap.add_argument("--closures", nargs="+", default=["kinematic", "momentum"],
                    choices=("kinematic", "momentum"))
    ap.add_argument("--code", action="append", default=[],
                    help="another checkout to time beside this one (repeatable)")
    ap.add_argument("--momentum-end", type=float, default=MOMENTUM_END_S,
                    help="simulated seconds of each momentum run, s (0: whole runs)")
    ap.add_argument("--no-profile", action="store_true")
    ap.add_argument("--out", default=str(OUT))
    ap.add_argument("--append", action="store_true",
                    help="keep the rows already in --out (e.g. a repeat at a lower load) and add these")
    args = ap.parse_args()
    codes = [str(Path(c).resolve()) for c in args.code] + [str(REPO)]
    env = environment()
    rows, profiles = [], {}
    if args.append and Path(args.out).exists():
        import csv
        with open(args.out, newline="") as f:
            rows = list(csv.DictReader(f))
    with tempfile.TemporaryDirectory(prefix="user_wait_numba_ready_") as ready_cache:
        timed(numba_ready_argv(ready_cache), str(REPO), child_env(Path(ready_cache) / "cache"))
        modes = ["warm"] + ([] if args.no_cold else ["cold"])
        for mode in modes:
            for closure in args.closures:
                for scene in args.scenes:
                    for code in (codes if mode == "warm" else [str(REPO)]):
                        repeats = args.warm if mode == "warm" else args.cold
                        rows.append({**measure(code, scene, closure, mode, repeats, ready_cache,
                                               args.momentum_end), **env})
                        write_table(args.out, rows, restval="")
    if not args.no_profile and "kinematic" in args.closures:
        for code in codes:
            for scene in args.scenes:
                profiles[(code_label(code), scene)] = (import_profile(code, scene),
                                                       run_profile(code, scene))
    write_md(Path(args.out).with_suffix(".md"), rows, profiles, env, args.momentum_end)


if __name__ == "__main__":
    main()
