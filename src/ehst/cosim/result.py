"""The outcome of a co-simulation run: :class:`RunResult` (rows, read lazily from the row
spool) and :class:`RunFailure` (where an FMU failed)."""

from __future__ import annotations

import enum
from dataclasses import asdict, dataclass

import numpy as np

from .errors import InterlockError, SimulationError
from .instance import LogMessage
from .interlocks import InterlockTrip
from .spool import ArrayRows

__all__ = ["Outcome", "RunFailure", "RunResult"]


class Outcome(enum.Enum):
    """How a run ended: the one answer every command reads (its value is run.json's
    ``status``)."""

    COMPLETED = "completed"  # reached its stop time
    INTERLOCK = "interlock"  # an interlock tripped (RunResult.interlock says which)
    INTERRUPTED = "interrupted"  # a stop request (a signal) ended it (RunResult.stopped_by)
    FAILED = "failed"  # an FMU failed (RunResult.failure says where)


@dataclass(frozen=True)
class RunFailure:
    """Where a run stopped: the time, the component, the FMI call, its status, its log."""

    time: float
    component: str
    model: str
    function: str
    status: str
    messages: tuple[str, ...]

    def describe(self) -> str:
        """One line: when, who, which call, which status, and what the FMU said about it."""
        said = f": {self.reason}" if self.messages else " (the FMU logged nothing)"
        return (f"at t = {self.time:.6g} s, component '{self.component}' ({self.model}) "
                f"{self.function} returned {self.status}{said}")


    @property
    def reason(self) -> str:
        """The FMU's own last message, on one line (pythonfmu's generic 'Fatal py exception'
        wrapper is skipped when the slave logged its reason before it)."""
        own = [m for m in self.messages if not m.startswith("Fatal py exception")]
        return " ".join((own or list(self.messages) or [""])[-1].split())


class RunResult:
    """Recorded rows and the outcome of a run.

    The rows live in a row spool on disk (:mod:`ehst.cosim.spool`) and are read lazily, one
    column at a time: :attr:`time`, :meth:`column` and :meth:`vector` load only what they
    return, so a long run's result costs no memory until asked. :attr:`rows` loads every row
    at once (for small runs and tests). A spool that belongs to the result (a temporary
    folder) is removed by :meth:`close` (``with simulate(...) as result:``), when the result
    is garbage-collected, or at exit.

    Parameters
    ----------
    columns : tuple of str
        Recorded scalars, without ``time``.
    rows : ndarray or ColumnSpool
        (rows, 1 + len(columns)) in memory (column 0: time), or a spool on disk.
    """

    def __init__(self, columns, rows, steps: int, wall_time: float,
                 failure: RunFailure | None = None, messages: tuple[LogMessage, ...] = (),
                 stopped_by: str | None = None, interlock: InterlockTrip | None = None,
                 steps_run: int | None = None, outcome: Outcome | None = None):
        self.columns = tuple(columns)
        self._store = rows if hasattr(rows, "read") else ArrayRows(rows)
        self.steps = steps  # communication steps completed
        # steps this call of simulate stepped (fewer than ``steps`` after a resume)
        self.steps_run = steps if steps_run is None else steps_run
        self.wall_time = wall_time  # s
        self.failure = failure
        self.messages = tuple(messages)
        self.stopped_by = stopped_by  # why a stop was requested (e.g. "SIGINT"), if it was
        self.interlock = interlock  # the interlock that stopped the run, if one did
        self.outcome = outcome if outcome is not None else (
            Outcome.FAILED if failure is not None else Outcome.INTERLOCK if interlock
            else Outcome.INTERRUPTED if stopped_by else Outcome.COMPLETED)

    def __enter__(self) -> RunResult:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Remove the result's temporary row spool (the rows can no longer be read)."""
        self._store.close()

    @property
    def ok(self) -> bool:
        """True if no FMU failed and no interlock tripped (a stop request is ok)."""
        return self.outcome in (Outcome.COMPLETED, Outcome.INTERRUPTED)

    @property
    def complete(self) -> bool:
        """True if the run reached its stop time (no failure, no trip, no stop request)."""
        return self.outcome is Outcome.COMPLETED

    @property
    def row_count(self) -> int:
        """Rows recorded."""
        return self._store.row_count

    @property
    def rows(self) -> np.ndarray:
        """Every row as one (rows, 1 + columns) array: loads the whole run into memory."""
        return self._store.read(range(1 + len(self.columns)))

    @property
    def time(self) -> np.ndarray:
        """The recorded times (s), loaded from the spool."""
        return self._store.read_column(0)

    def column(self, name: str) -> np.ndarray:
        """One recorded scalar, e.g. ``'plant.x_act[3]'`` (loaded from the spool)."""
        return self._store.read_column(1 + self._index(name))

    def columns_of(self, ref: str) -> tuple[str, ...]:
        """The column names of ``'component.port'``: itself for a scalar, else its elements
        ``ref[1]``, ``ref[2]``, ...; KeyError if it was not recorded."""
        if ref in self.columns:
            return (ref,)
        names, k = [], 1
        while f"{ref}[{k}]" in self.columns:
            names.append(f"{ref}[{k}]")
            k += 1
        if not names:
            raise KeyError(f"'{ref}' was not recorded")
        return tuple(names)

    def vector(self, ref: str) -> np.ndarray:
        """A recorded vector ``'component.port'`` as (rows, n), or a scalar as (rows, 1)."""
        return self._store.read([1 + self._index(name) for name in self.columns_of(ref)])

    def _index(self, name: str) -> int:
        try:
            return self.columns.index(name)
        except ValueError:
            raise KeyError(f"'{name}' was not recorded") from None

    def trip_json(self) -> dict | None:
        """The trip as JSON (its fields and its one-line message), or None."""
        trip = self.interlock
        return None if trip is None else {**asdict(trip), "message": trip.describe()}

    def raise_for_failure(self) -> None:
        """Raise :class:`SimulationError` if the run failed, :class:`InterlockError` (one)
        if an interlock tripped."""
        if self.failure is not None:
            raise SimulationError(self.failure)
        if self.interlock is not None:
            raise InterlockError(self.interlock)
