"""The acceptance checks of the verdict banner, from what the runs recorded: each run
completed, no interlock tripped, each axis's TRS inside its band; a sweep's runs; an
iteration's last step per axis."""

from __future__ import annotations

from .model import Check
from .reading import RunFiles

AXIS_ORDER = ("X", "Y", "Z")


def run_checks(run: RunFiles) -> list[Check]:
    """Completion, interlocks and the response-spectrum band of one run."""
    outcome = run.outcome
    status = str(outcome.get("status"))
    checks = [Check(run.label, "run completed", status == "completed",
                    _status_detail(outcome))]
    trip = outcome.get("interlock")
    checks.append(Check(run.label, "interlocks", trip is None,
                        "no interlock tripped" if trip is None
                        else str(trip.get("message", trip))))
    checks += spectrum_checks(run.label, run.metrics)
    return checks


def spectrum_checks(label: str, metrics: dict | None) -> list[Check]:
    """One check per axis with a response spectrum: TRS within the band of the RRS."""
    spectra = (metrics or {}).get("response_spectrum") or {}
    settings = (metrics or {}).get("settings", {}).get("response_spectrum", {})
    low, high = settings.get("band_pct", (None, None))
    band = f" (band {low:+g} % / {high:+g} %)" if low is not None else ""
    checks = []
    for axis in AXIS_ORDER:
        spectrum = spectra.get(axis)
        if not spectrum:
            continue
        checks.append(Check(label, f"TRS band {axis}", bool(spectrum["passed"]),
                            f"worst deviation {spectrum['worst_pct']:+.1f} % at "
                            f"{spectrum['worst_frequency_hz']:.3g} Hz{band}"))
    return checks


def sweep_checks(sweep: dict) -> list[Check]:
    """Every run of a sweep completed; each completed run's TRS band, where it has one."""
    runs = sweep.get("runs") or []
    failed = [run for run in runs if run.get("status") != "completed"]
    checks = [Check("sweep", "runs completed", bool(runs) and not failed,
                    f"{len(runs) - len(failed)} of {len(runs)} runs completed"
                    + "".join(f"; run {r.get('run')}: {r.get('status')} {r.get('error') or ''}"
                              .rstrip() for r in failed[:5]))]
    for run in runs:
        checks += spectrum_checks(f"run {run.get('run')}", run.get("metrics"))
    return checks


def iteration_checks(iteration: dict) -> list[Check]:
    """The last iteration's verdict per axis (its ``passed``), and a failed check for an
    iteration a pass stopped (``"stopped"`` with ``failed``)."""
    steps = iteration.get("iterations") or []
    stopped = iteration.get("stopped") or {}
    checks = [Check("iteration", "iteration stopped", False, str(stopped.get("reason")))
              ] if stopped.get("failed") else []
    if not steps:
        return checks + [Check("iteration", "iterations", False,
                               "iteration.json holds no iteration")]
    last = steps[-1]
    for axis, figures in (last.get("axes") or {}).items():
        checks.append(Check(f"iteration {last.get('iteration')}", f"drive iteration {axis}",
                            bool(figures.get("passed")),
                            f"acc RMS error {_pct(figures.get('rms_acc_error_pct'))}, "
                            f"TRS worst {_pct(figures.get('trs_worst_pct'))}, "
                            f"outside the band {_pct(figures.get('trs_outside_pct'))}"))
    return checks


def _pct(value) -> str:
    return "-" if value is None else f"{float(value):.3g} %"


def _status_detail(outcome: dict) -> str:
    status = outcome.get("status")
    at = outcome.get("stopped_at")
    when = f" at t = {float(at):.6g} s" if isinstance(at, (int, float)) else ""
    if status == "completed":
        return f"completed{when} ({outcome.get('steps_done')} steps)"
    failure = outcome.get("failure") or {}
    why = failure.get("message") if isinstance(failure, dict) else None
    return f"{status}{when}" + (f": {why}" if why else "")
