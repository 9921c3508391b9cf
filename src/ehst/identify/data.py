"""A lab's recorded test: the CSV, its columns, and the checks that make it usable.

Columns: ``time`` (s) and per actuator k = 1..8 ``i_valve[k]`` (A, required), optionally
``i_offset[k]`` (A), ``x_act[k]`` (m), ``a_act[k]`` (m/s^2), ``p_load[k]`` (Pa) and
``f_act[k]`` (N). A column may carry a component prefix (``plant.x_act[1]``), so an
``ehst run`` results.csv that records those ports is a recorded test; a column map
(``x_act=sensor.x_meas``) names a lab's own columns: ``SIGNAL=NAME`` reads ``NAME[k]`` (or
``NAME`` with ``{k}`` replaced by k) for SIGNAL's actuator k, and a record without those
columns is read by the standard names (so one map serves a test and its validation record).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import EhstError

#: the signals a recorded test may hold, with their units; i_valve is required
SIGNALS = {"i_valve": "A", "i_offset": "A", "x_act": "m", "a_act": "m/s2", "p_load": "Pa",
           "f_act": "N"}
REQUIRED = ("i_valve",)
ACTUATOR_COUNT = 8
#: fewest samples of a record: the derivative filters span 21 samples, the windows more
MIN_SAMPLES = 200


class DataError(ValueError, EhstError):
    """A recorded test that cannot be used (the message names the file, column and why)."""


@dataclass(frozen=True)
class RecordedTest:
    """A recorded test: ``time`` (n,) s with a constant step, and per signal (n, 8) arrays."""

    source: str
    time: np.ndarray
    signals: dict  # name -> (n, 8) float array, only the signals the record has

    @property
    def step(self) -> float:
        """The sampling step (s)."""
        return float(self.time[1] - self.time[0])

    @property
    def duration(self) -> float:
        """Recorded length (s)."""
        return float(self.time[-1] - self.time[0])

    def has(self, name: str) -> bool:
        """True if the record holds signal ``name``."""
        return name in self.signals

    def current(self) -> np.ndarray:
        """Total valve current (n, 8), A: i_valve plus i_offset where recorded."""
        total = self.signals["i_valve"]
        return total + self.signals["i_offset"] if "i_offset" in self.signals else total


def parse_column_map(text: str | None) -> dict[str, str]:
    """``SIGNAL=NAME,...`` into {signal: column name pattern}; DataError naming what is wrong."""
    mapping: dict[str, str] = {}
    for item in filter(None, (part.strip() for part in (text or "").split(","))):
        signal, sep, name = (s.strip() for s in item.partition("="))
        if not sep or not name or signal not in SIGNALS:
            raise DataError(f"--columns: '{item}': expected SIGNAL=COLUMN with SIGNAL one of "
                            f"{', '.join(SIGNALS)}")
        mapping[signal] = name
    return mapping


def read_recorded_test(path: Path, columns: dict[str, str] | None = None) -> RecordedTest:
    """Read and check the CSV ``path``; ``columns`` as from :func:`parse_column_map`."""
    path = Path(path)
    header, table = _read_table(path)
    where = {name: i for i, name in enumerate(header)}
    if "time" not in where:
        raise DataError(f"{path}: no 'time' column (expected time in s and i_valve[1..8])")
    signals = {}
    for signal in SIGNALS:
        index = _signal_columns(where, signal, (columns or {}).get(signal), path)
        if index is not None:
            signals[signal] = table[:, index]
    time = table[:, where["time"]]
    check_recorded(path, time, signals)
    return RecordedTest(str(path), time, signals)


def _read_table(path: Path) -> tuple[list[str], np.ndarray]:
    try:
        with path.open(newline="") as handle:
            header = [name.strip() for name in next(csv.reader(handle), [])]
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except StopIteration:
        raise DataError(f"{path}: empty file (expected a CSV with a header)") from None
    except ValueError as error:
        raise DataError(f"{path}: not a numeric CSV ({error})") from None
    if table.shape[1] != len(header):
        raise DataError(f"{path}: {table.shape[1]} values a row for {len(header)} columns")
    return header, table


def _signal_columns(where: dict, signal: str, mapped: str | None, path: Path):
    """Column indices (8,) of ``signal`` or None if absent; DataError if only partly there."""
    names = [_column_name(signal, mapped, k) for k in range(1, ACTUATOR_COUNT + 1)]
    found = [_find(where, name, exact=mapped is not None, path=path) for name in names]
    if mapped is not None and all(i is None for i in found):  # the standard names, then
        return _signal_columns(where, signal, None, path)
    if all(i is None for i in found):
        if signal in REQUIRED:
            raise DataError(f"{path}: no column {names[0]} (expected {signal}[1..8] in "
                            f"{SIGNALS[signal]}, a component prefix allowed, or --columns "
                            f"{signal}=NAME)")
        return None
    missing = [name for name, i in zip(names, found, strict=True) if i is None]
    if missing:
        raise DataError(f"{path}: column {missing[0]} missing (expected {signal} of all 8 "
                        "actuators)")
    return found


def _column_name(signal: str, mapped: str | None, k: int) -> str:
    if mapped is None:
        return f"{signal}[{k}]"
    return mapped.replace("{k}", str(k)) if "{k}" in mapped else f"{mapped}[{k}]"


def _find(where: dict, name: str, exact: bool, path: Path):
    if name in where:
        return where[name]
    if exact:
        return None
    hits = [column for column in where if column.endswith("." + name)]
    if len(hits) > 1:
        raise DataError(f"{path}: {len(hits)} columns could be {name} ({', '.join(hits)}): "
                        f"expected one; name it with --columns {name.split('[')[0]}=COMPONENT."
                        f"{name.split('[')[0]}")
    return where[hits[0]] if hits else None


def check_recorded(path, time: np.ndarray, signals: dict) -> None:
    """DataError unless time increases with a constant step and every channel is finite
    and varies, over at least MIN_SAMPLES samples."""
    if time.size < MIN_SAMPLES:
        raise DataError(f"{path}: {time.size} samples, too short: expected at least "
                        f"{MIN_SAMPLES}")
    steps = np.diff(time)
    if not np.all(np.isfinite(time)) or np.any(steps <= 0.0):
        sample = int(np.argmax(~np.isfinite(steps) | (steps <= 0.0))) + 2
        raise DataError(f"{path}: time does not increase at data row {sample} (expected "
                        "strictly increasing time in s)")
    if np.ptp(steps) > 1e-6 * steps.mean():
        raise DataError(f"{path}: the time step varies from {steps.min():g} to "
                        f"{steps.max():g} s (expected a constant sampling step)")
    for name, values in signals.items():
        bad = ~np.isfinite(values)
        if bad.any():
            row, k = np.argwhere(bad)[0]
            raise DataError(f"{path}: {name}[{k + 1}] is not a finite number at data row "
                            f"{row + 1} (time {time[row]:g} s)")
        flat = np.flatnonzero(np.ptp(values, axis=0) == 0.0)
        if flat.size and name != "i_offset":
            raise DataError(f"{path}: {name}[{flat[0] + 1}] is constant "
                            f"({values[0, flat[0]]:g} {SIGNALS[name]}): a channel that "
                            "never changes carries nothing to identify from")
