"""A specimen FMU not built by ehst (plain pythonfmu, same ports) plugs into the same loop.

The scenario of scenarios/sine.toml on X, shortened, with a one-storey specimen wired as in
scenarios/elcentro_specimen.toml: once the ehst Specimen, once the plain FMU of
``plain_fmus/cosim_plain_specimen.py`` with the same structure. The table must feel both alike.
The loop runs ThreeState: a linear controller carries the small difference of the two (the
ehst specimen's Y storey, which the plain one lacks) through linearly, where AISMC's switching
amplified it to 5e-3 of the specimen's effect on the acceleration (measured).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = Path(__file__).resolve().parent / "plain_fmus" / "cosim_plain_specimen.py"
MASS, FREQUENCY, HEIGHT = 300.0, 8.0, 0.75  # kg, Hz, m: the plain FMU's defaults
STIFFNESS = MASS * (2 * math.pi * FREQUENCY) ** 2

WIRING = """
[[connections]]
from = "plant.pose_true"
to = "specimen.pose"
check_units = CHECK
[[connections]]
from = "plant.vel_true"
to = "specimen.vel"
check_units = CHECK
[[connections]]
from = "specimen.wrench"
to = "plant.f_ext"
check_units = CHECK
"""


@pytest.fixture(scope="module")
def plain_specimen(tmp_path_factory):
    from plain_fmu import build_plain_fmu

    return build_plain_fmu(SCRIPT, tmp_path_factory.mktemp("plain_specimen"))


def scenario(folder: Path, specimen: str | None, check_units: bool = True) -> Path:
    """sine.toml on X at 8 Hz for 0.6 s, with ``specimen`` (a TOML component body) or none;
    ``check_units`` false for an FMU that declares no units (plain pythonfmu)."""
    text = (ROOT / "scenarios" / "sine.toml").read_text()
    text = text.replace("stop_time = 4.0", "stop_time = 0.6")
    text = text.replace('dofs = "X,Y,Z", amplitude = 0.001, frequency = 5.0, fade = 0.5, '
                        'duration = 4.0', 'dofs = "X", amplitude = 0.001, frequency = 8.0, '
                        'fade = 0.2, duration = 0.6')
    text = text.replace('fmu = "Aismc"', 'fmu = "ThreeState"')
    assert "duration = 0.6" in text and "ThreeState" in text
    if specimen is not None:
        wiring = WIRING.replace("CHECK", "true" if check_units else "false")
        text = text.replace("[record]", f"[components.specimen]\n{specimen}\n{wiring}\n[record]")
    path = folder / f"scenario_{len(list(folder.iterdir()))}.toml"
    path.write_text(text)
    return path


def table_acc_x(path: Path) -> np.ndarray:
    result = simulate(resolve_system(load_scenario(path)))
    result.raise_for_failure()
    return result.column("mapping.acc[1]")


def test_a_plain_pythonfmu_specimen_keeps_the_specimen_role(plain_specimen):
    """The ports of ``ehst validate --role specimen``: pose, vel in, wrench out; the plain FMU
    declares no units, which the contract accepts as the master does (the units check of
    ``ehst validate`` still reports them)."""
    from ehst.fmi.fmu_info import contract_problems, read_info

    assert contract_problems(read_info(plain_specimen), "specimen") == []


def test_a_plain_pythonfmu_specimen_loads_the_table_as_the_ehst_one(tmp_path, plain_specimen):
    ehst_specimen = (f'fmu = "Specimen"\nparameters = {{ storeys = 1, mass_1 = {MASS}, '
                     f'height_1 = {HEIGHT}, base_height = 0.0, stiffness_x_1 = {STIFFNESS}, '
                     f'stiffness_y_1 = {STIFFNESS}, gravity = 0.0 }}')
    bare = table_acc_x(scenario(tmp_path, None))
    with_ehst = table_acc_x(scenario(tmp_path, ehst_specimen))
    with_plain = table_acc_x(scenario(tmp_path, f'fmu = "{plain_specimen.as_posix()}"',
                                      check_units=False))
    effect = np.abs(with_ehst - bare).max()
    assert effect > 0.02 * np.abs(bare).max()  # the specimen changes the table's motion
    # the same structure by another hand: the same table motion, up to the ehst specimen's
    # Y storey, which an X-only test barely moves, and rounding
    assert np.abs(with_plain - with_ehst).max() < 1e-4 * effect
