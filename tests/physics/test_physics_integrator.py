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
    """(DOP853 reference, RK4 with default substeps, RK4 with 4 substeps), (401, 36) each."""
    model = PlantModel()
    current = rich_current(model)
    x_ref = x = x4 = model.initial_state()
    ref, rk4, rk4_fine = [x_ref], [x], [x4]
    used = set()
    for k in range(STEPS):
        sol = solve_ivp(lambda _t, y, i=current[k]: model.derivatives(y, i), (0.0, H), x_ref,
                        method="DOP853", rtol=1e-10, atol=1e-12)
        x_ref = sol.y[:, -1]
        ref.append(x_ref)
        x = model.step(x, current[k], H)
        used.add(model.last_substeps)
        rk4.append(x)
        x4 = model.step(x4, current[k], H, 4)
        rk4_fine.append(x4)
    assert used == {2}  # the default, never raised by the stability bound here
    return np.array(ref), np.array(rk4), np.array(rk4_fine)


def relative_error(result, ref, sl):
    return np.abs(result[:, sl] - ref[:, sl]).max() / np.abs(ref[:, sl]).max()


def test_the_input_is_rich(trajectories):
    ref = trajectories[0]
    assert np.abs(ref[:, POSE]).max() > 1e-3  # mm-size motion
    assert np.abs(ref[:, PRESSURE] - ref[0, PRESSURE]).max() > 5e6  # MPa-size pressure swings
    assert np.abs(ref[:, SPOOL]).max() > 0.01


@pytest.mark.parametrize("group", list(GROUPS), ids=list(GROUPS))
def test_rk4_default_substeps_against_dop853(trajectories, group):
    ref, rk4, _ = trajectories
    error = relative_error(rk4, ref, GROUPS[group])
    # measured with the default 2 substeps (8 evaluations per 0.5 ms): at most 3.9e-5 of
    # each group's range (pose: 1.8e-5 of 2.9 mm = 51 nm; pressure: 2.9e-5 of 16 MPa =
    # 470 Pa); the reference's own error is ~1e-9 (Radau at the same rtol agrees to 1e-9).
    # Tolerance 1e-4: 2.5x margin, below the 2.3e-4 that 1 substep gives.
    assert error < 1e-4, f"{group}: max error {error:.3g} of its range"


@pytest.mark.parametrize("group", list(GROUPS), ids=list(GROUPS))
def test_rk4_converges_at_fourth_order(trajectories, group):
    ref, rk4, rk4_fine = trajectories
    ratio = relative_error(rk4, ref, GROUPS[group]) / relative_error(rk4_fine, ref,
                                                                      GROUPS[group])
    # halving the substep cuts a 4th-order error 16x; measured 8-16x (the kinks of the
    # flow law at xv = 0 cost a little); a 2nd-order method would give 4x
    assert ratio > 7.0, f"{group}: error ratio {ratio:.3g}"
