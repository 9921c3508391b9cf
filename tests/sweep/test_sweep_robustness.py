"""The robustness study's table and figure from hand-written sweep.csv files."""

import csv

import numpy as np
from numpy.testing import assert_allclose

from ehst.sweep.robustness import main, markdown_table, pose_error_series, study_tables

COLUMNS = ["run", "controller.fmu", "plant.dead_zone", "pose_error.X.rms", "pose_error.Y.rms",
           "pose_error.Z.rms", "status", "wall_time_s", "error", "key"]


def _write(folder, rows):
    folder.mkdir(parents=True)
    with open(folder / "sweep.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(COLUMNS)
        writer.writerows(rows)


def _study(tmp_path):
    _write(tmp_path / "dead_zone", [
        [0, "Aismc", 0.01, 2e-6, 3e-6, 4e-6, "completed", 1.0, "", "a"],
        [1, "Aismc", 0.005, 1e-6, 1e-6, 1e-6, "completed", 1.0, "", "b"],
        [2, "Smc", 0.005, 5e-6, 6e-6, 7e-6, "completed", 1.0, "", "c"],
        [3, "Smc", 0.01, "", "", "", "failed", 1.0, "boom", "d"],
    ])
    return study_tables(tmp_path)


def test_series_are_sorted_by_value_per_controller(tmp_path):
    tables = _study(tmp_path)
    assert list(tables) == ["plant.dead_zone"]
    series = pose_error_series(tables["plant.dead_zone"], "plant.dead_zone")
    values, rms = series["Aismc"]
    assert_allclose(values, [0.005, 0.01])
    assert_allclose(rms["Z"], [1e-6, 4e-6])
    assert np.isnan(series["Smc"][1]["X"][1])  # the failed run


def test_markdown_table_in_micrometres(tmp_path):
    text = markdown_table(_study(tmp_path))
    assert "| plant.dead_zone | Aismc | Smc |" in text
    assert "| 0.005 | 1.00 / 1.00 / 1.00 | 5.00 / 6.00 / 7.00 |" in text
    assert "| 0.01 | 2.00 / 3.00 / 4.00 | failed / failed / failed |" in text


def test_cli_writes_the_figure(tmp_path, capsys):
    _study(tmp_path / "study")
    png = tmp_path / "fig.png"
    assert main([str(tmp_path / "study"), "--png", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "Aismc" in capsys.readouterr().out
    assert main([str(tmp_path / "nothing")]) == 2
