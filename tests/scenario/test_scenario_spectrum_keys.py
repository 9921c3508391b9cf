"""The [metrics] response-spectrum keys: defaults, values, and one problem line per bad one."""

from __future__ import annotations

from pathlib import Path

import pytest

from ehst.scenario import load_scenario
from ehst.scenario.errors import ScenarioError

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def metrics(*overrides):
    return load_scenario(SCENARIOS / "elcentro.toml", list(overrides)).metrics


def test_record_scenario_asks_for_the_default_spectra_and_paper_scenario_does_not():
    spec = metrics()
    assert spec.response_spectrum and spec.response_spectrum_damping == 0.05
    assert spec.response_spectrum_frequencies == (1.0, 33.0)
    assert spec.response_spectrum_band == (-10.0, 30.0)
    assert not load_scenario(SCENARIOS / "paper_random.toml").metrics.response_spectrum


def test_values_are_taken():
    spec = metrics(("metrics.response_spectrum_damping", 0.02),
                   ("metrics.response_spectrum_frequencies", [0.5, 50.0]),
                   ("metrics.response_spectrum_band", [-15.0, 15.0]))
    assert spec.response_spectrum_damping == 0.02
    assert spec.response_spectrum_frequencies == (0.5, 50.0)
    assert spec.response_spectrum_band == (-15.0, 15.0)


def test_a_spectrum_key_alone_switches_them_on():
    spec = load_scenario(SCENARIOS / "paper_random.toml",
                         [("metrics.response_spectrum_damping", 0.05)]).metrics
    assert spec.response_spectrum


@pytest.mark.parametrize("key, value, expected", [
    ("response_spectrum_damping", 0.0, "in (0, 1)"),
    ("response_spectrum_damping", 1.0, "in (0, 1)"),
    ("response_spectrum_damping", True, "in (0, 1)"),
    ("response_spectrum_frequencies", [33.0, 1.0], "0 < min < max"),
    ("response_spectrum_frequencies", [5.0, 5.0], "0 < min < max"),
    ("response_spectrum_frequencies", [1.0, 1500.0], "Nyquist"),
    ("response_spectrum_frequencies", [1.0], "[min, max]"),
    ("response_spectrum_band", [30.0, -10.0], "low <= 0 <= high"),
    ("response_spectrum_band", [5.0, 30.0], "low <= 0 <= high"),
    ("response_spectrum", "yes", "true or false"),
])
def test_bad_value_gets_one_line_naming_the_key(key, value, expected):
    with pytest.raises(ScenarioError) as caught:
        metrics((f"metrics.{key}", value))
    text = str(caught.value)
    assert f"metrics.{key}" in text and expected in text and "\n" not in text
