"""The multisine's table on a time grid against an exact-phase sum, and the reference's look-up.

The exact sum evaluates line n at sample m with the phase 2 pi (n m mod L) / L from integers
(no rounding of a large w t) and adds the terms with math.fsum: its own error is a few ulp of
the largest term. The table must agree within 1e-12 of the signal's peak everywhere (the
direct kernel does too, but its error grows with sqrt(N) and with t).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ehst.control.multisine import GridMultisine, grid_index
from ehst.control.reference import ReferenceParameters, ReferenceSignal

H = 5e-4  # s
PERIOD = 100.0  # s: lines every 0.01 Hz
FIRST, LINES = 10, 991  # 0.1-10 Hz, as the paper's reference


def _coefficients(dofs: int = 3) -> np.ndarray:
    rng = np.random.default_rng(7)
    return 1e-4 * rng.uniform(0.5, 1.5, (dofs, LINES)) * np.exp(
        1j * rng.uniform(0, 2 * np.pi, (dofs, LINES)))


def _exact(coeffs: np.ndarray, m: int, length: int) -> np.ndarray:
    """(4, n_dof) pose..jerk at t = m H from integer phases, summed with math.fsum."""
    n = FIRST + np.arange(LINES)
    phase = 2.0 * np.pi * ((n * m) % length) / length
    w = 2.0 * np.pi * n / PERIOD
    out = np.empty((4, coeffs.shape[0]))
    for order in range(4):
        terms = coeffs * (1j * w) ** order * np.exp(1j * phase)
        out[order] = [math.fsum(row) for row in terms.real]
    return out


def _source(coeffs):
    return GridMultisine(coeffs, 2 * np.pi * FIRST / PERIOD, 2 * np.pi / PERIOD)


def test_table_matches_the_exact_sum_over_a_long_run():
    coeffs = _coefficients()
    source = _source(coeffs)
    length = round(PERIOD / H)
    assert source.grid(H) == (length, FIRST)
    table = source.tabulate(H, 10**9)  # an endless run: one period, sample m -> m mod L
    assert table.shape == (length, 4, 3)
    peak = np.max(np.abs(table), axis=(0, 2))  # per derivative
    # sample indices of a 600-s run and beyond (wrapped), incl. both ends of the period
    picks = [0, 1, length - 1, length, 1_199_999, 5 * length + 12_345]
    picks += np.random.default_rng(1).integers(0, 3 * length, 40).tolist()
    for m in picks:
        exact = _exact(coeffs, m, length)
        np.testing.assert_allclose(table[m % length], exact, rtol=0,
                                   atol=1e-12 * peak.max(), err_msg=f"sample {m}")
        for order in range(4):  # and per derivative, relative to its own peak
            assert np.max(np.abs(table[m % length][order] - exact[order])) <= 1e-12 * peak[
                order], (m, order)


def test_direct_kernel_agrees_with_the_table_off_the_wrap():
    coeffs = _coefficients()
    source = _source(coeffs)
    table = source.tabulate(H, 20_001)
    assert table.shape == (20_001, 4, 3)  # a 10-s signal keeps only its samples
    peak = np.max(np.abs(table), axis=(0, 2))
    for m in (3, 777, 20_000):
        got = source.derivatives(m * H)
        assert np.all(np.abs(got - table[m]) <= 1e-12 * peak[:, None]), m


def test_sum_of_squares_in_chunks_equals_the_direct_one():
    coeffs = _coefficients(2)
    source = _source(coeffs)
    dt, samples = 2e-3, 150_001  # 300 s: several chunks and a wrap of the period
    times = np.arange(samples) * dt
    window = lambda t: np.cos(t)  # noqa: E731 - any weight
    got = source.pose_sum_of_squares(dt, samples, window)
    few = np.arange(0, samples, 97)  # a direct check on a subset is enough for the layout
    sub = source.pose_sum_of_squares(dt, samples, lambda t: window(t) * np.isin(t, times[few]))
    direct = np.sum((source.pose_samples(times[few]) * window(times[few])) ** 2, axis=1)
    np.testing.assert_allclose(sub, direct, rtol=1e-12)
    assert np.all(got > sub)


@pytest.mark.parametrize("dt, why", [(3e-4, "period not a whole number of samples"),
                                     (0.05, "lines above Nyquist"), (0.0, "no step")],
                         ids=["period", "nyquist", "zero"])
def test_grids_that_do_not_fit_are_refused(dt, why):
    assert _source(_coefficients()).grid(dt) is None, why
    assert _source(_coefficients()).tabulate(dt, 100) is None


def test_grid_index_takes_master_times_only():
    assert grid_index(20_000 * H, H) == 20_000
    assert grid_index(0.1 + H, H) == 201  # t + h as a slave computes it
    assert grid_index((20_000 + 1e-6) * H, H) is None  # between grid points: direct


def _paper(duration):
    return ReferenceSignal(ReferenceParameters(signal="random", dofs=("X", "Y", "Z"),
                                               rms=0.000881, duration=duration))


@pytest.mark.parametrize("duration", [10.0, None], ids=["10s", "endless"])
def test_reference_look_up_equals_direct_evaluation(duration):
    tabled, direct = _paper(duration), _paper(duration)
    assert tabled.tabulate(H)
    scale = [np.max(np.abs(direct.at(t)[i])) for t in (3.3,) for i in range(4)]
    rng = np.random.default_rng(3)
    steps = [0, 1, 999, 1000, 19_000, 19_999, 20_000] + rng.integers(0, 20_001, 30).tolist()
    if duration is None:
        steps += [400_000 + 17, 1_200_000]  # beyond one period
    for k in steps:
        for i, (a, b) in enumerate(zip(tabled.at(k * H), direct.at(k * H), strict=True)):
            # 1e-12 of the signal's scale; fades (k < 1000, k > 19 000) included
            assert np.max(np.abs(a - b)) <= 1e-12 * 10 * scale[i], (k, i)
    # off the grid the tabled signal evaluates directly, bit for bit
    for t in (0.123456789, 7.00001):
        for a, b in zip(tabled.at(t), direct.at(t), strict=True):
            assert np.array_equal(a, b)


def test_reference_is_a_pure_function_of_time():
    # what the FMU's save/restore relies on: the value at t does not depend on what came
    # before (no running state), so a restored instance continues bit for bit
    a, b = _paper(10.0), _paper(10.0)
    a.tabulate(H)
    b.tabulate(H)
    for k in range(50):
        a.at(k * H)
    for k in (5000, 12_345, 20_000):
        for x, y in zip(a.at(k * H), b.at(k * H), strict=True):
            assert np.array_equal(x, y)


def test_normalised_rms_is_kept():
    # the chunked normalisation: RMS sampled every 2 ms over [0, duration], fades included
    signal = _paper(60.0)
    times = np.arange(0.0, 60.0 + 1e-3, 2e-3)
    pose = np.array([signal.at(t)[0][:3] for t in times])
    np.testing.assert_allclose(np.sqrt(np.mean(pose ** 2, axis=0)), 0.000881, rtol=1e-12)
