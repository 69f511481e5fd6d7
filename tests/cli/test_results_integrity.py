"""Issue 13, section 5: output integrity of `pcvg simulate`, `pcvg demo` and `pcvg reproduce`.

A failed run leaves no result that looks fresh; a successful one removes a stale
``.incomplete.csv``; a result folder is written whole (hidden partial folder,
``manifest.json``, one rename), so kill -9 at any point leaves the old complete
folder or none; the output folder is checked before the run; files get the
umask's mode.
"""
import json
import os
import random
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pcvg_fmu.cli import main
from pcvg_fmu.io import MANIFEST, atomic_path, verify_result_folder
from tests.cli._run import run_cli


def _pcvg(*args, cwd, timeout=300):
    return run_cli(args, cwd=cwd, timeout=timeout)


@pytest.fixture(scope="module")
def fmus(fmu_dir):
    """The session's FMUs (tests/conftest.py), the two-joint controllers and the plants among them: only read
    here (a test that changes an FMU changes a copy)."""
    return fmu_dir


@pytest.fixture
def cached_study(python_study, monkeypatch):
    """`pcvg reproduce paper-2link` runs in seconds: the study's closed loops come from the session's cache."""
    import pcvg_fmu.studies.paper_2link as study

    results, _ = python_study
    calls = []

    def run(*args, **kwargs):
        calls.append(kwargs)
        return results

    monkeypatch.setattr(study, "run_paper_2link", run)
    return calls


def _siblings(out: Path):
    """Hidden leftovers beside ``out`` (``.<name>.partial-*``, ``.<name>.old-*``)."""
    return sorted(p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}."))


def _state(out: Path) -> str:
    """'absent' or 'complete'; anything else fails the test."""
    if not out.exists():
        return "absent"
    assert (out / MANIFEST).is_file(), f"{out} exists without {MANIFEST}: {sorted(os.listdir(out))}"
    problems = verify_result_folder(out)
    assert not problems, problems
    assert not [p for p in out.rglob("*") if ".partial" in p.name]
    return "complete"


def _simulate(fmus, cwd, out, *extra):
    return _pcvg("simulate", "--controller", fmus / "PcvgPpcVgfeso2.fmu", "--plant", fmus / "TwoLinkArm.fmu",
                 "--out", out, "--quiet", *extra, cwd=cwd)


# --------------------------------------------------------------------------- 5.1 a failed run, an older out.csv
def test_a_failed_run_removes_an_older_result(fmus, tmp_path):
    out = tmp_path / "run.csv"
    out.write_text("time\n0\n")                       # a result of an earlier run
    # the controller refuses a step mid-run (|q_ref| beyond its input contract from t = 0.02 s)
    r = _simulate(fmus, tmp_path, out, "--reference", "0 if t < 0.02 else 2e3")
    assert r.returncode == 1, r.stderr
    assert not out.exists()
    # an input error is refused before the run and writes (and removes) nothing
    out.with_suffix(".incomplete.csv").unlink()
    r = _simulate(fmus, tmp_path, out, "--set", "controller.rho1[1]=-1")
    assert r.returncode == 2 and "rho1[1] = -1.0: must be > 0" in r.stderr, r.stderr
    assert not out.exists() and not out.with_suffix(".incomplete.csv").exists()


def test_a_failed_run_keeps_its_rows_only_in_the_incomplete_file(fmus, tmp_path):
    out = tmp_path / "run.csv"
    out.write_text("time\n0\n")
    r = _simulate(fmus, tmp_path, out, "--reference", "0 if t < 0.2 else 1e309 - 1e309", "--stop-time", "1")
    assert r.returncode == 1, r.stderr
    assert not out.exists()
    rows = np.genfromtxt(tmp_path / "run.incomplete.csv", delimiter=",", names=True, deletechars="")
    assert len(rows) == 200


# --------------------------------------------------------------------------- 5.2 a stale .incomplete.csv
def test_a_successful_run_removes_a_stale_incomplete_file(fmus, tmp_path):
    out = tmp_path / "run.csv"
    stale = tmp_path / "run.incomplete.csv"
    stale.write_text("time\n0\n")
    r = _simulate(fmus, tmp_path, out, "--stop-time", "0.1")
    assert r.returncode == 0, r.stderr
    assert out.exists() and not stale.exists()


# --------------------------------------------------------------------------- 5.3 kill -9
def _kill_demo_runs(fmus, cwd: Path, out: Path, kills: int, seed: int, low: float, high: float):
    """Start `pcvg demo` ``kills`` times, SIGKILL it after a seeded random delay; check the folder each time."""
    rng = random.Random(seed)
    log = []
    for _ in range(kills):
        delay = rng.uniform(low, high)
        err_path = cwd / "kill-run.stderr"
        with open(err_path, "w") as err:
            proc = subprocess.Popen([sys.executable, "-m", "pcvg_fmu.cli", "demo", "--out", str(out), "--fmu-dir",
                                     str(fmus), "--quiet"], cwd=cwd, stdout=subprocess.DEVNULL, stderr=err)
            try:
                rc = proc.wait(timeout=delay)
            except subprocess.TimeoutExpired:
                os.kill(proc.pid, signal.SIGKILL)
                rc = proc.wait()
        if rc not in (0, -signal.SIGKILL):             # a run that failed by itself: say why in the log
            rc = (rc, err_path.read_text().strip().splitlines()[-1:])
        state = _state(out)
        if state == "complete":
            state += " " + json.loads((out / MANIFEST).read_text())["created"]
        log.append((round(delay, 2), rc, state))
        leftovers = _siblings(out)
        assert all(".partial-" in n or ".old-" in n for n in leftovers), leftovers
    return log


