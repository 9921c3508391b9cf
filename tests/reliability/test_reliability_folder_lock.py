"""One writer per run folder, with real concurrent processes.

A checkpointed ``ehst run`` of the paper scenario (1 s simulated, a few seconds of CPU) writes
DIR in a child process. While it runs, an ``ehst run --resume DIR`` in another child, and a
second ``ehst run --out DIR``, an ``ehst compare --out DIR`` and an ``ehst sweep --out DIR`` in
the test's own process, are each refused: exit code 2, one ``ehst: error:`` line naming DIR and
the pid of the first run, and DIR's files are left to the first run, whose results.csv and
metrics.json are then byte for byte those of the same run made alone in another folder
(run.json too, but for the wall time).

The lock is the kernel's (``flock`` on the folder): it dies with its process, so a SIGKILLed
holder never blocks (checked here with a child holding the lock, and by the resume of a killed
run in test_reliability_resume).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import time

import pytest
from reliability_kit import PAPER_SCENARIO, REPO, child_env, ehst_command

from ehst.cli import main
from ehst.folder_lock import FolderBusy, folder_lock

RUN = ["--set", "simulation.stop_time=1", "--checkpoint-every", "0.25"]
SHORT = ["--set", "simulation.stop_time=0.01"]


def _refused_here(*argv) -> str:
    """``ehst ARGV`` in this process: assert exit code 2, return its one stderr line."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()) as out:
        code = main(list(argv))
    assert code == 2 and out.getvalue() == "", err.getvalue()
    lines = err.getvalue().strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ehst: error: "), err.getvalue()
    return lines[0]


def _start(*argv):
    return subprocess.Popen(ehst_command(*argv), cwd=REPO, env=child_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _files(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def _run_json(folder):
    run = json.loads((folder / "run.json").read_text())
    return {k: v for k, v in run.items() if k not in ("wall_time_s", "real_time_factor")}


@pytest.mark.subprocess
@pytest.mark.slow
def test_a_folder_being_written_is_refused_to_every_other_writer(tmp_path):
    busy, alone = tmp_path / "busy", tmp_path / "alone"
    first = _start("run", str(PAPER_SCENARIO), "--out", str(busy), *RUN)
    reference = _start("run", str(PAPER_SCENARIO), "--out", str(alone), *RUN)
    try:
        deadline = time.monotonic() + 180
        while not list((busy / "checkpoints").glob("checkpoint-*.npz")):
            assert first.poll() is None, first.communicate()[1]
            assert time.monotonic() < deadline, "no checkpoint after 180 s"
            time.sleep(0.02)
        holder = f"{busy}: process {first.pid} is writing this folder"
        resume = _start("run", "--resume", str(busy))
        for argv in (["run", str(PAPER_SCENARIO), "--out", str(busy), *RUN],
                     ["compare", str(PAPER_SCENARIO), "--controllers", "smc", "--out",
                      str(busy), *SHORT],
                     ["sweep", str(PAPER_SCENARIO), "--param", "plant.mass=2000,3000",
                      "--workers", "0", "--out", str(busy), *SHORT]):
            assert holder in _refused_here(*argv)
        out, err = resume.communicate(timeout=180)
        assert resume.returncode == 2 and out == "", err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("ehst: error: "), err
        assert holder in lines[0], err
        assert first.poll() is None, "the first run ended before the others were refused"
        assert not (busy / "comparison.json").exists() and not (busy / "sweep.csv").exists()
        assert first.wait(timeout=300) == 0, first.communicate()[1]
        assert reference.wait(timeout=300) == 0, reference.communicate()[1]
    finally:
        for child in (first, reference):
            if child.poll() is None:
                child.kill()
            child.communicate()
    assert sorted(_files(busy)) == sorted(_files(alone)) == ["metrics.json", "results.csv",
                                                              "run.json"]
    for name in ("results.csv", "metrics.json"):
        assert (busy / name).read_bytes() == (alone / name).read_bytes(), name
    assert _run_json(busy) == _run_json(alone)


def test_a_lock_dies_with_its_killed_holder(tmp_path):
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from pathlib import Path; "
         "from ehst.folder_lock import folder_lock\n"
         f"with folder_lock(Path({str(tmp_path)!r})):\n"
         "    print('held', flush=True); time.sleep(120)"],
        env=child_env(), stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline() == "held\n"
        with pytest.raises(FolderBusy, match=f"process {holder.pid} is writing"):
            with folder_lock(tmp_path):
                pass
        os.kill(holder.pid, signal.SIGKILL)
        assert holder.wait(timeout=30) == -signal.SIGKILL
    finally:
        if holder.poll() is None:
            holder.kill()
        holder.communicate()
    with folder_lock(tmp_path):  # free at once: the kernel dropped it with the process
        with pytest.raises(FolderBusy):  # and held again by this one (one writer, even here)
            with folder_lock(tmp_path):
                pass
    assert list(tmp_path.iterdir()) == []  # no lock file is ever written
