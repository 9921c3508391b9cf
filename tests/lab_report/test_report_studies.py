"""The report of a sweep (a real one on the test FMUs, in this process) and of a drive
iteration (an ``iteration.json`` as ``ehst iterate`` writes it); the templates in the wheel."""

from __future__ import annotations

import fnmatch
import json
from pathlib import Path

from page_kit import parse_page

from ehst.cli import main
from ehst.files import tomllib
from ehst.lab_report import build_report, write_report

REPO = Path(__file__).resolve().parents[2]


def axes(rms, worst, outside, pga, passed):
    return {"rms_acc_error_pct": rms, "trs_worst_pct": worst, "trs_outside_pct": outside,
            "pga_ratio": pga, "passed": passed}


# X fails first and passes last; Z passes first and fails last: the verdict is the last's
ITERATIONS = {"iterations": [
    {"iteration": 0, "axes": {"X": axes(35.0, -42.0, 60.0, 0.7, False),
                              "Z": axes(5.0, 8.0, 0.0, 0.98, True)}},
    {"iteration": 1, "axes": {"X": axes(12.0, -15.0, 10.0, 0.9, False),
                              "Z": axes(6.0, 9.5, 0.0, 0.97, True)}},
    {"iteration": 2, "axes": {"X": axes(4.0, -6.0, 0.0, 0.99, True),
                              "Z": axes(9.0, 31.0, 2.0, 1.1, False)}},
]}


def test_an_iteration_is_judged_by_its_last_step_and_shows_its_convergence(tmp_path):
    (tmp_path / "iteration.json").write_text(json.dumps(ITERATIONS))
    report = build_report(tmp_path)
    assert [(c.name, c.passed) for c in report.checks] == [("drive iteration X", True),
                                                           ("drive iteration Z", False)]
    assert not report.passed
    page = parse_page(write_report(tmp_path).read_text(encoding="utf-8"))
    header, *rows = page.titled["Drive iteration: convergence per axis"]
    assert [row[0] for row in rows] == ["0", "1", "2"]
    verdicts = [(row[header.index("X verdict")], row[header.index("Z verdict")]) for row in rows]
    assert verdicts == [("FAIL", "pass"), ("FAIL", "pass"), ("pass", "FAIL")]
    assert [row[header.index("X acc RMS error (%)")] for row in rows] == ["35", "12", "4"]


def test_a_sweep_shows_each_run_with_its_verdict(tmp_path, report_scenario):
    # the gain k = 1: the response is the reference (TRS = RRS, inside the band); k = 2: TRS =
    # 2 RRS, +100 %, outside
    out = tmp_path / "sweep"
    assert main(["sweep", str(report_scenario), "--param", "controller.k=1,2",
                 "--workers", "0", "--out", str(out)]) == 0
    report = build_report(out)
    assert report.kind == "sweep"
    trs = {(c.run, c.name): c.passed for c in report.checks if c.name.startswith("TRS")}
    assert trs == {(f"run {run}", f"TRS band {axis}"): run == 0
                   for run in (0, 1) for axis in "XYZ"}
    page = parse_page(write_report(out).read_text(encoding="utf-8"))
    header, *rows = page.titled["Sweep: 2 runs"]
    k = header.index("controller.k")
    assert [(row[k], row[header.index("X TRS")]) for row in rows] == [("1", "pass"),
                                                                     ("2", "FAIL")]


def test_the_templates_are_package_data_of_the_wheel():
    # guards a template left out of a non-editable install: every file of the templates
    # folder matches a package-data pattern of pyproject.toml
    config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = config["tool"]["setuptools"]["package-data"]["ehst.lab_report"]
    folder = REPO / "src" / "ehst" / "lab_report"
    files = [p.relative_to(folder).as_posix() for p in (folder / "templates").iterdir()]
    assert "templates/report.html.j2" in files
    assert [f for f in files if not any(fnmatch.fnmatch(f, p) for p in patterns)] == []
