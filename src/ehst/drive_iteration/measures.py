"""What a lab reports of a seismic-test pass, per axis, against the target acceleration."""

from __future__ import annotations

import numpy as np

from ..analysis.response_spectrum import octave_frequencies, response_spectra


def axis_measures(target: np.ndarray, achieved: np.ndarray, dt: float, damping: float,
                  band_hz: tuple[float, float], tolerance_pct: tuple[float, float]) -> dict:
    """The iteration.json measures of one axis, and the spectra behind them.

    ``target`` and ``achieved`` are the axis's accelerations (m/s^2) sampled every ``dt``
    (s). Returns ``rms_acc_error_pct`` (RMS of achieved - target in % of the target's RMS),
    ``trs_worst_pct`` (the signed TRS/RRS - 1 deviation farthest outside, or nearest to
    leaving, the band), ``trs_outside_pct`` (% of the spectrum's frequencies outside the
    band), ``pga_ratio`` (achieved over target peak |acceleration|), ``passed`` (every
    frequency in the band), and ``spectra`` (frequencies_hz, rrs, trs, for the figures).
    """
    target, achieved = np.asarray(target, float), np.asarray(achieved, float)
    frequencies = octave_frequencies(*band_hz)
    spectra = response_spectra(target, achieved, dt, frequencies, damping, tolerance_pct)
    deviation = np.asarray(spectra["deviation_pct"])
    low, high = tolerance_pct
    outside = (deviation < low) | (deviation > high)
    target_rms = float(np.sqrt(np.mean(target**2)))
    error_rms = float(np.sqrt(np.mean((achieved - target) ** 2)))
    return {
        "rms_acc_error_pct": 100.0 * error_rms / target_rms if target_rms > 0 else float("nan"),
        "trs_worst_pct": float(spectra["worst_pct"]),
        "trs_outside_pct": 100.0 * float(np.mean(outside)),
        "pga_ratio": float(np.max(np.abs(achieved)) / np.max(np.abs(target))),
        "passed": bool(spectra["passed"]),
        "spectra": {key: spectra[key] for key in ("frequencies_hz", "rrs", "trs")},
    }
