"""Where the files ehst ships beside its code are: the FMU scripts (``fmus/``) and the example
scenarios with the strong-motion records they play (``scenarios/``).

In a clone (and its editable install) they are the repository's top-level folders; a wheel or
an sdist carries them inside the package, as ``ehst/data/fmus`` and ``ehst/data/scenarios``
(``setup.py`` maps them there at build time). :func:`shipped_folder` is the one lookup, for
both: the package's copy first, then the source tree's. A built package also holds the git
commit it was built from (:func:`built_from_commit`).
"""

from __future__ import annotations

from pathlib import Path

from .errors import EhstError

__all__ = ["MissingShippedFiles", "built_from_commit", "candidate_folders", "reinstall_hint",
           "shipped_folder"]

PACKAGE_ROOT = Path(__file__).resolve().parent
#: where an installed package holds the shipped folders (``setup.py`` writes them there)
DATA_FOLDER = "data"
#: the file of the data folder holding the commit the package was built from
COMMIT_FILE = "COMMIT"


class MissingShippedFiles(LookupError, EhstError):
    """Files ehst ships with (FMU scripts, scenarios) that cannot be found where it runs."""


def candidate_folders(name: str) -> tuple[Path, Path]:
    """Where the shipped folder ``name`` (``"fmus"``, ``"scenarios"``) may be: inside the
    installed package, then at the top of the source tree ehst is imported from."""
    return PACKAGE_ROOT / DATA_FOLDER / name, PACKAGE_ROOT.parents[1] / name


def reinstall_hint() -> str:
    """What to do when shipped files are missing (one sentence, for an error line)."""
    return ("reinstall ehst from its wheel or sdist (pip install --force-reinstall ehst-*.whl)"
            " or, in a clone, with 'pip install -e .'")


def shipped_folder(name: str, what: str) -> Path:
    """The shipped folder ``name``; MissingShippedFiles naming ``what`` it holds, where it was
    looked for and what to do, if it is in neither place."""
    for folder in candidate_folders(name):
        if folder.is_dir():
            return folder
    looked = " and ".join(f"'{folder}'" for folder in candidate_folders(name))
    raise MissingShippedFiles(f"no {what}: neither {looked} exists (an install that left "
                              f"them out): {reinstall_hint()}")


def built_from_commit() -> str | None:
    """The git commit (``+dirty`` if the tree had changes) a built package was made from, or
    None: a clone, or a build that knew none."""
    try:
        text = (PACKAGE_ROOT / DATA_FOLDER / COMMIT_FILE).read_text(encoding="utf-8").strip()
    except OSError:
        return None
    return text or None
