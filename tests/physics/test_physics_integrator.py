"""Accuracy of PlantModel.step (RK4, default substeps) against scipy's DOP853 at rtol 1e-10."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ehst.physics.plant import POSE, POSE_RATE, PRESSURE, SPOOL, SPOOL_RATE, PlantModel

H = 5e-4  # communication step (2 kHz)
STEPS = 400  # 0.2 s
GROUPS = {"spool": SPOOL, "spool_rate": SPOOL_RATE, "pressure": PRESSURE, "pose": POSE,
          "pose_rate": POSE_RATE}


def rich_current(model):
    """Holding current plus a 6-tone multisine (7-230 Hz) of random phase on every valve,
    held constant over each step: it excites the valve, the hydraulic modes and the
    couplings while keeping the pose within a few mm (no end stop)."""
    rng = np.random.default_rng(7)
    t = np.arange(STEPS) * H
    freqs = np.array([7.0, 13.0, 29.0, 61.0, 113.0, 230.0])
    weights = 1e-4 / (1.0 + np.arange(freqs.size))  # A
    phase = rng.uniform(0.0, 2 * np.pi, (8, freqs.size))
    tones = np.sin(2 * np.pi * freqs * t[:, None, None] + phase[None])  # (t, valve, tone)
    return model.holding_current() + tones @ weights


@pytest.fixture(scope="module")
def trajectories():
    model = PlantModel()
    current = rich_current(model)
    x_ref = x = model.initial_state()
    ref, rk4 = [x_ref], [x]
    for k in range(STEPS):
        sol = solve_ivp(lambda _t, y, i=current[k]: model.derivatives(y, i), (0.0, H), x_ref,
                        method="DOP853", rtol=1e-10, atol=1e-12)
        x_ref = sol.y[:, -1]
        ref.append(x_ref)
        x = model.step(x, current[k], H)
        rk4.append(x)
    return np.array(ref), np.array(rk4)


def test_the_input_is_rich(trajectories):
    ref, _ = trajectories
    assert np.abs(ref[:, POSE]).max() > 1e-3  # mm-size motion
    assert np.abs(ref[:, PRESSURE] - ref[0, PRESSURE]).max() > 5e6  # MPa-size pressure swings
    assert np.abs(ref[:, SPOOL]).max() > 0.01


@pytest.mark.parametrize("group", list(GROUPS), ids=list(GROUPS))
def test_rk4_default_substeps_against_dop853(trajectories, group):
    ref, rk4 = trajectories
    sl = GROUPS[group]
    error = np.abs(rk4[:, sl] - ref[:, sl]).max() / np.abs(ref[:, sl]).max()
    # measured with 3 substeps (12 evaluations per 0.5 ms): at most 8.4e-6 of each group's
    # range (pose: 4.4e-6 of 2.9 mm = 13 nm; pressure: 6.6e-6 of 16 MPa = 105 Pa); the
    # reference's own error is ~1e-9. Tolerance 3e-5: 3.5x margin, far below the
    # 2.2e-4 that 1 substep gives, so a wrong coefficient or a lost order fails.
    assert error < 3e-5, f"{group}: max error {error:.3g} of its range"
