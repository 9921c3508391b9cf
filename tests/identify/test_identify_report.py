"""``ehst report`` of an identification folder: the checks, the tables, the scenario."""

from __future__ import annotations

import json

from ehst.lab_report import build_report, write_report

RECORD = {
    "record": "lab.csv", "samples": 8001, "step": 5e-4, "signals": ["i_valve", "x_act"],
    "parameters": {
        "rated_flow": {"estimate": 0.006, "initial": 0.00666667, "unit": "m3/s",
                       "interval95": [0.0059, 0.0061], "identified": True},
        "payload_mass": {"estimate": None, "initial": 1000.0, "unit": "kg",
                         "interval95": None, "identified": False,
                         "note": "not identified: the record has no p_load"}},
    "not_separated": [{"parameters": ["rated_flow", "dead_zone"], "correlation": 0.97}],
    "condition_number": 12.0, "autocorrelation_samples": 3.0,
    "fit_error": {"x_act": [0.01] * 8},
    "validation": {"record": "elcentro.csv", "identified": {"x_act": 0.05},
                   "initial": {"x_act": 0.1}},
}


def test_identification_page(tmp_path):
    (tmp_path / "identification.json").write_text(json.dumps(RECORD))
    (tmp_path / "scenario.toml").write_text("# identified\n")
    report = build_report(tmp_path)
    assert report.kind == "identification"
    assert [(c.name, c.passed) for c in report.checks] == [
        ("rated_flow", True), ("payload_mass", False), ("x_act prediction", False)]
    tables = {t.title: t for t in report.tables}
    rows = tables["Identified parameters"].rows
    assert rows[0][:4] == ["rated_flow", "0.006", "0.0066667", "-10.0 %"]
    assert rows[1][1] == "not identified" and "p_load" in rows[1][6]
    assert any("rated_flow and dead_zone" in note for note in report.notes)
    assert report.scenarios[0].text == "# identified\n"
    html = write_report(tmp_path).read_text()
    assert "Identified parameters" in html and "elcentro.csv" in html