def _timed_demo(fmus, cwd, out):
    t0 = time.monotonic()
    r = _pcvg("demo", "--out", out, "--fmu-dir", fmus, "--quiet", cwd=cwd)
    assert r.returncode == 0, r.stderr
    return time.monotonic() - t0


@pytest.mark.slow
def test_kill_9_leaves_no_partial_files_fast(fmus, tmp_path, cached_study):
    """Three kills early in the demo; then a successful run removes what they left."""
    out = tmp_path / "demo"
    log = _kill_demo_runs(fmus, tmp_path, out, kills=3, seed=13, low=0.5, high=4.0)
    print("kills (delay s, exit code, folder):", log)
    assert all(state == "absent" for _, _, state in log)
    assert _siblings(out)                                  # the killed runs left their partial folders ...
    assert main(["reproduce", "paper-2link", "--out", str(out), "--quiet"]) == 0
    assert _state(out) == "complete" and _siblings(out) == []       # ... which a successful run removes


_CRASH_CHILD = """
import os, shutil, signal, sys
from pathlib import Path
import pcvg_fmu.io as io

target, die_at, version = Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
calls = 0
def dies(real):
    def call(*args, **kwargs):
        global calls
        calls += 1
        if calls == die_at:
            os.kill(os.getpid(), signal.SIGKILL)   # kill -9: no cleanup code runs
        return real(*args, **kwargs)
    return call
io.os.replace = dies(os.replace)
io.shutil.rmtree = dies(shutil.rmtree)
with io.result_folder(target, command=["crash-test", version]) as rf:
    for k in range(3):
        with io.atomic_open(rf.path / f"timeseries_{k}.csv") as fh:
            fh.write(version * 1000)
print(calls)
"""


def test_a_crash_at_any_rename_of_the_commit_leaves_the_old_set_or_none(tmp_path):
    """The process dies at each os.replace / rmtree of writing and committing a set in turn (SIGKILL)."""
    out = tmp_path / "set"

    def child(die_at, version):
        r = subprocess.run([sys.executable, "-c", _CRASH_CHILD, str(out), str(die_at), version], capture_output=True,
                           text=True, cwd=tmp_path, timeout=120)
        return r

    assert child(0, "A").returncode == 0
    r = child(0, "A2")                                  # a run that replaces a set: the most steps
    assert r.returncode == 0, r.stderr
    points = int(r.stdout)
    assert points >= 7                                  # 3 files, manifest, move aside, move in, remove old
    seen, log = set(), []
    for die_at in range(1, points + 1):
        if not out.exists():
            assert child(0, f"A{die_at}").returncode == 0
        r = child(die_at, f"B{die_at}")
        state = _state(out)
        seen.add(state)
        log.append((die_at, r.returncode, state, _siblings(out)))
        if state == "complete":
            assert json.loads((out / MANIFEST).read_text())["command"][0] == "crash-test"
    print("crash points (call, exit code, folder, hidden leftovers):", log)
    assert seen == {"absent", "complete"}             # the window between the two renames was hit
    assert child(0, "C").returncode == 0
    assert _state(out) == "complete" and _siblings(out) == []
    assert json.loads((out / MANIFEST).read_text())["command"] == ["crash-test", "C"]


@pytest.mark.slow
def test_kill_9_at_random_points_of_the_demo(fmus, tmp_path):
    """20 kills at seeded random points of the demo: the folder is always absent or complete.

    The delays run from 0.5 s to 1.2 times a first run's duration, so that some
    kills fall in the writing and the commit, and some runs complete.
    """
    out = tmp_path / "demo"
    duration = _timed_demo(fmus, tmp_path, out)              # an older complete set to be replaced
    assert _state(out) == "complete"
    t0 = time.monotonic()
    log = _kill_demo_runs(fmus, tmp_path, out, kills=20, seed=2024, low=0.5, high=1.2 * duration)
    kill_time = time.monotonic() - t0
    final = _timed_demo(fmus, tmp_path, out)
    print(f"demo {duration:.1f} s; 20 kills in {kill_time:.1f} s; final run {final:.1f} s")
    print("kills (delay s, exit code, folder):", log)
    assert _state(out) == "complete" and _siblings(out) == []
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["command"][1:3] == ["demo", "--out"]


