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
                                        (np.ones((2, 8)), "8 values")],
                         ids=["zero", "three", "matrix"])
def test_bad_gain(gain, match):
    with pytest.raises(ControlParameterError, match=match):
        PressureStabilizer(gain=gain)
