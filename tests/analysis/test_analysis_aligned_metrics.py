"""metrics.json at the plant's own time: a measurement one row late scores zero error once
aligned, and keeps its row-by-row figures under ``*_as_received``."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.analysis.metrics import run_metrics
from ehst.physics.kinematics import AXES
from ehst.scenario.model import MetricsSpec

H = 0.0005  # s, the paper's step
N = 4000


class RecordedRun:
    """What run_metrics reads of a RunResult: times and the four 6-DOF signals by column."""

    def __init__(self, lag_rows: int):
        self.time = H * np.arange(N)
        wave = np.sin(2 * np.pi * 3.0 * self.time)  # 3 Hz, inside the 0.1-10 Hz band
        late = np.concatenate([np.zeros(lag_rows), wave[:N - lag_rows]])
        self.columns = {}
        for name, values in (("reference.pose_ref", wave), ("mapping.pose", late),
                             ("reference.acc_ref", wave), ("mapping.acc", late)):
            for k, _ in enumerate(AXES, start=1):
                self.columns[f"{name}[{k}]"] = 1e-3 * k * values

    def columns_of(self, ref: str) -> tuple[str, ...]:
        return tuple(f"{ref}[{k}]" for k in range(1, len(AXES) + 1))

    def column(self, name: str) -> np.ndarray:
        return self.columns[name]


def test_an_aligned_measurement_one_row_late_scores_no_error():
    run = RecordedRun(lag_rows=1)
    alignment = {"pose_steps": 1, "acc_steps": 1, "pose_rows": 1, "acc_rows": 1,
                 "source": "wiring"}
    metrics = run_metrics(run, MetricsSpec(enabled=True), alignment)
    received = run_metrics(run, MetricsSpec(enabled=True))
    assert metrics["settings"]["alignment"] == alignment
    for axis in AXES:
        # the late copy is exact: ref[k] - res[k + 1] is 0 to the last bit
        assert metrics["pose_error"][axis]["rms"] == 0.0
        assert metrics["acc_error"][axis]["max"] == 0.0
        # the row-by-row figure stays under a name that says so, equal to the unaligned run's
        assert metrics["pose_error_as_received"][axis] == received["pose_error"][axis]
        assert metrics["acc_error_as_received"][axis] == received["acc_error"][axis]
        assert received["pose_error"][axis]["rms"] > 1e-6  # one step of a 3 Hz sine
        # the pose figures themselves are not shifted
        assert metrics["pose"][axis] == received["pose"][axis]


def test_without_an_alignment_nothing_is_added():
    metrics = run_metrics(RecordedRun(lag_rows=0), MetricsSpec(enabled=True))
    assert "alignment" not in metrics["settings"]
    assert not [key for key in metrics if key.endswith("_as_received")]
    assert_allclose([metrics["pose_error"][a]["rms"] for a in AXES], 0.0, atol=0)


def test_an_alignment_as_long_as_the_record_is_refused():
    with pytest.raises(ValueError, match="alignment of 3999 rows for 'pose'"):
        run_metrics(RecordedRun(lag_rows=1), MetricsSpec(enabled=True),
                    {"pose_rows": N - 1, "acc_rows": 0})
