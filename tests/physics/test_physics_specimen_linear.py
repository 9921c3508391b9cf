"""The specimen's step and response as matrices (ehst.physics.specimen_linear) against the
model's own step and response."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.physics.specimen import SpecimenModel, SpecimenParameters
from ehst.physics.specimen_linear import RESPONSE_LAYOUT, LinearSpecimen, response_vector

H = 5e-4  # s

THREE_STOREYS = SpecimenParameters(masses=(150.0, 150.0, 80.0), heights=(0.6, 1.2, 1.8),
                                   stiffness_x=(4e5, 6e4, 5e4), stiffness_y=(3e5, 7e4, 7e4),
                                   damping_ratio=0.05, base_height=0.2)


def random_motion(rng, steps):
    """(steps, 6) poses and velocities of a table moving by millimetres."""
    return rng.normal(0.0, 2e-3, (steps, 6)), rng.normal(0.0, 5e-2, (steps, 6))


@pytest.mark.parametrize("params", [SpecimenParameters(), THREE_STOREYS],
                         ids=["default", "three-storeys"])
def test_the_matrices_follow_the_model_for_a_thousand_steps(params):
    model = SpecimenModel(params)
    linear = LinearSpecimen(model, H)
    rng = np.random.default_rng(7)
    poses, vels = random_motion(rng, 1000)
    state = fast = model.initial_state(poses[0], vels[0])
    scale = 0.0
    for pose, vel in zip(poses, vels, strict=True):
        z = np.concatenate([fast, pose, vel])
        expected = response_vector(model, state, pose, vel)
        # rtol 1e-12, atol 1e-12 of the response's size: the products sum the model's terms
        # in another order (a few ulps each); a wrong column is off by O(1)
        assert_allclose(linear.response(z), expected, rtol=1e-12,
                        atol=1e-12 * np.abs(expected).max())
        scale = max(scale, np.abs(expected[:6]).max())
        state, fast = model.step(state, pose, vel, H), linear.step(z)
        assert_allclose(fast, state, rtol=1e-12, atol=1e-15)
    assert scale > 10.0  # N: the motion loads the table


def test_the_layout_is_the_fmu_outputs_with_floors_beyond_the_storeys_zero():
    model = SpecimenModel()
    rng = np.random.default_rng(3)
    pose, vel = random_motion(rng, 1)
    state = model.step(model.initial_state(), pose[0], vel[0], H)
    values = LinearSpecimen(model, H).response(np.concatenate([state, pose[0], vel[0]]))
    parts, start = {}, 0
    for name, size in RESPONSE_LAYOUT:
        parts[name], start = values[start:start + size], start + size
    r = model.response(state, pose[0], vel[0])
    assert_allclose(parts["drift_x"][:2], r.drift_x, rtol=1e-12, atol=1e-18)
    assert_allclose(parts["floor_acc_y"][:2], r.acc_y, rtol=1e-12, atol=1e-12)
    assert_allclose(parts["base_shear"], r.wrench[:2], rtol=1e-12)
    assert np.all(parts["floor_acc_x"][2:] == 0.0) and np.all(parts["drift_y"][2:] == 0.0)
