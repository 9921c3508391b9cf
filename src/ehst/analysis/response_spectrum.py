"""Response spectra of a seismic test: RRS of the reference, TRS of the achieved motion.

The pseudo-acceleration response spectrum of an acceleration a(t) at natural frequency f and
damping ratio zeta is ``PSA(f) = w^2 max_t |u(t)|``, w = 2 pi f, where u is the relative
displacement of the single-degree-of-freedom oscillator ``u'' + 2 zeta w u' + w^2 u = -a(t)``
started at rest. A lab judges a shaking-table run by comparing the test response spectrum
(TRS, of the achieved acceleration) with the required one (RRS, of the reference) inside a
band, e.g. -10 % / +30 % (ICC-ES AC156).

u is integrated exactly for an acceleration that is linear between samples (Nigam and
Jennings, 1968): the two-by-two step matrices A, B of ``x_{k+1} = A x_k + B (a_k, a_{k+1})``,
x = (u, u'), come from :func:`eqsig.sdof.compute_a_and_b`; the recursion is run as the
equivalent second-order IIR filter of u by :func:`scipy.signal.lfilter` (one C loop per
oscillator instead of eqsig's Python loop over the samples; same numbers to rounding).

Frequencies in Hz, accelerations in any one unit (the spectra carry it), damping as a
fraction of critical.
"""

from __future__ import annotations

import math

import numpy as np

# eqsig and scipy.signal are imported where a spectrum is computed: together they cost about
# 1 s of every run's start (measured), and only record scenarios ask for spectra.

DEFAULT_DAMPING = 0.05
DEFAULT_BAND_HZ = (1.0, 33.0)
DEFAULT_TOLERANCE_PCT = (-10.0, 30.0)  # TRS/RRS - 1 must lie in here (ICC-ES AC156)
PER_OCTAVE = 12


def octave_frequencies(f_min: float, f_max: float, per_octave: int = PER_OCTAVE) -> np.ndarray:
    """Frequencies 2^(k/per_octave) Hz (k integer, so anchored at 1 Hz) in [f_min, f_max].

    The anchor keeps the same frequencies whatever the band, so two runs' spectra compare
    point by point. Raises ValueError unless 0 < f_min < f_max.
    """
    if not (0.0 < f_min < f_max and math.isfinite(f_max)):
        raise ValueError(f"response spectrum band [{f_min}, {f_max}] Hz: expected "
                         "0 < min < max")
    k0 = math.ceil(per_octave * math.log2(f_min) - 1e-9)
    k1 = math.floor(per_octave * math.log2(f_max) + 1e-9)
    return 2.0 ** (np.arange(k0, k1 + 1) / per_octave)


def oscillator_filter(frequency: float, damping: float, dt: float) -> tuple[np.ndarray,
                                                                             np.ndarray]:
    """(b, a) of the IIR filter from the samples a_k to the oscillator displacement u_k.

    The state recursion ``x_{k+1} = A x_k + B0 a_k + B1 a_{k+1}`` gives, for the first row,
    ``U(z)/A(z) = [(z - A11) (B1u z + B0u) + A01 (B1v z + B0v)] / det(z I - A)``. The sign of
    the forcing is dropped (the spectrum takes |u|).
    """
    from eqsig.sdof import compute_a_and_b

    (a00, a01), (a10, a11) = compute_a_and_b(damping, 2.0 * math.pi * frequency, dt)[0]
    (b0u, b1u), (b0v, b1v) = compute_a_and_b(damping, 2.0 * math.pi * frequency, dt)[1]
    b = np.array([b1u, b0u - a11 * b1u + a01 * b1v, -a11 * b0u + a01 * b0v])
    a = np.array([1.0, -(a00 + a11), a00 * a11 - a01 * a10])
    return b, a


def pseudo_acceleration_spectrum(acc: np.ndarray, dt: float, frequencies: np.ndarray,
                                 damping: float = DEFAULT_DAMPING) -> np.ndarray:
    """PSA (unit of ``acc``) at each of ``frequencies`` (Hz) for samples ``acc`` every ``dt`` s.

    The oscillator starts at rest with the acceleration zero before the first sample (a
    record that starts from rest, as a faded drive signal does). Raises ValueError for a
    damping outside (0, 1) or a frequency not below the Nyquist frequency.
    """
    if not 0.0 < damping < 1.0:
        raise ValueError(f"response spectrum damping {damping!r}: expected a value in (0, 1)")
    acc = np.asarray(acc, dtype=float)
    frequencies = np.asarray(frequencies, dtype=float)
    if frequencies.size and not (frequencies.min() > 0 and frequencies.max() < 0.5 / dt):
        raise ValueError(f"response spectrum frequencies must lie in (0, {0.5 / dt:g}) Hz "
                         "(below the Nyquist frequency of the samples)")
    from scipy.signal import lfilter

    out = np.empty(frequencies.size)
    for j, f in enumerate(frequencies):
        b, a = oscillator_filter(float(f), damping, dt)
        out[j] = (2.0 * math.pi * f) ** 2 * np.max(np.abs(lfilter(b, a, acc)))
    return out


def band_check(rrs: np.ndarray, trs: np.ndarray,
               tolerance_pct: tuple[float, float] = DEFAULT_TOLERANCE_PCT) -> dict:
    """Deviation ``100 (TRS/RRS - 1)`` per frequency and whether it stays in the band.

    Returns ``deviation_pct`` (list), ``min_pct``, ``max_pct``, ``worst_pct`` (the signed
    deviation farthest outside, or nearest to leaving, the band, measured in band widths
    from its centre), ``worst_index`` and ``passed`` (every point inside, ends included).
    """
    rrs, trs = np.asarray(rrs, dtype=float), np.asarray(trs, dtype=float)
    low, high = tolerance_pct
    deviation = 100.0 * (trs / rrs - 1.0)
    # distance beyond the nearer edge, as a fraction of that side's half width (> 0: out)
    excess = np.where(deviation < 0.0, deviation / low if low < 0 else np.inf,
                      deviation / high if high > 0 else np.inf)
    worst = int(np.argmax(excess))
    return {"deviation_pct": deviation.tolist(), "min_pct": float(deviation.min()),
            "max_pct": float(deviation.max()), "worst_pct": float(deviation[worst]),
            "worst_index": worst,
            "passed": bool(np.all((deviation >= low) & (deviation <= high)))}


def response_spectra(reference_acc: np.ndarray, acc: np.ndarray, dt: float,
                     frequencies: np.ndarray, damping: float = DEFAULT_DAMPING,
                     tolerance_pct: tuple[float, float] = DEFAULT_TOLERANCE_PCT) -> dict:
    """RRS, TRS and their band check for one axis (JSON-able).

    ``reference_acc`` and ``acc`` are the required and achieved accelerations sampled every
    ``dt`` (s); keys: ``frequencies_hz``, ``rrs``, ``trs`` (unit of the inputs),
    ``deviation_pct``, ``min_pct``, ``max_pct``, ``worst_pct``, ``worst_frequency_hz``,
    ``passed``.
    """
    rrs = pseudo_acceleration_spectrum(reference_acc, dt, frequencies, damping)
    trs = pseudo_acceleration_spectrum(acc, dt, frequencies, damping)
    check = band_check(rrs, trs, tolerance_pct)
    worst = check.pop("worst_index")
    return {"frequencies_hz": np.asarray(frequencies, float).tolist(), "rrs": rrs.tolist(),
            "trs": trs.tolist(), **check,
            "worst_frequency_hz": float(np.asarray(frequencies)[worst])}
