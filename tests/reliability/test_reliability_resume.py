"""Checkpoint and restart: ``ehst run --checkpoint-every T`` then ``ehst run --resume DIR``.

The paper scenario (a copy in tmp_path, so that one test can change it) runs for 0.5 s with a
checkpoint every 0.05 s (100 steps). One run goes through uninterrupted; another gets SIGTERM (a
third SIGKILL) as soon as its first checkpoint file exists, a fourth SIGTERM once the
checkpoint at 0.35 s exists (then 0.45 s of simulated time, about
a second of CPU, are still ahead, so the signal lands mid-run: asserted through its exit code
143 and run.json's "interrupted"; the killed one leaves rows past the checkpoint and a run.json
saying "running"), and each is resumed. The resumed ``results.csv`` and ``metrics.json`` must
equal the uninterrupted ones byte for byte: the FMU states restored are complete (see
test_reliability_rollback), the master goes on at the checkpoint's step with its values, and the
CSV and the row spool are cut back to the checkpoint's row. While the last of those runs writes
its folder, every other writer (a resume, a run, a compare, a sweep) is refused: one writer
per folder. run.json's ``steps_run`` (the steps
the resuming process stepped) tells a resume from a restart, which writes the same bytes.

Bad input (no checkpoint, a scenario changed since, an FMU that cannot serialize its state,
--checkpoint-every <= 0 or not a whole number of steps) gives one ``ehst: error:`` line, exit
code 2, and leaves every file of the folder as it was.
"""

from __future__ import annotations

import contextlib
import io
import json
import shutil
import signal
import subprocess
import zipfile

import pytest
from reliability_kit import (
    PAPER_SCENARIO,
    REPO,
    child_env,
    ehst_command,
    run_ehst,
    signal_after_checkpoint,
)

from ehst.cli import main
from ehst.fmi.build import builtin_fmu

STOP = ["--set", "simulation.stop_time=0.5"]
EVERY = ["--checkpoint-every", "0.05"]


def _files(folder):
    """Relative path -> bytes of every file under ``folder``."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def _interrupted_run(scenario, out, number, after_step=100, while_writing=None):
    """Signal ``number`` once the checkpoint at ``after_step`` (or a later one) exists."""
    returncode, stderr = signal_after_checkpoint(
        ("run", str(scenario), "--out", str(out), *STOP, *EVERY), out, number, after_step,
        while_writing, timeout=120)
    status = json.loads((out / "run.json").read_text())["status"]
    if number == signal.SIGTERM:  # a clean stop at the next communication point
        assert returncode == 128 + signal.SIGTERM, stderr
        assert status == "interrupted"
    else:  # killed at once: run.json still says what was started
        assert returncode == -signal.SIGKILL, stderr
        assert status == "running"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """(scenario copy, uninterrupted out, {"stopped": SIGTERM out, "killed": SIGKILL out,
    "stopped at 0.35 s": a SIGTERM out later in the run}, refusals: {command: (exit code,
    stderr, stdout, pid of the writer)} of other writers tried while that last run wrote)."""
    base = tmp_path_factory.mktemp("resume")
    scenario = base / "paper.toml"
    shutil.copyfile(PAPER_SCENARIO, scenario)
    full, stopped = base / "full", base / "stopped"
    done = run_ehst("run", str(scenario), "--out", str(full), *STOP, *EVERY)
    assert done.returncode == 0, done.stderr
    _interrupted_run(scenario, stopped, signal.SIGTERM)
    _interrupted_run(scenario, base / "killed", signal.SIGKILL)
    late, refusals = base / "stopped700", {}
    _interrupted_run(scenario, late, signal.SIGTERM, after_step=700,
                     while_writing=lambda pid: refusals.update(_other_writers(scenario, late,
                                                                              pid)))
    return scenario, full, {"stopped": stopped, "killed": base / "killed",
                            "stopped at 0.35 s": late}, refusals


def _other_writers(scenario, busy, pid) -> dict:
    """Try a resume (a child process), a run, a compare and a sweep (this process) into
    ``busy``: {command: (exit code, stderr, stdout, pid)}."""
    resume = subprocess.Popen(ehst_command("run", "--resume", str(busy)), cwd=REPO,
                              env=child_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True)
    short = ["--set", "simulation.stop_time=0.01"]
    tried = {}
    for argv in (["run", str(scenario), "--out", str(busy), *STOP],
                 ["compare", str(scenario), "--controllers", "smc", "--out", str(busy), *short],
                 ["sweep", str(scenario), "--param", "plant.mass=2000,3000", "--workers", "0",
                  "--out", str(busy), *short]):
        err, out = io.StringIO(), io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            code = main(argv)
        tried[argv[0]] = (code, err.getvalue(), out.getvalue(), pid)
    out, err = resume.communicate(timeout=120)
    tried["run --resume"] = (resume.returncode, err, out, pid)
    return tried


@pytest.mark.parametrize("how", ["stopped", "killed", "stopped at 0.35 s"])
@pytest.mark.subprocess
@pytest.mark.slow
def test_a_resumed_run_gives_the_uninterrupted_bytes(runs, tmp_path, how):
    _scenario, full, interrupted, _refusals = runs
    resumed = tmp_path / "resumed"
    shutil.copytree(interrupted[how], resumed)  # the other tests use the stopped folder too
    done = run_ehst("run", "--resume", str(resumed))
    assert done.returncode == 0, done.stderr
    assert (resumed / "results.csv").read_bytes() == (full / "results.csv").read_bytes()
    assert (resumed / "metrics.json").read_bytes() == (full / "metrics.json").read_bytes()
    run = json.loads((resumed / "run.json").read_text())
    assert run["status"] == "completed" and run["steps_done"] == run["steps"] == 1000
    signalled_after = 0.35 if how == "stopped at 0.35 s" else 0.05
    assert run["resumed_at"] >= signalled_after - 1e-9
    # only the steps after the checkpoint ran: a restart at t = 0 writes the same bytes but
    # steps all 1000 (and says nothing of a checkpoint)
    assert run["steps_run"] == 1000 - round(run["resumed_at"] / 5e-4) < 1000
    assert json.loads((full / "run.json").read_text())["steps_run"] == 1000
    # a completed run keeps no checkpoints (the row spool inside them neither)
    assert not (resumed / "checkpoints").exists() and not (full / "checkpoints").exists()
    code, message = _refused("run", "--resume", str(resumed))
    assert code == 2 and "the run completed: nothing to resume" in message


@pytest.mark.subprocess
@pytest.mark.slow
def test_a_folder_being_written_is_refused_to_every_other_writer(runs):
    # While the "stopped at 0.35 s" run wrote its folder (held still by SIGSTOP after its
    # first checkpoint, so that no timing decides the test), a resume child and a run, a
    # compare and a sweep in this process were each refused: exit 2, one line naming the
    # folder and the writer's pid, nothing on stdout. That the writer's files were left to it
    # is shown by its resume, byte-identical to the uninterrupted run (the test above).
    _scenario, _full, interrupted, refusals = runs
    assert sorted(refusals) == ["compare", "run", "run --resume", "sweep"]
    for command, (code, err, out, pid) in refusals.items():
        assert code == 2 and out == "", (command, err)
        assert len(err.splitlines()) == 1 and err.startswith("ehst: error: "), (command, err)
        busy = interrupted["stopped at 0.35 s"]
        assert f"{busy}: process {pid} is writing this folder" in err, (command, err)


def _refused(*argv) -> tuple[int, str]:
    """Run ``ehst ARGV`` in this process: (exit code, its one ``ehst: error:`` line)."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(list(argv))
    text = err.getvalue()
    assert len(text.splitlines()) == 1 and text.startswith("ehst: error: "), text
    return code, text


