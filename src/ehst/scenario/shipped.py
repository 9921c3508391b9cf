"""The example scenarios ehst ships, by name: what a command's scenario argument means,
listing them, and copying one out to edit.

A shipped scenario's name is its path in ``scenarios/`` without ``.toml``: ``paper_random``,
``faults/stuck_valve``. The folder is :func:`ehst.shipped.shipped_folder` ``("scenarios")``:
the clone's ``scenarios/``, or ``ehst/data/scenarios`` of an installed package, records
included, so a shipped scenario's relative file names (``records/...``) resolve against
where it lies (:func:`ehst.scenario.paths.scenario_path`). A command's scenario argument is
a file where one exists, else a shipped scenario's name (:func:`scenario_file`).
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from ..errors import EhstError
from ..files import tomllib
from ..shipped import MissingShippedFiles, shipped_folder
from .paths import names_a_file, scenario_path

__all__ = ["CopyError", "copy_scenario", "describe", "find_shipped", "scenario_file",
           "scenario_files", "shipped_root", "shipped_scenarios"]

#: longest one-line description :func:`describe` gives (characters)
DESCRIPTION_WIDTH = 72


class CopyError(ValueError, EhstError):
    """A shipped scenario that cannot be copied (unknown name, a different file in the way)."""


def shipped_root() -> Path:
    """The folder of the shipped scenarios (MissingShippedFiles if there is none)."""
    return shipped_folder("scenarios", "example scenarios")


def shipped_scenarios() -> dict[str, Path]:
    """Name (``paper_random``, ``faults/stuck_valve``) -> file of every shipped scenario,
    top-level ones first, each group sorted."""
    root = shipped_root()
    files = sorted(root.glob("*.toml")) + sorted(root.glob("*/*.toml"))
    return {path.relative_to(root).with_suffix("").as_posix(): path for path in files}


def find_shipped(name: str) -> Path | None:
    """The file of the shipped scenario ``name`` (``.toml`` optional), or None."""
    name = name.replace("\\", "/").removesuffix(".toml")
    return shipped_scenarios().get(name)


def scenario_file(text: str) -> Path:
    """What a command's scenario argument ``text`` means (an argparse ``type``): the file
    ``text`` where one exists, else the shipped scenario of that name (``paper_random``,
    ``faults/stuck_valve.toml``; also where a folder of that name exists, as ``--out
    paper_random`` makes), else ``Path(text)`` for the loader to report; a bare name (no
    folder, no suffix) that is neither is refused here, pointing at ``ehst scenarios``."""
    path = Path(text)
    if path.is_file():
        return path
    try:
        shipped = find_shipped(text)
    except MissingShippedFiles:
        shipped = None
    if shipped is not None:
        return shipped
    if not names_a_file(text) and not path.suffix:
        raise argparse.ArgumentTypeError(f"no file '{text}' and no shipped scenario of that "
                                         "name ('ehst scenarios' lists them)")
    return path


def describe(path: Path) -> str:
    """One line about the scenario ``path``: the first sentence of its leading comment,
    cut at a word to :data:`DESCRIPTION_WIDTH` characters (``...`` marks a cut)."""
    words = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        text = line.strip()
        if not text.startswith("#") or (words and text == "#"):
            break
        words += text.lstrip("#").split()
    sentence = " ".join(words)
    end = sentence.find(". ")
    sentence = sentence if end < 0 else sentence[:end + 1]
    if len(sentence) <= DESCRIPTION_WIDTH:
        return sentence
    return sentence[:DESCRIPTION_WIDTH - 3].rsplit(" ", 1)[0] + "..."


def scenario_files(path: Path, root: Path) -> list[Path]:
    """The scenario ``path`` and every existing file under ``root`` its values name (the
    records it plays, any .fmu), sorted: what a copy of it needs."""
    raw = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    found = {Path(path).resolve()}
    for value in _strings(raw):
        if names_a_file(value):
            target = scenario_path(value, Path(path).parent)
            if target.is_file() and target.is_relative_to(root.resolve()):
                found.add(target)
    return sorted(found)


def _strings(value):
    """Every string in a parsed TOML value, however nested."""
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict):
        for item in value.values():
            yield from _strings(item)
    elif isinstance(value, list):
        for item in value:
            yield from _strings(item)


def copy_scenario(name: str, dest: Path) -> list[tuple[Path, bool]]:
    """Copy the shipped scenario ``name`` and the files it names into ``dest``, at the same
    places relative to each other as shipped (``dest/elcentro.toml``,
    ``dest/records/elcentro-1940/...``), so its relative file names keep working.

    Returns ``(path written, True)`` per file, ``(path, False)`` for one already there with
    the same bytes. CopyError, before anything is written, for an unknown name or a
    different file in the way.
    """
    path = find_shipped(name)
    if path is None:
        raise CopyError(f"no shipped scenario '{name}' ('ehst scenarios' lists them)")
    root = shipped_root().resolve()
    plan = [(source, Path(dest) / source.relative_to(root))
            for source in scenario_files(path, root)]
    for source, target in plan:
        if target.exists() and (not target.is_file()
                                or target.read_bytes() != source.read_bytes()):
            raise CopyError(f"'{target}' exists and is not the shipped file: remove it, or "
                            "copy into another folder")
    done = []
    for source, target in plan:
        fresh = not target.exists()
        if fresh:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, target)
        done.append((target, fresh))
    return done
