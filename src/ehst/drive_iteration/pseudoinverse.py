"""The textbook law: a single-shot FRF pseudoinverse drive, drive = H^+ target.

The transient control law of open-source MIMO vibration controllers (Sandia's Rattlesnake,
``rattlesnake-vibration-controller``): at every frequency line, the Moore-Penrose
pseudoinverse of the FRF matrix H (outputs x drives), with the singular values below
``cutoff`` times the largest dropped, applied to the target's spectrum, and the drive back in
time. No coherence weighting, no regularisation beyond the cutoff, no iteration: the
yardstick ehst's drive iteration is measured against (benchmarks/pseudoinverse_vs_iteration.py).
"""

from __future__ import annotations

import numpy as np

from .correction import DEFAULT_BAND_HZ, correction

#: singular values below this fraction of the largest are dropped (numpy's rcond)
DEFAULT_CUTOFF = 0.1


def pseudoinverse(response: np.ndarray, cutoff: float = DEFAULT_CUTOFF) -> np.ndarray:
    """H^+ (frequencies, drives, outputs) of H (frequencies, outputs, drives), complex: per
    line the pseudoinverse with the singular values below ``cutoff`` times the largest set
    to zero (an all-zero H gives zero)."""
    return np.linalg.pinv(np.asarray(response, complex), rcond=cutoff)


def diagonal_pseudoinverse(response: np.ndarray, cutoff: float = DEFAULT_CUTOFF) -> np.ndarray:
    """(frequencies, axes): the diagonal of H^+ for the per-axis FRF ``response``
    (frequencies, axes), H the diagonal matrix of it at each line (ehst's estimate: each
    axis's drive to its own response). Its singular values are the |H_i|, so an axis whose
    |H| is below ``cutoff`` times the line's largest gets no drive there."""
    response = np.asarray(response, complex)
    matrices = np.einsum("fi,ij->fij", response, np.eye(response.shape[1]))
    return np.diagonal(pseudoinverse(matrices, cutoff), axis1=1, axis2=2)


def pseudoinverse_drive(target: np.ndarray, dt: float, frequencies: np.ndarray,
                        response: np.ndarray, cutoff: float = DEFAULT_CUTOFF,
                        band_hz=DEFAULT_BAND_HZ) -> np.ndarray:
    """(samples, axes) drive H^+ target, m/s^2, for the target (samples, axes) sampled every
    ``dt`` (s) and the per-axis FRF ``response`` (len(frequencies), axes) at ``frequencies``
    (Hz); zero outside ``band_hz`` (the passes' filtering: zero-padded, H^+ interpolated)."""
    inverse = diagonal_pseudoinverse(response, cutoff)
    return correction(target, dt, frequencies, inverse, 1.0, band_hz)
