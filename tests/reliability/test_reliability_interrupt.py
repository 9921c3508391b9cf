"""Interrupted runs: SIGINT or SIGTERM to a running ``ehst run`` stop it cleanly.

The child runs the paper scenario for 5 s of simulated time (10 000 steps, tens of seconds of
wall time here); the signal is sent once ``results.csv`` holds rows, i.e. while the master is
stepping. Expected: exit code 128 + the signal number, exactly one ``ehst: error:`` line on
stderr and no traceback, a ``results.csv`` whose every row is complete with times
``t_k = k h`` up to the stopping point, a ``run.json`` saying ``interrupted`` and a
``metrics.json`` with ``"complete": false``, ``"stopped_at"`` and the statistics of the rows
recorded.
"""

from __future__ import annotations

import json
import signal
import subprocess
import time

import numpy as np
import pytest
from reliability_kit import PAPER_SCENARIO, REPO, child_env, ehst_command, reaped

STEP = 0.0005  # s, the scenario's step_size
ROWS_BEFORE_SIGNAL = 3  # data rows seen in the CSV before signalling: the loop is running


def _wait_for_rows(csv_path, child, rows: int, timeout: float = 90.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert child.poll() is None, "the run ended before it could be interrupted"
        if csv_path.exists() and csv_path.read_bytes().count(b"\n") > rows:
            return
        time.sleep(0.05)
    raise AssertionError(f"no {rows} rows in {csv_path} after {timeout} s")


@pytest.mark.parametrize("number", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.subprocess
@pytest.mark.slow
def test_signal_stops_the_run_cleanly(tmp_path, number):
    out = tmp_path / "out"
    # 60 s simulated (the signal ends it after a few): the loop runs at RTF ~0.3 and the CSV
    # is flushed about every second, so with 5 s a loaded machine saw runs end before the
    # signal
    child = subprocess.Popen(
        ehst_command("run", str(PAPER_SCENARIO), "--out", str(out),
                     "--set", "simulation.stop_time=60.0"),
        cwd=REPO, env=child_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    with reaped(child):
        _wait_for_rows(out / "results.csv", child, ROWS_BEFORE_SIGNAL)
        child.send_signal(number)
        stdout, stderr = child.communicate(timeout=60)
    name = signal.Signals(number).name

    assert child.returncode == 128 + number, stderr  # 130 for SIGINT, 143 for SIGTERM
    assert "Traceback" not in stderr
    lines = stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"ehst: error: stopped by {name} at t = ")
    assert stdout == ""  # the list of written files is printed for completed runs only

    text = (out / "results.csv").read_text(encoding="utf-8")
    assert text.endswith("\n")  # no partial last line
    header, *rows = text.splitlines()
    columns = header.split(",")
    assert columns[0] == "time" and len(rows) > ROWS_BEFORE_SIGNAL
    assert all(len(row.split(",")) == len(columns) for row in rows)  # every row complete
    data = np.array([[float(v) for v in row.split(",")] for row in rows])
    assert np.isfinite(data).all()
    times = data[:, 0]
    assert (np.diff(times) > 0).all()
    # The master writes t_k = k h with 15 significant digits: one row per step from t = 0.
    assert [row.split(",")[0] for row in rows] == [f"{k * STEP:.15g}"
                                                   for k in range(len(rows))]

    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "interrupted" and run["stopped_by"] == name
    assert run["steps_done"] == len(rows) - 1 < run["steps"] == 120_000  # 60 s at 0.5 ms

    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["stopped_by"] == name
    # Stopped right after the row of its last step: stopped_at = k h as the master computes
    # it, the CSV's last time is the same number written with 15 significant digits.
    assert f"{metrics['stopped_at']:.15g}" == rows[-1].split(",")[0]
    assert run["stopped_at"] == metrics["stopped_at"]
    assert metrics["rows"] == len(rows)
    # The statistics are those of the rows in the CSV (recomputed here from the file; the CSV
    # keeps 15 significant digits, so rtol 1e-12 covers the rounding of ~1e-15 per value).
    pose_ref_x = data[:, columns.index("reference.pose_ref[1]")]
    np.testing.assert_allclose(metrics["reference_pose"]["X"]["rms"],
                               np.sqrt(np.mean(pose_ref_x ** 2)), rtol=1e-12)
    np.testing.assert_allclose(metrics["reference_pose"]["X"]["max"],
                               np.max(np.abs(pose_ref_x)), rtol=1e-12)
