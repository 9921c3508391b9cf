"""``ehst --version``: the package version, the git commit where known (as run.json's
provenance records them), where ehst is imported from and the Python running it."""

from __future__ import annotations

import argparse
import platform
from pathlib import Path


class VersionAction(argparse.Action):
    """Print :func:`version_line` and exit 0 (computed only when asked: it may run git)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="print ehst's version (and git commit where known) and exit"):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_line())
        parser.exit(0)


def version_line() -> str:
    """``ehst 0.1.0 (commit 9f6c1f8...) from /path/to/ehst (Python 3.11.7)``; no commit part
    where none is known."""
    from .. import __file__ as package_file
    from ..provenance import ehst_release

    release = ehst_release()
    commit = f" (commit {release['ehst_commit']})" if release["ehst_commit"] else ""
    return (f"ehst {release['ehst_version']}{commit} from {Path(package_file).parent} "
            f"(Python {platform.python_version()})")
