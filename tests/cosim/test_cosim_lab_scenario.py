"""scenarios/lab_random.toml loads, runs with its interlocks armed, and scores the true motion.

A 0.4-s run (the reference fades in over 0.5 s, so the motion is small but not zero). The
lab loop's readings are quantised and noisy and its velocity is estimated: what the
controller sees must differ from the truth by about the sensors' noise, and the metrics must
score the truth.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "lab_random.toml"
STOP = 0.4  # s


@pytest.fixture(scope="module")
def lab():
    scenario = load_scenario(SCENARIO, [("simulation.stop_time", STOP)])
    return scenario, simulate(resolve_system(scenario))


def test_the_lab_scenario_runs_without_tripping_its_interlocks(lab):
    scenario, result = lab
    assert result.ok, result.failure and result.failure.describe()
    assert result.interlock is None
    assert result.time[-1] == pytest.approx(STOP)
    # the interlocks are armed: the pose-error bound and the stroke limit of the paper loop,
    # and the redundancy check on the strokes the mapping receives
    assert scenario.interlocks.pose_error_max is not None
    assert [str(limit.variable) for limit in scenario.interlocks.limits] == [
        "plant.x_act", "mapping.stroke_residual"]


def test_the_metrics_score_the_true_motion_not_the_readings(lab):
    scenario, result = lab
    assert (str(scenario.metrics.pose), str(scenario.metrics.acc)) == ("truth.pose", "truth.acc")
    seen = result.vector("mapping.pose")[:, :3] - result.vector("truth.pose")[:, :3]
    # the estimator's filtered stroke is 0.29 um RMS off per actuator (docs/control.md),
    # 0.20 um on X, Y and 0.15 um on Z after the synthesis (measured 0.20 / 0.23 / 0.14):
    # clearly non-zero, and below the raw reading's 1.15 um (0.82 / 0.82 / 0.58 um), which
    # the synthesis would see if it were fed the reading instead of the estimate
    rms = np.sqrt(np.mean(seen[result.time >= 0.05] ** 2, axis=0))
    assert np.all(rms > 0.05e-6) and np.all(rms < 0.45e-6), rms
    # the tracking of the truth over the short run is at the acceptance level (20 um)
    error = result.vector("reference.pose_ref")[:, :3] - result.vector("truth.pose")[:, :3]
    assert np.abs(error).max() < 20e-6


def test_the_estimated_velocity_follows_the_true_velocity(lab):
    _, result = lab
    late = result.time >= 0.05  # after the estimator's start from rest (15 Hz poles)
    error = result.vector("mapping.vel")[late, :3] - result.vector("truth.vel")[late, :3]
    rms = np.sqrt(np.mean(error**2, axis=0))
    # predicted 0.027 mm/s per actuator (0.019 on a synthesised axis); differencing the
    # stroke reading would give 3.3 mm/s per actuator: a bound of 0.1 mm/s separates them
    assert np.all(rms < 1e-4), rms
    assert np.all(rms > 1e-6), rms  # and the readings are noisy: not the true velocity
