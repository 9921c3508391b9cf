"""Figures of a drive iteration: convergence per axis, TRS of the first and last pass."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def _save(fig: Figure, path: Path) -> Path:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=110)
    return path


def convergence_plot(path: Path, passes: list[dict]) -> Path:
    """RMS acceleration error (% of the target's) and worst TRS deviation (%) per pass."""
    fig = Figure(figsize=(9, 4), layout="constrained")
    error_ax, trs_ax = fig.subplots(1, 2)
    iterations = [p["iteration"] for p in passes]
    for axis in passes[0]["axes"]:
        error_ax.plot(iterations, [p["axes"][axis]["rms_acc_error_pct"] for p in passes], "o-",
                      label=axis)
        trs_ax.plot(iterations, [p["axes"][axis]["trs_worst_pct"] for p in passes], "o-",
                    label=axis)
    error_ax.set(xlabel="iteration", ylabel="RMS acceleration error, % of target RMS",
                 yscale="log", title="Tracking")
    trs_ax.set(xlabel="iteration", ylabel="worst TRS/RRS - 1, %", title="Response spectrum")
    for ax in (error_ax, trs_ax):
        ax.grid(True, alpha=0.3)
        ax.legend()
        ax.set_xticks(iterations)
    return _save(fig, path)


def trs_plot(path: Path, passes: list[dict], tolerance_pct, damping: float) -> Path:
    """TRS of the first and the last pass against the RRS band, one panel per axis."""
    axes = list(passes[0]["axes"])
    fig = Figure(figsize=(4 * len(axes), 4), layout="constrained")
    panels = np.atleast_1d(fig.subplots(1, len(axes)))
    low, high = tolerance_pct
    for ax, axis in zip(panels, axes, strict=True):
        first = passes[0]["axes"][axis]["spectra"]
        f, rrs = np.asarray(first["frequencies_hz"]), np.asarray(first["rrs"])
        ax.fill_between(f, rrs * (1 + low / 100), rrs * (1 + high / 100), color="0.85",
                        label=f"RRS {low:+g} / {high:+g} %")
        ax.plot(f, rrs, "k-", lw=1, label="RRS")
        ax.plot(f, first["trs"], label=f"TRS, iteration {passes[0]['iteration']}")
        if len(passes) > 1:
            ax.plot(f, passes[-1]["axes"][axis]["spectra"]["trs"],
                    label=f"TRS, iteration {passes[-1]['iteration']}")
        ax.set(xscale="log", yscale="log", xlabel="frequency, Hz",
               ylabel=f"pseudo-acceleration ({100 * damping:g} %), m/s2", title=axis)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    return _save(fig, path)
