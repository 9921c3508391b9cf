"""The result table of a sweep (one row per run) and its ``sweep.csv`` / ``sweep.json``."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .runner import flatten

#: the columns after the parameters and metrics
TAIL = ("status", "wall_time_s", "error", "key")


@dataclass(frozen=True)
class SweepTable:
    """One row per run: ``run``, every swept ``NAME.PARAM``, every flattened metric
    (``pose_error.X.rms``, SI units), then ``status``, ``wall_time_s`` (s), ``error``, ``key``
    (the run's folder ``runs/<key>`` under the sweep's output folder)."""

    columns: tuple[str, ...]
    rows: tuple[dict, ...]

    def __len__(self) -> int:
        return len(self.rows)

    def column(self, name: str) -> np.ndarray:
        """Column ``name`` as a float array (missing values NaN), or an object array of text."""
        values = [row.get(name) for row in self.rows]
        try:
            return np.array([np.nan if v is None else float(v) for v in values])
        except (TypeError, ValueError):
            return np.array(values, dtype=object)

    @property
    def failed(self) -> tuple[dict, ...]:
        """The rows whose run did not complete."""
        return tuple(row for row in self.rows if row.get("status") != "completed")


def make_table(param_names, rows) -> SweepTable:
    """A :class:`SweepTable` of ``rows`` (dicts with the parameter values, ``metrics``, ...)."""
    flat_rows, metric_names = [], {}
    for row in rows:
        metrics = flatten(row.get("metrics") or {})
        for name in metrics:
            metric_names.setdefault(name, None)
        flat = {"run": row["run"], **dict(row["values"]), **metrics}
        flat.update({name: row.get(name) for name in TAIL})
        flat_rows.append(flat)
    columns = ("run", *param_names, *metric_names, *TAIL)
    return SweepTable(columns, tuple(flat_rows))


def write_csv(table: SweepTable, path: Path) -> None:
    """``sweep.csv``: a header of :attr:`SweepTable.columns`; empty cells for missing values."""
    partial = path.with_suffix(".csv.part")
    with open(partial, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(table.columns)
        for row in table.rows:
            writer.writerow(["" if row.get(c) is None else _cell(row.get(c))
                             for c in table.columns])
    partial.replace(path)


def _cell(value) -> str:
    return repr(value) if isinstance(value, float) else str(value)




def read_csv(path) -> SweepTable:
    """Read a ``sweep.csv`` back (numbers as float, empty cells as None)."""
    with open(path, newline="", encoding="utf-8") as handle:
        reader = csv.reader(handle)
        columns = tuple(next(reader))
        rows = tuple({c: _parse(v) for c, v in zip(columns, line, strict=True)}
                     for line in reader)
    return SweepTable(columns, rows)


def _parse(text: str):
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text
