"""The tables of a study of many runs: a sweep's runs (``sweep.json``) and an iteration's
convergence (``iteration.json``)."""

from __future__ import annotations

import json

from .model import HtmlTable, Provenance

#: (metric, what, unit, scale) per axis in the sweep table
SWEEP_METRICS = (("pose_error", "pose error RMS", "mm", 1e3),
                 ("acc_error", "acc error RMS", "m/s²", 1.0))
#: (key of iteration.json, column title, format) per axis in the convergence table
ITERATION_FIGURES = (("rms_acc_error_pct", "acc RMS error (%)", "{:.3g}"),
                     ("trs_worst_pct", "TRS worst (%)", "{:+.1f}"),
                     ("trs_outside_pct", "TRS outside band (%)", "{:.3g}"),
                     ("pga_ratio", "PGA ratio", "{:.3f}"))


def sweep_table(sweep: dict) -> HtmlTable:
    """One row per run: its parameter values, status, wall time, tracking errors and TRS."""
    runs = sweep.get("runs") or []
    params = list(dict.fromkeys(name for run in runs for name in (run.get("values") or {})))
    axes = _active_axes(runs)
    header = ["run", *params, "status", "wall time (s)"]
    header += [f"{axis} {what} ({unit})" for axis in axes for _, what, unit, _ in SWEEP_METRICS]
    header += [f"{axis} TRS" for axis in axes if _has_spectrum(runs, axis)]
    rows = []
    for run in runs:
        metrics = run.get("metrics") or {}
        cells = [str(run.get("run")), *(_value((run.get("values") or {}).get(p)) for p in params),
                 str(run.get("status")), _fmt(run.get("wall_time_s"), "{:.1f}")]
        for axis in axes:
            cells += [_fmt(((metrics.get(key) or {}).get(axis) or {}).get("rms"), "{:.4g}",
                           scale) for key, _, _, scale in SWEEP_METRICS]
        cells += [_verdict(((metrics.get("response_spectrum") or {}).get(axis) or {})
                           .get("passed")) for axis in axes if _has_spectrum(runs, axis)]
        rows.append(cells)
    align = ["right"] * len(header)
    return HtmlTable(f"Sweep: {len(runs)} runs", header, rows, align)


def iteration_table(iteration: dict) -> HtmlTable:
    """One row per iteration: each axis's figures and verdict (the convergence)."""
    steps = iteration.get("iterations") or []
    axes = list(dict.fromkeys(axis for step in steps for axis in (step.get("axes") or {})))
    header = ["iteration"] + [f"{axis} {title}" for axis in axes
                              for _, title, _ in ITERATION_FIGURES] + [f"{axis} verdict"
                                                                        for axis in axes]
    rows = []
    for step in steps:
        figures = step.get("axes") or {}
        cells = [str(step.get("iteration"))]
        for axis in axes:
            cells += [_fmt((figures.get(axis) or {}).get(key), form)
                      for key, _, form in ITERATION_FIGURES]
        cells += [_verdict((figures.get(axis) or {}).get("passed")) for axis in axes]
        rows.append(cells)
    align = ["right"] * (1 + len(axes) * len(ITERATION_FIGURES)) + ["center"] * len(axes)
    return HtmlTable("Drive iteration: convergence per axis", header, rows, align)


def sweep_provenance(sweep: dict) -> Provenance:
    """The sweep's own record: scenario, overrides, grid, samples, engine, pinned FMUs."""
    rows = [(key, _value(sweep.get(key))) for key in
            ("scenario", "overrides", "grid", "swaps", "vary", "samples", "seed", "engine")]
    fmus = [(given, "", str(path)) for given, path in (sweep.get("fmus") or {}).items()]
    return Provenance("sweep", rows, fmus)


def _active_axes(runs) -> list[str]:
    for run in runs:
        active = ((run.get("metrics") or {}).get("settings") or {}).get("active_axes")
        if active:
            return list(active)
    return []


def _has_spectrum(runs, axis: str) -> bool:
    return any(((run.get("metrics") or {}).get("response_spectrum") or {}).get(axis)
               for run in runs)


def _verdict(passed) -> str:
    return "-" if passed is None else "pass" if passed else "FAIL"


def _fmt(value, form: str, scale: float = 1.0) -> str:
    return form.format(scale * float(value)) if isinstance(value, (int, float)) else "-"


def _value(value) -> str:
    return value if isinstance(value, str) else json.dumps(value)
