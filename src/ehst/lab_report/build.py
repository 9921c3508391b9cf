"""From an output folder to a :class:`~.model.LabReport`: the checks, the tables and the
figures of a run, a comparison, a sweep, an iteration or an identification."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from .analysis import paper_tables
from .checks import iteration_checks, run_checks, sweep_checks
from .figures import folder_figures, spectrum_svgs
from .identification_tables import (
    fit_error_table,
    identification_checks,
    identification_notes,
    parameter_table,
    validation_table,
)
from .model import HtmlTable, LabReport, NotAnOutputFolder, ScenarioText
from .reading import OutputFolder, RunFiles, read_folder
from .run_sections import run_events, run_provenance, scenario_text
from .study_tables import iteration_table, sweep_provenance, sweep_table

TITLES = {"run": "Run", "comparison": "Controller comparison", "sweep": "Parameter sweep",
          "iteration": "Drive iteration", "identification": "Identification"}


def build_report(path: Path) -> LabReport:
    """The report of the output folder ``path`` (NotAnOutputFolder if it is none)."""
    folder = read_folder(path)
    try:
        return _build(folder)
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as error:
        if isinstance(error, NotAnOutputFolder):
            raise
        raise NotAnOutputFolder(f"{folder.path}: its {folder.kind} files are not those of "
                                f"this ehst ({type(error).__name__}: {error})") from None


def _build(folder: OutputFolder) -> LabReport:
    runs = list(folder.runs.values())
    checks, tables, notes = [], [], []
    for run in runs:
        checks += run_checks(run)
    scored = _scored_metrics(folder)
    if scored:
        tables += [HtmlTable(*table) for table in paper_tables(scored)]
    if folder.kind == "sweep":
        checks += sweep_checks(folder.record)
        tables.append(sweep_table(folder.record))
    if folder.kind == "iteration":
        checks += iteration_checks(folder.record)
        tables.insert(0, iteration_table(folder.record))
    if folder.kind == "identification":
        checks += identification_checks(folder.record)
        tables += [parameter_table(folder.record), fit_error_table(folder.record)]
        tables += [t for t in [validation_table(folder.record)] if t is not None]
        notes += identification_notes(folder.record)
    spectra = _spectra(scored)
    figures = folder_figures(folder.path, skip_spectra=bool(spectra))
    if not figures and runs:
        notes.append("No figures in the folder: 'ehst run' writes them with --plot (or "
                     "--report); 'ehst compare' always does.")
    provenance = [run_provenance(run) for run in runs]
    if folder.kind == "sweep":
        provenance.insert(0, sweep_provenance(folder.record))
    if folder.kind == "iteration" and folder.record.get("provenance"):
        provenance.insert(0, run_provenance(RunFiles("iteration", folder.path, folder.record,
                                                     None)))
    events = [event for run in runs for event in run_events(run)]
    return LabReport(folder.kind, f"{TITLES[folder.kind]}: {_scenario_name(folder)}",
                     str(folder.path), checks, _scenarios(runs) + _identified(folder), tables,
                     spectra, figures, events, provenance, notes)


def _scored_metrics(folder: OutputFolder) -> dict[str, dict]:
    """Run label -> metrics of the runs the tables show (a comparison: comparison.json's;
    a run: its metrics.json, when complete)."""
    if folder.kind == "comparison":
        labels = {name: run.label for name, run in folder.runs.items()}
        return {labels.get(name, name): metrics for name, metrics in folder.record.items()}
    return {run.label: run.metrics for run in folder.runs.values()
            if run.metrics and run.metrics.get("complete", True) and "pose" in run.metrics}


def _spectra(scored: dict[str, dict]) -> list:
    with_spectra = {label: m["response_spectrum"] for label, m in scored.items()
                    if m.get("response_spectrum")}
    if not with_spectra:
        return []
    settings = next(m for m in scored.values()
                    if m.get("response_spectrum"))["settings"]["response_spectrum"]
    return spectrum_svgs(with_spectra, settings["band_pct"], settings["damping"])


def _identified(folder: OutputFolder) -> list[ScenarioText]:
    """An identification's scenario.toml (the input with the estimates), if there is one."""
    path = folder.path / "scenario.toml"
    if folder.kind != "identification" or not path.is_file():
        return []
    return [ScenarioText(str(path), path.read_text(encoding="utf-8"),
                         "the identified scenario written by ehst identify", [], [])]


def _scenarios(runs) -> list[ScenarioText]:
    """The scenario of each run; runs of the same file and text (a comparison's, which
    differ by the controller swapped in) share one, with every run's values and delays."""
    shown: dict[tuple, ScenarioText] = {}
    for run in runs:
        scenario = scenario_text(run)
        delays = [f"{run.label}: {line}" if len(runs) > 1 else line
                  for line in scenario.loop_delays]
        key = (scenario.path, scenario.text)
        if key not in shown:
            shown[key] = dataclasses.replace(scenario, loop_delays=delays)
            continue
        first = shown[key]
        overrides = first.overrides + [o for o in scenario.overrides
                                       if o not in first.overrides]
        shown[key] = dataclasses.replace(first, overrides=overrides,
                                         loop_delays=first.loop_delays + delays)
    return list(shown.values())


def _scenario_name(folder: OutputFolder) -> str:
    for run in folder.runs.values():
        return Path(str(run.outcome.get("scenario", folder.path.name))).name
    record = folder.record or {}
    return Path(str(record.get("scenario", folder.path.name))).name
