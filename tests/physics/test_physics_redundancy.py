"""Redundancy residual of the 8 readings and the likely faulty channel (closed forms)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.physics.geometry import actuator_geometry, actuator_strokes
from ehst.physics.kinematics import ACTUATORS, decomposition_matrix, internal_force_projector
from ehst.physics.parameters import PlantParameters
from ehst.physics.redundancy import (
    PATTERNS,
    likely_channel,
    orthogonal_residual,
    redundancy_residual,
)

GEOMETRY = actuator_geometry(PlantParameters())
#: the paper test's pose range, rounded up (measured over the 10-s run: |X|, |Y|, |Z| <= 3.23
#: mm, |Rx| <= 4.5 urad; docs/model.md "Redundancy residual"); the bound stated with margin
TRANSLATION, ROTATION = 3.5e-3, 5e-6
FINITE_ROTATION_BOUND = 3e-8  # m (the box corners reach 2.25e-8), stated in docs/model.md


def test_patterns_span_the_left_null_space_of_the_decomposition():
    j = decomposition_matrix(GEOMETRY.lever_arm)
    assert np.abs(PATTERNS @ j).max() == 0.0
    # N^T N / 4 is exactly the projector I - J J_t of the internal patterns
    assert_allclose(PATTERNS.T @ PATTERNS / 4.0, internal_force_projector(), atol=1e-15)


def test_small_angle_rigid_strokes_give_zero_residual():
    rng = np.random.default_rng(1)
    j = decomposition_matrix(GEOMETRY.lever_arm)
    for _ in range(100):
        q = np.r_[rng.uniform(-0.05, 0.05, 3), rng.uniform(-0.05, 0.05, 3)]
        strokes = j @ q
        # rounding only: a few ulp of the largest stroke (<= 0.1 m)
        assert np.abs(redundancy_residual(strokes)).max() <= 1e-16


def test_exact_geometry_residual_over_the_paper_pose_range_is_below_the_bound():
    rng = np.random.default_rng(2)
    worst = 0.0
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6)).reshape(6, -1).T
    scale = np.array([TRANSLATION] * 3 + [ROTATION] * 3)
    poses = np.vstack([corners * scale, rng.uniform(-1, 1, (2000, 6)) * scale])
    for q in poses:
        worst = max(worst, np.abs(redundancy_residual(actuator_strokes(q, GEOMETRY))).max())
    assert 0.0 < worst < FINITE_ROTATION_BOUND


def test_pure_translations_give_zero_residual_even_in_exact_geometry():
    # by the symmetry of the layout, rotation-free poses leave the patterns exactly balanced
    for q in ([0.04, 0, 0, 0, 0, 0], [0.01, -0.02, 0.03, 0, 0, 0]):
        assert np.abs(redundancy_residual(actuator_strokes(q, GEOMETRY))).max() <= 1e-17


@pytest.mark.parametrize("channel", range(8))
def test_single_channel_offset_reads_exactly_the_offset(channel):
    q = [1e-3, -2e-3, 5e-4, 0, 0, 0]
    strokes = decomposition_matrix(GEOMETRY.lever_arm) @ np.array(q)
    offset = 2.0 ** -12  # exactly representable: the residual is the offset to the bit
    faulty = strokes.copy()
    faulty[channel] += offset
    expected = PATTERNS[:, channel] * offset
    assert_allclose(redundancy_residual(faulty), expected, rtol=0, atol=1e-18)
    # the orthogonal part on the faulty channel is a quarter of the offset
    assert orthogonal_residual(faulty)[channel] == pytest.approx(offset / 4, abs=1e-18)


def _readings_with_fault(channel, kind):
    j = decomposition_matrix(GEOMETRY.lever_arm)
    before = j @ np.array([1e-3, -1e-3, 2e-3, 0, 0, 0])
    now = j @ np.array([1.4e-3, -0.6e-3, 2.5e-3, 0, 0, 0])
    if kind == "freeze":
        now[channel] = before[channel]
    elif kind == "drop":
        before[channel] = now[channel] = 0.0
    else:  # offset: +1 mm on both
        before[channel] += 1e-3
        now[channel] += 1e-3
    return before, now


@pytest.mark.parametrize("channel", range(8))
@pytest.mark.parametrize("kind", ["freeze", "drop"])
def test_a_stale_channel_is_named_alone(channel, kind):
    before, now = _readings_with_fault(channel, kind)
    r = redundancy_residual(now)
    pattern = int(np.argmax(np.abs(r)))
    suspect = likely_channel(pattern, r[pattern], now, before)
    assert suspect.channels == (ACTUATORS[channel],)
    assert ("dropped" if kind == "drop" else "frozen") in suspect.text


@pytest.mark.parametrize("channel", range(8))
def test_an_offset_channel_is_named_with_the_one_it_cannot_be_told_from(channel):
    before, now = _readings_with_fault(channel, "offset")
    r = redundancy_residual(now)
    pattern = int(np.argmax(np.abs(r)))
    assert pattern == (0 if channel < 4 else 1)
    suspect = likely_channel(pattern, r[pattern], now, before)
    # +1 mm: the faulty channel and its same-sign partner read high, listed first
    partner = next(ACTUATORS[i] for i in np.flatnonzero(PATTERNS[pattern])
                   if i != channel and PATTERNS[pattern, i] == PATTERNS[pattern, channel])
    assert set(suspect.channels[:2]) == {ACTUATORS[channel], partner}
    assert f"{' or '.join(suspect.channels[:2])} reading high" in suspect.text
    assert "cannot tell" in suspect.text
