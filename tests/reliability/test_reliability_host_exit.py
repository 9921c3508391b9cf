"""Hosts that ran ehst FMUs exit normally: no heap corruption at process exit.

Each process is a host program with nothing of ehst imported (ehst.fmi.host_exit): fmpy
runs EhstPlant, Aismc, Reference and DofMapping one after the other, every run raising once
the FMU is initialized (an ``output_interval`` given as a string, caught by the host), so
every FMU stays instantiated until the interpreter and the C library tear the process down.
With pythonfmu's unrepaired Linux library every such exit writes into a freed heap block once
per FMU library; whether glibc notices ("corrupted double-linked list", status 134) depends on
the process's heap layout (from 0 of 60 to 3 of 90 processes, docs/reliability.md). This
count is a host's view; the write itself is checked deterministically by
tests/fmus/test_exit_patch.py. Each run must exit with status 0.
"""

from __future__ import annotations

import pytest

from ehst.fmi.build import builtin_fmu, has_native_loader
from ehst.fmi.host_exit import FMPY_SEQUENCE, run_host

pytestmark = pytest.mark.subprocess

PROCESSES = 20


def test_twenty_fmpy_hosts_that_raise_mid_run_all_exit_with_status_zero():
    fmus = [builtin_fmu(name) for name in FMPY_SEQUENCE]
    runs = run_host("fmpy-raise", PROCESSES, jobs=2, fmus=fmus, stop_time=0.05)
    assert len(runs.statuses) == PROCESSES
    assert runs.statuses == [0] * PROCESSES, (
        f"{runs.failures} of {PROCESSES} hosts did not exit cleanly ({runs.aborts} SIGABRT); "
        f"last: {runs.last_error}")


def test_a_host_whose_program_fails_is_counted():
    # the count must see a failing host: the same program without its FMU files raises
    fmus = [builtin_fmu("DofMapping").with_name("missing.fmu")]
    runs = run_host("fmpy", 2, jobs=2, fmus=fmus, stop_time=0.01)
    assert runs.failures == 2 and runs.aborts == 0
    assert "missing.fmu" in runs.last_error or "No such file" in runs.last_error


def test_native_hosts_exit_with_status_zero():
    # a C host holds no Python: the FMUs' loader starts one, pythonfmu never owns it, and
    # the process ends through the C library's exit with four pythonfmu libraries loaded
    if not has_native_loader():
        pytest.skip("no C compiler: the FMUs were built without the native loader")
    fmus = [builtin_fmu(name) for name in FMPY_SEQUENCE]
    runs = run_host("native", 10, jobs=2, fmus=fmus, stop_time=0.01)
    assert runs.statuses == [0] * 10, runs.last_error
