"""SIGINT or SIGTERM to ``ehst compare --jobs 2`` stops every run cleanly.

The command compares two controllers on the paper scenario for 5 s of simulated time (10 000
steps each, far longer than the test waits), one worker process each. The signal is sent
once both ``results.csv`` hold rows, i.e. while both workers are stepping: to the parent only
(as ``kill`` or a service manager does) or to the whole process group (as Ctrl-C in a
terminal does). Expected: both runs stop at their next communication point and keep a
complete ``results.csv``, a ``run.json`` saying ``interrupted`` and a ``metrics.json`` marked
incomplete; the parent waits for them, prints exactly one ``ehst: error:`` line and no
traceback, writes no comparison, and exits 128 + the signal number; no process it started
outlives it.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from reliability_kit import PAPER_SCENARIO, REPO, child_env, ehst_command

STEP = 0.0005  # s, the scenario's step_size
STEPS = 120_000  # 60 s at 0.5 ms
CONTROLLERS = ("smc", "asmc")
ROWS_BEFORE_SIGNAL = 3  # data rows in each CSV before signalling: both loops are running


def _rows(csv_path: Path) -> int:
    return csv_path.read_bytes().count(b"\n") - 1 if csv_path.exists() else 0


def _descendants(root: int) -> set[int]:
    """Every live process below ``root`` (from /proc)."""
    parent_of = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parent_of[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    found, frontier = set(), {root}
    while frontier:
        frontier = {pid for pid, ppid in parent_of.items() if ppid in frontier} - found
        found |= frontier
    return found


def _running(pid: int) -> bool:
    """True if ``pid`` exists and is not a zombie (a zombie has exited, only not reaped)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.parametrize("number,target", [(signal.SIGTERM, "parent"),
                                           (signal.SIGINT, "group"),
                                           (signal.SIGINT, "parent")],
                         ids=["SIGTERM-parent", "SIGINT-group", "SIGINT-parent"])
@pytest.mark.subprocess
@pytest.mark.slow
def test_signal_stops_every_compare_worker_cleanly(tmp_path, number, target):
    out = tmp_path / "cmp"
    # 60 s simulated (the signal ends it after a few): the loop runs at RTF ~0.3 and the CSV
    # is flushed about every second, so with 5 s a loaded machine saw runs end before the
    # signal
    child = subprocess.Popen(
        ehst_command("compare", str(PAPER_SCENARIO), "--controllers", ",".join(CONTROLLERS),
                     "--jobs", "2", "--out", str(out), "--set", "simulation.stop_time=60.0"),
        cwd=REPO, env=child_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)  # its own process group: killpg reaches it and its workers
    try:
        deadline = time.monotonic() + 120
        while not all(_rows(out / c / "results.csv") > ROWS_BEFORE_SIGNAL for c in CONTROLLERS):
            assert child.poll() is None, "compare ended before it could be interrupted"
            assert time.monotonic() < deadline, "the runs did not start within 120 s"
            time.sleep(0.05)
        started = _descendants(child.pid)
        assert len(started) >= 2  # the two workers (and multiprocessing's resource tracker)
        if target == "group":
            os.killpg(child.pid, number)
        else:
            child.send_signal(number)
        stdout, stderr = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
            child.communicate()
    name = signal.Signals(number).name

    assert child.returncode == 128 + number, stderr  # 130 for SIGINT, 143 for SIGTERM
    assert "Traceback" not in stderr
    assert stderr.splitlines() == [
        f"ehst: error: stopped by {name}: 2 of 2 runs stopped early, each keeping its "
        f"results.csv, run.json and metrics.json (marked incomplete) in {out}/<controller>"]
    assert stdout == ""  # no tables: the comparison is of complete runs only
    assert not (out / "comparison.json").exists()

    for controller in CONTROLLERS:
        folder = out / controller
        text = (folder / "results.csv").read_text(encoding="utf-8")
        assert text.endswith("\n")  # no partial last line
        header, *rows = text.splitlines()
        assert len(rows) > ROWS_BEFORE_SIGNAL
        assert all(len(row.split(",")) == len(header.split(",")) for row in rows)
        # one row per step from t = 0, t_k = k h written with 15 significant digits
        assert [row.split(",")[0] for row in rows] == [f"{k * STEP:.15g}"
                                                       for k in range(len(rows))]
        run = json.loads((folder / "run.json").read_text())
        assert run["status"] == "interrupted" and run["stopped_by"] == name
        assert run["steps_done"] == len(rows) - 1 < run["steps"] == STEPS  # stopped early
        metrics = json.loads((folder / "metrics.json").read_text())
        assert metrics["complete"] is False and metrics["stopped_by"] == name
        assert metrics["rows"] == len(rows) and metrics["stopped_at"] == run["stopped_at"]
        assert f"{metrics['stopped_at']:.15g}" == rows[-1].split(",")[0]

    # Every process compare started has exited (the resource tracker exits when its pipe
    # closes, just after the parent; allow it a few seconds to be reaped or left a zombie).
    deadline = time.monotonic() + 10
    while any(_running(pid) for pid in started) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in started if _running(pid)]


@pytest.mark.subprocess
def test_signal_relay_shares_the_first_signal_and_delivers_one_sent_while_spawning():
    import multiprocessing

    from ehst.cosim.stopping import SignalRelay

    before = signal.getsignal(signal.SIGTERM)
    with SignalRelay(multiprocessing.get_context("spawn")) as relay:
        with relay.spawning():
            assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN  # what children inherit
            os.kill(os.getpid(), signal.SIGTERM)  # blocked: pending, not lost
            assert relay() is None
        assert relay() == "SIGTERM" and relay.shared.value == signal.SIGTERM
        os.kill(os.getpid(), signal.SIGINT)  # handled (no KeyboardInterrupt); the first stays
        assert relay() == "SIGTERM"
    assert signal.getsignal(signal.SIGTERM) is before
    assert signal.pthread_sigmask(signal.SIG_BLOCK, []) == set()  # nothing left blocked
