"""A scene's result appears whole or not at all, one folder holds one scene's result, and Ctrl-C
says one line and leaves nothing half-written (`continuum.io.results.publish`, `continuum.run`).

Scene 6.1 with the kinematic closure runs no time loop (a single size), so its result is written
in about a second: it is the scene these tests write and break."""

import json
import os
import re
import signal
import subprocess
import sys

import pytest

import continuum.io.results as results
import continuum.run as run
from continuum.__main__ import main
from continuum.errors import CaseError
from continuum.io.outlet_table import read_outlet_csv, write_outlet_csv
from continuum.run import run_scene
from tests.conftest import REPO, scene_path

FILES = ["consistency_6_1.h5", "consistency_6_1.xdmf", "outlet.csv", "summary.json"]


def snapshot(folder):
    """{name: bytes} of every file in a folder, hidden ones too."""
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture
def old_result(tmp_path):
    """A finished result of scene 6.1 in tmp_path/r/, and its files' bytes."""
    folder = tmp_path / "r"
    run_scene(scene_path("consistency_6_1"), folder / "consistency_6_1.h5")
    assert sorted(p.name for p in folder.iterdir()) == FILES
    return folder, snapshot(folder)


def test_a_failed_write_leaves_the_old_result_whole(old_result, monkeypatch):
    folder, before = old_result

    def half_then_fail(path, *args):
        path.write_text("t_start_s,t_end_s\n0,")        # half a table, then the disk is full
        raise OSError("no space left on device")
    monkeypatch.setattr(run, "write_outlet_csv", half_then_fail)
    with pytest.raises(OSError, match="no space left"):
        run_scene(scene_path("consistency_6_1"), folder / "consistency_6_1.h5")
    assert snapshot(folder) == before                   # nothing new, nothing staged left


def test_an_interrupted_rename_leaves_no_result_at_all(old_result, monkeypatch):
    """The renames into place fail after the first: no new HDF5 beside an old summary, no old
    files beside new ones; the scene's result is absent."""
    folder, _ = old_result
    real_replace, calls = os.replace, []

    def replace_once(src, dst):
        if os.path.dirname(dst) == str(folder):       # a rename into place (not within staging)
            calls.append(dst)
            if len(calls) > 1:
                raise KeyboardInterrupt
        real_replace(src, dst)
    monkeypatch.setattr(results.os, "replace", replace_once)
    with pytest.raises(KeyboardInterrupt):
        run_scene(scene_path("consistency_6_1"), folder / "consistency_6_1.h5")
    assert len(calls) == 2 and list(folder.iterdir()) == []


def test_summary_json_is_renamed_into_place_last(tmp_path, monkeypatch):
    real_replace, order = os.replace, []

    def replace(src, dst):
        if os.path.dirname(dst) == str(tmp_path):      # a rename into place
            order.append(os.path.basename(dst))
        real_replace(src, dst)
    monkeypatch.setattr(results.os, "replace", replace)
    run_scene(scene_path("consistency_6_1"), tmp_path / "consistency_6_1.h5")
    assert sorted(order) == FILES and order[-1] == "summary.json"


