"""The pre-test's FRF and coherence: the estimate the passes start from, as data and a figure.

The pre-test run's (played, achieved) accelerations go into a
:class:`~ehst.drive_iteration.frf.FrfEstimate` (the passes' own Welch spectra, 4-s segments):
the passes then add theirs to it, so the pre-test seeds the estimate and the passes sharpen
it. Their drives are at the test's level, louder than the pre-test's, so as spectra summed
they outweigh it where the two differ (the dead band and friction make the table's response
level-dependent): the passes' own estimate takes over as they come.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .correction import correction
from .frf import FrfEstimate


def pretest_estimate(played: np.ndarray, achieved: np.ndarray, dt: float) -> FrfEstimate:
    """An FrfEstimate holding one run: ``played``, ``achieved`` (samples, axes), m/s^2."""
    frf = FrfEstimate(dt, np.asarray(played).shape[1])
    frf.add(played, achieved)
    return frf


def predicted_response(target: np.ndarray, frf: FrfEstimate, band_hz,
                       min_coherence: float) -> np.ndarray:
    """(samples, axes): what the table would play for the drive ``target`` per the estimate
    H, inside ``band_hz`` (0 outside), m/s^2 (the passes' zero-padded filtering). Where the
    coherence is below ``min_coherence`` H is not known (a line the drive left silent has a
    meaningless S_da / S_dd): there the prediction is the target itself (no error)."""
    known = np.where(frf.coherence() >= min_coherence, frf.response(), 1.0)
    return correction(target, frf.dt, frf.frequencies, known, 1.0, band_hz)


def frf_table(frf: FrfEstimate, axes) -> tuple[list[str], np.ndarray]:
    """(column names, rows): frequency (Hz), then per axis |H| (-), phase (deg), coherence."""
    names, columns = ["frequency_hz"], [frf.frequencies]
    response, coherence = frf.response(), frf.coherence()
    for i, axis in enumerate(axes):
        names += [f"{axis}_gain", f"{axis}_phase_deg", f"{axis}_coherence"]
        columns += [np.abs(response[:, i]), np.degrees(np.angle(response[:, i])),
                    coherence[:, i]]
    return names, np.column_stack(columns)


def write_frf_csv(path: Path, frf: FrfEstimate, axes) -> None:
    """:func:`frf_table` as a CSV file with a header line."""
    names, rows = frf_table(frf, axes)
    np.savetxt(path, rows, fmt="%.10g", delimiter=",", header=",".join(names), comments="")


def plot_frf(path: Path, frf: FrfEstimate, axes, band_hz=(0.2, 50.0)) -> None:
    """Gain and coherence of each axis over ``band_hz`` (log frequency) into a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    inside = (frf.frequencies >= band_hz[0]) & (frf.frequencies <= band_hz[1])
    f = frf.frequencies[inside]
    fig, (gain, coherence) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    for i, axis in enumerate(axes):
        gain.semilogx(f, np.abs(frf.response()[inside, i]), label=axis)
        coherence.semilogx(f, frf.coherence()[inside, i], label=axis)
    gain.set_ylabel("|H|, achieved / drive (-)")
    coherence.set_ylabel("coherence (-)")
    coherence.set_xlabel("frequency (Hz)")
    coherence.set_ylim(0.0, 1.05)
    gain.legend()
    gain.set_title("Pre-test: the table's response to the pink-noise drive")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
