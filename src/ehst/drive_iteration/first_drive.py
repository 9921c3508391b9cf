"""The first pass's drive from the pre-test's FRF: the inverse-corrected target.

As if a pass 0 had played the target T and the table had answered as the estimate says
(A0 = H T), the first drive is one correction step from it at full gain:

    D1 = T + w Hinv (T - H T),

Hinv the passes' regularised, coherence-weighted inverse and w the Reference's fade window.
Where H is well known (coherence above the gate, |H| above the floor) this is T / H, the
table's inverse applied to the target; where the pre-test did not identify the table
(no coherence, outside the correction band) Hinv is 0 and the drive is the raw target.
"""

from __future__ import annotations

import numpy as np

from .correction import correction, regularised_inverse
from .frf import FrfEstimate
from .pretest_frf import predicted_response

#: the first step's gain: the pre-test's FRF is used whole (the passes then use theirs)
FIRST_GAIN = 1.0


def inverse_corrected_target(target: np.ndarray, frf: FrfEstimate, floor: float,
                             min_coherence: float, band_hz,
                             window: np.ndarray | None = None,
                             gain: float = FIRST_GAIN) -> np.ndarray:
    """D1 (samples, axes), m/s^2: ``target`` (samples, axes) corrected by the estimate's
    inverse as above; ``window`` (samples,) multiplies the correction (None: 1)."""
    target = np.asarray(target, float)
    inverse = regularised_inverse(frf.response(), frf.coherence(), floor, min_coherence)
    error = target - predicted_response(target, frf, band_hz, min_coherence)
    step = correction(error, frf.dt, frf.frequencies, inverse, gain, band_hz)
    return target + (step if window is None else window[:, None] * step)