# --------------------------------------------------------------------------- 5.4 a reused folder
@pytest.mark.slow
def test_a_reused_folder_is_replaced_as_a_whole(tmp_path, cached_study):
    out = tmp_path / "paper"
    out.mkdir()
    for name in ("fig3_observer_errors.png", "fig9_from_an_older_version.png", "timeseries_old_controller.csv",
                 "metrics.json", ".metrics.json.abc.partial.json"):
        (out / name).write_text("old")
    assert main(["reproduce", "paper-2link", "--out", str(out), "--quiet"]) == 0
    assert _state(out) == "complete"
    names = set(os.listdir(out))
    assert "fig9_from_an_older_version.png" not in names and "timeseries_old_controller.csv" not in names
    assert (out / "fig3_observer_errors.png").read_bytes()[:4] == b"\x89PNG"
    manifest = json.loads((out / MANIFEST).read_text())
    assert {f["name"] for f in manifest["files"]} | {MANIFEST} == names
    assert manifest["command"] == sys.argv and manifest["created"].endswith("Z")
    assert _siblings(out) == []


@pytest.mark.slow
def test_a_run_that_fails_while_writing_keeps_the_older_complete_set(tmp_path, cached_study, monkeypatch):
    import pcvg_fmu.plots as plots

    out = tmp_path / "paper"
    assert main(["reproduce", "paper-2link", "--out", str(out), "--quiet"]) == 0
    before = (out / MANIFEST).read_bytes()

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(plots, "plot_torques", broken)
    assert main(["reproduce", "paper-2link", "--out", str(out), "--quiet"]) == 2
    assert (out / MANIFEST).read_bytes() == before and _state(out) == "complete"
    assert _siblings(out) == []


def test_a_folder_of_other_files_is_not_replaced(tmp_path, cached_study, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    assert main(["reproduce", "paper-2link", "--out", str(out), "--quiet"]) == 2
    assert "notes.txt" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "keep me" and not cached_study


# --------------------------------------------------------------------------- 5.5 an unwritable output folder
def test_unwritable_result_folder_is_found_before_the_run(tmp_path, cached_study, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    out = blocker / "demo"
    assert main(["reproduce", "paper-2link", "--out", str(out), "--quiet"]) == 2
    assert not cached_study                                    # the study never ran
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(blocker) in err[0]


def test_demo_checks_its_folder_before_building_or_running(tmp_path, monkeypatch, capsys):
    import pcvg_fmu.fmi.loops as loops
    import pcvg_fmu.studies.paper_2link as study

    calls = []
    monkeypatch.setattr(loops, "ensure_fmus", lambda *a, **k: calls.append("ensure"))
    monkeypatch.setattr(study, "run_paper_2link", lambda *a, **k: calls.append("run"))
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert main(["demo", "--out", str(blocker / "demo"), "--fmu-dir", str(tmp_path / "fmus"), "--quiet"]) == 2
    assert calls == [] and str(blocker) in capsys.readouterr().err


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_parent_is_found_before_the_run(tmp_path, cached_study, capsys):
    parent = tmp_path / "ro"
    parent.mkdir()
    parent.chmod(0o555)
    try:
        assert main(["reproduce", "paper-2link", "--out", str(parent / "demo"), "--quiet"]) == 2
        assert not cached_study and "not writable" in capsys.readouterr().err
    finally:
        parent.chmod(0o755)


def test_simulate_checks_its_output_folder_before_the_run(fmus, tmp_path, monkeypatch, capsys):
    """Before: the whole simulation ran, then writing failed (or its error hid the FMU's)."""
    import pcvg_fmu.fmi.loops as loops

    calls = []
    monkeypatch.setattr(loops, "cosimulate_closed_loop", lambda *a, **k: calls.append(1))
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    rc = main(["simulate", "--controller", str(fmus / "PcvgPpcVgfeso2.fmu"), "--plant", str(fmus / "TwoLinkArm.fmu"),
               "--stop-time", "0.5", "--out", str(blocker / "run.csv"), "--quiet"])
    assert rc == 2 and calls == []
    err = capsys.readouterr().err
    assert str(blocker) in err and "FMU error" not in err


# --------------------------------------------------------------------------- 5.6 file modes
@pytest.mark.parametrize("mask", [0o022, 0o027])
def test_files_are_written_with_the_umask_mode(tmp_path, mask):
    old = os.umask(mask)
    try:
        target = tmp_path / "x.csv"
        with atomic_path(target) as tmp:
            Path(tmp).write_text("1\n")
        assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~mask
    finally:
        os.umask(old)


@pytest.mark.slow
def test_result_sets_are_written_with_the_umask_mode(tmp_path, cached_study):
    old = os.umask(0o022)
    try:
        out = tmp_path / "paper"
        assert main(["reproduce", "paper-2link", "--out", str(out), "--quiet"]) == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE(out.stat().st_mode) == 0o755
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in out.iterdir()}
    assert set(modes.values()) == {0o644}, modes


def test_built_fmus_get_the_umask_mode(fmus):
    mask = os.umask(0o022)
    os.umask(mask)
    for path in fmus.glob("*.fmu"):
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask, path
