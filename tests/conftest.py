"""Session-wide test settings and the fixtures shared by every test package."""

from __future__ import annotations

import os

import pytest
from cli_kit import CliRun, run_ehst
from cosim_testkit import build_test_fmus, scenario_text, write_scenario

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


@pytest.fixture(scope="session")
def test_fmus(tmp_path_factory):
    """Model name -> .fmu of the small test FMUs of tests/cosim/fmus (CosimCounter,
    CosimGain, ...), built once per session."""
    return build_test_fmus(tmp_path_factory.getbasetemp())


@pytest.fixture
def scenario_file(tmp_path, test_fmus):
    """Factory: ``scenario_file(template, overrides=(), name=..., swaps=())`` -> the path of a
    written scenario.

    ``template`` names a file of tests/scenarios (without ``.toml``); ``overrides`` are
    ``--set``-style ``"NAME.KEY=VALUE"`` strings and ``swaps`` ``--swap``-style
    ``"COMPONENT=FMU"`` strings, applied by ehst's own override code and written into the file
    (so problems name the file, as they would for a hand-written one). A ``template`` holding
    a newline is TOML text; without overrides it is written as it is (for malformed or
    hostile files).
    """
    def make(template, overrides=(), name="scenario.toml", swaps=()):
        if "\n" in template and not overrides and not swaps:
            return write_scenario(tmp_path, template, test_fmus, name)
        target = tmp_path / name
        target.write_text(scenario_text(template, test_fmus, overrides, swaps), encoding="utf-8")
        return target

    return make


@pytest.fixture
def run_scenario(scenario_file):
    """Factory: ``run_scenario(template, overrides=(), **simulate_options)`` -> the result of
    ``simulate`` on the scenario ``scenario_file(template, overrides)``."""
    from ehst.cosim import resolve_system, simulate
    from ehst.scenario import load_scenario

    def run(template, overrides=(), **options):
        return simulate(resolve_system(load_scenario(scenario_file(template, overrides))),
                        **options)

    return run


@pytest.fixture
def ehst_cli(capsys):
    """Factory: ``ehst_cli(*args, subprocess=False, cwd=None)`` -> :class:`CliRun` of the
    ``ehst`` command: ``main(args)`` in this process (stdout and stderr captured), or with
    ``subprocess=True`` ``python -m ehst.cli ARGS`` as a child process (mark such tests
    ``subprocess``)."""
    def run(*args, subprocess=False, cwd=None, timeout=120.0):
        argv = [str(a) for a in args]
        if subprocess:
            done = run_ehst(*argv, cwd=cwd, timeout=timeout)
            return CliRun(done.returncode, done.stdout, done.stderr)
        from ehst.cli import main

        capsys.readouterr()  # only what this command prints
        code = main(argv)
        printed = capsys.readouterr()
        return CliRun(code, printed.out, printed.err)

    return run
