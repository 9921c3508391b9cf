"""The lab report of real output folders (compare and run on the test FMUs): verdicts as
recorded, one self-contained file, every figure embedded, the tables, the provenance."""

from __future__ import annotations

import json
import shlex
import subprocess
from pathlib import Path

import pytest
from page_kit import image_bytes, parse_page

from ehst.files import file_sha256
from ehst.lab_report import build_report, write_report


def page_of(folder):
    html = (folder / "report.html").read_text(encoding="utf-8")
    return html, parse_page(html)


def test_the_banner_holds_every_verdict_of_comparison_json(comparison_folder):
    # guards a verdict inverted or dropped: each axis's TRS check reads as comparison.json
    comparison = json.loads((comparison_folder / "comparison.json").read_text())
    html, page = page_of(comparison_folder)
    shown = {(run, check): result for run, check, result in page.checks}
    expected = {(name, f"TRS band {axis}"): "pass" if spectrum["passed"] else "FAIL"
                for name, metrics in comparison.items()
                for axis, spectrum in metrics["response_spectrum"].items() if spectrum}
    assert len(expected) == 6
    assert {key: shown[key] for key in expected} == expected
    assert set(expected.values()) == {"pass", "FAIL"}  # the gain fails, the delay passes
    assert shown[("CosimGain", "interlocks")] == "pass"
    assert "Verdict: FAIL" in html and "Verdict: PASS" not in html


def test_the_spectrum_table_shows_the_same_verdicts(comparison_folder):
    comparison = json.loads((comparison_folder / "comparison.json").read_text())
    _, page = page_of(comparison_folder)
    title = next(t for t in page.titled if t.startswith("Response spectra"))
    header, *rows = page.titled[title]
    for row in rows:
        for axis in "XYZ":
            passed = comparison[row[0]]["response_spectrum"][axis]["passed"]
            assert row[header.index(f"{axis} TRS/RRS")] == ("pass" if passed else "FAIL")


def test_a_run_whose_checks_all_pass_reads_pass(run_folder):
    html, page = page_of(run_folder)
    assert "Verdict: PASS" in html
    assert [result for _, _, result in page.checks] == ["pass"] * 5  # run, interlocks, X Y Z


def test_the_page_fetches_nothing(comparison_folder):
    # guards an external href or src left in the template: every one is a data: URI or an
    # anchor, no stylesheet link, no script
    _, page = page_of(comparison_folder)
    references = [(tag, attrs[name]) for tag, attrs in page.tags for name in ("src", "href")
                  if name in attrs]
    assert references and all(value.startswith(("data:", "#")) for _, value in references)
    assert not [tag for tag, _ in page.tags if tag in ("link", "script", "iframe", "object")]


def test_every_figure_of_the_folder_is_embedded(comparison_folder):
    # guards a figure not embedded: each PNG byte for byte, each spectrum as SVG
    _, page = page_of(comparison_folder)
    images = [image_bytes(attrs["src"]) for tag, attrs in page.tags if tag == "img"]
    pngs = sorted(comparison_folder.glob("*.png"))
    drawn = [p for p in pngs if not p.name.startswith("response_spectrum_")]
    assert len(drawn) == 15  # 5 figures for each of X, Y, Z
    embedded_pngs = [data for kind, data in images if kind == "image/png"]
    assert sorted(embedded_pngs) == sorted(p.read_bytes() for p in drawn)
    svgs = [data for kind, data in images if kind == "image/svg+xml"]
    assert len(svgs) == 3 and all(b"<svg" in svg and b"RRS" in svg for svg in svgs)


def test_the_paper_tables_are_there_with_their_figures(comparison_folder):
    # default gain k = 2: error = -ref, max |error| on X = 1e-3 * 100 m = 100 mm; the delay:
    # 1 mm (tests/cli/test_cli_commands.py)
    _, page = page_of(comparison_folder)
    assert [t for t in page.titled][:5] == [
        "Table 2. Pose (mm)", "Table 3. Pose error (mm)", "Table 4. Acceleration (m/s^2)",
        "Table 5. Acceleration error (m/s^2)",
        "Frequency response over the reference band (mean |H|, phase delay, mean PSD ratio)"]
    header, *rows = page.titled["Table 3. Pose error (mm)"]
    x_max = header.index("X max (mm)")
    assert {row[0]: row[x_max] for row in rows} == {"CosimGain": "100", "CosimDelay": "1"}


def test_provenance_names_each_fmu_by_its_sha256(comparison_folder):
    outcome = json.loads((comparison_folder / "CosimDelay" / "run.json").read_text())
    recorded = outcome["provenance"]
    controller = outcome["components"]["controller"]["fmu"]
    assert recorded["fmu_sha256"]["controller"] == file_sha256(controller)
    assert recorded["scenario"]["text"].startswith("[simulation]")
    html, _ = page_of(comparison_folder)
    assert file_sha256(controller) in html
    shown = next(p for p in build_report(comparison_folder).provenance if p.run == "CosimDelay")
    rows = dict(shown.rows)
    assert rows["command line"] == shlex.join(recorded["command_line"])  # (pytest's, here)
    assert rows["started at"] == recorded["started_at"]
    assert ("controller", "CosimDelay", file_sha256(controller)) in shown.fmus


