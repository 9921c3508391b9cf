"""The pass loop started from a pre-test: pass 1 plays the inverse-corrected target, the
pre-test's estimate is the one the passes add to, and a drive base longer than a pass
(pure numpy, an LTI plant)."""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import bilinear, lfilter

from ehst.drive_iteration.first_drive import inverse_corrected_target
from ehst.drive_iteration.passes import IterationSettings, PassRun, iterate
from ehst.drive_iteration.pretest_frf import pretest_estimate
from ehst.drive_iteration.pretest_signal import PretestSettings, pretest_drive

DT = 1e-3  # s
N = 20000  # samples: 20 s
BAND = (0.2, 50.0)  # Hz
NEVER_PASSES = (-1e-6, 1e-6)  # a band no pass meets: every pass runs


def plant():
    """Digital (b, a) of a 12-Hz, 30 %-damped second order (bilinear)."""
    w = 2 * math.pi * 12.0
    return bilinear([w * w], [1.0, 0.6 * w, w * w], fs=1 / DT)


def target_signal():
    t = np.arange(N) * DT
    rng = np.random.default_rng(4)
    freqs = np.arange(0.5, 20.0, 0.05)
    signal = np.sum(np.sin(2 * np.pi * freqs[:, None] * t
                           + rng.uniform(0, 2 * np.pi, freqs.size)[:, None]), axis=0)
    signal *= np.clip(t / 0.5, 0, 1) * np.clip((t[-1] - t) / 0.5, 0, 1)
    return (signal / np.sqrt(np.mean(signal**2)))[:, None]


def recording_plant(b, a, seen):
    """run_pass of the LTI plant that keeps every drive it is given (None: the target)."""
    def run(k, drive):
        seen.append(drive)
        played = target_signal() if drive is None else drive[:N]
        return PassRun(played, lfilter(b, a, played, axis=0))

    return run


def seeded_start(b, a):
    noise = pretest_drive(PretestSettings(duration=40.0, band_hz=(0.2, 45.0)), DT, 1)
    frf = pretest_estimate(noise, lfilter(b, a, noise, axis=0), DT)
    target = target_signal()
    return frf, target, inverse_corrected_target(target, frf, 0.1, 0.5, BAND)


def test_pass_1_plays_the_first_drive_and_is_near_the_target():
    b, a = plant()
    settings = IterationSettings(axes=("X",), dt=DT, tolerance_pct=NEVER_PASSES)
    frf, target, first = seeded_start(b, a)
    seen = []
    record = iterate(recording_plant(b, a, seen), 2, settings, target=target,
                     first_drive=first, frf=frf)
    assert seen[0] is first and np.array_equal(record.drives[0], first)
    plain = iterate(recording_plant(b, a, []), 1, settings)
    corrected = record.passes[0]["axes"]["X"]["rms_acc_error_pct"]
    raw = plain.passes[0]["axes"]["X"]["rms_acc_error_pct"]
    # the plant's lag leaves the raw target ~20 % off; the pre-test's inverse, within a few
    # % (the FRF's leakage bias and the record's ends, where the inverse is cut)
    assert raw > 15.0 and corrected < 0.25 * raw
    # the passes add their spectra to the pre-test's: two runs in the estimate after pass 1
    assert frf.runs == 2


def test_a_drive_base_longer_than_a_pass_takes_the_correction_on_its_first_samples():
    b, a = plant()
    settings = IterationSettings(axes=("X",), dt=DT, tolerance_pct=NEVER_PASSES)
    target = target_signal()
    tail = np.linspace(1.0, 0.0, 5000)[:, None] * target[-1]
    base = np.vstack([target, tail])  # the target, and 5 s past its end
    seen = []
    iterate(recording_plant(b, a, seen), 2, settings, base=base)
    assert seen[0] is None  # pass 1 plays the scenario's own
    second = seen[1]
    assert second.shape == base.shape
    assert np.array_equal(second[N:], base[N:])  # the pad is left as it was
    assert np.abs(second[:N] - base[:N]).max() > 0.05  # corrected where the pass is
