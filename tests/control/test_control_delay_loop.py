"""Delay compensation and identification in a closed loop with the nonlinear plant."""

from __future__ import annotations

import numpy as np
import pytest

from ehst.control.predictor import DelaySettings
from ehst.control.reference import make_reference
from ehst.control.sliding_mode import Aismc, SlidingModeGains
from ehst.physics.kinematics import PAPER_DECOMPOSITION, synthesis_matrix
from ehst.physics.parameters import PlantParameters
from ehst.physics.plant import PlantModel

H = 5e-4


def _loop(delay, settings, seconds):
    """AISMC on the plant (small-angle geometry, holding current) with ``delay`` steps from
    the measurement to the valves; (pose-error RMS X Y Z m, delay in use at each step)."""
    params = PlantParameters()
    plant = PlantModel(params, exact_geometry=False)
    x, hold = plant.initial_state(), plant.holding_current()
    ctl = Aismc(params, SlidingModeGains(), bias_current=hold, delay=settings)
    ref = make_reference(signal="random", duration=1.0, fade=0.5, seed=0)
    jt = synthesis_matrix(params.rotation_scale)
    in_flight = [np.zeros(6)] * delay
    err, used = [], []
    for k in range(int(round(seconds / H))):
        out = plant.outputs(x)
        pose = jt @ out.x_act
        r = ref.at(k * H)
        u = ctl.update(H, *r, pose, jt @ out.v_act, jt @ out.a_act)
        used.append(ctl.delay.delay_in_use)
        in_flight.append(u)
        x = plant.step(x, hold + PAPER_DECOMPOSITION @ in_flight.pop(0), H)
        err.append(r[0][:3] - pose[:3])
    return np.sqrt(np.mean(np.array(err) ** 2, axis=0)), np.array(used)


@pytest.mark.parametrize("delay", [0, 3])
def test_identification_finds_the_loop_delay(delay):
    # not told (loop_delay_steps = 0): d = 0 must never be left, d = 3 found within 0.12 s
    # (measured 0.042 s; the loop rings until then)
    _, used = _loop(delay, DelaySettings(identify=True), 0.12)
    assert used[-1] == delay
    if delay == 0:
        assert np.all(used == 0)


def test_compensation_keeps_the_accuracy_a_three_step_delay_destroys():
    # 0.3 s: uncompensated the loop rings (tens of um), compensated it stays at the
    # zero-delay level (~1 um; 5 um is the bound)
    bare, _ = _loop(3, DelaySettings(identify=False), 0.3)
    told, _ = _loop(3, DelaySettings(loop_delay_steps=3, identify=False), 0.3)
    assert np.all(told < 5e-6)
    assert np.all(bare > 4 * told)
