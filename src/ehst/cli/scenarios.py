"""``ehst scenarios``: the example scenarios ehst ships (name and one line each), and
``ehst scenarios copy NAME [DIR]``: one of them, with the records it plays, copied out to edit
(:mod:`ehst.scenario.shipped`). ``ehst run NAME`` (and every command taking a scenario) runs a
shipped one by its name where no such file exists."""

from __future__ import annotations

import sys
from pathlib import Path

from .errors import EXIT_OK


def register(subparsers) -> None:
    """Add ``scenarios`` (and ``scenarios copy``) to an argparse subparsers object."""
    scenarios = subparsers.add_parser(
        "scenarios", help="list the example scenarios ehst ships, or copy one out to edit",
        description="Lists the shipped scenarios: run one by its name (ehst run paper_random) "
        "or copy it, with the records it plays, into a folder to edit.")
    scenarios.set_defaults(handler=list_command)
    actions = scenarios.add_subparsers(dest="action", metavar="{list,copy}")
    actions.add_parser("list", help="the shipped scenarios (the default)").set_defaults(
        handler=list_command)
    copy = actions.add_parser("copy", help="copy a shipped scenario and the files it names")
    copy.add_argument("name", help="a shipped scenario's name (see 'ehst scenarios')")
    copy.add_argument("dest", nargs="?", type=Path, default=Path("."), metavar="DIR",
                      help="the folder to copy into (default: the current folder)")
    copy.set_defaults(handler=copy_command)


def list_command(args) -> int:
    """``ehst scenarios``: one line per shipped scenario, name then description."""
    from ..scenario.shipped import describe, shipped_root, shipped_scenarios

    scenarios = shipped_scenarios()
    width = max(map(len, scenarios), default=0)
    for name, path in scenarios.items():
        print(f"{name:<{width}}  {describe(path)}")
    print(f"ehst: note: shipped in {shipped_root()}; 'ehst run NAME' runs one, 'ehst scenarios "
          "copy NAME [DIR]' copies it out to edit", file=sys.stderr)
    return EXIT_OK


def copy_command(args) -> int:
    """``ehst scenarios copy NAME [DIR]``: print each file written (or already there)."""
    from ..scenario.shipped import copy_scenario

    for path, fresh in copy_scenario(args.name, args.dest):
        print(path if fresh else f"{path} (already there, unchanged)")
    return EXIT_OK
