"""Tracking metrics of a 6-DOF run: peaks, RMS, FRF over the reference band, PSD deviation.

All values in SI units (m, rad, m/s2, rad/s2, s). Definitions, per axis X Y Z Rx Ry Rz:

* ``max``: the largest absolute value; ``rms``: root mean square; both over the samples from
  ``start_time`` to the end of the run.
* errors are reference minus response (``pose_error = reference_pose - pose``).
* FRF (pose response over pose reference), H1 estimator ``H = P_xy / P_xx`` from Welch
  estimates (:func:`ehst.analysis.spectra.welch_spectra`, the estimator of
  ``scipy.signal.csd``/``welch``: Hann window, 50 % overlap, segments of ``nperseg``
  samples: the largest power of two not above a quarter of the record, at least 64), on the bins
  with ``band_hz[0] <= f <= band_hz[1]``: ``amplitude_ratio`` mean/min/max of ``|H|``;
  ``phase_deg`` mean/min/max of the unwrapped phase (negative: response lags);
  ``delay_s`` the least-squares slope of ``phase = -2 pi f delay`` through the origin.
* ``acc_psd_deviation_db``: ``10 log10(P_acc / P_acc_ref)`` on the same bins, mean and largest
  absolute value.
* An axis whose reference RMS is below ``1e-9`` of the largest axis' (no excitation) gets
  ``None`` for the FRF and PSD entries.
* ``response_spectrum`` (only when the metrics spec asks for it): per translational axis X,
  Y, Z the pseudo-acceleration response spectra of the reference (RRS) and the response
  (TRS) at twelfth-octave frequencies and their band check, see :mod:`.response_spectrum`; ``None``
  for an idle axis.
* alignment (``run_metrics(..., alignment=...)``): where the measured pose or acceleration is
  older than its reference by ``pose_rows``/``acc_rows`` > 0 recorded rows (a jacobi run: each
  direct-feedthrough FMU after the plant adds a step), ``pose_error``/``acc_error`` compare the
  reference at t_k with the measurement of the plant at t_k, the row that many later
  (``ref[k] - res[k + rows]``, the last rows of the reference dropped): the error at the
  plant's own time. ``pose_error_as_received``/``acc_error_as_received`` then keep the
  row-by-row figures and ``settings.alignment`` the alignment used. Without an alignment
  (gauss-seidel) neither key is written.
"""

from __future__ import annotations

import math

import numpy as np

from ..physics.kinematics import AXES
from .response_spectrum import octave_frequencies, response_spectra
from .spectra import welch_spectra

_QUIET = 1e-9  # an axis with less reference RMS than this fraction of the largest is idle


def peak_and_rms(values: np.ndarray) -> dict:
    """``{axis: {"max": max |v|, "rms": sqrt(mean v^2)}}`` of a (samples, 6) array."""
    values = np.asarray(values, dtype=float)
    return {axis: _peak_and_rms(values[:, i]) for i, axis in enumerate(AXES)}


