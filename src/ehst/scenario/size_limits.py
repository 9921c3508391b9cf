"""Bounds on a scenario from an untrusted source: file size, nesting, string and array
lengths, numbers of components, connections and recorded variables, and the step count.

The scenario loader calls these before it copies or checks anything, so an oversized file is
refused with one line per problem before any FMU is loaded. The limits themselves (and the
``EHST_MAX_*`` variables that raise them) are in :mod:`ehst.limits`.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from .. import limits
from .errors import Problem, ScenarioError


def read_scenario_text(path: Path, source: str) -> str:
    """The UTF-8 text of the scenario file ``path``, reading at most the size limit."""
    try:
        limit = limits.SCENARIO_BYTES.value()
    except ValueError as error:
        raise ScenarioError([Problem(source, "(file)", str(error))]) from None
    try:
        with open(path, "rb") as handle:
            data = handle.read(limit + 1)
            size = max(len(data), os.fstat(handle.fileno()).st_size)
    except OSError as error:
        raise ScenarioError([Problem(source, "(file)", "cannot read the scenario: "
                                     f"{error.strerror or error}")]) from None
    if len(data) > limit:
        message = limits.SCENARIO_BYTES.exceeded(size)
        raise ScenarioError([Problem(source, "(file)", message)])
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        detail = f"not UTF-8 text: byte {data[error.start]:#04x} at offset {error.start}"
        raise ScenarioError([Problem(source, "(file)", detail)]) from None


def raw_problems(raw) -> list[tuple[str, str]]:
    """(key, message) for each bound a parsed scenario dict breaks (empty if none)."""
    if not isinstance(raw, dict):
        return []
    found = list(limits.oversized(raw))
    counts = [("components", raw.get("components"), dict, limits.COMPONENTS),
              ("connections", raw.get("connections"), list, limits.CONNECTIONS)]
    record = raw.get("record")
    if isinstance(record, dict):
        counts.append(("record.variables", record.get("variables"), list,
                       limits.RECORD_VARIABLES))
    for key, value, kind, limit in counts:
        if isinstance(value, kind):
            message = limit.exceeded(len(value))
            if message:
                found.append((key, message))
    return found


def steps_problem(start: float, stop: float, step: float) -> str | None:
    """None if ``(stop - start) / step`` communication steps are within the limit, else the
    message naming the count, the limit and how to raise it."""
    steps = (stop - start) / step
    if not math.isfinite(steps):
        return (f"(stop_time - start_time) / step_size = ({stop!r} - {start!r}) / {step!r} is "
                "not a finite number of steps")
    return limits.STEPS.exceeded(steps, "(stop_time - start_time) / step_size =")


def record_size_problem(scenario, recorded) -> str | None:
    """None if the recorder's rows x (1 + columns) values fit the limit, else the message
    (the recorder writes them to a row spool on disk, 8 bytes each: the limit bounds that
    file and what reading a whole result back into memory costs)."""
    interval = scenario.record.interval
    every = 1 if interval is None else max(1, round(interval / scenario.simulation.step_size))
    rows = scenario.simulation.n_steps // every + 1
    columns = 1 + sum(len(r.columns) for r in recorded)
    return limits.RECORD_VALUES.exceeded(rows * columns, f"{rows} rows x {columns} columns =")
