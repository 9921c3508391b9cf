"""PNG figures like the paper's Figs. 5-16: tracking and error per axis, acceleration PSD.

Matplotlib's Agg canvas is used directly (no pyplot, no display needed). Per excited axis:
``pose_<AXIS>.png`` (reference and response, 0-2 s, with a 0.3-0.4 s zoom inset),
``pose_error_<AXIS>.png``, ``acc_<AXIS>.png``, ``acc_error_<AXIS>.png`` and
``acc_psd_<AXIS>.png`` (Welch PSD of reference and achieved acceleration, band shaded).
Several runs (``ehst compare``) are overlaid in one figure per quantity and axis.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from functools import partial
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..errors import EhstError
from ..physics.kinematics import AXES
from .metrics import segment_length
from .spectra import welch_spectra

WINDOW = (0.0, 2.0)  # s, as Figs. 5-16
ZOOM = (0.3, 0.4)  # s, the paper's insets
_TRANSLATION = {"pose": ("mm", 1e3), "acc": ("m/s$^2$", 1.0)}
_ROTATION = {"pose": ("mrad", 1e3), "acc": ("rad/s$^2$", 1.0)}


def save_run_plots(out_dir: Path, runs: Mapping[str, object], spec, jobs: int = 1,
                   alignments: Mapping[str, dict | None] | None = None) -> list[Path]:
    """Write the figures of one or more runs (label -> RunResult) into ``out_dir``, in
    ``jobs`` processes (forked, where the platform can) when more than 1. ``alignments``:
    label -> the alignment of :func:`ehst.analysis.metrics.run_metrics` (or None): the error
    figures show ``ref[k] - response[k + rows]``, as metrics.json scores them.

    The reference is taken from the first run; axes without reference motion are skipped.
    Returns the paths written.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    first = next(iter(runs.values()))
    ref_pose = first.vector(str(spec.reference_pose))
    ref_acc = first.vector(str(spec.reference_acc))
    rms = np.sqrt(np.mean(ref_pose ** 2, axis=0))
    active = [i for i in range(6) if rms[i] > 1e-9 * max(float(rms.max()), 1e-300)]
    figures = []  # (path, draw it): drawn after, so that several processes can share them
    for i in active:
        axis = AXES[i]
        units = _TRANSLATION if i < 3 else _ROTATION
        for quantity, ref, ref_ref in (("pose", ref_pose, spec.pose), ("acc", ref_acc, spec.acc)):
            unit, scale = units[quantity]
            responses = {label: r.vector(str(ref_ref))[:, i] for label, r in runs.items()}
            times = {label: r.time for label, r in runs.items()}
            name = "Pose" if quantity == "pose" else "Acceleration"
            figures.append(partial(
                _time_plot, out_dir / f"{quantity}_{axis}.png", f"{name} tracking, {axis}",
                f"{name} ({unit})", first.time, scale * ref[:, i],
                {k: (times[k], scale * v) for k, v in responses.items()}))
            errors = {k: _error_curve(times[k], _aligned(first.time, ref[:, i], times[k]), v,
                                      _rows(alignments, k, quantity), scale)
                      for k, v in responses.items()}
            figures.append(partial(
                _time_plot, out_dir / f"{quantity}_error_{axis}.png", f"{name} error, {axis}",
                f"Error ({unit})", None, None, errors))
        figures.append(partial(
            _psd_plot, out_dir / f"acc_psd_{axis}.png", axis, first.time, ref_acc[:, i],
            {k: (r.time, r.vector(str(spec.acc))[:, i]) for k, r in runs.items()},
            spec.band_hz, units["acc"][0]))
    draw_all(figures, jobs)
    return [figure.args[0] for figure in figures]