def test_publish_removes_the_old_summary_first(tmp_path, monkeypatch):
    """While the new files are renamed in, no summary.json is there to vouch for them."""
    (tmp_path / "summary.json").write_text('{"scene": "old"}')
    seen = []

    def write_summary(path):
        seen.append(("staging", (tmp_path / "summary.json").exists()))   # the old one stays
        path.write_text('{"scene": "new"}')
    real_replace = os.replace

    def replace(src, dst):
        if os.path.dirname(dst) == str(tmp_path):      # a rename into place
            seen.append((os.path.basename(dst), (tmp_path / "summary.json").exists()))
        real_replace(src, dst)
    monkeypatch.setattr(results.os, "replace", replace)
    results.publish([(tmp_path / "a.h5", lambda path: path.write_text("h5")),
                     (tmp_path / "summary.json", write_summary),
                     (tmp_path / "outlet.csv", lambda path: path.write_text("csv"))],
                    tmp_path / "summary.json", "a")
    assert seen == [("staging", True), ("a.h5", False), ("outlet.csv", False),
                    ("summary.json", False)]
    assert json.loads((tmp_path / "summary.json").read_text()) == {"scene": "new"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.h5", "outlet.csv", "summary.json"]


def test_ctrl_c_while_writing_says_one_line(old_result, monkeypatch, capsys):
    folder, before = old_result

    def interrupted(*args):
        raise KeyboardInterrupt
    monkeypatch.setattr(run, "write_result", interrupted)
    code = main(["run", str(scene_path("consistency_6_1")), "--out",
                 str(folder / "consistency_6_1.h5"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 130
    assert err.splitlines()[-1] == "interrupted: nothing written for scene consistency_6_1"
    assert "Traceback" not in err
    assert snapshot(folder) == before


# --- one folder, one scene ----------------------------------------------------------------------

def test_a_second_scene_into_the_same_folder_is_refused(old_result):
    folder, before = old_result
    proc = subprocess.run([sys.executable, "-m", "continuum", "run",
                           str(scene_path("flat_binary_6_2")), "--out",
                           str(folder / "flat_binary_6_2.h5"), "--quiet"],
                          cwd=REPO, capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.startswith(f"error: {folder} holds the result consistency_6_1.h5 of scene "
                                  "'consistency_6_1'; writing flat_binary_6_2.h5 of scene "
                                  "'flat_binary_6_2' there would overwrite that result's outlet.csv "
                                  "and summary.json: give each result a folder of its own (e.g. "
                                  f"--out {folder / 'flat_binary_6_2' / 'flat_binary_6_2.h5'})")
    assert "Traceback" not in proc.stderr
    assert snapshot(folder) == before                   # refused before any work


def test_a_second_result_of_the_same_scene_into_the_folder_is_refused(old_result):
    """Another result of one scene (say with --set) would leave the first's HDF5 file beside the
    second's summary.json."""
    folder, before = old_result
    with pytest.raises(CaseError, match=r"holds the result consistency_6_1\.h5 of scene "
                                        r"'consistency_6_1'; writing fine\.h5 of scene"):
        run_scene(scene_path("consistency_6_1"), folder / "fine.h5", overrides={"mesh.n_r": 28})
    assert snapshot(folder) == before


def test_a_summary_of_another_scene_is_refused(tmp_path):
    (tmp_path / "summary.json").write_text('{"scene": "other_scene"}')
    with pytest.raises(CaseError, match=r"summary\.json holds the result of scene 'other_scene'; "
                                        r"writing scene 'consistency_6_1' there would overwrite it"):
        run_scene(scene_path("consistency_6_1"), tmp_path / "consistency_6_1.h5")


def test_the_same_scene_again_into_its_folder_replaces_its_result(old_result):
    folder, before = old_result
    run_scene(scene_path("consistency_6_1"), folder / "consistency_6_1.h5")
    after = snapshot(folder)
    assert sorted(after) == FILES
    assert after["summary.json"] == before["summary.json"]


def test_an_outlet_table_of_another_scene_is_refused(tmp_path):
    write_outlet_csv(tmp_path / "outlet.csv", [0.0, 1.0], [[1.0]], ["mono"], "other_scene")
    with pytest.raises(CaseError, match=r"outlet\.csv holds the result of scene 'other_scene'"):
        run_scene(scene_path("consistency_6_1"), tmp_path / "consistency_6_1.h5")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["outlet.csv"]


def test_an_older_table_without_the_scene_column_leaves_it_to_the_summary(old_result):
    """A folder written before outlet.csv named its scene: its summary.json says whose it is."""
    folder, _ = old_result
    text = (folder / "outlet.csv").read_text().splitlines()
    (folder / "outlet.csv").write_text("\n".join(line.rsplit(",", 1)[0] for line in text) + "\n")
    assert read_outlet_csv(folder / "outlet.csv")[0] is None
    run_scene(scene_path("consistency_6_1"), folder / "consistency_6_1.h5")
    assert read_outlet_csv(folder / "outlet.csv")[0] == "consistency_6_1"


def test_a_summary_this_stage_did_not_write_is_refused(tmp_path):
    (tmp_path / "summary.json").write_text("my notes\n")
    with pytest.raises(CaseError, match=r"summary\.json holds no scene's summary"):
        run_scene(scene_path("consistency_6_1"), tmp_path / "consistency_6_1.h5")
    assert (tmp_path / "summary.json").read_text() == "my notes\n"


# --- a very fine mesh: the estimate first, set-up progress, Ctrl-C ------------------------------

def test_a_very_fine_mesh_says_its_cost_shows_set_up_and_stops_on_ctrl_c(tmp_path):
    """6.2 at mesh.refinement 64: cells, steps and a time estimate before any work, the set-up's
    stages and the material tables' progress; SIGINT (Ctrl-C) in the set-up gives one line,
    exit code 130 and no file."""
    out = tmp_path / "out" / "flat_binary_6_2.h5"
    proc = subprocess.Popen([sys.executable, "-m", "continuum", "run",
                             str(scene_path("flat_binary_6_2")), "--out", str(out),
                             "--set", "mesh.refinement=64"], cwd=REPO, stderr=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    lines = []
    try:
        for line in proc.stderr:                        # up to the material tables' bar
            lines.append(line.rstrip("\n"))
            if "material tables" in line:
                break
        proc.send_signal(signal.SIGINT)
        stdout, rest = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    lines += rest.splitlines()
    err = "\n".join(lines)
    assert re.fullmatch(r"flat_binary_6_2: mesh 896 x 1280 = 1,146,880 cells, about [0-9.]+ "
                        r"million time steps of \S+ s \(Courant bound\)", lines[0]), lines[0]
    assert re.match(r"flat_binary_6_2: expected wall time about [0-9.]+ days, ", lines[1]), lines[1]
    assert "flat_binary_6_2: grid: cut-cell volumes and face areas" in lines
    assert "flat_binary_6_2: T_c at 1,146,880 cell centroids, stagnant-zone boundaries" in lines
    assert any(line.startswith("flat_binary_6_2 material tables:") for line in lines)
    assert proc.returncode == 130
    assert stdout == ""                                 # no closing summary
    assert err.endswith("interrupted: nothing written for scene flat_binary_6_2")
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_warnings_go_to_the_log_the_summary_and_the_result_file(tmp_path, capsys):
    """6.1 on 10 rings: its 65 mm outlet spans 1.0 rings (no warning); on 9, 0.9 rings."""
    import h5py
    summary = run_scene(scene_path("consistency_6_1"), tmp_path / "c.h5", overrides={"mesh.n_r": 9})
    [text] = summary["warnings"]
    assert text.startswith("geometry.outlet_diameter_m = 0.065 m: its radius spans 0.90 grid cells")
    assert f"warning: {text}" in capsys.readouterr().err.splitlines()
    assert json.loads((tmp_path / "summary.json").read_text())["warnings"] == [text]
    with h5py.File(tmp_path / "c.h5") as f:
        assert json.loads(f.attrs["warnings_json"]) == [text]
