"""Figures of an identification: the recorded signals against the identified and the
initial model over the first windows (matplotlib's Agg canvas, PNG)."""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..physics.kinematics import ACTUATORS
from ..physics.parameters import PlantParameters
from .data import RecordedTest
from .output_error import window_data, window_residuals

#: windows shown, and the actuators (indices): a horizontal and a vertical one
SHOWN_WINDOWS = 3
SHOWN_ACTUATORS = (0, 4)
UNITS = {"x_act": ("mm", 1e3), "p_load": ("MPa", 1e-6), "a_act": ("m/s²", 1.0)}


def fit_figure(path: Path, test: RecordedTest, identified: PlantParameters,
               initial: PlantParameters) -> Path:
    """Write ``path``: per fitted signal and shown actuator, recorded vs the two models."""
    windows = window_data(test, identified)
    first = slice(0, SHOWN_WINDOWS)
    shown = windows.starts[first]
    windows = type(windows)(shown, windows.length, windows.pose[first],
                            windows.pose_rate[first],
                            None if windows.pressure is None else windows.pressure[first],
                            windows.scales)
    models = {"identified": window_residuals(identified, test, windows),
              "initial": window_residuals(initial, test, windows)}
    names = list(windows.scales)
    fig = Figure(figsize=(10, 2.6 * len(names)))
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(names), len(SHOWN_ACTUATORS), squeeze=False)
    for j, name in enumerate(names):
        unit, factor = UNITS[name]
        for col, k in enumerate(SHOWN_ACTUATORS):
            ax = axes[j, col]
            for w, start in enumerate(shown):
                span = slice(start, start + windows.length)
                t, rec = test.time[span], test.signals[name][span, k]
                ax.plot(t, rec * factor, color="0.75", lw=3.0,
                        label="recorded" if w == 0 else None)
                for label, style in (("identified", "C0"), ("initial", "C3--")):
                    sim = rec + models[label][w, :, j, k] * windows.scales[name]
                    ax.plot(t, sim * factor, style, lw=0.9, label=label if w == 0 else None)
            ax.set_title(f"{name} {ACTUATORS[k]}", fontsize=9)
            ax.set_ylabel(unit)
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.suptitle("Recorded test against the identified and the initial model "
                 "(each window starts from the recorded state)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return Path(path)
