"""EhstPlant's fault parameters under fmpy: the FMU does what the physics model does."""

from __future__ import annotations

import numpy as np
import pytest
from fmu_harness import InitializationRefused
from numpy.testing import assert_allclose, assert_array_equal

from ehst.physics.faults import FaultSettings, sagged_supply_pressure
from ehst.physics.plant import PlantModel

H = 5e-4  # s
FAULTS = dict(stuck_valve=5, stuck_time=0.01, weak_valve=1, weak_flow_factor=0.5,
              leaking_actuator=6, leak_coefficient=2e-11, supply_sag=0.2, sag_time=0.005,
              sag_time_constant=0.02)


def _current(model, k):
    """A varying valve current (A) at step k: holding current plus 3 mA sines."""
    return model.holding_current() + 0.003 * np.sin(2 * np.pi * 5 * k * H + np.arange(8))


def _by_hand(steps):
    """x_act (steps, 8) of PlantModel with the faults applied as the FMU documents it."""
    settings = FaultSettings(**FAULTS)
    model = PlantModel()
    x = model.initial_state()
    rows = []
    for k in range(steps):
        t = k * H
        model.apply_faults(settings.faults_at(t + 1e-9 * H))
        x = model.arrest_spools(x)
        model.set_supply_pressure(settings.supply_pressure(t + 0.5 * H, 25e6))
        x = model.step(x, _current(model, k), H)
        rows.append(model.outputs(x).x_act)
    return np.array(rows), model


def _run(fmu, model, steps, start=0):
    rows, supply = [], []
    for k in range(start, start + steps):
        fmu.set("i_valve", _current(model, k))
        fmu.step(k * H, H)
        rows.append(fmu.get("x_act"))
        supply.append(fmu.get("p_supply")[0])
    return np.array(rows), np.array(supply)


def test_the_faulted_fmu_equals_the_faulted_physics_model(harness):
    steps = 60  # 30 ms: the valve sticks at 10 ms, the supply sags from 5 ms
    expected, model = _by_hand(steps)
    fmu = harness("EhstPlant")
    fmu.initialize(**FAULTS)
    x_act, supply = _run(fmu, model, steps)
    # the same vendored code on the same numbers: bit for bit
    assert_array_equal(x_act, expected)
    # the supply output is the closed-form sag at each communication point
    times = H * np.arange(1, steps + 1)
    assert_allclose(supply, sagged_supply_pressure(times, 25e6, 0.2, 0.005, 0.02), rtol=1e-15)
    nominal = harness("EhstPlant", "nominal")
    nominal.initialize()
    assert np.abs(_run(nominal, model, steps)[0] - x_act).max() > 1e-6  # m: faults matter


def test_a_stuck_valve_ignores_its_current(harness):
    fmu = harness("EhstPlant")
    fmu.initialize(stuck_valve=1, stuck_time=0.0)
    model = PlantModel()
    current = model.holding_current()
    current[0] = 0.01  # full current on x1: a healthy valve would drive x1 at ~0.5 m/s
    fmu.set("i_valve", current)
    for k in range(40):
        fmu.step(k * H, H)
    # x1's spool stays at its equilibrium (closed: no horizontal load) and x1 barely moves
    assert abs(fmu.get("v_act")[0]) < 1e-4


def test_save_restore_across_the_stuck_time_is_bit_identical(harness):
    fmu = harness("EhstPlant")
    fmu.initialize(**FAULTS)
    model = PlantModel()
    _run(fmu, model, 15)
    state = fmu.fmu.getFMUstate()
    first = _run(fmu, model, 10, start=15)  # the valve sticks at step 20
    fmu.fmu.setFMUstate(state)
    again = _run(fmu, model, 10, start=15)
    assert_array_equal(again[0], first[0])
    assert_array_equal(again[1], first[1])
    fmu.fmu.freeFMUstate(state)


@pytest.mark.parametrize("name, value, expected", [
    ("weak_flow_factor", 0.0, r"\(0, 1\]"), ("stuck_valve", 9, r"\[0, 8\]"),
    ("supply_sag", 0.95, r"\[0, 0.9\]"), ("leak_coefficient", -1.0, r"\[0, inf\)")],
    ids=["weak-0", "stuck-9", "sag-0.95", "negative-leak"])
def test_a_bad_fault_parameter_is_refused_naming_it(harness, name, value, expected):
    fmu = harness("EhstPlant")
    with pytest.raises(InitializationRefused, match=rf"'{name}'.*{expected}"):
        fmu.initialize(**{name: value})