def draw_all(figures: list, jobs: int = 1) -> None:
    """Call every ``figures[k]()`` (each writes one file): the k-th of every ``jobs`` in
    forked child process k (the figures share the parent's data, nothing is sent), the rest
    here. Serial where the platform cannot fork. Raises PlotError if a child failed."""
    jobs = max(1, min(jobs, len(figures)))
    if jobs == 1 or not hasattr(os, "fork"):
        for draw in figures:
            draw()
        return
    children = []
    for part in range(1, jobs):
        pid = os.fork()
        if pid == 0:  # the child draws its share and leaves without the parent's clean-up
            code = 1
            try:
                for draw in figures[part::jobs]:
                    draw()
                code = 0
            finally:
                os._exit(code)
        children.append(pid)
    try:
        for draw in figures[0::jobs]:
            draw()
    finally:
        failed = [pid for pid in children if os.waitpid(pid, 0)[1] != 0]
    if failed:
        raise PlotError(f"{len(failed)} of {jobs - 1} figure processes failed: some figures "
                        f"in {Path(figures[0].args[0]).parent} are missing")


class PlotError(RuntimeError, EhstError):
    """A figure could not be written."""


def _rows(alignments, label: str, quantity: str) -> int:
    """Rows the response of run ``label`` lags its reference in ``quantity`` (0: none)."""
    alignment = (alignments or {}).get(label) or {}
    return int(alignment.get(f"{quantity}_rows", 0))


def _error_curve(time, ref, response, rows: int, scale: float):
    """(time, scale * (ref[k] - response[k + rows])) over the rows both have."""
    n = len(response) - rows
    return time[:n], scale * (ref[:n] - response[rows:])


def _aligned(time, values, other_time):
    if len(time) == len(other_time):
        return values
    return np.interp(other_time, time, values)