@pytest.mark.subprocess
@pytest.mark.slow
def test_resume_refuses_a_changed_scenario_and_keeps_every_file(runs, tmp_path):
    scenario, _full, interrupted, _refusals = runs
    stopped = interrupted["stopped"]
    before = _files(stopped)
    text = scenario.read_text()
    scenario.write_text(text + "\n# changed\n")
    try:
        code, message = _refused("run", "--resume", str(stopped))
    finally:
        scenario.write_text(text)
    assert code == 2
    assert "the scenario file" in message and "changed" in message
    assert _files(stopped) == before


@pytest.mark.subprocess
@pytest.mark.slow
def test_resume_refuses_a_folder_without_checkpoints(runs, tmp_path):
    _scenario, _full, interrupted, _refusals = runs
    stopped = interrupted["stopped"]
    empty = tmp_path / "empty"
    shutil.copytree(stopped, empty)
    shutil.rmtree(empty / "checkpoints")
    before = _files(empty)
    code, message = _refused("run", "--resume", str(empty))
    assert code == 2 and "no checkpoint in" in message
    assert _files(empty) == before
    code, message = _refused("run", "--resume", str(tmp_path / "nowhere"))
    assert code == 2 and "no run.json" in message


@pytest.mark.parametrize("every, expected", [
    ("0", "expected a positive time in s, got 0"),
    ("-0.1", "expected a positive time in s, got -0.1"),
    ("0.0007", "0.0007 s is not a whole number of steps of 0.0005 s"),
])
def test_bad_checkpoint_interval_is_refused_before_anything_is_written(tmp_path, every,
                                                                        expected):
    code, message = _refused("run", str(PAPER_SCENARIO), "--out", str(tmp_path / "out"),
                             "--checkpoint-every", every)
    assert code == 2 and expected in message
    assert not (tmp_path / "out").exists()


def test_an_fmu_that_cannot_serialize_its_state_is_refused(tmp_path):
    plain = tmp_path / "PressureStabilizer.fmu"
    with zipfile.ZipFile(builtin_fmu("PressureStabilizer")) as source, \
            zipfile.ZipFile(plain, "w", zipfile.ZIP_DEFLATED) as target:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                assert b'canSerializeFMUstate="true"' in data
                data = data.replace(b'canSerializeFMUstate="true"',
                                    b'canSerializeFMUstate="false"')
            target.writestr(item, data)
    code, message = _refused("run", str(PAPER_SCENARIO), "--out", str(tmp_path / "out"),
                             "--swap", f"stabilizer={plain}", "--checkpoint-every", "0.05")
    assert code == 2
    assert "component 'stabilizer' (PressureStabilizer) cannot serialize its state" in message
    assert not (tmp_path / "out").exists()
