"""Tables of tracking metrics side by side, as the paper's Tables 2-5: as data
(:class:`Table`, for the HTML lab report) and as markdown (``ehst compare``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

from ..physics.kinematics import AXES

#: (title, metrics key, reference key or None, translation unit, rotation unit, scale)
TABLES = (
    ("Table 2. Pose", "pose", "reference_pose", "mm", "mrad", 1e3),
    ("Table 3. Pose error", "pose_error", None, "mm", "mrad", 1e3),
    ("Table 4. Acceleration", "acc", "reference_acc", "m/s^2", "rad/s^2", 1.0),
    ("Table 5. Acceleration error", "acc_error", None, "m/s^2", "rad/s^2", 1.0),
)


def _axes(comparison: Mapping[str, dict]) -> list[str]:
    first = next(iter(comparison.values()))
    active = first.get("settings", {}).get("active_axes")
    return list(active) if active else ["X", "Y", "Z"]


def _number(value: float) -> str:
    return f"{value:.4g}" if abs(value) < 1e4 else f"{value:.4e}"


class Table(NamedTuple):
    """One table as text cells: its title, header, rows (the first cell labels the row) and
    whether each column is numeric (right-aligned) or a verdict (centred)."""

    title: str
    header: list[str]
    rows: list[list[str]]
    align: list[str]  # per column: "left", "right" or "center"

    def markdown(self) -> str:
        """The table as a titled markdown table."""
        rule = "|" + "|".join({"left": "---", "right": "---:", "center": ":---:"}[a]
                              for a in self.align) + "|"
        lines = [self.title, "", "| " + " | ".join(self.header) + " |", rule]
        lines += ["| " + " | ".join(row) + " |" for row in self.rows]
        return "\n".join(lines)


def markdown_tables(comparison: Mapping[str, dict]) -> str:
    """Tables 2-5 (max and RMS per excited axis, one row per run) plus an FRF/PSD table.

    Parameters
    ----------
    comparison : mapping
        Run label -> metrics dict of :func:`ehst.analysis.metrics.tracking_metrics`.
    """
    return "\n\n".join(table.markdown() for table in paper_tables(comparison)) + "\n"


def paper_tables(comparison: Mapping[str, dict]) -> list[Table]:
    """The tables of :func:`markdown_tables` as :class:`Table` objects."""
    axes = _axes(comparison)
    tables = []
    for title, key, ref_key, t_unit, r_unit, scale in TABLES:
        units = [t_unit if AXES.index(a) < 3 else r_unit for a in axes]
        header = ["Control type"] + [f"{a} {s} ({u})" for a, u in zip(axes, units, strict=True)
                                     for s in ("max", "RMS")]
        rows = []
        if ref_key is not None:
            rows.append(_row("Reference", next(iter(comparison.values()))[ref_key], axes, scale))
        rows += [_row(label, metrics[key], axes, scale) for label, metrics in comparison.items()]
        tables.append(Table(f"{title} ({t_unit})", header, rows,
                            ["left"] + ["right"] * 2 * len(axes)))
    tables.append(_frf_table(comparison, axes))
    if any(m.get("response_spectrum") for m in comparison.values()):
        tables.append(spectrum_table(comparison))
    return tables


def spectrum_table(comparison: Mapping[str, dict]) -> Table:
    """Pass/fail and worst deviation (TRS/RRS - 1, %, at which frequency) per axis and run."""
    runs = {label: m["response_spectrum"] for label, m in comparison.items()
            if m.get("response_spectrum")}
    axes = [a for a in AXES[:3] if any(s.get(a) for s in runs.values())]
    settings = next(m for m in comparison.values()
                    if m.get("response_spectrum"))["settings"]["response_spectrum"]
    header = ["Control type"] + [f"{a} {s}" for a in axes
                                 for s in ("TRS/RRS", "worst dev. (%)", "at (Hz)")]
    rows = []
    for label, spectra in runs.items():
        cells = [label]
        for axis in axes:
            s = spectra.get(axis)
            cells += (["-", "-", "-"] if s is None else
                      ["pass" if s["passed"] else "FAIL", f"{s['worst_pct']:+.1f}",
                       f"{s['worst_frequency_hz']:.3g}"])
        rows.append(cells)
    low, high = settings["band_pct"]
    f_min, f_max = settings["frequencies_hz"]
    title = (f"Response spectra ({100 * settings['damping']:g} % damping, {f_min:g}-{f_max:g} Hz"
             f" at 1/12 octave; pass: TRS within {low:+g} % / {high:+g} % of RRS)")
    return Table(title, header, rows, ["left"] + ["center", "right", "right"] * len(axes))


def _row(label: str, stats: dict, axes: list[str], scale: float) -> list[str]:
    cells = [label]
    for axis in axes:
        cells += [_number(scale * stats[axis]["max"]), _number(scale * stats[axis]["rms"])]
    return cells


def _frf_table(comparison: Mapping[str, dict], axes: list[str]) -> Table:
    header = ["Control type"] + [f"{a} {s}" for a in axes for s in (
        "amplitude ratio", "delay (ms)", "acc PSD dev. (dB)")]
    rows = []
    for label, metrics in comparison.items():
        cells = [label]
        for axis in axes:
            frf, psd = metrics["frf"].get(axis), metrics["acc_psd_deviation_db"].get(axis)
            cells += ["-" if frf is None else _number(frf["amplitude_ratio"]["mean"]),
                      "-" if frf is None else _number(1e3 * frf["delay_s"]),
                      "-" if psd is None else _number(psd["mean"])]
        rows.append(cells)
    title = "Frequency response over the reference band (mean |H|, phase delay, mean PSD ratio)"
    return Table(title, header, rows, ["left"] + ["right"] * 3 * len(axes))
