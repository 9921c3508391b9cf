"""The drive iteration on plants with a known frequency response (pure numpy, no FMU)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import bilinear, lfilter

from ehst.drive_iteration.correction import regularised_inverse
from ehst.drive_iteration.frf import FrfEstimate
from ehst.drive_iteration.passes import IterationSettings, PassRun, iterate

DT = 1e-3  # s
N = 20000  # 20 s


def target_signal(seed=1, band=(0.5, 20.0)):
    """(N, 1) band-limited random multisine, 1 m/s^2 RMS."""
    rng = np.random.default_rng(seed)
    t = np.arange(N) * DT
    freqs = np.arange(band[0], band[1], 0.05)
    phases = rng.uniform(0, 2 * math.pi, freqs.size)
    signal = np.sum(np.sin(2 * math.pi * freqs[:, None] * t + phases[:, None]), axis=0)
    window = np.clip(t / 0.5, 0, 1) * np.clip((t[-1] - t) / 0.5, 0, 1)
    signal *= window
    return (signal / np.sqrt(np.mean(signal**2)))[:, None]


def second_order(frequency, damping):
    """Digital (b, a) of w^2 / (s^2 + 2 zeta w s + w^2) by the bilinear transform."""
    w = 2 * math.pi * frequency
    return bilinear([w * w], [1.0, 2 * damping * w, w * w], fs=1 / DT)


def linear_plant(b, a, noise=0.0, seed=7):
    """run_pass of an LTI plant: achieved = filter(drive) (+ white noise that never repeats)."""
    rng = np.random.default_rng(seed)

    def run(k, drive):
        played = target_signal() if drive is None else drive
        achieved = lfilter(b, a, played, axis=0)
        return PassRun(played, achieved + noise * rng.standard_normal(played.shape))

    return run


#: a band no pass meets: the loop runs every pass (the contraction is what is tested)
NEVER_PASSES = (-1e-6, 1e-6)


def rms_errors(record):
    return [p["axes"]["X"]["rms_acc_error_pct"] for p in record.passes]


def test_the_frf_estimate_recovers_a_known_response():
    b, a = second_order(25.0, 0.5)
    drive = target_signal()
    estimate = FrfEstimate(DT, 1)
    estimate.add(drive, lfilter(b, a, drive, axis=0))
    f = estimate.frequencies
    band = (f > 1.0) & (f < 19.0)
    w = 2j * math.pi * f[band]
    exact = (2 * math.pi * 25) ** 2 / (w**2 + 2 * 0.5 * 2 * math.pi * 25 * w
                                       + (2 * math.pi * 25) ** 2)
    # H1 of a noise-free LTI plant: exact but for the Hann window's leakage and the bilinear
    # warping (tan(w dt / 2) vs w dt / 2: 0.4 % at 20 Hz); 1 % covers both
    np.testing.assert_allclose(estimate.response()[band, 0], exact, rtol=1e-2)
    assert np.min(estimate.coherence()[band, 0]) > 0.99


@pytest.mark.parametrize("gain", [0.5, 0.8, 1.0], ids=["G0.5", "G0.8", "G1"])
def test_each_pass_cuts_the_error_by_one_minus_the_gain(gain):
    # theory: with Hinv = H^-1 the error spectrum becomes (1 - G H Hinv) E each pass;
    # 1 <= |H| <= 1.2 in the target's band, so H Hinv = |H|^2 / (|H|^2 + floor^2) is
    # 0.990-0.993: the RMS error shrinks by 1 - 0.99 G per pass
    b, a = second_order(25.0, 0.5)
    settings = IterationSettings(axes=("X",), dt=DT, gain=gain, tolerance_pct=NEVER_PASSES)
    record = iterate(linear_plant(b, a), 4, settings)
    errors = rms_errors(record)
    assert len(errors) == 4
    assert errors[0] > 50.0  # %: the plant's phase lag alone misses the target
    ratios = np.array(errors[1:]) / np.array(errors[:-1])
    if gain < 1.0:  # measured 0.5036 and 0.2058 at every pass
        np.testing.assert_allclose(ratios, 1 - 0.99 * gain, atol=0.01)
    else:  # one pass removes all but the estimate's own error (measured 0.0076), which
        assert ratios[0] < 0.02  # then bounds the next passes (0.008 % of the target)
        assert errors[-1] < 0.05


def test_a_plant_that_tracks_passes_at_the_first_iteration():
    settings = IterationSettings(axes=("X",), dt=DT)
    record = iterate(lambda k, drive: PassRun(target_signal(), target_signal()), 5, settings)
    assert len(record.passes) == 1 and record.passes[0]["axes"]["X"]["passed"]
    assert record.stopped == "every axis passed at iteration 1"


def test_the_notch_stays_uncorrected_where_the_floor_says():
    # a 0.05 deep notch at 8 Hz on a unit plant: there H Hinv = 0.05^2 / (0.05^2 + 0.1^2)
    # = 0.2, so a sine target at the notch loses 1 - G 0.2 of its error per pass, not 1 - G
    w0 = 2 * math.pi * 8.0
    b, a = bilinear([1, 2 * 0.05 * w0 * 0.05, w0 * w0], [1, 2 * 0.05 * w0, w0 * w0], fs=1 / DT)
    t = np.arange(N) * DT
    sine = (np.sin(2 * math.pi * 8.0 * t) * np.clip(t / 2, 0, 1) * np.clip((t[-1] - t) / 2, 0,
                                                                             1))[:, None]

    def run(k, drive):
        played = sine if drive is None else drive
        return PassRun(played, lfilter(b, a, played, axis=0))

    settings = IterationSettings(axes=("X",), dt=DT, gain=1.0, tolerance_pct=NEVER_PASSES)
    record = iterate(run, 3, settings, target=sine)
    errors = rms_errors(record)
    assert len(errors) == 3
    h = abs(np.polyval(b, np.exp(2j * math.pi * 8.0 * DT)) / np.polyval(a, np.exp(
        2j * math.pi * 8.0 * DT)))
    expected = 1 - h * h / (h * h + 0.01)
    # the 4-s Welch segments smear the notch (0.25-Hz bins on a 0.8-Hz wide notch): 0.1
    np.testing.assert_allclose(np.array(errors[1:]) / errors[:-1], expected, atol=0.1)


def test_error_that_does_not_repeat_bounds_the_iteration():
    # white output noise of 5 % of the target's RMS, fresh every pass: no drive can cancel
    # it, so the error settles near it (within the corrected band's share) and no lower
    b, a = second_order(25.0, 0.5)
    settings = IterationSettings(axes=("X",), dt=DT, gain=0.8, tolerance_pct=NEVER_PASSES)
    record = iterate(linear_plant(b, a, noise=0.05), 5, settings)
    errors = rms_errors(record)
    assert len(errors) == 5
    assert errors[-1] > 4.5  # %: the noise stays
    assert errors[-1] < 7.0  # and the repeatable error is gone


def test_regularised_inverse_limits_small_responses():
    h = np.array([1.0, 0.1, 0.01, 0.0]) + 0j
    inverse = regularised_inverse(h, np.ones(4), floor=0.1)
    np.testing.assert_allclose(inverse, [1 / 1.01, 5.0, 0.01 / 0.0101, 0.0])
    assert np.max(np.abs(inverse)) <= 1 / (2 * 0.1) + 1e-12


def test_no_correction_where_the_response_does_not_follow_the_drive():
    h = np.full(3, 2.0 + 0j)
    inverse = regularised_inverse(h, np.array([0.49, 0.5, 0.9]), floor=0.1)
    np.testing.assert_allclose(inverse, [0.0, 0.5 * 2 / 4.01, 0.9 * 2 / 4.01])
    lower = regularised_inverse(h, np.array([0.19, 0.2, 0.9]), floor=0.1, min_coherence=0.2)
    np.testing.assert_allclose(lower, [0.0, 0.2 * 2 / 4.01, 0.9 * 2 / 4.01])


def test_iteration_json_has_the_format_of_the_lab_report():
    b, a = second_order(12.0, 0.3)  # fails the -10 / +30 % band at first (+33 %)
    settings = IterationSettings(axes=("X",), dt=DT)
    data = iterate(linear_plant(b, a), 2, settings).iteration_json()
    assert [p["iteration"] for p in data["iterations"]] == [1, 2]
    assert set(data["iterations"][0]["axes"]["X"]) == {
        "rms_acc_error_pct", "trs_worst_pct", "trs_outside_pct", "pga_ratio", "passed"}


@pytest.mark.parametrize("factor, passed", [(1.1, True), (1.4, False), (0.85, False)],
                         ids=["+10%", "+40%", "-15%"])
def test_measures_of_a_scaled_response(factor, passed):
    # achieved = factor * target: every response spectrum scales by it (a linear oscillator),
    # so TRS/RRS - 1 = factor - 1 at every frequency, the RMS error is |factor - 1|
    from ehst.drive_iteration.measures import axis_measures

    target = target_signal()[:, 0]
    m = axis_measures(target, factor * target, DT, 0.05, (1.0, 33.0), (-10.0, 30.0))
    assert m["rms_acc_error_pct"] == pytest.approx(100 * abs(factor - 1), rel=1e-9)
    assert m["trs_worst_pct"] == pytest.approx(100 * (factor - 1), rel=1e-9)
    assert m["pga_ratio"] == pytest.approx(factor, rel=1e-12)
    assert m["passed"] is passed
    assert m["trs_outside_pct"] == (0.0 if passed else 100.0)


def test_the_window_weights_each_correction_and_leaves_the_drive_alone_where_it_is_zero():
    # the same LTI plant with and without a window that is 0 over the first and last 2 s, 1
    # over 5-15 s and ramps between: the windowed drive of pass 2 equals the first drive
    # where the window is 0 (to the bit: nothing added there), and drive_1 + the unwindowed
    # correction where it is 1 (to 1e-12 of the target's RMS: the same numbers multiplied by 1)
    b, a = second_order(25.0, 0.5)
    t = np.arange(N) * DT
    window = np.clip((t - 2.0) / 3.0, 0, 1) * np.clip((t[-1] - 2.0 - t) / 3.0, 0, 1)
    asked = []
    settings = IterationSettings(axes=("X",), dt=DT, tolerance_pct=NEVER_PASSES)
    drives = [iterate(linear_plant(b, a), 2, settings, window=w).drives[1][:, 0]
              for w in (lambda n: (asked.append(n), window[:n])[1], None)]
    first = target_signal()[:, 0]
    assert asked == [N]  # called with the pass's sample count
    zero, one = window == 0.0, window == 1.0
    assert np.all(drives[0][zero] == first[zero])
    np.testing.assert_allclose(drives[0][one], drives[1][one], rtol=0, atol=1e-12)
    assert np.abs(drives[1][zero] - first[zero]).max() > 1e-3  # the window did something


def test_a_scenarios_correction_window_is_its_references_fade(tmp_path):
    # El Centro with the specimen: a 0.5-s fade at both ends of the 20-s record, so the
    # window is 0 at t = 0 and at 20 s, 1 from 0.5 s to 19.5 s, and in between the
    # degree-7 smoothstep S(x) = x^4 (35 - 84 x + 70 x^2 - 20 x^3) of the fade (at 0.25 s: 1/2)
    from pathlib import Path

    from ehst.drive_iteration.scenario_passes import ScenarioPasses
    from ehst.runs.loading import load_any

    root = Path(__file__).resolve().parents[2]
    passes = ScenarioPasses(load_any(root / "scenarios" / "elcentro_specimen.toml"), tmp_path)
    n = 40001  # 20 s at 0.5 ms, both ends included
    window = passes.correction_window(n)
    t = np.arange(n) * passes.dt
    assert window[0] == 0.0 and window[-1] == 0.0
    assert np.all(window[(t >= 0.5) & (t <= 19.5)] == 1.0)
    np.testing.assert_allclose(window[500], 0.5, rtol=1e-9)  # t = 0.25 s
    x = t[(t > 0) & (t < 0.5)] / 0.5
    np.testing.assert_allclose(window[(t > 0) & (t < 0.5)],
                               x**4 * (35 - 84 * x + 70 * x**2 - 20 * x**3), rtol=1e-9)
