"""The pre-run record check: what the scenario's record needs, and the refusal line."""

from __future__ import annotations

from pathlib import Path

import pytest

from ehst.runs.record_check import demand_lines, record_check, refusal
from ehst.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def test_el_centro_at_its_scale_fits_and_says_the_largest_scale():
    demand = record_check(load_scenario(SCENARIOS / "elcentro.toml"))
    assert demand is not None and demand.fits and refusal(demand) is None
    lines = demand_lines(demand)
    assert lines[0].startswith("record at scale 0.3 needs")
    assert [line.split()[0] for line in lines[1:5]] == ["stroke", "velocity", "force", "valve"]
    # 44.8 mm of the 50 mm end stops on y1 at 0.3: stroke sets the largest scale, 0.3 * 50/44.8
    assert "on y1" in lines[1] and "(stroke)" in lines[-1]
    assert demand.largest_scale == pytest.approx(0.3 * 0.05 / demand.demands[0].peak)


def test_too_strong_a_scale_is_refused_naming_the_limit_and_the_scale_that_fits():
    demand = record_check(load_scenario(SCENARIOS / "elcentro.toml", [("reference.scale", 1.0)]))
    line = refusal(demand)
    assert line is not None and "\n" not in line
    assert "of stroke on y1" in line and "50 mm" in line and f"{demand.largest_scale:.4g}" in line


def test_plant_parameters_of_the_scenario_set_the_limits():
    # a longer stroke on the plant lets the same record through
    demand = record_check(load_scenario(SCENARIOS / "elcentro.toml", [
        ("reference.scale", 1.0), ("plant.stroke", 0.2)]))
    assert demand.fits and demand.demands[0].limit == 0.2


def test_no_record_no_check():
    assert record_check(load_scenario(SCENARIOS / "paper_random.toml")) is None
