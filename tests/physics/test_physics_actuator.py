"""Friction and end stops of one actuator."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.physics.actuator import (
    END_STOP_DAMPING_DEPTH,
    beyond_stroke,
    end_stop_force,
    friction_force,
    update_end_stop_flags,
)
from ehst.physics.parameters import PlantParameters

P = PlantParameters()
ARGS = (P.viscous_damping, P.coulomb_friction, P.stribeck_friction, P.stribeck_velocity,
        P.friction_velocity)


def test_friction_is_odd_and_zero_at_rest():
    v = np.array([0.0, 1e-4, 3e-3, 0.05, 1.0])
    assert friction_force(0.0, *ARGS) == 0.0
    assert_allclose(friction_force(-v, *ARGS), -friction_force(v, *ARGS), rtol=1e-15)


@pytest.mark.parametrize(
    ("velocity", "expected"),
    [
        # fast: the Stribeck bump has decayed, tanh = 1: F_c + B v
        (0.5, 150.0 + 2000.0 * 0.5),
        # v = v_s = 10 mm/s: tanh(10) ~ 1 - 4e-9, exp(-1)
        (0.01, 2000.0 * 0.01 + (150.0 + 100.0 * math.exp(-1.0)) * math.tanh(10.0)),
        # v = v_f = 1 mm/s: inside the smoothing, tanh(1)
        (1e-3, 2.0 + (150.0 + 100.0 * math.exp(-0.01)) * math.tanh(1.0)),
    ],
    ids=["fast", "stribeck-velocity", "smoothing-velocity"],
)
def test_friction_levels(velocity, expected):
    assert_allclose(friction_force(velocity, *ARGS), expected, rtol=1e-12)


def test_friction_peak_is_near_the_static_level():
    v = np.linspace(1e-5, 0.05, 20001)
    peak = friction_force(v, *ARGS).max()
    # static friction F_c + F_s = 250 N, reduced a little by the smoothing and the decay
    assert 240.0 < peak < 250.0 + P.viscous_damping * 0.01


def test_end_stop_is_zero_inside_the_stroke():
    x = np.linspace(-P.stroke, P.stroke, 11)
    assert np.all(end_stop_force(x, np.full(11, 0.3), P.stroke, P.end_stop_stiffness,
                                 P.end_stop_damping) == 0.0)


@pytest.mark.parametrize(
    ("stroke", "velocity", "expected"),
    [
        (0.0501, 0.0, 1e8 * 1e-4),  # spring only
        (0.0505, 0.2, 1e8 * 5e-4 + 1e5 * 0.2),  # deep: full damping
        (0.05005, 0.2, 1e8 * 5e-5 + 1e5 * 0.5 * 0.2),  # half the damping depth: half damping
        (-0.0502, 0.0, -1e8 * 2e-4),  # lower stop pushes the other way
        (0.0501, -0.5, 0.0),  # leaving fast: the stop does not pull the rod in
    ],
    ids=["spring", "spring-damper", "ramp", "lower", "no-pull"],
)
def test_end_stop_force(stroke, velocity, expected):
    assert END_STOP_DAMPING_DEPTH == 1e-4  # the ramp depth the expectations assume
    got = end_stop_force(np.array([stroke]), np.array([velocity]), P.stroke,
                         P.end_stop_stiffness, P.end_stop_damping)
    assert_allclose(got, [expected], rtol=1e-9, atol=1e-9)


def test_beyond_stroke():
    assert beyond_stroke(np.array([0.0, 0.05, 0.0500001, -0.06]), 0.05).tolist() == [
        False, False, True, True]


def test_end_stop_flags_follow_beyond_stroke_and_report_new_hits_as_bits():
    """The flags are beyond_stroke's as 1.0/0.0, and only actuators that were not flagged
    before count as new (bit i for actuator i)."""
    flags = np.array([0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    stroke = np.array([0.0, 0.06, 0.0500001, -0.05, -0.07, 0.0, 0.0, 0.051])
    new = update_end_stop_flags(stroke, 0.05, flags)
    assert flags.tolist() == beyond_stroke(stroke, 0.05).astype(float).tolist()
    assert new == (1 << 2) | (1 << 4) | (1 << 7)  # actuator 1 (index 1) was flagged already
    assert update_end_stop_flags(stroke, 0.05, flags) == 0  # nothing new the second time
