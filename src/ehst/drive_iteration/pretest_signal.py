"""The pre-test's drive: band-limited pink noise at a low level, seeded, faded in and out.

A lab identifies its table before a seismic test with a low-level broadband run (LNEC, for
instance, plays pink noise up to 40 Hz at about 3 mm before adapting the drive). Here, per
iterated axis, an acceleration whose power spectral density is c / f between the band's
edges and zero outside (a random-phase noise with those amplitudes), scaled so that
the displacement it makes has the RMS ``level`` (m), then faded in and out by a raised cosine
of ``fade`` seconds. For a PSD c / f on [f1, f2] the acceleration's variance is c ln(f2 / f1)
and the displacement's c (f1^-4 - f2^-4) / (4 (2 pi)^4): so at a given displacement level the
acceleration's RMS is fixed by the band (:func:`pink_acceleration_rms`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PretestSettings:
    """The pre-test's drive. Defaults: LNEC's practice (pink noise to 40 Hz at ~3 mm), from
    0.5 Hz (the lowest frequency the passes correct where El Centro has its content; below
    it a 3-mm pink noise would ask for strokes no table has), 40 s (19 half-overlapping 4-s
    Welch segments: the passes' own 0.25-Hz resolution)."""

    level: float = 3e-3  # m, RMS displacement on each axis
    band_hz: tuple[float, float] = (0.5, 40.0)  # Hz
    duration: float = 40.0  # s
    fade: float = 1.0  # s, raised-cosine fade-in and fade-out
    seed: int = 1  # of the noise


def pink_acceleration_rms(level: float, band_hz) -> float:
    """RMS acceleration (m/s^2) of a pink (PSD c / f) acceleration on ``band_hz`` whose
    displacement has the RMS ``level`` (m): level sqrt(4 (2 pi)^4 ln(f2/f1) / (f1^-4 - f2^-4))."""
    f1, f2 = (float(f) for f in band_hz)
    return level * math.sqrt(4.0 * (2.0 * math.pi) ** 4 * math.log(f2 / f1)
                             / (f1 ** -4 - f2 ** -4))


def raised_cosine_fade(samples: int, dt: float, fade: float) -> np.ndarray:
    """(samples,) window: 0.5 (1 - cos(pi t / fade)) over the first ``fade`` s, 1, then the
    mirror image over the last ``fade`` s (fade 0: all ones)."""
    t = np.arange(samples) * dt
    if fade <= 0.0:
        return np.ones(samples)
    rise = np.clip(t / fade, 0.0, 1.0)
    fall = np.clip((t[-1] - t) / fade, 0.0, 1.0)
    return 0.25 * (1.0 - np.cos(np.pi * rise)) * (1.0 - np.cos(np.pi * fall))


def pink_noise(samples: int, dt: float, band_hz, level: float, rng) -> np.ndarray:
    """(samples,) acceleration (m/s^2): a random-phase noise whose every line on ``band_hz``
    has the amplitude of a PSD c / f (zero outside), scaled so that its displacement's RMS
    is ``level`` (m) (the displacement of line f is the acceleration's over -(2 pi f)^2).
    Exact amplitudes and random phases (a random-phase multisine, Gaussian by the central
    limit theorem): the level holds to the bit for every seed, and no line of the band is
    left weak by chance, as a Gaussian noise's periodogram would leave some."""
    f = np.fft.rfftfreq(samples, dt)
    inside = (f >= band_hz[0]) & (f <= band_hz[1])
    safe = np.where(inside, f, 1.0)
    phases = np.exp(2j * np.pi * rng.uniform(0.0, 1.0, f.size))
    shaped = np.where(inside, phases / np.sqrt(safe), 0.0)
    displacement = np.where(inside, shaped / (2.0 * np.pi * safe) ** 2, 0.0)
    rms = np.sqrt(np.sum(_one_sided_weights(samples) * np.abs(displacement) ** 2)) / samples
    return np.fft.irfft(shaped * (level / rms), samples)


def _one_sided_weights(samples: int) -> np.ndarray:
    """Parseval's weights of an rfft's bins: 1 for DC (and Nyquist), 2 for the others."""
    weights = np.full(samples // 2 + 1, 2.0)
    weights[0] = 1.0
    if samples % 2 == 0:
        weights[-1] = 1.0
    return weights


def pretest_drive(settings: PretestSettings, dt: float, axes: int) -> np.ndarray:
    """(samples, axes) acceleration drive (m/s^2) every ``dt`` (s) over ``duration``: an
    independent pink noise per axis (one seeded generator), faded in and out."""
    samples = int(round(settings.duration / dt))
    rng = np.random.default_rng(settings.seed)
    window = raised_cosine_fade(samples, dt, settings.fade)
    return np.column_stack([window * pink_noise(samples, dt, settings.band_hz,
                                                settings.level, rng) for _ in range(axes)])
