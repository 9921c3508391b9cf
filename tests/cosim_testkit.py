"""Test FMUs and scenario files shared by the test packages (and benchmarks/).

Scenario templates live in ``tests/scenarios/*.toml``; ``{CosimGain}`` etc. in them become the
built test FMUs' paths, and variations are ``--set NAME.KEY=VALUE`` overrides applied by ehst's
own override code before the file is written.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

from ehst.fmi.build import build_fmu
from ehst.scenario.toml_text import toml_text

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

TESTS = Path(__file__).resolve().parent
SCRIPTS = TESTS / "cosim" / "fmus"
TEMPLATES = TESTS / "scenarios"
MODELS = ("CosimCounter", "CosimGain", "CosimDelay", "CosimIntegrator", "CosimFailer",
          "CosimSpike")


def build_test_fmus(base_temp: Path) -> dict[str, Path]:
    """Model name -> .fmu of every script in tests/cosim/fmus, built once per session folder."""
    out = Path(base_temp) / "cosim_test_fmus"
    built = {model: out / f"{model}.fmu" for model in MODELS}
    if not all(path.exists() for path in built.values()):
        for script in sorted(SCRIPTS.glob("cosim_test_*.py")):
            build_fmu(script, out)
    return built


def fill_fmus(text: str, fmus: dict[str, Path]) -> str:
    """``text`` dedented, with ``{CosimGain}`` etc. replaced by the built FMUs' paths."""
    body = textwrap.dedent(text)
    for model, path in fmus.items():
        body = body.replace("{" + model + "}", path.as_posix())
    return body


def write_scenario(folder: Path, text: str, fmus: dict[str, Path], name="scenario.toml") -> Path:
    """Write a scenario; ``{CosimGain}`` etc. in ``text`` become the built FMUs' paths."""
    target = Path(folder) / name
    target.write_text(fill_fmus(text, fmus), encoding="utf-8")
    return target


def template_text(template: str) -> str:
    """The text of ``tests/scenarios/TEMPLATE.toml``."""
    return (TEMPLATES / f"{template}.toml").read_text(encoding="utf-8")


def scenario_text(template: str, fmus: dict[str, Path], overrides=(), swaps=()) -> str:
    """The TOML of a template (a name in tests/scenarios, or TOML text if it holds a newline)
    with ``--set`` ``overrides`` (and ``--swap`` ``swaps``) applied as ``ehst run`` applies
    them; problems (an override naming no component) raise."""
    from ehst.scenario.overrides import apply_overrides

    text = template if "\n" in template else template_text(template)
    raw = tomllib.loads(fill_fmus(text, fmus))
    problems: list = []
    apply_overrides(raw, overrides, swaps, problems, {})
    if problems:
        raise ValueError(f"{template}: {problems}")
    return toml_text(raw)


#: a counter feeding a gain, recording the gain's output: the smallest valid scenario (the
#: FMU names are filled in by write_scenario)
COUNTER_GAIN_SCENARIO = template_text("counter_gain")