def test_a_tripped_run_shows_its_interlock_with_its_time(tmp_path, comparison_folder):
    # the CosimGain run as if an interlock had stopped it at 0.59 s
    folder = tmp_path / "tripped"
    folder.mkdir()
    outcome = json.loads((comparison_folder / "CosimGain" / "run.json").read_text())
    message = "interlock interlocks.limit[0] tripped at t = 0.59 s: controller.y6[6] = 0.708"
    outcome.update(status="interlock", stopped_at=0.59,
                   interlock={"time": 0.59, "message": message})
    (folder / "run.json").write_text(json.dumps(outcome))
    report = build_report(folder)
    assert not report.passed
    assert [(c.name, c.passed) for c in report.checks] == [("run completed", False),
                                                           ("interlocks", False)]
    assert [(e.kind, e.time, e.text) for e in report.events] == [("interlock", 0.59, message)]
    html = (write_report(folder)).read_text()
    assert "0.59" in html and "No figures in the folder" in html


@pytest.mark.parametrize("make, expected", [
    (lambda folder: None, "not an ehst output folder"),
    (lambda folder: (folder / "run.json").write_text("{"), "not readable as JSON"),
    (lambda folder: (folder / "run.json").write_text("[]"), "expected a JSON object"),
    (lambda folder: (folder / "comparison.json").write_text('{"a": 1}'), "are not those of"),
], ids=["empty", "not-json", "not-an-object", "not-a-comparison"])
def test_a_folder_that_is_no_ehst_output_is_one_line_and_exit_2(tmp_path, ehst_cli, make,
                                                                  expected):
    folder = tmp_path / "folder"
    folder.mkdir()
    make(folder)
    before = sorted(folder.iterdir())
    done = ehst_cli("report", folder)
    assert done.code == 2 and len(done.lines) == 1, done.err
    assert done.lines[0].startswith("ehst: error: ") and expected in done.lines[0]
    assert sorted(folder.iterdir()) == before  # nothing written


def test_report_writes_where_asked(comparison_folder, tmp_path, ehst_cli):
    target = tmp_path / "elsewhere.html"
    done = ehst_cli("report", comparison_folder, "-o", target)
    assert done.code == 0 and done.out.strip() == str(target)
    assert target.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_run_report_after_an_interlock_trip(scenario_file, tmp_path, ehst_cli):
    # CosimGain (k = 2): y6[6] = 2 * 6e-3 k beyond 0.7 first at k = 59, t = 0.59 s
    # (tests/cli/test_cli_interlocks.py); the run ends with exit 3 and still gets its report
    path = scenario_file("reference_loop",
                         ["interlocks.limit=[{variable = 'controller.y6', max_abs = 0.7}]"])
    out = tmp_path / "tripped"
    done = ehst_cli("run", path, "--out", out, "--report")
    assert done.code == 3, done.err
    assert str(out / "report.html") in done.err
    html, page = page_of(out)
    assert ("Response", "interlocks", "FAIL") in page.checks and "Verdict: FAIL" in html
    events = next(rows for rows in page.tables if rows and rows[0][:3] == ["Run", "Kind",
                                                                           "Time (s)"])
    # the trip, and metrics.json of the rows before it
    assert [row[1:3] for row in events[1:]] == [["interlock", "0.59"], ["metrics", "0.59"]]


def test_a_tripped_controller_of_a_comparison_is_reported_beside_the_scored_ones(
        tmp_path, comparison_folder):
    # as 'ehst compare' leaves a controller stopped by an interlock: its folder and run.json,
    # no entry in comparison.json
    folder = tmp_path / "cmp"
    comparison = json.loads((comparison_folder / "comparison.json").read_text())
    for name in comparison:
        (folder / name).mkdir(parents=True)
        (folder / name / "run.json").write_bytes((comparison_folder / name / "run.json")
                                                  .read_bytes())
    tripped = json.loads((folder / "CosimGain" / "run.json").read_text())
    tripped.update(status="interlock", interlock={"time": 0.59, "message": "tripped"})
    (folder / "CosimGain" / "run.json").write_text(json.dumps(tripped))
    (folder / "comparison.json").write_text(json.dumps({"CosimDelay": comparison["CosimDelay"]}))
    report = build_report(folder)
    failed = {(c.run, c.name) for c in report.checks if not c.passed}
    assert failed == {("CosimGain", "run completed"), ("CosimGain", "interlocks")}
    table = next(t for t in report.tables if t.title == "Table 3. Pose error (mm)")
    assert [row[0] for row in table.rows] == ["CosimDelay"]


def test_provenance_names_the_commit_of_a_git_checkout(comparison_folder):
    repo = Path(__file__).resolve().parents[2]
    if not (repo / ".git").exists():
        pytest.skip(f"{repo} is not a git checkout: no commit to record")
    head = subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True,
                          text=True, check=True).stdout.strip()
    outcome = json.loads((comparison_folder / "CosimDelay" / "run.json").read_text())
    assert outcome["provenance"]["ehst_commit"].split("+")[0] == head


def test_text_from_the_folder_is_escaped(tmp_path, run_folder):
    # a scenario (or an FMU's warning) is untrusted text: shown as text, never as markup
    folder = tmp_path / "hostile"
    folder.mkdir()
    outcome = json.loads((run_folder / "run.json").read_text())
    outcome["provenance"]["scenario"]["text"] = "</pre><script>alert(1)</script>"
    outcome["warnings"] = ['<img src="http://example.com/x.png">']
    (folder / "run.json").write_text(json.dumps(outcome))
    html = write_report(folder).read_text(encoding="utf-8")
    page = parse_page(html)
    assert not [tag for tag, _ in page.tags if tag in ("script", "img")]
    assert "&lt;/pre&gt;&lt;script&gt;alert(1)&lt;/script&gt;" in html
