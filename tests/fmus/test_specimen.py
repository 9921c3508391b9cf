"""Specimen standalone under fmpy, and EhstPlant's specimen ports (f_ext, vel_true)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmu_harness import InitializationRefused
from numpy.testing import assert_allclose

from ehst.physics.plant import PlantModel
from ehst.physics.specimen import SpecimenModel, SpecimenParameters

H = 5e-4  # s


def table_motion(t):
    """Pose and velocity (6,) of a smooth table motion at t (s)."""
    amp = np.array([2e-3, -1e-3, 5e-4, 1e-3, -2e-3, 0.0])
    omega = 2 * math.pi * np.array([3.0, 9.0, 20.0, 5.0, 2.0, 1.0])
    return amp * np.sin(omega * t), amp * omega * np.cos(omega * t)


def drive(fmu, model, steps):
    """Step the FMU and the numpy model side by side; yield (step, the model's response)
    before each step."""
    state = None
    for k in range(steps):
        pose, vel = table_motion(k * H)
        fmu.set("pose", pose)
        fmu.set("vel", vel)
        state = model.initial_state(pose, vel) if state is None else state
        yield k, model.response(state, pose, vel)
        fmu.step(k * H, H)
        state = model.step(state, pose, vel, H)


def test_the_fmu_is_the_numpy_model(harness):
    fmu = harness("Specimen")
    fmu.initialize()
    model = SpecimenModel()
    seen = 0.0
    for _, response in drive(fmu, model, 400):
        assert_allclose(fmu.get("wrench"), response.wrench, rtol=1e-12, atol=1e-9)
        assert_allclose(fmu.get("floor_acc_x")[:2], response.acc_x, rtol=1e-12, atol=1e-12)
        assert_allclose(fmu.get("drift_y")[:2], response.drift_y, rtol=1e-12, atol=1e-15)
        assert_allclose(fmu.get("base_shear"), response.wrench[:2], rtol=1e-12, atol=1e-9)
        seen = max(seen, np.abs(response.wrench).max())
    assert seen > 10.0  # N: the motion loads the table
    assert_allclose(fmu.get("floor_acc_x")[2:], 0.0)  # floors 3, 4 absent


def test_three_storeys_set_by_parameters(harness):
    fmu = harness("Specimen")
    values = dict(storeys=3, mass_3=80.0, height_3=1.8, stiffness_x_3=5e4, stiffness_y_3=7e4,
                  damping_ratio=0.05, base_height=0.2, vertical_frequency=18.0)
    fmu.initialize(**values)
    base = SpecimenParameters()
    model = SpecimenModel(SpecimenParameters(
        masses=base.masses + (80.0,), heights=base.heights + (1.8,),
        stiffness_x=base.stiffness_x + (5e4,), stiffness_y=base.stiffness_y + (7e4,),
        damping_ratio=0.05, base_height=0.2, vertical_frequency=18.0))
    for _, response in drive(fmu, model, 200):
        assert_allclose(fmu.get("wrench"), response.wrench, rtol=1e-12, atol=1e-9)
        assert_allclose(fmu.get("drift_x")[:3], response.drift_x, rtol=1e-12, atol=1e-15)


def test_save_step_restore_step_repeats_the_wrench(harness):
    fmu = harness("Specimen")
    fmu.initialize()
    for k in range(100):
        pose, vel = table_motion(k * H)
        fmu.set("pose", pose)
        fmu.set("vel", vel)
        fmu.step(k * H, H)
    saved = fmu.fmu.getFMUstate()
    fmu.step(100 * H, H)
    first = fmu.get("wrench")
    fmu.fmu.setFMUstate(saved)
    fmu.step(100 * H, H)
    assert_allclose(fmu.get("wrench"), first, rtol=0, atol=0)
    assert np.abs(first).max() > 1.0
    fmu.fmu.freeFMUstate(saved)


@pytest.mark.parametrize("values, name", [({"mass_2": -5.0}, "mass_2"),
                                          ({"storeys": 5}, "storeys"),
                                          ({"storeys": 3}, "mass_3")],
                         ids=["negative-mass", "too-many-storeys", "third-floor-unset"])
def test_bad_parameters_are_refused_by_name(harness, values, name):
    fmu = harness("Specimen")
    with pytest.raises(InitializationRefused):
        fmu.initialize(**values)
    assert any(f"'{name}'" in m for m in fmu.errors())


def test_wrench_depends_on_pose_and_velocity_only(harness):
    fmu = harness("Specimen")
    described = {u.variable.name: {d.name for d in u.dependencies}
                 for u in fmu.description.outputs}
    assert described["wrench[5]"] == {f"{p}[{k}]" for p in ("pose", "vel") for k in range(1, 7)}
    units = {v.name: v.declaredType or v.unit for v in fmu.description.modelVariables}
    assert units["wrench[1]"] == "N" and units["wrench[4]"] == "N.m"


def test_plant_f_ext_accelerates_the_table_by_the_inverse_mass(harness):
    # a wrench of 2 kN along X and 300 N m about Z on the resting table for one step: the
    # pose rates grow by M^-1 f h to first order; the oil reacts at O(h^2), the smoothed
    # friction at (F_c + F_s) v / v_f ~ 2 N against the 2 kN (5e-3 covers both; measured 2e-3)
    fmu = harness("EhstPlant")
    fmu.initialize()
    model = PlantModel()
    wrench = np.array([2000.0, 0, 0, 0, 0, 300.0])
    fmu.set("i_valve", model.holding_current())
    fmu.set("f_ext", wrench)
    h = 1e-5
    fmu.step(0.0, h)
    expected = model.mass_matrix_inverse @ wrench * h
    assert_allclose(fmu.get("vel_true")[[0, 4, 5]], expected[[0, 4, 5]], rtol=5e-3)
    # a_act at t = h carries the wrench held over the step: x1 sees X - r Rz
    acc = model.mass_matrix_inverse @ wrench
    assert fmu.get("a_act")[0] == pytest.approx(acc[0] + 0.32 * acc[5], rel=2e-2)
