"""``ehst iterate`` on the run service: a pass scores as ``ehst run`` scores (jacobi too), and
a pass that does not complete (an interlock trip at pass 2) keeps iteration.json with the
passes before it and why it stopped, with ``ehst run``'s exit code."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
ELCENTRO = ROOT / "scenarios" / "elcentro.toml"
SHORT = ["--set", "simulation.stop_time=1", "--set", "reference.duration=1"]


@pytest.mark.slow
def test_a_jacobi_pass_scores_as_ehst_run(tmp_path, ehst_cli):
    jacobi = ["--set", "simulation.algorithm=jacobi", *SHORT]
    ran = ehst_cli("run", ELCENTRO, *jacobi, "--out", tmp_path / "run")
    iterated = ehst_cli("iterate", ELCENTRO, *jacobi, "--iterations", "1",
                        "--out", tmp_path / "it")
    assert ran.code == 0 and iterated.code == 0, iterated.err
    run = json.loads((tmp_path / "run" / "metrics.json").read_text())
    one = json.loads((tmp_path / "it" / "pass_1" / "metrics.json").read_text())
    # the same rows scored by the same function: equal to the bit. Unaligned (the one-step
    # misalignment a direct analysis.metrics call makes under jacobi) the pose error RMS is
    # 20 to 170 times larger (measured: 1.18 / 6.87 / 0.58 um against 0.05 / 0.04 / 0.49)
    assert one["settings"]["alignment"] is not None
    assert one["pose_error"] == run["pose_error"]
    assert one["acc_error"] == run["acc_error"]


def _limited(tmp_path: Path, variable: str, acc_max: float) -> Path:
    """elcentro.toml with an interlock on ``variable`` at ``acc_max``."""
    records = (ROOT / "scenarios" / "records").as_posix()
    text = ELCENTRO.read_text().replace('"records/', f'"{records}/')
    path = tmp_path / "limited.toml"
    path.write_text(text + f'\n[[interlocks.limit]]\nvariable = "{variable}"\n'
                    f"max_abs = {acc_max!r}\n")
    return path


def _peaks(folder: Path) -> np.ndarray:
    """The peak |reference acceleration| on X, Y, Z of the run in ``folder`` (m/s^2)."""
    rows = np.genfromtxt(folder / "results.csv", delimiter=",", names=True)
    return np.array([np.abs(rows[f"referenceacc_ref{k}"]).max() for k in (1, 2, 3)])


@pytest.mark.slow
def test_an_interlock_trip_at_pass_2_keeps_the_passes_before_it(tmp_path, ehst_cli):
    swap = ["--swap", "controller=ThreeState", "--set", "simulation.stop_time=5",
            "--set", "reference.duration=5"]  # the FRF estimate needs passes of 4 s or more
    free = ehst_cli("iterate", ELCENTRO, *swap, "--iterations", "2", "--out", tmp_path / "a")
    assert free.code == 0, free.err
    # an interlock on the axis whose corrected drive (pass 2) peaks highest above the record
    # itself (pass 1), half-way between the two peaks: pass 1 stays inside, pass 2 trips
    first, second = _peaks(tmp_path / "a" / "pass_1"), _peaks(tmp_path / "a" / "pass_2")
    axis = int(np.argmax(second / first))
    assert second[axis] > 1.001 * first[axis]  # the correction raised that peak
    limit = float(first[axis] + second[axis]) / 2
    out = tmp_path / "b"
    tripped = ehst_cli("iterate", _limited(tmp_path, f"reference.acc_ref[{axis + 1}]", limit),
                       *swap, "--iterations", "3", "--out", out)
    assert tripped.code == 3, tripped.err
    errors = [line for line in tripped.err.splitlines() if line.startswith("ehst: error:")]
    assert len(errors) == 1 and "iteration 2: interlock interlocks.limit[0] tripped" in errors[0]
    assert "Traceback" not in tripped.err
    record = json.loads((out / "iteration.json").read_text())
    assert [p["iteration"] for p in record["iterations"]] == [1]
    assert record["stopped"]["iteration"] == 2 and record["stopped"]["outcome"] == "interlock"
    assert record["provenance"]["ehst_version"] and record["provenance"]["fmu_sha256"]
    assert json.loads((out / "pass_2" / "run.json").read_text())["status"] == "interlock"
