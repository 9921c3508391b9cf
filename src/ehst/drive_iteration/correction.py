"""The drive correction of one pass: D_{k+1} = D_k + G Hinv (T - A_k), regularised.

The inverse is Tikhonov-regularised and weighted by the coherence,

    Hinv = coherence * conj(H) / (|H|^2 + floor^2)   where coherence >= min_coherence,

and zero elsewhere, so that where |H| is well above ``floor`` it is 1/H, where the table
barely responds (a specimen's notch, the roll-off above the band) it stays below
1 / (2 floor), and where the achieved motion does not follow the drive (low coherence: its
content there does not come from the drive, and a drive cannot cancel it) there is no
correction. Outside the correction band it is zero too: the drive keeps its content there.
"""

from __future__ import annotations

import numpy as np

#: the smallest |H| (achieved over drive, -) inverted at full gain: Hinv <= 1 / (2 floor) = 5
DEFAULT_FLOOR = 0.1
#: Hz, the band corrected: above the shaping high-pass, up to the loop's useful bandwidth
DEFAULT_BAND_HZ = (0.2, 50.0)
#: below this coherence the achieved motion is mostly not the drive's response: no correction
#: (the default of ``min_coherence``)
MIN_COHERENCE = 0.5


def regularised_inverse(response: np.ndarray, coherence: np.ndarray,
                        floor: float = DEFAULT_FLOOR,
                        min_coherence: float = MIN_COHERENCE) -> np.ndarray:
    """coherence * conj(H) / (|H|^2 + floor^2) where coherence >= ``min_coherence``, else 0,
    element-wise (H, coherence: same shape)."""
    inverse = coherence * np.conj(response) / (np.abs(response) ** 2 + floor * floor)
    return np.where(coherence >= min_coherence, inverse, 0.0)


def correction(error: np.ndarray, dt: float, frequencies: np.ndarray, inverse: np.ndarray,
               gain: float, band_hz=DEFAULT_BAND_HZ) -> np.ndarray:
    """G Hinv (T - A) in time, (samples, axes), from the error T - A (samples, axes) in m/s^2
    sampled every ``dt`` (s), Hinv (len(frequencies), axes) given at ``frequencies`` (Hz).

    The error is zero-padded to twice its length (Hinv is not causal: no wrap-around), Hinv is
    interpolated linearly (real and imaginary parts) onto the padded FFT's bins, and set to
    zero outside ``band_hz``.
    """
    error = np.asarray(error, float)
    n = error.shape[0]
    size = 1 << int(np.ceil(np.log2(2 * n)))
    bins = np.fft.rfftfreq(size, dt)
    inside = (bins >= band_hz[0]) & (bins <= band_hz[1])
    out = np.empty_like(error)
    for axis in range(error.shape[1]):
        spectrum = np.fft.rfft(error[:, axis], size)
        inverse_at = (np.interp(bins, frequencies, inverse[:, axis].real)
                      + 1j * np.interp(bins, frequencies, inverse[:, axis].imag))
        out[:, axis] = np.fft.irfft(gain * np.where(inside, inverse_at, 0.0) * spectrum,
                                    size)[:n]
    return out