def _time_plot(path, title, ylabel, ref_time, ref, curves) -> Path:
    fig = Figure(figsize=(8, 4.5), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    end = min(WINDOW[1], max(float(t[-1]) for t, _ in curves.values()))
    inset = None
    if end > ZOOM[1]:
        inset = ax.inset_axes([0.62, 0.58, 0.35, 0.38])
    for target in (ax, inset):
        if target is None:
            continue
        if ref is not None:
            target.plot(*_shown(ref_time, ref, end), color="black", lw=1.2, label="Reference")
        for label, (time, values) in curves.items():
            target.plot(*_shown(time, values, end), lw=0.9, label=label)
    ax.set_xlim(WINDOW[0], end)
    _limit_y(ax, [ref] if ref is not None else [], ref_time, curves, (WINDOW[0], end))
    if inset is not None:
        inset.set_xlim(*ZOOM)
        _limit_y(inset, [ref] if ref is not None else [], ref_time, curves, ZOOM)
        inset.tick_params(labelsize=7)
        inset.locator_params(axis="y", nbins=4)
        ax.indicate_inset_zoom(inset, edgecolor="gray")
    ax.set_xlabel("Time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    _fixed_margins(fig)
    fig.savefig(path)
    return path


def _fixed_margins(fig) -> None:
    """The margins of every figure: room for the labels of an 8 x 4.5 in figure, without
    tight_layout's measuring draw (which cost as much as drawing the figure itself)."""
    fig.subplots_adjust(left=0.135, right=0.97, bottom=0.11, top=0.925)


def _shown(time, values, end):
    """The samples up to the first one after ``end`` (s): the figure shows [0, end], and
    the line to that sample is cut at the edge as before (a 10-s run: 5x fewer points)."""
    stop = int(np.searchsorted(time, end, side="right")) + 1
    return time[:stop], values[:stop]


def _limit_y(ax, refs, ref_time, curves, window):
    chunks = []
    for time, values in curves.values():
        mask = (time >= window[0]) & (time <= window[1])
        chunks.append(values[mask])
    for ref in refs:
        mask = (ref_time >= window[0]) & (ref_time <= window[1])
        chunks.append(ref[mask])
    data = np.concatenate([c for c in chunks if c.size]) if chunks else np.zeros(1)
    low, high = float(np.min(data)), float(np.max(data))
    pad = 0.05 * (high - low) or max(abs(high), 1e-12) * 0.05
    ax.set_ylim(low - pad, high + pad)


def _psd_plot(path, axis, ref_time, ref, curves, band, unit) -> Path:
    fig = Figure(figsize=(8, 4.5), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    fs = 1.0 / float(np.median(np.diff(ref_time)))
    nperseg = segment_length(len(ref))
    f, p, _, _ = welch_spectra(ref, None, fs, nperseg)
    low, high = max(f[1], band[0] / 2), min(f[-1], band[1] * 10)
    ax.loglog(f[1:], p[1:], color="black", lw=1.2, label="Reference")
    shown = [p[(f >= low) & (f <= high)]]
    for label, (time, values) in curves.items():
        fr, pr, _, _ = welch_spectra(values, None, 1.0 / float(np.median(np.diff(time))),
                                     segment_length(len(values)))
        ax.loglog(fr[1:], pr[1:], lw=0.9, label=label)
        shown.append(pr[(fr >= low) & (fr <= high)])
    ax.axvspan(band[0], band[1], color="tab:green", alpha=0.08, label="Reference band")
    ax.set_xlim(low, high)
    positive = np.concatenate(shown)
    positive = positive[positive > 0]
    if positive.size:
        ax.set_ylim(positive.min() / 3, positive.max() * 3)
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel(f"PSD (({unit})$^2$/Hz)")
    ax.set_title(f"Acceleration PSD, {axis}: reference vs achieved")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    _fixed_margins(fig)
    fig.savefig(path)
    return path


def save_spectrum_plots(out_dir: Path, spectra: Mapping[str, Mapping], band_pct,
                        damping: float) -> list[Path]:
    """``response_spectrum_<AXIS>.png`` per translational axis: TRS of each run against the
    RRS and its tolerance band (log-log).

    ``spectra``: run label -> the ``response_spectrum`` entry of its metrics (axis ->
    :func:`~ehst.analysis.response_spectrum.response_spectra` dict or None); the RRS is the
    first run's.
    ``band_pct`` (low, high) in %. Returns the paths written.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for axis, fig in spectrum_figures(spectra, band_pct, damping).items():
        path = out_dir / f"response_spectrum_{axis}.png"
        fig.savefig(path)
        paths.append(path)
    return paths


def spectrum_figures(spectra: Mapping[str, Mapping], band_pct, damping: float) -> dict:
    """Axis -> the Figure of :func:`save_spectrum_plots` (same arguments), not yet saved."""
    figures = {}
    for axis in AXES[:3]:
        curves = {label: s[axis] for label, s in spectra.items() if s and s.get(axis)}
        if curves:
            figures[axis] = _spectrum_figure(axis, curves, band_pct, damping)
    return figures


def _spectrum_figure(axis: str, curves: Mapping[str, Mapping], band_pct, damping: float):
    first = next(iter(curves.values()))
    f, rrs = np.asarray(first["frequencies_hz"]), np.asarray(first["rrs"])
    fig = Figure(figsize=(8, 4.5), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    low, high = (1.0 + band_pct[0] / 100.0), (1.0 + band_pct[1] / 100.0)
    ax.fill_between(f, low * rrs, high * rrs, color="tab:green", alpha=0.15,
                    label=f"RRS {band_pct[0]:+g} % / {band_pct[1]:+g} %")
    ax.loglog(f, rrs, color="black", lw=1.4, label="RRS (reference)")
    for label, s in curves.items():
        verdict = "pass" if s["passed"] else "FAIL"
        ax.loglog(f, s["trs"], lw=1.0, label=f"TRS {label}: worst {s['worst_pct']:+.1f} % "
                                              f"({verdict})")
    ax.set_xlim(f[0], f[-1])
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel("Pseudo-acceleration (m/s$^2$)")
    ax.set_title(f"Response spectrum, {axis}, {100 * damping:g} % damping")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    _fixed_margins(fig)
    return fig
