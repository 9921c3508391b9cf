"""The sections of the report that come from each run's ``run.json``: its scenario (text,
command-line values, loop delay), its warnings and interlock events, its provenance."""

from __future__ import annotations

import shlex
from pathlib import Path

from .model import Event, Provenance, ScenarioText
from .reading import RunFiles


def scenario_text(run: RunFiles) -> ScenarioText:
    """The scenario of ``run``: as recorded in run.json, else as the file reads now."""
    outcome = run.outcome
    recorded = (outcome.get("provenance") or {}).get("scenario") or {}
    path = str(recorded.get("path") or outcome.get("scenario") or "?")
    text, source = recorded.get("text"), "as recorded in run.json when the run started"
    if text is None:
        text, source = _file_text(Path(path), run.folder)
    origins = outcome.get("origins") or {}
    overrides = [(str(key), str(origin)) for key, origin in origins.items()]
    return ScenarioText(path, text, source, overrides, loop_delays(outcome))


def _file_text(path: Path, folder: Path) -> tuple[str | None, str]:
    for candidate in (path, folder / path):
        try:
            return (candidate.read_text(encoding="utf-8"),
                    f"read from {candidate} when the report was made (run.json holds no copy)")
        except (OSError, UnicodeDecodeError):
            continue
    return None, "not recorded in run.json, and the file is not readable now"


def loop_delays(outcome: dict) -> list[str]:
    """One line per controller: the loop delay (steps) ehst computed or the scenario set."""
    lines = []
    for component, delay in (outcome.get("loop_delay_steps") or {}).items():
        if not isinstance(delay, dict):
            lines.append(f"{component}: {delay}")
            continue
        loop = " → ".join(delay.get("path") or [])
        lines.append(f"{component}: {delay.get('steps')} step(s), {delay.get('source')} "
                     f"(latency {delay.get('latency_steps')} step(s), measurement delay "
                     f"{delay.get('measurement_delay_steps')} step(s), "
                     f"{delay.get('algorithm')}" + (f"; loop {loop}" if loop else "") + ")")
    return lines


def run_events(run: RunFiles) -> list[Event]:
    """The interlock trip (with its time), the failure and the warnings of ``run``."""
    outcome, events = run.outcome, []
    trip = outcome.get("interlock")
    if trip:
        events.append(Event(run.label, "interlock", _number(trip.get("time")),
                            str(trip.get("message", trip))))
    failure = outcome.get("failure")
    if failure:
        events.append(Event(run.label, "failure", _number(outcome.get("stopped_at")),
                            str(failure.get("message", failure) if isinstance(failure, dict)
                                else failure)))
    events += [Event(run.label, "warning", None, str(text))
               for text in outcome.get("warnings") or []]
    if run.metrics is not None and run.metrics.get("complete") is False:
        events.append(Event(run.label, "metrics", _number(run.metrics.get("stopped_at")),
                            "metrics.json holds the statistics of the rows recorded before "
                            "the run stopped (incomplete)"))
    return events


def run_provenance(run: RunFiles) -> Provenance:
    """What ``run`` was made with; rows for what run.json did not record say so."""
    outcome = run.outcome
    recorded = outcome.get("provenance") or {}
    missing = "not recorded (run.json of an earlier ehst)"
    libraries = recorded.get("libraries") or {}
    command = recorded.get("command_line")
    rows = [
        ("ehst", f"{recorded.get('ehst_version', missing)}"
                 + (f" (commit {recorded['ehst_commit']})" if recorded.get("ehst_commit")
                    else "")),
        ("Python", recorded.get("python", missing)),
        *((name, version or "not installed") for name, version in libraries.items()),
        ("platform", recorded.get("platform", missing)),
        ("command line", shlex.join(command) if command else missing),
        ("started at", recorded.get("started_at", missing)),
        ("wall time", _seconds(outcome.get("wall_time_s"))),
        ("real-time factor", _plain(outcome.get("real_time_factor"))),
        ("simulated", f"{_plain(outcome.get('start_time'))}–{_plain(outcome.get('stop_time'))}"
                      f" s, step {_plain(outcome.get('step_size'))} s, "
                      f"{outcome.get('algorithm')}; {outcome.get('steps_done')} of "
                      f"{outcome.get('steps')} steps"),
        ("scenario SHA-256", (recorded.get("scenario") or {}).get("sha256") or missing),
    ]
    digests = recorded.get("fmu_sha256") or {}
    fmus = [(name, str(component.get("model")), digests.get(name) or missing)
            for name, component in (outcome.get("components") or {}).items()]
    return Provenance(run.label, [(name, str(value)) for name, value in rows], fmus)


def _number(value) -> float | None:
    return float(value) if isinstance(value, (int, float)) else None


def _plain(value) -> str:
    return f"{value:.6g}" if isinstance(value, (int, float)) else "-"


def _seconds(value) -> str:
    return f"{value:.1f} s" if isinstance(value, (int, float)) else "-"
