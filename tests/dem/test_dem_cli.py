"""The DEM command line (`python -m dem`): progress read from LIGGGHTS' screen output as it grows,
quiet with --quiet, and the closing summary.

data/liggghts_screen_polypropylene_quick.txt is the screen output of a real run (quick
polypropylene shear cell, serial, LIGGGHTS 3.8.0): three runs (compaction, shearing, sampling) of
4868, 4011 and 16029 steps, thermo every 100 steps. Most tests replay it in place of LIGGGHTS;
the last one runs LIGGGHTS.
"""

import io
import json
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

import dem.__main__ as cli

HERE = Path(__file__).resolve().parent
RECORDED = HERE / "data" / "liggghts_screen_polypropylene_quick.txt"
MATERIALS = HERE.parents[1] / "dem" / "materials"
RUN_STEPS = [4868, 4011, 16029]   # the "Loop time of ... for N steps" lines of the recording
PHASES = list(zip(["compaction", "shearing", "sampling"], RUN_STEPS))


class Stream(io.StringIO):
    def __init__(self, tty):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


def test_parser_reads_every_thermo_row_of_a_recorded_screen():
    lines = RECORDED.read_text().splitlines()
    parser = cli.ThermoParser()
    steps = [s for s in map(parser.feed, lines) if s is not None]
    # the thermo rows, found independently: 6 numeric columns, the atom count in the second
    rows = [int(line.split()[0]) for line in lines if re.fullmatch(r"\s*\d+\s+978(\s+\S+){4}\s*", line)]
    assert steps == rows and len(steps) > 100
    assert steps[0] == 0 and steps[-1] == sum(RUN_STEPS)
    assert all(b >= a for a, b in zip(steps, steps[1:]))
    assert parser.runs_done == 3
    loops = [int(m) for m in re.findall(r"Loop time of \S+ on \d+ procs for (\d+) steps", RECORDED.read_text())]
    assert loops == RUN_STEPS


def test_parser_skips_warnings_and_statistics():
    parser = cli.ThermoParser()
    feed = ["Nlocal:    978 ave 978 max 978 min", "    Step    Atoms  KinEng", "     100  978  0.1",
            "WARNING: something", "     200  978  0.2", "Loop time of 1.0 on 1 procs for 200 steps",
            "Histogram: 1 0 0 0", "2500 atoms in group mobile"]
    assert [parser.feed(line) for line in feed] == [None, None, 100, None, 200, None, None, None]


def test_follower_returns_complete_lines_of_a_growing_file(tmp_path):
    path = tmp_path / "screen.txt"
    text = RECORDED.read_text()
    follower = cli.LogFollower(path)
    assert follower.new_lines() == []            # not there yet
    path.write_text("")
    got = []
    cuts = list(range(0, len(text), 997)) + [len(text)]   # chunks that split lines
    with open(path, "a") as f:
        for a, b in zip(cuts, cuts[1:]):
            f.write(text[a:b])
            f.flush()
            got += follower.new_lines()
    assert got == text.split("\n")[:-1]           # the text ends with a newline
    path.write_text("    Step\n     7 978\n")     # truncated and rewritten: read from the start
    assert follower.new_lines() == ["    Step", "     7 978"]


def test_bar_in_a_log_writes_a_line_every_ten_percent_with_the_phase():
    stream = Stream(tty=False)
    bar = cli.StepBar("pp shear", PHASES, stream=stream)
    for step in range(0, sum(RUN_STEPS) + 1, 100):
        bar(step)
    bar(sum(RUN_STEPS))
    lines = stream.getvalue().splitlines()
    assert len(lines) == 11
    assert lines[0].startswith("pp shear:   0.0%  step     0 / 24908  compaction")
    assert lines[-1] == "pp shear: 100.0%  step 24908 / 24908  sampling"
    assert bar.phase(4868) == "compaction" and bar.phase(4869) == "shearing"
    assert bar.phase(4868 + 4011) == "shearing" and bar.phase(4868 + 4012) == "sampling"


