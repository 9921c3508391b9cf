"""Every fault scenario of scenarios/faults/ loads, runs and degrades the tracking.

Each runs for 0.4 s with its interlocks off (the event faults start at 0.2 s; the weak valve
and the leak are there from the start) next to the nominal paper scenario, and the pose error
of the TRUE motion over 0.2-0.4 s must grow by a stated factor. The factors are below the
measured ratios (in the table below, measured on this plant with AISMC) with a margin; the
runs are deterministic, so the margin covers only changes of the model, not chance.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
STOP = 0.4  # s
FAULT_FROM = 0.2  # s, the event faults' time in every scenario
LEVER = 0.32  # m, rotations as equivalent stroke (paper Eq. 5)
#: scenario -> least ratio of faulty to nominal pose-error RMS (measured ratio in comments)
MIN_RATIO = {
    "frozen_channel": 50.0,  # 434: Z, Rx, Ry track a frozen z1 reading
    "dropped_channel": 100.0,  # 538: Z, Rx, Ry track a z1 reading of 0
    "drifting_channel": 10.0,  # 20: 0.1 mm of drift reached at 0.4 s
    "stuck_valve": 5.0,  # 13
    "quantisation": 2.0,  # 3.2: 24-um LSB on the strokes
    "sensor_noise": 1.4,  # 1.7
    "weak_valve": 1.3,  # 1.8
    "leaking_cylinder": 1.3,  # 1.7
    "supply_sag": 1.1,  # 1.2: 19 % of sag reached at 0.4 s
}


def _pose_error_rms(path: Path, pose: str) -> tuple[float, object]:
    """RMS over 0.2-0.4 s of |pose_ref - pose| (m; rotations times the lever arm)."""
    # interlocks off: the redundancy interlock of the sensor faults would end the run
    scenario = load_scenario(path, [("simulation.stop_time", STOP), ("interlocks.enabled", False)])
    result = simulate(resolve_system(scenario))
    assert result.ok, result.failure and result.failure.describe()
    error = result.vector("reference.pose_ref") - result.vector(pose)
    error[:, 3:] *= LEVER
    window = result.time >= FAULT_FROM
    return float(np.sqrt(np.mean(np.sum(error[window] ** 2, axis=1)))), result


@pytest.fixture(scope="module")
def nominal():
    return _pose_error_rms(SCENARIOS / "paper_random.toml", "mapping.pose")[0]


def test_every_fault_scenario_is_tested():
    assert {p.stem for p in (SCENARIOS / "faults").glob("*.toml")} == set(MIN_RATIO)


@pytest.mark.parametrize("name", sorted(MIN_RATIO), ids=sorted(MIN_RATIO))
def test_the_fault_degrades_the_true_tracking(nominal, name):
    faulty, result = _pose_error_rms(SCENARIOS / "faults" / f"{name}.toml", "truth.pose")
    assert faulty > MIN_RATIO[name] * nominal, (faulty, nominal)
    if name in ("sensor_noise", "quantisation", "frozen_channel", "dropped_channel",
                "drifting_channel"):
        # the controller saw the sensor's reading, not the truth: they differ
        seen = result.vector("mapping.pose") - result.vector("truth.pose")
        assert np.abs(seen).max() > 1e-6  # m
    if name == "supply_sag":
        supply = result.vector("plant.p_supply")[:, 0]
        assert supply[0] == 25e6 and supply[-1] < 0.85 * 25e6  # 25 (1 - 0.3 (1 - 1/e)) MPa
