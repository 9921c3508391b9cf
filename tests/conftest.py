"""Session-wide test settings."""

from __future__ import annotations

import os

import pytest

from ehst.process import exit_without_teardown

_EXIT_STATUS = {"status": 0}


def pytest_sessionfinish(session, exitstatus):
    _EXIT_STATUS["status"] = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """Leave without interpreter teardown, keeping pytest's exit status.

    A test session loads hundreds of FMU shared libraries in one process, some of them plain
    pythonfmu FMUs with the library as pythonfmu writes it, which writes into freed memory
    at exit (see ehst.process and docs/reliability.md).
    Every result is final here, so skip the native teardown. With EHST_TEST_NORMAL_EXIT=1
    the session exits normally (.ci/run does so once for tests/fmus).
    """
    if os.environ.get("EHST_TEST_NORMAL_EXIT") == "1":
        return
    exit_without_teardown(_EXIT_STATUS["status"])
