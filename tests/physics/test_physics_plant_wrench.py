"""The plant's external wrench (a specimen's reaction): M q'' = J^T f + Q_g + f_ext."""

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal

from ehst.physics.plant import POSE_RATE, PlantModel


def test_the_wrench_adds_its_inverse_mass_acceleration():
    model = PlantModel()
    x0, hold = model.initial_state(), model.holding_current()
    wrench = np.array([1500.0, -800.0, 400.0, 120.0, -60.0, 30.0])
    without = model.derivatives(x0, hold)
    with_wrench = model.derivatives(x0, hold, wrench)
    assert_allclose(with_wrench[POSE_RATE] - without[POSE_RATE],
                    np.linalg.solve(model.mass_matrix, wrench), rtol=1e-12, atol=1e-15)
    rest = np.ones(36, dtype=bool)
    rest[POSE_RATE] = False
    assert_array_equal(with_wrench[rest], without[rest])  # only the table's equations


def test_no_wrench_is_exactly_the_plant_without_the_port():
    model = PlantModel()
    x0, hold = model.initial_state(), model.holding_current()
    x0[30] = 1e-3  # moving, so that every term is non-trivial
    assert_array_equal(model.step(x0, hold, 5e-4), model.step(x0, hold, 5e-4, wrench=None))
    assert_array_equal(model.step(x0, hold, 5e-4, wrench=np.zeros(6)),
                       model.step(x0, hold, 5e-4))


def test_the_measured_acceleration_carries_the_wrench():
    model = PlantModel(exact_geometry=False)
    x0 = model.initial_state()
    wrench = np.array([2000.0, 0, 0, 0, 0, 0])
    delta = model.outputs(x0, wrench).a_act - model.outputs(x0).a_act
    assert_allclose(delta, model.jacobian0 @ np.linalg.solve(model.mass_matrix, wrench),
                    rtol=1e-12, atol=1e-12)
