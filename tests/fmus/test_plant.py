"""EhstPlant standalone under fmpy, as a user would run it."""

from __future__ import annotations

import numpy as np
import pytest
from fmu_harness import FMICallException, InitializationRefused
from numpy.testing import assert_allclose

from ehst.physics.parameters import PlantParameters

H = 5e-4  # s
P = PlantParameters()


def _hold(fmu):
    """The constant current that holds the table: leakage flow plus the valve dead band."""
    # the vertical valves must pass the leakage flow C_tl * P_L of the static load pressure
    # P_L = m g / (4 A): i = d + C_tl P_L / (K_q' sqrt((Ps - P_L)/dp_r)) with K_q' = Q_r / i_r
    p_static = P.total_mass * P.gravity / (4 * P.area)
    leak = P.leakage_coefficient * p_static
    flow_per_amp = P.rated_flow / P.rated_current * np.sqrt(
        (P.supply_pressure - p_static) / P.rated_pressure_drop)
    current = P.dead_zone * P.rated_current + leak / flow_per_amp
    return np.array([0, 0, 0, 0, current, current, current, current])


def _run(fmu, current, seconds):
    fmu.set("i_valve", current)
    for k in range(int(round(seconds / H))):
        fmu.step(k * H, H)


def test_a_constant_current_holds_z_against_gravity(harness):
    fmu = harness("EhstPlant")
    fmu.initialize()
    p_static = P.total_mass * P.gravity / (4 * P.area)
    assert_allclose(fmu.get("p_load")[4:], p_static, rtol=1e-9)
    _run(fmu, _hold(fmu), 0.25)
    # held to within 1 micrometre over 0.25 s (without the holding current the leakage alone
    # sinks the table at C_tl P_L / A ~ 4 mm/s: 1 mm in this time)
    assert np.abs(fmu.get("pose_true")).max() < 1e-6
    assert_allclose(fmu.get("p_load")[4:], p_static, rtol=1e-4)


def test_equal_current_on_x1_x2_moves_the_table_along_plus_x_only(harness):
    fmu = harness("EhstPlant")
    # payload centred on the actuator plane: with the default raised payload an X force below
    # the centre of gravity also pitches the table (Ry about 2 % of X here), which is physics
    fmu.initialize(payload_cg_z=0.0)
    current = _hold(fmu)
    current[:2] = 0.02 * P.rated_current
    _run(fmu, current, 0.05)
    pose = fmu.get("pose_true")
    assert pose[0] > 1e-4  # m: 2 % current is well beyond the 0.5 % dead band
    # every other DOF stays at least 100x smaller than X (translations in m, rotations times
    # the 0.32 m lever arm); what remains is the second-order geometry of the finite stroke
    others = np.abs(np.r_[pose[1:3], 0.32 * pose[3:]])
    assert others.max() < 0.01 * pose[0]
    assert fmu.get("v_act")[0] > 0 and fmu.get("v_act")[1] > 0


def test_no_direct_feedthrough(built_fmus):
    from fmpy import read_model_description

    md = read_model_description(str(built_fmus["EhstPlant"]))
    assert all(o.dependencies == [] for o in md.outputs)


def test_state_save_step_restore_step_is_identical(harness):
    fmu = harness("EhstPlant")
    fmu.initialize()
    current = _hold(fmu)
    current[0] = 0.001
    _run(fmu, current, 0.005)
    state = fmu.fmu.getFMUstate()
    fmu.step(0.005, H)
    first = np.r_[fmu.get("x_act"), fmu.get("a_act"), fmu.get("p_load")]
    fmu.fmu.setFMUstate(state)
    fmu.step(0.005, H)
    again = np.r_[fmu.get("x_act"), fmu.get("a_act"), fmu.get("p_load")]
    assert_allclose(again, first, rtol=0, atol=0)
    fmu.fmu.freeFMUstate(state)


def test_serialized_state_restores_in_a_fresh_instance(harness):
    fmu = harness("EhstPlant", "first")
    fmu.initialize()
    current = _hold(fmu)
    current[4] += 0.002
    _run(fmu, current, 0.005)
    blob = fmu.fmu.serializeFMUstate(fmu.fmu.getFMUstate())
    other = harness("EhstPlant", "second")
    other.initialize()
    other.fmu.setFMUstate(other.fmu.deSerializeFMUstate(blob))
    for h in (fmu, other):
        h.set("i_valve", current)
        h.step(0.005, H)
    assert_allclose(other.get("x_act"), fmu.get("x_act"), rtol=0, atol=0)


@pytest.mark.parametrize("name, value", [("mass", -1.0), ("area", 0.0),
                                         ("bulk_modulus", float("nan"))],
                         ids=["negative-mass", "zero-area", "nan-bulk-modulus"])
def test_unphysical_parameter_is_refused_naming_it(harness, name, value):
    fmu = harness("EhstPlant")
    with pytest.raises(InitializationRefused):
        fmu.initialize(**{name: value})
    assert any(f"'{name}'" in m and "out of range" in m for m in fmu.errors()), fmu.errors()


def test_nan_current_rejects_the_step_and_outputs_stay_finite(harness):
    fmu = harness("EhstPlant")
    fmu.initialize()
    before = fmu.get("x_act")
    fmu.set("i_offset", [0, 0, 0, float("inf"), 0, 0, 0, 0])
    with pytest.raises(FMICallException, match="discard"):
        fmu.step(0.0, H)
    assert any("i_offset[4]" in m for m in fmu.errors())
    assert_allclose(fmu.get("x_act"), before)


def test_end_stop_hit_is_a_flag_output_and_a_warning(harness):
    fmu = harness("EhstPlant")
    fmu.initialize()
    assert np.all(fmu.get("end_stop") == 0.0)
    current = _hold(fmu)
    current[0] = current[1] = P.current_limit  # full opening on x1 and x2: +X at ~1 m/s
    _run(fmu, current, 0.2)  # the 50-mm half stroke is reached within about 0.1 s
    flags = fmu.get("end_stop")
    assert flags[0] == 1.0 and flags[1] == 1.0 and np.all(flags[4:] == 0.0)
    assert np.all(np.abs(fmu.get("x_act")[:2]) > P.stroke)
    warnings = [m for status, m in fmu.messages if status == 1]
    assert any("end stop hit by x1, x2" in m for m in warnings), warnings