def test_bar_on_a_terminal_redraws_one_line():
    stream = Stream(tty=True)
    bar = cli.StepBar("pp shear", PHASES, width=10, stream=stream)
    bar(6000)
    bar(24908)
    out = stream.getvalue()
    assert out == ("\rpp shear [##........]  24.1%  step  6000 / 24908  shearing"
                   "\rpp shear [##########] 100.0%  step 24908 / 24908  sampling\n")


SUMMARY = {"material_name": "polypropylene", "cell_kind": "shear", "size": "quick",
           "shear_rate_s": 23.26, "apparent_shear_rate_s": 21.19, "nominal_shear_rate_s": 20.0,
           "solid_fraction": 0.577, "wall_stress_Pa": 1000.2, "gap_m": 0.0566,
           "profile_max_deviation": 0.0101, "sampled_strain": 14.0, "liggghts_wall_time_s": 10.3,
           "particle_steps_per_s": 2.36e6, "n_procs": 1, "n_particles": 800, "n_atoms": 978,
           "n_steps": 24908, "n_frames": 1233, "shear_rate_halves_s": [22.42, 24.17],
           "shear_rate_gradient_1_s_m": -28.4}


@pytest.fixture
def replay(monkeypatch):
    """run_cell replaced by a replay of the recording into its log_path (in ~1 s, in chunks);
    records the log_path it was given. `calls[0]["upto"]` cuts the replay short."""
    calls = [{"upto": None}]
    monkeypatch.setattr(cli, "planned_phases", lambda *a: PHASES)
    monkeypatch.setattr(cli, "POLL_S", 0.05)

    def fake_run_cell(material, out, size, cell_kind, n_procs, log_path):
        calls[0]["log_path"] = log_path
        if log_path:
            text = RECORDED.read_text()[:calls[0]["upto"]]
            with open(log_path, "w") as f:
                for i in range(0, len(text), 2000):
                    f.write(text[i:i + 2000])
                    f.flush()
                    time.sleep(0.01)
        return dict(SUMMARY)

    monkeypatch.setattr(cli, "run_cell", fake_run_cell)
    return calls[0]


def test_cli_shows_progress_from_the_log_and_a_closing_summary(replay, capsys, tmp_path):
    assert cli.main([str(MATERIALS / "polypropylene.yaml"), str(tmp_path / "t.h5"), "--size", "quick"]) == 0
    out, err = capsys.readouterr()
    percents = [float(m) for m in re.findall(r"polypropylene shear:\s+([\d.]+)%", err)]
    assert percents[-1] == 100.0 and len(percents) >= 5 and percents == sorted(percents)
    assert "LIGGGHTS finished" in err.splitlines()[-1]
    assert not Path(replay["log_path"]).exists()      # the scratch screen file is removed
    assert out.startswith(f"dem polypropylene, shear cell (quick size): trajectory {tmp_path / 't.h5'}")
    assert "core shear rate         23.26 1/s (nominal 20.00, 2U/gap 21.19)" in out
    assert "solid fraction          0.577" in out


