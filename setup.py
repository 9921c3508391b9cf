"""The build hook of ehst's wheel: the repository's ``fmus/`` (the FMU scripts) and
``scenarios/`` (the example scenarios and the strong-motion records they play) copied into
the built package as ``ehst/data/fmus`` and ``ehst/data/scenarios``, where
``ehst.shipped.shipped_folder`` finds them once installed. The top-level folders stay where
the project's layout has them; an editable install reads them in place (nothing is copied).
The sdist carries them through MANIFEST.in. Everything else is in pyproject.toml.
"""

from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
#: repository folder -> the files of it the package carries (globs, relative to the folder;
#: dotfiles and __pycache__ left out): the folders as they are
SHIPPED = {"fmus": ("**/*",), "scenarios": ("**/*",)}
#: where in the package they go (ehst.shipped.DATA_FOLDER)
TARGET = Path("ehst", "data")


def shipped_files():
    """(source, path relative to the package's data folder) of every shipped file, sorted."""
    for folder, patterns in SHIPPED.items():
        for pattern in patterns:
            for source in sorted((HERE / folder).glob(pattern)):
                if source.is_file() and not any(part.startswith((".", "__pycache__"))
                                                for part in source.relative_to(HERE).parts):
                    yield source, source.relative_to(HERE)


class BuildPyWithShippedFiles(build_py):
    """build_py, then the shipped folders copied into the built package."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):  # the source tree is read in place
            return
        for source, relative in shipped_files():
            target = Path(self.build_lib, TARGET, relative)
            self.mkpath(str(target.parent))
            self.copy_file(str(source), str(target), preserve_mode=False)


setup(cmdclass={"build_py": BuildPyWithShippedFiles})
