"""Size and count limits on untrusted input (scenario files, archives, sweeps).

Every limit has a default that is far above what a real shaking-table study needs and an
environment variable ``EHST_MAX_<NAME>`` that the operator (not the input file) sets to allow
more. A value over its limit is refused before any FMU is loaded, with one line naming the
limit and that variable. See docs/security.md.
"""

from __future__ import annotations

import os
from dataclasses import dataclass


@dataclass(frozen=True)
class Limit:
    """One limit: ``name`` (the variable is ``EHST_MAX_<NAME>``), default and what it counts."""

    name: str
    default: int
    what: str

    @property
    def variable(self) -> str:
        return f"EHST_MAX_{self.name.upper()}"

    def value(self) -> int:
        """The limit in force: the environment variable if set, else the default.

        Raises
        ------
        ValueError
            If the variable is set to anything but a positive integer (the message names it).
        """
        text = os.environ.get(self.variable)
        if text is None or not text.strip():
            return self.default
        try:
            number = int(text.strip().replace("_", ""))
        except ValueError:
            number = 0
        if number < 1:
            raise ValueError(f"environment variable {self.variable}={text!r}: expected a "
                             "positive integer")
        return number

    def exceeded(self, count: float, subject: str = "") -> str | None:
        """None if ``count`` is within the limit, else the one-line message saying so."""
        try:
            limit = self.value()
        except ValueError as error:
            return str(error)
        if count <= limit:
            return None
        shown = f"{count:.6g}" if isinstance(count, float) else str(count)
        head = f"{subject} " if subject else ""
        return (f"{head}{shown} {self.what}: more than the limit of {limit} "
                f"(set {self.variable} to allow more)")


#: Bytes of one scenario TOML file.
SCENARIO_BYTES = Limit("scenario_bytes", 1 << 20, "bytes in the scenario file")
#: Components of one scenario.
COMPONENTS = Limit("components", 1000, "components")
#: Connections of one scenario (a vector connection counts once).
CONNECTIONS = Limit("connections", 100_000, "connections")
#: Entries of record.variables.
RECORD_VARIABLES = Limit("record_variables", 100_000, "recorded variables")
#: Characters of one string (value or key) in a scenario.
STRING_LENGTH = Limit("string_length", 4096, "characters")
#: Elements of one array in a scenario (e.g. a vector parameter).
ARRAY_LENGTH = Limit("array_length", 100_000, "array elements")
#: Communication steps of one run, (stop_time - start_time) / step_size.
STEPS = Limit("steps", 10_000_000, "communication steps")
#: Values a run records, rows x (1 + columns), 8 bytes each in its row spool on disk.
RECORD_VALUES = Limit("record_values", 100_000_000, "recorded values (rows x columns)")
#: Members of one zip archive (FMU or SSP).
ARCHIVE_MEMBERS = Limit("archive_members", 10_000, "archive members")
#: Uncompressed bytes of one zip archive (FMU or SSP), the sum of its members' sizes.
ARCHIVE_BYTES = Limit("archive_bytes", 2 << 30, "uncompressed bytes")
#: Bytes of one XML file read from an archive or next to an SSD (modelDescription, SSD, SSV).
XML_BYTES = Limit("xml_bytes", 64 << 20, "bytes of XML")
#: Runs of one sweep (grid product times Monte Carlo samples).
SWEEP_RUNS = Limit("sweep_runs", 100_000, "runs")

ALL = (SCENARIO_BYTES, COMPONENTS, CONNECTIONS, RECORD_VARIABLES, STRING_LENGTH,
       ARRAY_LENGTH, STEPS, RECORD_VALUES, ARCHIVE_MEMBERS, ARCHIVE_BYTES, XML_BYTES,
       SWEEP_RUNS)


#: Nesting depth of tables and arrays in a scenario (a real one needs 4); not configurable.
MAX_DEPTH = 32


def oversized(raw, prefix: str = ""):
    """Yield (key, message) for each string, key or array of ``raw`` (a parsed TOML dict)
    longer than its limit, and for nesting deeper than :data:`MAX_DEPTH` (iterative: a
    hostile file cannot exhaust the stack here)."""
    stack = [(prefix, raw, 0)]
    while stack:
        key, value, depth = stack.pop()
        where = key or "(file)"
        if depth > MAX_DEPTH:
            yield where, f"tables and arrays nested more than {MAX_DEPTH} deep"
            continue
        if isinstance(value, str):
            message = STRING_LENGTH.exceeded(len(value), "a string of")
            if message:
                yield where, message
        elif isinstance(value, list):
            message = ARRAY_LENGTH.exceeded(len(value), "an array of")
            if message:
                yield where, message
                continue
            stack.extend((f"{key}[{i}]", v, depth + 1)
                         for i, v in reversed(list(enumerate(value))))
        elif isinstance(value, dict):
            for name in reversed(list(value)):
                child = f"{key}.{name}" if key else str(name)
                message = STRING_LENGTH.exceeded(len(str(name)), "a key of")
                if message:
                    yield child, message
                    continue
                stack.append((child, value[name], depth + 1))
