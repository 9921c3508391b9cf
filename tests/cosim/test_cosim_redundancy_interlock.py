"""The redundancy residual in the paper loop: its interlock catches each sensor fault of
scenarios/faults/ in a stated time naming the channel, trips on no healthy or merely noisy
sensor, and ``on_trip = "hold"`` brings the table to rest.

Times are those measured on this plant with AISMC (in comments) with a margin; the runs are
deterministic, so the margin covers changes of the model, not chance.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from ehst.cosim import resolve_system, simulate
from ehst.physics.kinematics import ACTUATORS
from ehst.physics.redundancy import PATTERNS
from ehst.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
FAULT_FROM = 0.2  # s
#: fault scenario -> longest time from the fault to the trip (s), measured in comments
CAUGHT_WITHIN = {"frozen_channel": 0.03,  # 14 ms
                 "dropped_channel": 0.03,  # 5.5 ms
                 "drifting_channel": 0.25}  # 205 ms: 0.1 mm at 0.5 mm/s, plus 5 ms held


def _run(path: Path, overrides=(), stop: float = 0.5):
    scenario = load_scenario(path, [("simulation.stop_time", stop), *overrides])
    return simulate(resolve_system(scenario))


@pytest.mark.parametrize("name", sorted(CAUGHT_WITHIN))
def test_each_sensor_fault_trips_in_its_stated_time_naming_z1(name):
    with _run(SCENARIOS / "faults" / f"{name}.toml") as result:
        trip = result.interlock
        assert trip is not None and trip.variable == "mapping.stroke_residual[2]"
        assert FAULT_FROM < trip.time <= FAULT_FROM + CAUGHT_WITHIN[name]
        if name == "drifting_channel":  # a drift is not stale: named with its look-alike
            assert "z1 or z3 reading high, or z2 or z4 reading low" in trip.describe()
            assert "cannot tell" in trip.describe()
        else:
            assert "likely channel z1:" in trip.describe()


@pytest.mark.slow
@pytest.mark.parametrize("channel", range(1, 9), ids=ACTUATORS)
def test_a_frozen_channel_is_named_for_each_of_the_eight(channel):
    with _run(SCENARIOS / "faults" / "frozen_channel.toml",
              [("sensor.fault_channel", channel)]) as result:
        trip = result.interlock
        assert trip is not None, "no trip"
        assert trip.variable == f"mapping.stroke_residual[{1 if channel <= 4 else 2}]"
        assert f"likely channel {ACTUATORS[channel - 1]}: its reading is stale" in trip.diagnosis


@pytest.mark.parametrize("name", ["sensor_noise", "quantisation"])
def test_noisy_or_quantised_healthy_sensors_do_not_trip(name):
    with _run(SCENARIOS / "faults" / f"{name}.toml", stop=1.0) as result:
        assert result.complete and result.interlock is None


def test_the_residual_output_in_the_loop_is_the_pattern_of_the_readings():
    record = [("record.variables", ["mapping.stroke_residual", "mapping.velocity_residual",
                                    "mapping.x_act", "mapping.v_act"])]
    with _run(SCENARIOS / "paper_random.toml", record, stop=0.3) as result:
        assert result.complete
        for residual, reading in (("stroke_residual", "x_act"), ("velocity_residual", "v_act")):
            readings = result.vector(f"mapping.{reading}")
            # a sum of four: at most 4 roundings of the largest reading apart from numpy's
            tolerance = 4 * np.finfo(float).eps * np.abs(readings).max()
            assert_allclose(result.vector(f"mapping.{residual}"), readings @ PATTERNS.T,
                            rtol=0, atol=tolerance)
        # healthy rigid table: below the finite-rotation bound (docs/model.md)
        assert np.abs(result.vector("mapping.stroke_residual")).max() < 3e-8


def test_hold_brings_the_table_to_rest_at_its_pose_at_the_trip():
    ramp, settle, h = 0.2, 0.3, 5e-4
    overrides = [("interlocks.limit", [{"variable": "plant.x_act", "max_abs": 1e-3}]),
                 ("interlocks.on_trip", "hold"), ("interlocks.ramp_time", ramp),
                 ("interlocks.settle_time", settle),
                 ("record.variables", ["reference.pose_ref", "mapping.pose", "mapping.vel"])]
    with _run(SCENARIOS / "paper_random.toml", overrides, stop=3.0) as result:
        trip = result.interlock
        assert trip is not None and "held: the reference brought to rest" in trip.action
        assert trip.time < 3.0 - ramp - settle  # the hold fits in the run
        t = result.time
        assert t[-1] == pytest.approx(trip.time + ramp + settle, abs=h / 2)
        ref, pose, vel = (result.vector(n) for n in ("reference.pose_ref", "mapping.pose",
                                                     "mapping.vel"))
        at_trip = np.flatnonzero(np.isclose(t, trip.time, atol=h / 2))[0]
        held = ref[at_trip]
        settled = t >= trip.time + ramp
        assert_array_equal(ref[settled], np.broadcast_to(held, ref[settled].shape))
        late = t >= trip.time + ramp + settle - 0.1
        # AISMC tracks to ~1 um; at rest for 0.2 s: the pose within 10 um, velocity ~ 0
        assert np.abs(pose[late, :3] - held[:3]).max() < 1e-5
        assert np.abs(vel[late, :3]).max() < 1e-4
        # before the trip the reference was moving: the hold changed it
        assert np.abs(vel[at_trip, :3]).max() > 1e-3


def test_hold_under_jacobi_holds_the_reference_and_the_pose_stays_near_it():
    # the jacobi-tolerant gains of docs/results.md, "Under Jacobi" (tuned for an uncompensated
    # delay), which at rest chatter at ~3 mm/s (measured), so only the pose is checked, 10x looser
    ramp, settle, h = 0.2, 0.3, 5e-4
    overrides = [("simulation.algorithm", "jacobi"), ("controller.c1", 150.0),
                 ("controller.c2", 7500.0), ("controller.c3", 3e5), ("controller.gamma", 200.0),
                 ("controller.valve_compensation", False),
                 ("interlocks.limit", [{"variable": "plant.x_act", "max_abs": 1e-3}]),
                 ("interlocks.on_trip", "hold"), ("interlocks.ramp_time", ramp),
                 ("interlocks.settle_time", settle),
                 ("record.variables", ["reference.pose_ref", "mapping.pose"])]
    with _run(SCENARIOS / "paper_random.toml", overrides, stop=3.0) as result:
        trip = result.interlock
        assert trip is not None and "held" in trip.action
        t, ref, pose = result.time, result.vector("reference.pose_ref"), result.vector(
            "mapping.pose")
        held = ref[np.flatnonzero(np.isclose(t, trip.time, atol=h / 2))[0]]
        settled = t >= trip.time + ramp
        assert_array_equal(ref[settled], np.broadcast_to(held, ref[settled].shape))
        late = t >= trip.time + ramp + settle - 0.1
        assert np.abs(pose[late, :3] - held[:3]).max() < 1e-4  # 61 um measured
