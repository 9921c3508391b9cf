"""scenarios/lab_elcentro_specimen.toml: El Centro with the specimen in the lab-realistic loop.

A 0.4-s run (the record fades in over 0.5 s). The scenario is lab_random.toml's loop (the
same sensors, estimator, latency and off-nominal plant) with elcentro_specimen.toml's record,
record set-up and specimen; its metrics judge what the accelerometers read.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
STOP = 0.4  # s


@pytest.fixture(scope="module")
def lab():
    scenario = load_scenario(SCENARIOS / "lab_elcentro_specimen.toml",
                             [("simulation.stop_time", STOP)])
    return scenario, simulate(resolve_system(scenario))


def _parameters(scenario):
    return {c.name: (c.builtin, dict(c.parameters)) for c in scenario.components}


def test_it_is_the_lab_loop_with_the_record_set_up_and_the_specimen(lab):
    scenario, _ = lab
    here = _parameters(scenario)
    lab_loop = _parameters(load_scenario(SCENARIOS / "lab_random.toml"))
    record = _parameters(load_scenario(SCENARIOS / "elcentro_specimen.toml"))
    for name in ("plant", "sensor", "estimator", "truth", "stabilizer", "mapping"):
        assert here[name] == lab_loop[name], name
    assert here["reference"] == record["reference"] and here["specimen"] == record["specimen"]
    assert here["controller"][1] == {"latency_steps": 1, "loop_delay_steps": 1,
                                     **record["controller"][1]}
    wired = {(str(c.source), str(c.target)) for c in scenario.connections}
    assert {("controller.u_internal", "mapping.u_internal"),
            ("specimen.wrench", "plant.f_ext"), ("plant.pose_true", "specimen.pose")} <= wired


def test_it_runs_with_its_interlocks_armed_and_judges_the_readings(lab):
    scenario, result = lab
    assert result.ok, result.failure and result.failure.describe()
    assert result.interlock is None and result.time[-1] == pytest.approx(STOP)
    assert (str(scenario.metrics.acc), str(scenario.metrics.pose)) == ("mapping.acc",
                                                                       "mapping.pose")
    assert np.abs(result.vector("specimen.base_shear")).max() > 1.0  # N: the specimen works
    # the readings differ from the true acceleration by the accelerometers' 1 mg RMS noise
    # (9.8e-3 m/s2 per actuator; the synthesis averages two on X and Y, four on Z: 6.9e-3
    # and 4.9e-3 m/s2, plus the LSB's 3.5e-4): clearly non-zero, and below 1.5 mg
    late = result.time >= 0.05
    seen = result.vector("mapping.acc")[late, :3] - result.vector("truth.acc")[late, :3]
    rms = np.sqrt(np.mean(seen**2, axis=0))
    assert np.all(rms > 3e-3) and np.all(rms < 1.5 * 9.807e-3), rms
