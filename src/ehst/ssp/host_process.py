"""What the third-party host wrappers (``python -m ehst.ssp.libcosim``, ``... .ecos``) share:
the child process that runs a foreign master, its command line, its CSV and its result.

A child process keeps a crash or a hang of the foreign master out of the caller. The child
writes ``time`` (s) and one column per recorded scalar; :func:`run_host_child` reads it back.
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import time as _time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import numpy as np

from ..archive import ArchiveError, read_member
from .xmlns import q


@dataclass
class HostResult:
    """What a foreign master recorded: ``time`` and one column per scalar, plus wall time."""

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


def run_host_child(module: str, label: str, error: type[Exception], ssp, variables, out_csv,
                   stop_time: float | None, step_size: float | None,
                   timeout: float | None, extra: tuple[str, ...] = ()) -> HostResult:
    """Run ``python -m module SSP --out CSV --variables ...`` and read what it recorded.

    ``label`` names the master in messages; ``error`` is raised with the child's last line
    of stderr (and the FMUs' own last two messages where the master logs them on stdout as
    ``[FMI status=...] message``) if it fails, or if it outlives ``timeout`` s.
    """
    command = [sys.executable, "-m", module, str(ssp), "--out", str(out_csv),
               "--variables", ",".join(variables)]
    if stop_time is not None:
        command += ["--stop-time", repr(float(stop_time))]
    if step_size is not None:
        command += ["--step-size", repr(float(step_size))]
    command += list(extra)
    started = _time.perf_counter()
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as expired:
        raise error(f"{label} did not finish within {timeout} s") from expired
    wall = _time.perf_counter() - started
    if done.returncode != 0:
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        said = [line.split("] ")[-1] for line in done.stdout.splitlines()
                if "[FMI status=" in line]
        last = lines[-1] if lines else f"exit code {done.returncode}"
        raise error("; ".join([last, *said[-2:]]))
    columns, rows = read_csv(out_csv)
    return HostResult(columns, rows, wall)


def read_csv(path) -> tuple[tuple[str, ...], np.ndarray]:
    """(column names without 'time', rows) of a CSV written by :func:`host_main`."""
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


def host_parser(module: str, master: str) -> argparse.ArgumentParser:
    """The child's command line: ``python -m MODULE SSP --out CSV --variables a.x,b.y``."""
    parser = argparse.ArgumentParser(prog=f"python -m {module}",
                                     description=f"run an SSP archive in {master}")
    parser.add_argument("ssp", type=Path)
    parser.add_argument("--out", type=Path, required=True, help="CSV file to write")
    parser.add_argument("--variables", required=True, help="comma-separated component.var")
    parser.add_argument("--stop-time", type=float, default=None, help="s")
    parser.add_argument("--step-size", type=float, default=None, help="s")
    return parser


def host_main(args, prefix: str, error: type[Exception], simulate: Callable) -> int:
    """Run ``simulate(ssp, variables, stop, step)`` -> (columns, rows) for parsed ``args``
    and write the CSV; a failure is one ``PREFIX: error: ...`` line and exit status 1."""
    try:
        stop = args.stop_time if args.stop_time is not None else default_experiment(args.ssp)[0]
        if stop is None:
            raise error("no stop time: give --stop-time or a DefaultExperiment stopTime")
        variables = [v.strip() for v in args.variables.split(",") if v.strip()]
        columns, rows = simulate(args.ssp, variables, stop, args.step_size)
    except (error, OSError, ArchiveError, zipfile.BadZipFile) as failure:
        print(f"{prefix}: error: {failure}", file=sys.stderr)
        return 1
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(["time", *columns])
        writer.writerows([[repr(float(v)) for v in row] for row in rows])
    return 0
