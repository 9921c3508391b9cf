"""Recorded results: kept in memory for the metrics and streamed to CSV while the run goes.

The CSV has a header ``time,<column>,...`` with columns ``component.variable`` (vector
elements as ``component.port[i]``), one row per recorded communication point, numbers with 15
significant digits. Rows are written in chunks and the file is flushed at least every
``flush_seconds`` of wall time and when the recorder closes, so a run that fails or is
interrupted keeps every row it recorded.
"""

from __future__ import annotations

import time as _time
from pathlib import Path

import numpy as np

CSV_FORMAT = "%.15g"


class Recorder:
    """Rows of ``time`` + ``columns``, preallocated for ``capacity`` rows.

    Parameters
    ----------
    columns : sequence of str
        Column names (without ``time``).
    capacity : int
        Maximum number of rows.
    csv_path : Path, optional
        File to stream to (created or overwritten when the recorder is made).
    flush_seconds : float
        Longest wall time (s) between two flushes of the CSV file.
    """

    def __init__(self, columns, capacity: int, csv_path: Path | None = None,
                 flush_seconds: float = 1.0):
        self.columns = tuple(columns)
        self.data = np.zeros((capacity, 1 + len(self.columns)))
        self.count = 0
        self._written = 0
        self._flush_seconds = flush_seconds
        self._last_flush = _time.monotonic()
        self._file = None
        if csv_path is not None:
            self._file = open(csv_path, "w", encoding="utf-8", newline="\n")
            self._file.write(",".join(("time",) + self.columns) + "\n")
            self._file.flush()

    def append(self, t: float, values: np.ndarray, index: np.ndarray) -> None:
        """Add the row ``t, values[index]`` (hot path: no allocation)."""
        row = self.data[self.count]
        row[0] = t
        np.take(values, index, out=row[1:])
        self.count += 1
        if self._file is not None and (self.count & 63) == 0:
            now = _time.monotonic()
            if now - self._last_flush >= self._flush_seconds:
                self.flush()

    def flush(self) -> None:
        """Write the rows not written yet and flush the file."""
        if self._file is None:
            return
        if self.count > self._written:
            np.savetxt(self._file, self.data[self._written:self.count], fmt=CSV_FORMAT,
                       delimiter=",")
            self._written = self.count
        self._file.flush()
        self._last_flush = _time.monotonic()

    def close(self) -> None:
        """Flush and close the CSV file (safe to call twice)."""
        if self._file is not None:
            try:
                self.flush()
            finally:
                self._file.close()
                self._file = None

    @property
    def rows(self) -> np.ndarray:
        """The recorded rows so far (a view): column 0 is time."""
        return self.data[:self.count]


def read_results_csv(path) -> tuple[tuple[str, ...], np.ndarray]:
    """Read a ``results.csv``: (column names without time, array with time in column 0)."""
    path = Path(path)
    with open(path, encoding="utf-8") as handle:
        header = handle.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return tuple(header[1:]), data
