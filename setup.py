"""The build hooks of ehst's wheel and sdist.

* The repository's ``fmus/`` (the FMU scripts) and ``scenarios/`` (the example scenarios and
  the strong-motion records they play) are copied into the built package as
  ``ehst/data/fmus`` and ``ehst/data/scenarios``, where ``ehst.shipped.shipped_folder`` finds
  them once installed. The top-level folders stay where the project's layout has them; an
  editable install reads them in place (nothing is copied). The sdist carries them through
  MANIFEST.in.
* The git commit the package is built from goes into ``ehst/data/COMMIT`` (and into the
  sdist's ``COMMIT``, for the wheel built from it), so that an installed ehst reports it
  (``ehst --version``, run.json's provenance) as a clone does.

Everything else is in pyproject.toml.
"""

import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.command.sdist import sdist

HERE = Path(__file__).resolve().parent
#: repository folder -> the files of it the package carries (globs, relative to the folder;
#: dotfiles and __pycache__ left out): the folders as they are
SHIPPED = {"fmus": ("**/*",), "scenarios": ("**/*",)}
#: where in the package they go (ehst.shipped.DATA_FOLDER)
TARGET = Path("ehst", "data")
#: the commit's file, in the sdist's root and in the package's data folder
#: (ehst.shipped.COMMIT_FILE)
COMMIT_FILE = "COMMIT"


def shipped_files():
    """(source, path relative to the package's data folder) of every shipped file, sorted."""
    for folder, patterns in SHIPPED.items():
        for pattern in patterns:
            for source in sorted((HERE / folder).glob(pattern)):
                if source.is_file() and not any(part.startswith((".", "__pycache__"))
                                                for part in source.relative_to(HERE).parts):
                    yield source, source.relative_to(HERE)


def source_commit() -> str:
    """The commit of the tree being built, as ehst itself reads it from git (``+dirty`` with
    changes to tracked files), else the one the sdist carries, else empty."""
    sys.path.insert(0, str(HERE / "src"))  # ehst.provenance needs nothing beyond the stdlib
    try:
        from ehst.provenance import ehst_release
    finally:
        sys.path.pop(0)
    commit = ehst_release()["ehst_commit"]
    carried = HERE / COMMIT_FILE
    if commit is None and carried.is_file():
        commit = carried.read_text(encoding="utf-8").strip()
    return commit or ""


class BuildPyWithShippedFiles(build_py):
    """build_py, then the shipped folders and the commit written into the built package."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):  # the source tree is read in place
            return
        for source, relative in shipped_files():
            target = Path(self.build_lib, TARGET, relative)
            self.mkpath(str(target.parent))
            self.copy_file(str(source), str(target), preserve_mode=False)
        Path(self.build_lib, TARGET, COMMIT_FILE).write_text(source_commit() + "\n",
                                                             encoding="utf-8")


class SdistWithCommit(sdist):
    """sdist, with the commit it is made from in its root (no git in an unpacked sdist)."""

    def make_release_tree(self, base_dir, files):
        super().make_release_tree(base_dir, files)
        Path(base_dir, COMMIT_FILE).write_text(source_commit() + "\n", encoding="utf-8")


setup(cmdclass={"build_py": BuildPyWithShippedFiles, "sdist": SdistWithCommit})
