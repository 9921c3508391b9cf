"""A run interrupted inside the hold after a trip, resumed: the uninterrupted run, byte for byte.

scenarios/faults/frozen_channel.toml with ``interlocks.on_trip = "hold"``: the sensor's channel
5 freezes at 0.2 s, the stroke-residual interlock trips at 0.214 s, and the reference is
brought to rest and held until 1.214 s, where the run ends with the trip as its outcome. With a
checkpoint every 0.1 s, SIGTERM once the checkpoint at 0.5 s exists lands inside the hold (0.7
s of simulated time, about a second of CPU, are still ahead); ``ehst run --resume`` must then
write the uninterrupted run's results.csv (``cmp``) and metrics.json, and the same outcome in
run.json. A resume
that lost the hold's state (whether it holds, from where) ends at the stop time instead, or
trips again later, with other rows.

A checkpoint of an older format is refused with one ``ehst: error:`` line.
"""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import zipfile

import pytest
from reliability_kit import REPO, run_ehst, signal_after_checkpoint

from ehst.cosim.checkpoint import FORMAT

SCENARIO = REPO / "scenarios" / "faults" / "frozen_channel.toml"
OPTIONS = ["--set", "interlocks.on_trip=hold", "--set", "simulation.stop_time=2.0"]
EVERY = ["--checkpoint-every", "0.1"]
CHECKPOINT_STEP = 1000  # 0.5 s of 0.5 ms steps


def _outcome(out) -> dict:
    """run.json without what differs between any two runs (when, how long, how resumed)."""
    run = json.loads((out / "run.json").read_text())
    return {key: run[key] for key in ("status", "stopped_at", "steps_done", "interlock")}


@pytest.fixture(scope="module")
def held(tmp_path_factory):
    """(uninterrupted out, out of a run stopped by SIGTERM after the checkpoint at 0.5 s)."""
    base = tmp_path_factory.mktemp("hold")
    full, stopped = base / "full", base / "stopped"
    done = run_ehst("run", str(SCENARIO), "--out", str(full), *OPTIONS, *EVERY)
    assert done.returncode == 3, done.stderr  # the interlock's exit code
    code, stderr = signal_after_checkpoint(
        ("run", str(SCENARIO), "--out", str(stopped), *OPTIONS, *EVERY), stopped,
        signal.SIGTERM, CHECKPOINT_STEP)
    assert code == 128 + signal.SIGTERM, stderr  # stopped inside the hold
    assert json.loads((stopped / "run.json").read_text())["status"] == "interrupted"
    return full, stopped


@pytest.mark.subprocess
@pytest.mark.slow
def test_a_run_resumed_inside_the_hold_is_the_uninterrupted_run(held, tmp_path):
    full, stopped = held
    outcome = _outcome(full)
    assert outcome["status"] == "interlock"
    assert outcome["stopped_at"] == pytest.approx(1.214, abs=1e-3)  # the hold's end
    assert outcome["interlock"]["time"] < 0.5  # so the checkpoint at 0.5 s is inside it
    resumed = tmp_path / "resumed"
    shutil.copytree(stopped, resumed)
    done = run_ehst("run", "--resume", str(resumed))
    assert done.returncode == 3, done.stderr
    resumed_at = json.loads((resumed / "run.json").read_text())["resumed_at"]
    assert 0.5 - 1e-9 <= resumed_at < outcome["stopped_at"]  # from a checkpoint in the hold
    cmp = subprocess.run(["cmp", str(full / "results.csv"), str(resumed / "results.csv")],
                         capture_output=True, text=True)
    assert cmp.returncode == 0, cmp.stdout
    assert _outcome(resumed) == outcome
    assert (resumed / "metrics.json").read_bytes() == (full / "metrics.json").read_bytes()


@pytest.mark.subprocess
@pytest.mark.slow
def test_a_checkpoint_of_an_older_format_is_refused_in_one_line(held, tmp_path):
    _full, stopped = held
    old = tmp_path / "old"
    shutil.copytree(stopped, old)
    [path] = old.glob("checkpoints/checkpoint-*.npz")
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    import io

    import numpy as np

    meta = json.loads(bytes(np.load(io.BytesIO(members["meta.npy"]))).decode())
    meta.pop("format")
    meta["fingerprint"]["format"] = 2
    buffer = io.BytesIO()
    np.save(buffer, np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8))
    members["meta.npy"] = buffer.getvalue()
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    done = run_ehst("run", "--resume", str(old))
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("ehst: error: ")
    assert "checkpoint of format 2" in done.stderr and f"reads format {FORMAT} only" in done.stderr
