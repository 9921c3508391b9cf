"""Run an SSP archive in libcosim (the Open Simulation Platform's master, via ``libcosimpy``).

:func:`run_libcosim` starts ``python -m ehst.ssp.libcosim`` in a child process, which loads
the archive with libcosim's own SSP reader (``CosimExecution.from_ssp_file``), runs it with
libcosim's fixed-step algorithm, records the requested variables with a time-series observer
and writes them as CSV. A child process keeps a crash or a hang of the foreign master out of
the caller; it is not needed for correctness: libcosimpy calls libcosim through ``ctypes``,
which releases the GIL, so libcosim's worker threads can enter the Python FMUs (each
``fmi2DoStep`` of a pythonfmu FMU takes the GIL with ``PyGILState_Ensure``).

What libcosim does with our archive (libcosim 0.11 as shipped in libcosimpy 0.0.6, read from
its ``ssp_loader.cpp`` / ``ssp_parser.cpp``): the step is the ``osp:FixedStepAlgorithm``
annotation or the one given here; every component's *first* parameter set is applied;
connector units are not read at all (no conversion, no check); components are indexed in
an order of its own (looked up by name here). Its fixed-step algorithm is ehst's ``jacobi``:
every FMU steps, then all outputs are transferred.

libcosimpy 0.0.6 quirk worked around: ``time_series_real_samples`` trims its result by the
number of zero step numbers, which also counts the genuine step 0, so the sample at step 0 is
read on its own and the rest from step 1.

This module needs ``libcosimpy`` (``pip install libcosimpy``, part of ehst's ``test`` extra).
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import time as _time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import numpy as np

from ..archive import ArchiveError, read_member
from ..errors import EhstError
from .xmlns import q

NANOSECONDS = 1_000_000_000


class LibcosimError(RuntimeError, EhstError):
    """libcosim could not load or run the system (the message is libcosim's)."""


@dataclass
class LibcosimResult:
    """What libcosim recorded: ``time`` and one column per scalar, plus the wall time."""

    columns: tuple[str, ...]
    rows: np.ndarray  # column 0: time (s)
    wall_time: float  # s, the whole child process

    def column(self, name: str) -> np.ndarray:
        return self.rows[:, 1 + self.columns.index(name)]

    def vector(self, ref: str) -> np.ndarray:
        """``'component.port'`` as (rows, n) from the columns ``component.port[k]``."""
        index, k = [], 1
        while f"{ref}[{k}]" in self.columns:
            index.append(1 + self.columns.index(f"{ref}[{k}]"))
            k += 1
        if not index:
            return self.rows[:, [1 + self.columns.index(ref)]]
        return self.rows[:, index]


def run_libcosim(ssp, variables, out_csv, stop_time: float | None = None,
                 step_size: float | None = None, timeout: float | None = None) -> LibcosimResult:
    """Run ``ssp`` in libcosim in a child process; return the recorded ``variables``.

    Parameters
    ----------
    ssp : str or Path
        An SSP archive (or a folder holding ``SystemStructure.ssd``).
    variables : iterable of str
        ``component.variable`` names; a vector ``component.port`` stands for all its
        elements ``port[1..n]``.
    out_csv : str or Path
        Where the child writes the samples (``time`` in s, then one column per scalar).
    stop_time : float, optional
        s; default: the SSD's DefaultExperiment stopTime.
    step_size : float, optional
        s; default: the SSD's ``osp:FixedStepAlgorithm`` step.
    timeout : float, optional
        s of wall time before the child is killed.

    Raises
    ------
    LibcosimError
        If libcosim fails (its message) or the child dies.
    """
    command = [sys.executable, "-m", "ehst.ssp.libcosim", str(ssp), "--out", str(out_csv),
               "--variables", ",".join(variables)]
    if stop_time is not None:
        command += ["--stop-time", repr(float(stop_time))]
    if step_size is not None:
        command += ["--step-size", repr(float(step_size))]
    started = _time.perf_counter()
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as error:
        raise LibcosimError(f"libcosim did not finish within {timeout} s") from error
    wall = _time.perf_counter() - started
    if done.returncode != 0:
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        # libcosim logs the FMUs' own messages on stdout: '[FMI status=...] <message>'
        said = [line.split("] ")[-1] for line in done.stdout.splitlines()
                if "[FMI status=" in line]
        last = lines[-1] if lines else f"exit code {done.returncode}"
        raise LibcosimError("; ".join([last, *said[-2:]]))
    columns, rows = read_csv(out_csv)
    return LibcosimResult(columns, rows, wall)


def read_csv(path) -> tuple[tuple[str, ...], np.ndarray]:
    """(column names without 'time', rows) of a CSV written by :func:`main`."""
    with open(path, newline="", encoding="utf-8") as handle:
        reader = csv.reader(handle)
        header = next(reader)
        rows = np.array([[float(v) for v in row] for row in reader], dtype=float)
    return tuple(header[1:]), rows.reshape(-1, len(header))


def default_experiment(ssp) -> tuple[float | None, float | None]:
    """(stopTime, osp baseStepSize) of an archive's or folder's SystemStructure.ssd."""
    ssp = Path(ssp)
    if ssp.is_dir():
        root = ElementTree.parse(ssp / "SystemStructure.ssd").getroot()
    else:
        root = ElementTree.fromstring(read_member(ssp, "SystemStructure.ssd"))
    experiment = root.find(q("ssd", "DefaultExperiment"))
    stop = None if experiment is None or experiment.get("stopTime") is None else float(
        experiment.get("stopTime"))
    step = next((float(s.get("baseStepSize")) for s in root.iter(q("osp", "FixedStepAlgorithm"))),
                None)
    return stop, step


def _simulate(ssp: Path, variables: list[str], stop_time: float, step_size: float | None):
    """In this process: run libcosim, return (columns, rows)."""
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    h = step_size if step_size is not None else default_experiment(ssp)[1]
    if h is None:
        raise LibcosimError("no step size: give --step-size or an osp:FixedStepAlgorithm "
                            "annotation")
    n_steps = round(stop_time / h)
    try:
        execution = CosimExecution.from_ssp_file(str(ssp), step_size=round(h * NANOSECONDS))
    except AssertionError:
        raise LibcosimError(f"libcosim cannot load '{ssp}': {get_last_error_message()}") from None
    observer = CosimObserver.create_time_series(buffer_size=n_steps + 10)
    execution.add_observer(observer)
    columns, series = [], []
    for ref in variables:
        component, _, variable = ref.partition(".")
        index = execution.slave_index_from_instance_name(component)
        if index is None:
            raise LibcosimError(f"'{ref}': libcosim has no component '{component}'")
        references = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
        names = [variable] if variable in references else [
            n for n in sorted(references, key=references.get) if n.startswith(variable + "[")]
        if not names:
            raise LibcosimError(f"'{ref}': component '{component}' has no variable "
                                f"'{variable}'")
        for name in names:
            observer.start_time_series(index, references[name], CosimVariableType.REAL)
            columns.append(f"{component}.{name}")
            series.append((index, references[name]))
    if not execution.simulate_until(round(n_steps * h * NANOSECONDS)):
        raise LibcosimError(f"libcosim stopped: {get_last_error_message()}")
    rows = np.empty((n_steps + 1, 1 + len(series)))
    rows[:, 0] = np.arange(n_steps + 1) * h
    for j, (index, reference) in enumerate(series):
        _, steps0, first = observer.time_series_real_samples(index, reference, 0, 2)
        _, steps, rest = observer.time_series_real_samples(index, reference, 1, n_steps)
        if list(steps0[:1]) != [0] or list(steps) != list(range(1, n_steps + 1)):
            raise LibcosimError(f"'{columns[j]}': libcosim recorded steps "
                                f"{list(steps0[:1]) + list(steps)[:3]}..., expected 0..{n_steps}")
        rows[0, 1 + j] = first[0]
        rows[1:, 1 + j] = rest
    return columns, rows


def main(argv=None) -> int:
    """``python -m ehst.ssp.libcosim SSP --out CSV --variables a.x,b.y [--stop-time T]``."""
    parser = argparse.ArgumentParser(prog="python -m ehst.ssp.libcosim",
                                     description="run an SSP archive in libcosim")
    parser.add_argument("ssp", type=Path)
    parser.add_argument("--out", type=Path, required=True, help="CSV file to write")
    parser.add_argument("--variables", required=True, help="comma-separated component.var")
    parser.add_argument("--stop-time", type=float, default=None, help="s")
    parser.add_argument("--step-size", type=float, default=None, help="s")
    args = parser.parse_args(argv)
    try:
        stop = args.stop_time if args.stop_time is not None else default_experiment(args.ssp)[0]
        if stop is None:
            raise LibcosimError("no stop time: give --stop-time or a DefaultExperiment stopTime")
        variables = [v.strip() for v in args.variables.split(",") if v.strip()]
        columns, rows = _simulate(args.ssp, variables, stop, args.step_size)
    except (LibcosimError, OSError, ArchiveError, zipfile.BadZipFile) as error:
        print(f"libcosim: error: {error}", file=sys.stderr)
        return 1
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(["time", *columns])
        writer.writerows([[repr(float(v)) for v in row] for row in rows])
    return 0


if __name__ == "__main__":  # pragma: no cover
    from ..process import exit_without_teardown

    exit_without_teardown(main())
