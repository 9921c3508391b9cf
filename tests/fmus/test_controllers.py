"""Controller FMUs standalone under fmpy: feedthrough, adaptation, integral action, state."""

from __future__ import annotations

import numpy as np
import pytest
from fmu_harness import FMICallException, InitializationRefused
from numpy.testing import assert_allclose

H = 5e-4  # s, the controllers' default sample time
SLIDING = ["Smc", "Asmc", "Ismc", "Aismc"]
ALL = SLIDING + ["ThreeState"]


def _drive(fmu, steps, error=1e-4):
    """Hold a constant pose error of ``error`` m on X (reference ahead of the table)."""
    fmu.set("pose_ref", [error, 0, 0, 0, 0, 0])
    u = []
    for k in range(steps):
        u.append(fmu.get("u_dof"))
        fmu.step(k * H, H)
    return np.array(u)


def _varying_inputs(fmu, k):
    """Set inputs that change every step k: a reference and a table pose, 3-7 Hz sines (m)."""
    t = k * H
    fmu.set("pose_ref", [1e-4 * np.sin(2 * np.pi * 5 * t), 5e-5 * np.cos(2 * np.pi * 3 * t),
                         2e-5, 0, 0, 0])
    fmu.set("pose", [2e-5 * np.sin(2 * np.pi * 7 * t), 0, 1e-5 * np.cos(2 * np.pi * 4 * t),
                     0, 0, 0])


def _drive_varying(fmu, start, steps):
    """Steps start .. start + steps - 1 under :func:`_varying_inputs`: u_dof read at each."""
    u = []
    for k in range(start, start + steps):
        _varying_inputs(fmu, k)
        u.append(fmu.get("u_dof"))
        fmu.step(k * H, H)
    return np.array(u)


@pytest.mark.parametrize("model", ALL)
def test_u_dof_is_direct_feedthrough_and_pushes_toward_the_reference(harness, model):
    fmu = harness(model)
    fmu.initialize()
    rest = fmu.get("u_dof")
    fmu.set("pose_ref", [1e-4, 0, 0, 0, 0, 0])
    # read before any doStep: the output follows the new input at once
    u = fmu.get("u_dof")
    assert u[0] > rest[0]


@pytest.mark.parametrize("model", ALL)
def test_state_save_step_restore_step_is_identical(harness, model):
    fmu = harness(model)
    fmu.initialize()
    _drive_varying(fmu, 0, 20)
    _varying_inputs(fmu, 20)
    state = fmu.fmu.getFMUstate()  # with the inputs of step 20
    fmu.step(20 * H, H)
    first = np.vstack([fmu.get("u_dof"), _drive_varying(fmu, 21, 10)])
    fmu.set("pose_ref", [5e-4, 0, 0, 0, 0, 0])  # elsewhere, in inputs and in state
    for k in range(31, 34):
        fmu.step(k * H, H)
    fmu.fmu.setFMUstate(state)
    fmu.step(20 * H, H)  # on the restored inputs: none is set again before this step
    again = np.vstack([fmu.get("u_dof"), _drive_varying(fmu, 21, 10)])
    # exact: the same law on the same state and inputs, 11 steps after the restore
    assert_allclose(again, first, rtol=0, atol=0)
    assert np.ptp(first, axis=0).max() > 0  # the inputs and so the outputs vary
    fmu.fmu.freeFMUstate(state)


@pytest.mark.parametrize("model", ["Aismc", "Ismc"])  # stateful: adaptive gain, integral
def test_inputs_changed_after_a_read_step_with_the_last_inputs(harness, model):
    # u_dof is computed when read; a later write must make the step (and the next u_dof)
    # use the new inputs from the same state, as an instance given only those does
    changed, fresh = harness(model, "changed"), harness(model, "fresh")
    for fmu in (changed, fresh):
        fmu.initialize()
        _drive_varying(fmu, 0, 20)  # the same history: a state away from the initial one
    changed.set("pose_ref", [3e-4, 0, 0, 0, 0, 0])
    changed.get("u_dof")
    for fmu in (changed, fresh):
        fmu.set("pose_ref", [1e-4, 2e-5, 0, 0, 0, 0])
        fmu.get("u_dof")
        fmu.step(20 * H, H)
    # exact: both ran the same law on the same state with the same inputs
    assert_allclose(changed.get("u_dof"), fresh.get("u_dof"), rtol=0, atol=0)
    assert_allclose(_drive_varying(changed, 21, 5), _drive_varying(fresh, 21, 5), rtol=0, atol=0)


@pytest.mark.parametrize("model", ["Aismc", "Ismc"])  # stateful: adaptive gain, integral
def test_state_saved_between_the_read_and_the_step_is_the_state_before_the_step(harness,
                                                                                model):
    fmu = harness(model)
    fmu.initialize()
    _drive_varying(fmu, 0, 20)
    _varying_inputs(fmu, 20)
    fmu.get("u_dof")  # the law has run for this step: its result is pending
    state = fmu.fmu.getFMUstate()
    fmu.step(20 * H, H)
    first = _drive_varying(fmu, 21, 5)
    fmu.fmu.setFMUstate(state)
    fmu.step(20 * H, H)
    assert_allclose(_drive_varying(fmu, 21, 5), first, rtol=0, atol=0)
    fmu.fmu.freeFMUstate(state)


