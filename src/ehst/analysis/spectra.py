"""Welch estimates of auto and cross spectral densities with numpy's FFT alone.

The same estimator as ``scipy.signal.welch`` / ``csd`` with their defaults (periodic Hann
window, 50 % overlap, each segment's mean removed, density scaling, one-sided, mean over
segments), agreeing with them to rounding (``tests/analysis/test_analysis_spectra.py``: 1e-12
relative). It exists because importing ``scipy.signal`` costs about 0.6 s of a run (measured
in docs/performance.md) for two functions; it also transforms each signal once for its auto
and cross spectra, one segment at a time (the memory is two segments, not the whole record).
"""

from __future__ import annotations

import numpy as np


def hann_periodic(n: int) -> np.ndarray:
    """Periodic Hann window ``0.5 - 0.5 cos(2 pi k / n)``, k = 0..n-1 (scipy's 'hann')."""
    return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)


def welch_spectra(x: np.ndarray, y: np.ndarray | None, fs: float, nperseg: int):
    """Welch estimates ``(f, P_xx, P_yy, P_xy)`` of two equally long signals.

    Parameters
    ----------
    x, y : ndarray
        (samples,) signals; ``y`` None gives ``P_yy = P_xy = None``.
    fs : float
        Sample rate (Hz).
    nperseg : int
        Segment length (samples, at most ``len(x)``); hop ``nperseg - nperseg // 2``.

    Returns
    -------
    f : ndarray
        Frequencies (Hz), ``nperseg // 2 + 1`` bins.
    P_xx, P_yy : ndarray
        Power spectral densities (unit^2/Hz).
    P_xy : ndarray
        Cross spectral density ``conj(X) Y`` (complex), as ``scipy.signal.csd(x, y)``.
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    if not 1 <= nperseg <= n:
        raise ValueError(f"nperseg = {nperseg}: expected 1..{n} (the signal's length)")
    window = hann_periodic(nperseg)
    hop = nperseg - nperseg // 2
    segments = (n - nperseg // 2) // hop
    bins = nperseg // 2 + 1
    pxx = np.zeros(bins)
    pyy = np.zeros(bins) if y is not None else None
    pxy = np.zeros(bins, dtype=complex) if y is not None else None
    for s in range(segments):
        part = slice(s * hop, s * hop + nperseg)
        fx = _transform(x[part], window)
        pxx += fx.real ** 2 + fx.imag ** 2
        if y is not None:
            fy = _transform(np.asarray(y[part], dtype=float), window)
            pyy += fy.real ** 2 + fy.imag ** 2
            pxy += np.conj(fx) * fy
    scale = 1.0 / (fs * float(np.sum(window ** 2)) * segments)
    for p in (pxx, pyy, pxy):
        if p is not None:
            p *= scale
            p[1:-1 if nperseg % 2 == 0 else None] *= 2.0  # one-sided: fold negative bins
    return np.fft.rfftfreq(nperseg, 1.0 / fs), pxx, pyy, pxy


def _transform(segment: np.ndarray, window: np.ndarray) -> np.ndarray:
    return np.fft.rfft((segment - segment.mean()) * window)