def segment_length(n: int) -> int:
    """Welch segment: the largest power of two <= n / 4 (at least 64, at most n)."""
    return min(n, max(64, 2 ** int(math.floor(math.log2(max(n // 4, 1))))))


def frf_in_band(reference: np.ndarray, response: np.ndarray, fs: float,
                band_hz: tuple[float, float]) -> dict | None:
    """Amplitude ratio, phase and delay of ``response / reference`` over ``band_hz``.

    Parameters
    ----------
    reference, response : ndarray
        One axis each, sampled at ``fs`` (Hz).
    band_hz : (float, float)
        Band (Hz).

    Returns
    -------
    dict or None
        None if no frequency bin of the estimate lies in the band.
    """
    f, pxx, _, pxy = welch_spectra(reference, response, fs, segment_length(len(reference)))
    mask = (f >= band_hz[0]) & (f <= band_hz[1]) & (f > 0) & (pxx > 0)
    if not mask.any():
        return None
    h = pxy[mask] / pxx[mask]
    freq = f[mask]
    phase = np.unwrap(np.angle(h))
    delay = -float(np.sum(freq * phase) / (2 * np.pi * np.sum(freq ** 2)))
    magnitude = np.abs(h)
    degrees = np.degrees(phase)
    return {"amplitude_ratio": _stats(magnitude), "phase_deg": _stats(degrees),
            "delay_s": delay, "bins": int(mask.sum()),
            "f_min_hz": float(freq[0]), "f_max_hz": float(freq[-1])}


def psd_deviation_db(reference: np.ndarray, response: np.ndarray, fs: float,
                     band_hz: tuple[float, float]) -> dict | None:
    """``10 log10(PSD_response / PSD_reference)`` over ``band_hz``: mean and max |.| (dB)."""
    f, pxx, pyy, _ = welch_spectra(reference, response, fs, segment_length(len(reference)))
    mask = (f >= band_hz[0]) & (f <= band_hz[1]) & (f > 0) & (pxx > 0)
    if not mask.any():
        return None
    with np.errstate(divide="ignore"):
        deviation = 10 * np.log10(pyy[mask] / pxx[mask])
    return {"mean": float(np.mean(deviation)), "max_abs": float(np.max(np.abs(deviation)))}


def _stats(values: np.ndarray) -> dict:
    return {"mean": float(np.mean(values)), "min": float(np.min(values)),
            "max": float(np.max(values))}


def tracking_metrics(time: np.ndarray, reference_pose: np.ndarray, pose: np.ndarray,
                     reference_acc: np.ndarray, acc: np.ndarray,
                     band_hz: tuple[float, float] = (0.1, 10.0),
                     start_time: float = 0.0) -> dict:
    """Every metric of the module docstring, as a JSON-able dict.

    Parameters
    ----------
    time : ndarray
        Sample times (s), uniformly spaced.
    reference_pose, pose : ndarray
        (samples, 6) pose reference and synthesised response (m, rad).
    reference_acc, acc : ndarray
        (samples, 6) acceleration reference and response (m/s2, rad/s2).
    band_hz : (float, float)
        Reference band (Hz) for the FRF and PSD figures.
    start_time : float
        First time (s) included in the statistics.
    """
    signals = [np.asarray(v) for v in (reference_pose, pose, reference_acc, acc)]
    return _axis_by_axis(time, lambda which, i: signals[which][:, i], band_hz, start_time)


def run_metrics(result, spec, alignment: dict | None = None) -> dict:
    """:func:`tracking_metrics` of a :class:`~ehst.cosim.result.RunResult` per a
    :class:`~ehst.scenario.model.MetricsSpec`, loading two recorded columns at a time (the
    memory needed does not grow with the number of axes; a 600-s run at 2 kHz needs a few
    columns of 9.6 MB each). ``alignment``: ``{"pose_rows": int, "acc_rows": int, ...}``
    (rows the measurement lags its reference; written into ``settings.alignment`` as given)
    or None (no alignment)."""
    names = [result.columns_of(str(v)) for v in spec.variables()]
    for which, found in enumerate(names):
        if len(found) < len(AXES):
            raise ValueError(f"'{spec.variables()[which]}' has {len(found)} recorded elements, "
                           f"expected {len(AXES)}")
    out = _axis_by_axis(result.time, lambda which, i: result.column(names[which][i]),
                        spec.band_hz, spec.start_time, alignment)
    if spec.response_spectrum:
        out["response_spectrum"] = axis_response_spectra(
            result.time, lambda which, i: result.column(names[which][i]), spec,
            out["settings"]["active_axes"])
        out["settings"]["response_spectrum"] = {
            "damping": spec.response_spectrum_damping,
            "frequencies_hz": list(spec.response_spectrum_frequencies),
            "band_pct": list(spec.response_spectrum_band)}
    return out


def axis_response_spectra(time, load, spec, active_axes) -> dict:
    """``{X|Y|Z: response_spectra(...) or None}`` of the accelerations ``load(2|3, axis)``
    from ``spec.start_time`` on, per the spec's damping, frequencies and band."""
    time = np.asarray(time, dtype=float)
    keep = time >= spec.start_time - 1e-12
    dt = float(np.median(np.diff(time[keep])))
    frequencies = octave_frequencies(*spec.response_spectrum_frequencies)
    frequencies = frequencies[frequencies < 0.5 / dt]  # rows recorded coarser than the step
    out = {}
    for i, axis in enumerate(AXES[:3]):
        out[axis] = (response_spectra(load(2, i)[keep], load(3, i)[keep], dt, frequencies,
                                      spec.response_spectrum_damping,
                                      tuple(spec.response_spectrum_band))
                     if axis in active_axes else None)
    return out


def _axis_by_axis(time, load, band_hz, start_time, alignment=None) -> dict:
    """The metrics from ``load(which, axis)``: one column (samples,) of signal ``which``
    (0 reference pose, 1 pose, 2 reference acc, 3 acc) for ``axis`` 0..5. At most two
    columns (and their difference) are held at a time. ``alignment``: see :func:`run_metrics`."""
    time = np.asarray(time, dtype=float)
    keep = time >= start_time - 1e-12
    samples = int(keep.sum())
    if samples < 2:
        raise ValueError(f"fewer than 2 samples after start_time = {start_time} s")
    fs = 1.0 / float(np.median(np.diff(time[keep])))
    del time
    excitation = np.array([np.sqrt(np.mean(load(0, i)[keep] ** 2)) for i in range(len(AXES))])
    active = excitation > _QUIET * max(float(excitation.max()), np.finfo(float).tiny)
    shifts = _shifts(alignment, samples)
    out = {name: {} for name in ("reference_pose", "pose", "pose_error", "reference_acc",
                                 "acc", "acc_error", "frf", "acc_psd_deviation_db")}
    out.update({f"{name}_error_as_received": {} for name, rows in shifts.items() if rows})
    for i, axis in enumerate(AXES):
        for ref_name, name, error_name, which in (("reference_pose", "pose", "pose_error", 0),
                                                  ("reference_acc", "acc", "acc_error", 2)):
            ref, res = load(which, i)[keep], load(which + 1, i)[keep]
            out[ref_name][axis] = _peak_and_rms(ref)
            out[name][axis] = _peak_and_rms(res)
            out[error_name][axis] = _aligned_error(ref, res, shifts[name])
            if shifts[name]:
                out[f"{error_name}_as_received"][axis] = _peak_and_rms(ref - res)
            if which == 0:
                out["frf"][axis] = frf_in_band(ref, res, fs, band_hz) if active[i] else None
            else:
                out["acc_psd_deviation_db"][axis] = (psd_deviation_db(ref, res, fs, band_hz)
                                                     if active[i] else None)
            del ref, res
    out["settings"] = {"band_hz": list(band_hz), "start_time": float(start_time),
                       "sample_rate_hz": fs, "nperseg": segment_length(samples),
                       "samples": samples,
                       "active_axes": [a for a, on in zip(AXES, active, strict=True) if on]}
    if any(shifts.values()):
        out["settings"]["alignment"] = dict(alignment)
    return out


def _shifts(alignment: dict | None, samples: int) -> dict:
    """``{"pose": rows, "acc": rows}`` the measurement is shifted back by (0: none)."""
    shifts = {name: int((alignment or {}).get(f"{name}_rows", 0)) for name in ("pose", "acc")}
    for name, rows in shifts.items():
        if not 0 <= rows < samples - 1:
            raise ValueError(f"alignment of {rows} rows for '{name}' with {samples} samples")
    return shifts


def _aligned_error(ref: np.ndarray, res: np.ndarray, rows: int) -> dict:
    """Peak and RMS of ``ref[k] - res[k + rows]`` (the reference's last ``rows`` dropped)."""
    if rows == 0:
        return _peak_and_rms(ref - res)
    return _peak_and_rms(ref[:len(ref) - rows] - res[rows:])


def _peak_and_rms(values: np.ndarray) -> dict:
    """``{"max": max |v|, "rms": sqrt(mean v^2)}`` of one column (as :func:`peak_and_rms`)."""
    return {"max": float(np.max(np.abs(values))), "rms": float(np.sqrt(np.mean(values ** 2)))}
