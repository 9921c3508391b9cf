"""Output folders of ehst run and compare on the small test FMUs, made once per test run
for the report tests (tests/scenarios/reference_loop.toml: the counter as the reference, a
gain or a one-step delay as the controller)."""

from __future__ import annotations

import pytest
from cosim_testkit import scenario_text

from ehst.cli import main

# response spectra of the 1-s, 100 Hz runs: 1-10 Hz (the Nyquist frequency is 50 Hz); X, Y, Z
# excited (fewer figures to draw)
SPECTRA = ["metrics.response_spectrum=true", "metrics.response_spectrum_frequencies=[1.0, 10.0]",
           "reference.axes=3"]


@pytest.fixture(scope="session")
def report_scenario(tmp_path_factory, test_fmus):
    """reference_loop.toml with response spectra, written once."""
    path = tmp_path_factory.mktemp("report_scenario") / "reference_loop.toml"
    path.write_text(scenario_text("reference_loop", test_fmus, SPECTRA, ()), encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def comparison_folder(tmp_path_factory, test_fmus, report_scenario):
    """``ehst compare`` of CosimGain (k = 2: TRS = 2 RRS, outside the band) and CosimDelay
    (one step behind: inside it), with --report."""
    out = tmp_path_factory.mktemp("report_compare") / "cmp"
    controllers = f"{test_fmus['CosimGain']},{test_fmus['CosimDelay']}"
    assert main(["compare", str(report_scenario), "--controllers", controllers,
                 "--out", str(out), "--report"]) == 0
    return out


@pytest.fixture(scope="session")
def run_folder(tmp_path_factory, test_fmus, report_scenario):
    """``ehst run --report`` with CosimDelay as the controller (every check passes)."""
    out = tmp_path_factory.mktemp("report_run") / "run"
    assert main(["run", str(report_scenario), "--swap",
                 f"controller={test_fmus['CosimDelay']}", "--out", str(out), "--report"]) == 0
    return out
