"""physics.trajectory: the compiled loop steps the plant exactly as PlantModel.step does."""

from __future__ import annotations

import numpy as np
import pytest

from ehst.physics.parameters import PlantParameters
from ehst.physics.plant import PlantModel
from ehst.physics.trajectory import simulate_outputs


def test_compiled_steps_equal_repeated_plant_steps():
    model = PlantModel(PlantParameters(dead_zone=0.01, bulk_modulus=5e8))
    h, n = 5e-4, 300
    t = np.arange(n)[:, None] * h
    # currents that open the valves wide (more substeps than the default) and reverse them
    currents = model.holding_current() + 4e-3 * np.sin(2 * np.pi * 15 * t + np.arange(8))
    state = model.initial_state()
    x0 = state.copy()
    strokes, pressures, forces, accelerations = [], [], [], []
    for k in range(n + 1):
        out = model.outputs(state)
        strokes.append(out.x_act)
        pressures.append(out.p_load)
        forces.append(out.f_act)
        accelerations.append(out.a_act)
        if k < n:
            state = model.step(state, currents[k], h)
    sim = simulate_outputs(model, x0, currents, h)
    assert sim.points == n + 1
    # same operations in the same order: equal to the last bits
    for got, expected in ((sim.x_act, strokes), (sim.p_load, pressures),
                          (sim.f_act, forces), (sim.a_act, accelerations)):
        np.testing.assert_array_equal(got, np.array(expected))


def test_bad_shapes_are_refused():
    model = PlantModel()
    with pytest.raises(ValueError, match="currents"):
        simulate_outputs(model, model.initial_state(), np.zeros(8), 5e-4)