def test_cli_quiet_prints_no_progress(replay, capsys, tmp_path):
    assert cli.main([str(MATERIALS / "polypropylene.yaml"), str(tmp_path / "t.h5"), "--quiet", "--json"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and replay["log_path"] is None
    assert json.loads(out) == SUMMARY


def test_cli_old_log_is_not_shown_as_progress(replay, capsys, tmp_path):
    log = tmp_path / "screen.log"
    shutil.copy(RECORDED, log)                  # a complete log of an earlier run
    text = RECORDED.read_text()
    replay["upto"] = text.index("Loop time of")   # this run stops in its first phase
    assert cli.main([str(MATERIALS / "polypropylene.yaml"), str(tmp_path / "t.h5"),
                     "--liggghts-log", str(log)]) == 0
    err = capsys.readouterr().err
    percents = [float(m) for m in re.findall(r"shear:\s+([\d.]+)%", err)]
    assert percents and max(percents) <= 100 * 4868 / 24908
    assert "LIGGGHTS finished" not in err
    assert log.exists()                         # the user's log is kept


def test_planned_phases_match_the_driver_schedule():
    from dem import cell as cellmod
    from dem import deck, load_material
    material = load_material(MATERIALS / "lytag_binary.yaml")
    conditions = deck.run_conditions(material, "quick")
    cell = cellmod.build_cell(material, conditions["particle_count"], conditions["gap_m"],
                              material["conditions"]["seed"])
    steps = deck.schedule(cell, conditions, "quick", "gravity")
    assert cli.planned_phases(MATERIALS / "lytag_binary.yaml", "quick", "gravity") == [
        ("compaction", steps["n_compact"]), ("shearing", steps["n_steady"]), ("sampling", steps["n_sample"])]


def test_planned_phases_of_a_bad_material_leave_the_error_to_the_run(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\n")
    assert cli.planned_phases(bad, "quick", "shear") is None
    proc = subprocess.run([sys.executable, "-m", "dem", str(bad), str(tmp_path / "t.h5")],
                          cwd=HERE.parents[1], capture_output=True, text=True)
    assert proc.returncode == 1 and proc.stderr.startswith("dem: MaterialError:")
    assert not (tmp_path / "t.h5").exists()


@pytest.mark.liggghts
@pytest.mark.skipif(shutil.which("liggghts") is None, reason="needs the liggghts binary")
def test_real_run_reports_progress_while_liggghts_runs(tmp_path):
    """stderr is a pipe here (not a terminal): the log form, a line every 10%, read while LIGGGHTS
    writes its screen output."""
    out = tmp_path / "trajectory.h5"
    proc = subprocess.Popen([sys.executable, "-m", "dem", str(MATERIALS / "polypropylene.yaml"), str(out),
                             "--size", "quick", "--liggghts-log", str(tmp_path / "screen.log")],
                            cwd=HERE.parents[1], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines, seen_running = [], False
    for line in proc.stderr:
        lines.append(line)
        if "%" in line and not line.startswith("polypropylene shear: 100.0%"):
            # progress arrives while LIGGGHTS is still writing (no Loop line of the last run yet)
            seen_running |= (tmp_path / "screen.log").read_text().count("Loop time of") < 3
    stdout = proc.stdout.read()
    assert proc.wait(timeout=300) == 0, "".join(lines)
    percents = [float(m) for m in re.findall(r"polypropylene shear:\s+([\d.]+)%", "".join(lines))]
    assert seen_running and percents[-1] == 100.0 and len(percents) >= 8
    assert stdout.startswith(f"dem polypropylene, shear cell (quick size): trajectory {out}")
    assert out.exists()


@pytest.mark.parametrize("error, keeps_log", [("LiggghtsError", True), ("RunCheckError", False)])
def test_cli_failure_is_reported_and_the_scratch_screen_kept_only_for_liggghts(
        error, keeps_log, monkeypatch, capsys, tmp_path):
    seen = {}

    def failing_run_cell(material, out, size, cell_kind, n_procs, log_path):
        seen["log"] = Path(log_path)
        Path(log_path).write_text("ERROR: Lost atoms\n")
        raise getattr(cli, error)(f"failed, screen output in {log_path}")

    monkeypatch.setattr(cli, "planned_phases", lambda *a: PHASES)
    monkeypatch.setattr(cli, "run_cell", failing_run_cell)
    assert cli.main([str(MATERIALS / "polypropylene.yaml"), str(tmp_path / "t.h5")]) == 1
    err = capsys.readouterr().err
    assert f"dem: {error}: failed, screen output in {seen['log']}" in err
    assert seen["log"].exists() == keeps_log
    seen["log"].unlink(missing_ok=True)
