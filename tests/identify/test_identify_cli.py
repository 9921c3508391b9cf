"""``ehst identify`` on good and bad records: the files it writes, the one-line errors."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from identify_kit import recorded_test, write_csv

from ehst.physics.parameters import PlantParameters
from ehst.scenario import load_scenario

REPO_SCENARIO = "scenarios/lab_random.toml"


@pytest.fixture(scope="module")
def record():
    truth = PlantParameters(bulk_modulus=6.3e8, payload_mass=1100.0, dead_zone=0.008)
    return recorded_test(truth, duration=1.0, seed=3)


def _bad(record, tmp_path, change):
    data = {k: np.array(v, copy=True) for k, v in record.items()}
    signals = change(data) or ("i_valve", "x_act", "p_load")
    return write_csv(tmp_path / "bad.csv", data, signals=signals)


def _drop_time_row(d):
    d["time"][100] = d["time"][99]


def _nan(d):
    d["x_act"][50, 2] = np.nan


def _constant(d):
    d["p_load"][:, 5] = 1.0e6


def _short(d):
    for k in d:
        d[k] = d[k][:150]


BAD = {
    "missing i_valve": (lambda d: ("x_act", "p_load"), r"no column i_valve\[1\]"),
    "time not increasing": (_drop_time_row, "time does not increase at data row 101"),
    "NaN": (_nan, r"x_act\[3\] is not a finite number at data row 51"),
    "constant channel": (_constant, r"p_load\[6\] is constant"),
    "too short": (_short, "150 samples, too short"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_data_one_line_exit_2_folder_left_empty(case, record, tmp_path, ehst_cli):
    change, message = BAD[case]
    path = _bad(record, tmp_path, change)
    out = tmp_path / "out"
    done = ehst_cli("identify", path, "--scenario", REPO_SCENARIO, "--out", out)
    assert done.code == 2
    assert len(done.lines) == 1 and done.lines[0].startswith("ehst: error: ")
    assert re.search(message, done.lines[0])
    assert out.is_dir() and list(out.iterdir()) == []


def test_two_components_recording_a_signal_is_ambiguous(record, tmp_path, ehst_cli):
    data = {"time": record["time"], "plant.i_valve": record["i_valve"],
            "plant.x_act": record["x_act"], "truth.x_act": record["x_act"]}
    path = write_csv(tmp_path / "two.csv", data,
                     signals=("plant.i_valve", "plant.x_act", "truth.x_act"))
    done = ehst_cli("identify", path, "--scenario", REPO_SCENARIO, "--out", tmp_path / "o")
    assert done.code == 2
    assert "2 columns could be x_act[1] (plant.x_act[1], truth.x_act[1])" in done.lines[0]


def test_unknown_parameter_and_bad_column_map(record, tmp_path, ehst_cli):
    path = write_csv(tmp_path / "r.csv", record)
    done = ehst_cli("identify", path, "--scenario", REPO_SCENARIO, "--out", tmp_path / "o",
                    "--parameters", "bulk_modulus,area")
    assert done.code == 2 and "'area' cannot be identified" in done.lines[0]
    done = ehst_cli("identify", path, "--scenario", REPO_SCENARIO, "--out", tmp_path / "o",
                    "--columns", "stroke=LVDT")
    assert done.code == 2 and "expected SIGNAL=COLUMN" in done.lines[0]


def test_lab_columns_and_prefixes_give_the_same_identification(record, tmp_path, ehst_cli):
    prefixed = write_csv(tmp_path / "p.csv", record, prefix="plant.")
    renamed = {"time": record["time"], "cmd": record["i_valve"], "lvdt": record["x_act"],
               "dp": record["p_load"], "acc": record["a_act"]}
    lab = write_csv(tmp_path / "lab.csv", renamed, signals=("cmd", "lvdt", "dp", "acc"))
    results = []
    for path, extra in ((prefixed, ()), (lab, ("--columns",
                                               "i_valve=cmd,x_act=lvdt,p_load=dp,a_act=acc"))):
        out = tmp_path / path.stem
        done = ehst_cli("identify", path, "--scenario", REPO_SCENARIO, "--out", out,
                        "--parameters", "rated_flow,dead_zone", *extra)
        assert done.code == 0, done.err
        results.append(json.loads((out / "identification.json").read_text()))
    assert results[0]["parameters"] == results[1]["parameters"]
    assert results[0]["signals"] == results[1]["signals"] == ["a_act", "i_valve", "p_load",
                                                              "x_act"]


def test_identified_scenario_holds_the_estimates_and_the_rest(record, tmp_path, ehst_cli):
    path = write_csv(tmp_path / "r.csv", record)
    out = tmp_path / "out"
    done = ehst_cli("identify", path, "--scenario", REPO_SCENARIO, "--out", out,
                    "--parameters", "rated_flow,dead_zone,bulk_modulus")
    assert done.code == 0, done.err
    result = json.loads((out / "identification.json").read_text())
    written, original = load_scenario(out / "scenario.toml"), load_scenario(REPO_SCENARIO)
    plant = written.component("plant").parameters
    for name in ("rated_flow", "dead_zone", "bulk_modulus"):
        assert plant[name] == result["parameters"][name]["estimate"]
    assert plant["payload_mass"] == 1100.0  # not identified: as the scenario says
    assert written.connections == original.connections
    assert written.record == original.record and written.metrics == original.metrics
    assert (out / "identification_fit.png").stat().st_size > 10_000
