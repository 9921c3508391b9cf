"""PressureStabilizer standalone under fmpy: Eqs. 8-11."""

from __future__ import annotations

import numpy as np
import pytest
from fmu_harness import InitializationRefused
from numpy.testing import assert_allclose

from ehst.physics.kinematics import PAPER_DECOMPOSITION

GAIN = 2.0e6  # N/A, set explicitly so expected offsets are by hand


def test_pure_dof_force_pattern_gives_zero_offset(harness):
    fmu = harness("PressureStabilizer")
    fmu.initialize(gain=GAIN)
    # any force pattern J @ w moves the DOFs only: no internal force
    fmu.set("f_act", PAPER_DECOMPOSITION @ np.array([1e3, -2e3, 5e3, 300.0, -700.0, 40.0]))
    assert_allclose(fmu.get("i_offset"), 0.0, atol=1e-12)


def test_twist_pattern_gives_opposing_offsets(harness):
    fmu = harness("PressureStabilizer")
    fmu.initialize(gain=GAIN)
    twist = np.array([0, 0, 0, 0, 1, -1, 1, -1]) * 4000.0  # N
    fmu.set("f_act", twist)
    # the twist is entirely internal (Z, Rx, Ry of it are zero): i = -P/K = -twist/K
    assert_allclose(fmu.get("i_offset"), -twist / GAIN, rtol=1e-12)


def test_force_on_one_actuator_by_hand(harness):
    fmu = harness("PressureStabilizer")
    fmu.initialize(gain=GAIN)
    fmu.set("f_act", [1000.0, 0, 0, 0, 0, 0, 0, 0])
    # DOF means of Eq. 8: X = 500, Rz = 250; J back gives x1 750, x2 250, y1 250, y2 -250,
    # so P = [250, -250, -250, 250, 0...] N and i = -P/K
    expected = -np.array([250.0, -250.0, -250.0, 250.0, 0, 0, 0, 0]) / GAIN
    assert_allclose(fmu.get("i_offset"), expected, rtol=1e-12, atol=1e-18)


def test_zero_gain_means_the_bandwidth_gain(harness):
    fmu = harness("PressureStabilizer")
    fmu.initialize(bandwidth=5.0)
    twist = np.array([0, 0, 0, 0, 1, -1, 1, -1]) * 4000.0
    fmu.set("f_act", twist)
    # K = 4 beta K_q A / (V_t 2 pi f) with Table 1 and the documented V_t, rated drop
    kq = (400e-3 / 60) / 0.01 * np.sqrt(25e6 / 7e6)
    k = 4 * 700e6 * kq * 0.0019 / (3.8e-4 * 2 * np.pi * 5.0)
    assert_allclose(fmu.get("i_offset"), -twist / k, rtol=1e-9)


def test_negative_gain_is_refused(harness):
    fmu = harness("PressureStabilizer")
    with pytest.raises(InitializationRefused):
        fmu.initialize(gain=-1.0)
    assert any("'gain'" in m for m in fmu.errors())
