"""What a path in a scenario means: one rule, for FMU files and string parameters alike.

A value names a file when it holds a path separator (``/`` or ``\\``), or, for a component's
``fmu``, ends in ``.fmu``; every other string is a plain value (a built-in FMU's name,
``"random"``, ``"X,Y,Z"``), whatever files exist. A relative file name is relative to the
folder of the scenario file (in the file and in ``--set`` values alike); ``--swap`` FMU
paths, typed at a prompt, are relative to the current folder. Whether the file exists is
checked by what reads it (the loader for an FMU, the FMU for its own data files). A
command's scenario argument is a file where one exists, else the name of a scenario ehst
ships (:func:`ehst.scenario.shipped.scenario_file`), whose own file names resolve against
where it is shipped.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["is_fmu_path", "names_a_file", "scenario_path"]


def names_a_file(text: str) -> bool:
    """True if the string ``text`` is a file name (it holds a path separator)."""
    return "/" in text or "\\" in text


def is_fmu_path(text: str) -> bool:
    """True if ``text`` names an .fmu file rather than a built-in model."""
    return text.lower().endswith(".fmu") or names_a_file(text)


def scenario_path(text: str, base_dir: Path) -> Path:
    """The absolute path a file name ``text`` of a scenario in ``base_dir`` means."""
    return (Path(base_dir) / text).resolve()
