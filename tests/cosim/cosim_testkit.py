"""Shared by tests/cosim and tests/cli: build the test FMUs once, write scenario files."""

from __future__ import annotations

import textwrap
from pathlib import Path

from ehst.fmi.build import build_fmu

SCRIPTS = Path(__file__).resolve().parent / "fmus"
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


def write_scenario(folder: Path, text: str, fmus: dict[str, Path], name="scenario.toml") -> Path:
    """Write a scenario; ``{CosimGain}`` etc. in ``text`` become the built FMUs' paths."""
    body = textwrap.dedent(text)
    for model, path in fmus.items():
        body = body.replace("{" + model + "}", path.as_posix())
    target = Path(folder) / name
    target.write_text(body, encoding="utf-8")
    return target


#: a counter feeding a gain, recording the gain's output: the smallest valid scenario (the
#: FMU names are filled in by write_scenario)
COUNTER_GAIN_SCENARIO = """
[simulation]
stop_time = 0.01
step_size = 0.001
[components.src]
fmu = "{CosimCounter}"
[components.g]
fmu = "{CosimGain}"
[[connections]]
from = "src.y"
to = "g.u"
[record]
variables = ["g.y"]
"""
