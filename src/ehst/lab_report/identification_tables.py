"""The page of an identification (``identification.json`` of ``ehst identify``): the
estimates with their intervals, the fit's errors, the validation and its checks."""

from __future__ import annotations

from .model import Check, HtmlTable

ACTUATORS = ("x1", "x2", "y1", "y2", "z1", "z2", "z3", "z4")
#: the validation's acceptance: the identified table's error at most this share of the
#: initial table's
VALIDATION_RATIO = 1.0 / 3.0


def _num(value, fmt="{:.5g}") -> str:
    return "-" if value is None else fmt.format(value)


def parameter_table(record: dict) -> HtmlTable:
    """One row per parameter: estimate, initial, change, unit, 95 % interval, note."""
    rows = []
    for name, entry in record["parameters"].items():
        estimate, initial = entry.get("estimate"), entry.get("initial")
        change = (f"{100.0 * (estimate / initial - 1.0):+.1f} %"
                  if estimate is not None and initial else "-")
        interval = entry.get("interval95")
        shown = "-" if not interval else f"{interval[0]:.5g} .. {interval[1]:.5g}"
        rows.append([name, _num(estimate) if entry.get("identified") else "not identified",
                     _num(initial), change, entry.get("unit", ""), shown,
                     entry.get("note") or entry.get("combination") or ""])
    header = ["parameter", "estimate", "initial", "change", "unit", "95 % interval", "note"]
    return HtmlTable("Identified parameters", header, rows,
                     ["left", "right", "right", "right", "left", "right", "left"])


def fit_error_table(record: dict) -> HtmlTable:
    """Normalised fit error per signal (rows) and actuator (columns)."""
    errors = record.get("fit_error") or {}
    rows = [[signal, *(f"{e:.3g}" for e in values)] for signal, values in errors.items()]
    return HtmlTable("Fit error (RMS of model minus record over the RMS of the record's "
                     "variation, windows of the fit)", ["signal", *ACTUATORS], rows,
                     ["left"] + ["right"] * len(ACTUATORS))


def validation_table(record: dict) -> HtmlTable | None:
    """Prediction error on the validation record: identified and initial table."""
    validation = record.get("validation")
    if not validation:
        return None
    rows = [[signal, f"{validation['identified'][signal]:.3g}",
             f"{validation['initial'][signal]:.3g}",
             f"{validation['identified'][signal] / validation['initial'][signal]:.3g}"]
            for signal in validation["identified"]]
    return HtmlTable(f"Validation on {validation['record']} (normalised prediction error)",
                     ["signal", "identified", "initial", "ratio"], rows,
                     ["left", "right", "right", "right"])


def identification_checks(record: dict) -> list[Check]:
    """A check per parameter asked for (identified or not) and, with a validation, one per
    signal (the identified table's error at most a third of the initial's)."""
    checks = [Check("identification", name, bool(entry.get("identified")),
                    entry.get("note") or f"{_num(entry.get('estimate'))} {entry.get('unit')}")
              for name, entry in record["parameters"].items()]
    validation = record.get("validation") or {}
    for signal, error in (validation.get("identified") or {}).items():
        initial = validation["initial"][signal]
        checks.append(Check("validation", f"{signal} prediction",
                            error <= VALIDATION_RATIO * initial,
                            f"{error:.3g} against the initial table's {initial:.3g}"))
    return checks


def identification_notes(record: dict) -> list[str]:
    """What the data could not separate, and the method's figures."""
    notes = [f"Not separated by the data: {a} and {b} (correlation {r:+.3f})."
             for (a, b), r in ((p["parameters"], p["correlation"])
                               for p in record.get("not_separated") or [])]
    if "condition_number" in record:
        notes.append(f"Record {record['record']}: {record['samples']} samples at "
                     f"{record['step']:g} s; condition number of the scaled Jacobian "
                     f"{record['condition_number']:.3g}; residual autocorrelation time "
                     f"{record['autocorrelation_samples']:.3g} samples.")
    return notes