def test_integral_variant_grows_its_command_under_a_constant_error(harness):
    smc, ismc = harness("Smc", "smc"), harness("Ismc", "ismc")
    smc.initialize(valve_compensation=False)
    ismc.initialize(valve_compensation=False)
    u_smc, u_ismc = _drive(smc, 200)[:, 0], _drive(ismc, 200)[:, 0]
    # a constant error: SMC's command settles (no integral), ISMC's keeps rising by C3 * e * t
    assert abs(u_smc[-1] - u_smc[-100]) < 1e-3 * abs(u_smc[-1])
    assert u_ismc[-1] - u_ismc[-100] > 0.01 * abs(u_ismc[-1])


def test_adaptive_gain_rises_outside_the_boundary_layer_and_fixed_gain_does_not(harness):
    smc, asmc = harness("Smc", "smc"), harness("Asmc", "asmc")
    smc.initialize()
    asmc.initialize()
    k0 = asmc.get("k0")[0]  # the shared initial / fixed switching gain
    _drive(smc, 100, error=1e-3)
    _drive(asmc, 100, error=1e-3)
    assert asmc.get("k_hat")[0] > 1.5 * k0
    assert smc.get("k_hat")[0] == k0


def test_step_other_than_the_sample_time_is_rejected_with_a_message(harness):
    fmu = harness("Aismc")
    fmu.initialize()
    with pytest.raises(FMICallException, match="discard"):
        fmu.step(0.0, 1e-3)
    assert any("sample_time" in m for m in fmu.errors())


@pytest.mark.parametrize("model, name, value", [("Aismc", "eps", 0.0), ("Ismc", "c1", -1.0),
                                                ("Asmc", "adapt_exponent", 1.5),
                                                ("ThreeState", "xi_h", 0.0)],
                         ids=["eps-zero", "c1-negative", "gamma-above-one", "xi_h-zero"])
def test_out_of_range_gain_is_refused_naming_it(harness, model, name, value):
    fmu = harness(model)
    with pytest.raises(InitializationRefused):
        fmu.initialize(**{name: value})
    assert any(f"'{name}'" in m for m in fmu.errors()), fmu.errors()


def test_u_internal_is_the_controllers_internal_current_and_zero_for_three_state(harness):
    # the FMU publishes what the law computes: drive Aismc and its Python twin alike, with
    # the vertical valves wanting currents of mixed sign (Rx, Ry refs beside a small Z)
    from ehst.control.sliding_mode import Aismc, SlidingModeGains

    fmu, three = harness("Aismc"), harness("ThreeState")
    for f in (fmu, three):
        f.initialize()
    twin = Aismc(None, SlidingModeGains())
    rng = np.random.default_rng(11)
    seen = 0.0
    for k in range(40):
        ref = rng.normal(0.0, [1e-6, 1e-6, 2e-7, 2e-6, 2e-6, 1e-6])
        for f in (fmu, three):
            f.set("pose_ref", ref)
            f.set("vel_ref", 100 * ref)
        fmu.get("u_dof")
        zeros = np.zeros(6)
        twin.update(H, ref, 100 * ref, zeros, zeros, zeros, zeros, zeros)
        assert_allclose(fmu.get("u_internal"), twin.internal_current, rtol=1e-12, atol=1e-18)
        assert np.all(three.get("u_internal") == 0.0)
        seen = max(seen, float(np.abs(twin.internal_current).max()))
        for f in (fmu, three):
            f.step(k * H, H)
    assert seen > 1e-6  # the internal part was exercised (the dead band is 50 uA)


def test_three_states_compensations_are_the_laws_and_off_by_default(harness):
    # ThreeState with its dead-zone inverse and friction feedforward set as FMU parameters
    # publishes u_dof and u_internal of its Python twin with the same compensation, step by
    # step (to the bit's neighbourhood: the same code, the FMU's copies); by default the
    # FMU is the paper's law (u_internal zero, u_dof the plain twin's)
    from ehst.control.three_state import ThreeState, ThreeStateCompensation

    compensated = harness("ThreeState")
    compensated.initialize(dead_zone_compensation=True, dead_zone_smoothing=0.01,
                           friction_compensation=True)
    plain = harness("ThreeState", "plain")
    plain.initialize()
    twin = ThreeState(compensation=ThreeStateCompensation(
        dead_zone_compensation=True, dead_zone_smoothing=0.01, friction_compensation=True))
    bare = ThreeState()
    rng = np.random.default_rng(4)
    zeros = np.zeros(6)
    seen = 0.0
    for k in range(30):
        ref = rng.normal(0.0, [3e-4, 3e-4, 3e-5, 5e-4, 5e-4, 3e-4])
        vel = rng.normal(0.0, 1e-2, 6)
        for f in (compensated, plain):
            f.set("pose_ref", ref)
            f.set("vel_ref", vel)
        expected = twin.update(H, ref, vel, zeros, zeros, zeros, zeros, zeros)
        assert_allclose(compensated.get("u_dof"), expected, rtol=1e-12, atol=1e-18)
        assert_allclose(compensated.get("u_internal"), twin.internal_current, rtol=1e-12,
                        atol=1e-18)
        assert_allclose(plain.get("u_dof"),
                        bare.update(H, ref, vel, zeros, zeros, zeros, zeros, zeros),
                        rtol=1e-12, atol=1e-18)
        assert np.all(plain.get("u_internal") == 0.0)
        seen = max(seen, float(np.abs(twin.internal_current).max()))
        for f in (compensated, plain):
            f.step(k * H, H)
    assert seen > 1e-6  # the internal part was exercised (the dead band is 50 uA)
