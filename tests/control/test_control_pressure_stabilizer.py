"""Pressure stabilizer (Eqs. 8-11)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.control.pressure_stabilizer import PressureStabilizer, default_pressure_gain
from ehst.control.validation import ControlParameterError
from ehst.physics.kinematics import PAPER_DECOMPOSITION
from ehst.physics.parameters import PlantParameters


@pytest.mark.parametrize("dof", range(6), ids=["X", "Y", "Z", "Rx", "Ry", "Rz"])
def test_pure_dof_force_pattern_gives_no_offset(dof):
    stab = PressureStabilizer()
    mean = np.zeros(6)
    mean[dof] = 5e3  # N
    f = PAPER_DECOMPOSITION @ mean + PAPER_DECOMPOSITION @ np.array([1e3, -2e3, 7e3, 0, 0, 0])
    # a force pattern that is J @ (anything) moves DOFs only: no internal force
    assert_allclose(stab.offsets(f), 0.0, atol=1e-15)


def test_twist_pattern_gives_opposing_offsets():
    k = 2.0e8  # N/A
    stab = PressureStabilizer(gain=k)
    twist = 1e3 * np.array([0, 0, 0, 0, 1, -1, 1, -1])  # z1 - z2 + z3 - z4, N
    # the twist is orthogonal to Z, Rx and Ry: all of it is internal force, i = -P/K
    expected = np.array([0, 0, 0, 0, -1, 1, -1, 1]) * 1e3 / k
    assert_allclose(stab.offsets(twist + np.array([0, 0, 0, 0, 4e3, 4e3, 4e3, 4e3])),
                    expected, rtol=1e-12, atol=1e-20)


def test_horizontal_scissor_and_mean_force_example():
    stab = PressureStabilizer(gain=1.0)
    # x1 pushes 1000 N, the others nothing. DOF means (Eq. 9): X = 500, Rz = 250. J maps them
    # back to x1: 500 + 250 = 750, x2: 500 - 250 = 250, y1: 0 + 250, y2: 0 - 250.
    f = np.array([1000.0, 0, 0, 0, 0, 0, 0, 0])
    internal = f - np.array([750.0, 250.0, 250.0, -250.0, 0, 0, 0, 0])
    assert_allclose(stab.internal_forces(f), internal, atol=1e-12)
    assert_allclose(internal, 250.0 * np.array([1, -1, -1, 1, 0, 0, 0, 0]))


def test_default_gain_by_hand():
    p = PlantParameters()
    k_q = 400e-3 / 60 / 0.01 * math.sqrt(25 / 7)
    expected = 4 * 700e6 * k_q * 0.0019 / (3.8e-4 * 2 * math.pi * 5.0)  # 5 Hz loop corner
    assert_allclose(default_pressure_gain(p, 5.0), expected, rtol=1e-12)
    stab = PressureStabilizer(p)
    # 10 % of A Ps as internal force needs well under 1 % of rated current
    assert 0.1 * 0.0019 * 25e6 / stab.gain[0] < 0.01 * 0.01


@pytest.mark.parametrize("gain,match", [(0.0, r"gain\[1\]"), (np.ones(3), "8 values"),
                                        (np.ones((2, 8)), "8 values"),
                                        (np.ones((1, 8)), "8 values")],
                         ids=["zero", "three", "matrix", "row"])
def test_bad_gain(gain, match):
    with pytest.raises(ControlParameterError, match=match):
        PressureStabilizer(gain=gain)


def _twist_decay_rate(stabilizer, h=5e-4, steps=200):
    """Decay rate (1/s) of a 1 MPa twist z1 - z2 + z3 - z4 of the load pressures added to the
    plant's static equilibrium, the valves held at the holding current (plus the
    stabilizer's offsets from f_act at each step of h, as the master feeds them): the log
    slope of the twist amplitude from 10 ms (past the valve's transient) to 100 ms."""
    from ehst.physics.plant import PRESSURE, PlantModel

    plant = PlantModel()
    twist = np.array([0, 0, 0, 0, 1, -1, 1, -1]) / 2.0  # unit vector
    x = plant.initial_state()
    static = x[PRESSURE].copy()
    x[PRESSURE] += 1e6 * 2.0 * twist  # +-1 MPa on each vertical actuator
    hold = plant.holding_current()
    amplitude = np.empty(steps)
    for k in range(steps):
        amplitude[k] = (x[PRESSURE] - static) @ twist
        offsets = stabilizer.offsets(plant.outputs(x).f_act) if stabilizer else 0.0
        x = plant.step(x, hold + offsets, h)
    t = np.arange(steps) * h
    assert np.all(amplitude > 0)
    return -np.polyfit(t[20:], np.log(amplitude[20:]), 1)[0]


def test_stabilizer_closes_the_internal_force_loop_at_its_bandwidth():
    # The twist is an internal pattern: the rigid table cannot move along it, so its pressure
    # decays only through the valves' pressure-flow slope and leakage (about 16 1/s), and,
    # with the stabilizer, through i = -P/K as well: its default K adds
    # 4 beta K_q A / (V_t K) = 2 pi f_p = 31.4 1/s for f_p = 5 Hz. Tolerance 2 % of that:
    # the design neglects (a) the load dependence of the flow gain, K_q sqrt(1 -+ P_L/P_s)
    # at the static 3.9 MPa (15.5 % of P_s), which the twist's two spool directions average
    # to -0.3 %, and (b) the 120 Hz valve, whose phase lag at 5 Hz (about 0.06 rad) costs
    # 0.2 % of loop gain. Measured: 16.09 and 47.57 1/s, a difference of 31.48 1/s (+0.2 %).
    # A flipped sign of the offsets (+P/K) subtracts the 31 1/s and the twist grows.
    bandwidth = 5.0  # the documented default
    without = _twist_decay_rate(None)
    with_stabilizer = _twist_decay_rate(PressureStabilizer())
    assert 10.0 < without < 25.0  # leakage and pressure-flow slope alone: slow
    assert_allclose(with_stabilizer - without, 2 * math.pi * bandwidth, rtol=0.02)


def test_the_static_law_has_an_empty_state_and_refuses_any_other():
    stab = PressureStabilizer()
    assert stab.get_state().shape == (0,)
    stab.set_state(np.zeros(0))  # the empty state is accepted
    with pytest.raises(ControlParameterError, match="has no state"):
        stab.set_state(np.zeros(1))


def test_one_gain_per_actuator():
    gains = 1e8 * np.arange(1.0, 9.0)  # N/A
    stab = PressureStabilizer(gain=gains)
    f = 1e3 * np.array([0, 0, 0, 0, 1, -1, 1, -1])  # the twist: all internal force
    assert_allclose(stab.offsets(f), -f / gains, rtol=1e-12)


def test_bandwidth_must_be_positive():
    with pytest.raises(ControlParameterError, match="bandwidth"):
        PressureStabilizer(bandwidth=0.0)
    slow = PressureStabilizer(bandwidth=0.5)  # a slow loop is allowed: K ten times that of 5 Hz
    assert_allclose(slow.gain, 10 * PressureStabilizer().gain, rtol=1e-12)
