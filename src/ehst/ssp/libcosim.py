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

from pathlib import Path

import numpy as np

from ..errors import EhstError
from .host_process import HostResult, default_experiment, host_main, host_parser, run_host_child

NANOSECONDS = 1_000_000_000


class LibcosimError(RuntimeError, EhstError):
    """libcosim could not load or run the system (the message is libcosim's)."""


def run_libcosim(ssp, variables, out_csv, stop_time: float | None = None,
                 step_size: float | None = None, timeout: float | None = None) -> HostResult:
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
    return run_host_child("ehst.ssp.libcosim", "libcosim", LibcosimError, ssp, variables,
                          out_csv, stop_time, step_size, timeout)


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
    args = host_parser("ehst.ssp.libcosim", "libcosim").parse_args(argv)
    return host_main(args, "libcosim", LibcosimError, _simulate)


if __name__ == "__main__":  # pragma: no cover
    from ..process import exit_without_teardown

    exit_without_teardown(main())
