"""The metrics' alignment comes from the wiring: under jacobi the DofMapping's pose is one
step older than the plant (one direct-feedthrough hop), the Reference's outputs are of its
own state; under gauss-seidel nothing is aligned."""

from __future__ import annotations

from pathlib import Path

import pytest

from ehst.cosim import resolve_system
from ehst.runs.scoring import metrics_alignment
from ehst.scenario import load_scenario

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper_random.toml"


@pytest.mark.parametrize(("overrides", "expected"), [
    ((), None),
    (("simulation.algorithm=jacobi",),
     {"pose_steps": 1, "acc_steps": 1, "pose_rows": 1, "acc_rows": 1, "source": "wiring"}),
    # rows every 2 steps: a lag of 1 step is no whole row: nothing aligned
    (("simulation.algorithm=jacobi", "record.interval=0.001"), None),
], ids=["gauss-seidel", "jacobi", "jacobi-coarse-rows"])
def test_paper_loop_alignment(overrides, expected):
    system = resolve_system(load_scenario(PAPER, overrides))
    assert metrics_alignment(system) == expected


LAB = PAPER.parent / "lab_random.toml"
#: the lab loop scored on what its transducers give against the true motion: the measured pose
#: comes through the sensor, the velocity estimator and the mapping (3 jacobi hops), the
#: measured acceleration through the sensor and the mapping (2), their references, the truth
#: mapping's outputs, through one hop of their own
MEASURED_AGAINST_TRUTH = ("simulation.algorithm=jacobi", "metrics.reference_pose=truth.pose",
                          "metrics.pose=mapping.pose", "metrics.reference_acc=truth.acc",
                          "metrics.acc=mapping.acc")


def test_pose_and_acceleration_lags_differ_and_count_the_references_own_age():
    # a one-line bug that drops the reference's own hop gives pose 3 / acc 2; one that takes
    # the pose rows from the acceleration's lag gives pose_rows 1: both fail here
    system = resolve_system(load_scenario(LAB, MEASURED_AGAINST_TRUTH))
    assert metrics_alignment(system) == {"pose_steps": 2, "acc_steps": 1, "pose_rows": 2,
                                         "acc_rows": 1, "source": "wiring"}


def test_the_scores_shift_pose_and_acceleration_each_by_its_own_rows():
    import numpy as np

    from ehst.analysis.metrics import run_metrics
    from ehst.cosim.result import RunResult

    system = resolve_system(load_scenario(LAB, MEASURED_AGAINST_TRUTH))
    spec, alignment = system.scenario.metrics, metrics_alignment(system)
    t = np.arange(4001) * 0.0005
    wave = np.sin(2 * np.pi * 3.0 * t)[:, None] * np.linspace(1e-3, 6e-3, 6)
    lagged = {"pose": 2, "acc": 1}  # rows by which each measurement lags its reference
    columns, data = [], [t[:, None]]
    for name, ref in (("reference_pose", spec.reference_pose), ("pose", spec.pose),
                      ("reference_acc", spec.reference_acc), ("acc", spec.acc)):
        rows = lagged.get(name, 0)
        data.append(np.vstack([np.zeros((rows, 6)), wave[:len(t) - rows]]))
        columns += [f"{ref}[{k}]" for k in range(1, 7)]
    metrics = run_metrics(RunResult(columns, np.hstack(data), len(t) - 1, 0.0), spec, alignment)
    # aligned by its own lag each error is zero to rounding; by the other's it is a one-row
    # shift of a 3-Hz sine: 2 pi 3 h = 0.94 % of the signal's RMS
    for axis in ("X", "Y", "Z"):
        assert metrics["pose_error"][axis]["rms"] < 1e-12
        assert metrics["acc_error"][axis]["rms"] < 1e-12
