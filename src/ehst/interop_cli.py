"""``ehst`` subcommands for third-party tools: ``export-ssp``, ``export-fmu``, ``info``,
``validate``, and the
``--cross-check DIR`` option of ``ehst build``.

Wiring into ``ehst.cli``: call :func:`register` on the subparsers object; each subcommand
sets ``args.handler`` to a function ``handler(args) -> int`` (the exit code) that reports its
own errors as ``ehst: error: ...`` lines. ``ehst build --cross-check DIR`` calls
:func:`cross_check`.

Exit codes as ``ehst``: 0 done; 1 problems found (``validate``) or a failure; 2 a usage or
input error (a scenario that does not check, a file that is no FMU).

``python -m ehst.interop_cli ...`` (:func:`main`) runs these subcommands and passes every
other one to ``ehst.cli.main`` with ``.ssp``/``.ssd`` files accepted by ``run``/``compare``:
the same command line as ``ehst`` once these are wired there.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

from .cosim.errors import CosimError, ScenarioError
from .process import print_error, report_input_error

COMMANDS = ("export-ssp", "export-fmu", "info", "validate")


def register(subparsers) -> None:
    """Add ``export-ssp``, ``info`` and ``validate`` to an argparse subparsers object."""
    export = subparsers.add_parser("export-ssp", help="write a scenario as an SSP 1.0 archive")
    export.add_argument("scenario", type=Path, help="scenario TOML file (or .ssp/.ssd)")
    export.add_argument("-o", "--output", type=Path, default=None,
                        help="archive to write (default <scenario name>.ssp)")
    export.add_argument("--set", action="append", default=[], metavar="NAME.KEY=VALUE",
                        dest="overrides", help="override a value before export")
    export.add_argument("--swap", action="append", default=[], metavar="NAME=FMU",
                        help="replace a component's FMU before export")
    export.set_defaults(handler=export_ssp_command)
    container = subparsers.add_parser("export-fmu", help="write a scenario as one FMU "
                                      "(an FMU container of its FMUs)")
    container.add_argument("scenario", type=Path, help="scenario TOML file (or .ssp/.ssd)")
    container.add_argument("-o", "--output", type=Path, default=None,
                           help="FMU to write (default <scenario name>.fmu)")
    container.add_argument("--expose", default="", metavar="COMP.PARAM,...",
                           help="parameters made settable from the host")
    container.add_argument("--parallel", action="store_true",
                           help="parallel mode (ehst's jacobi) instead of sequential")
    container.add_argument("--set", action="append", default=[], metavar="NAME.KEY=VALUE",
                           dest="overrides", help="override a value before export")
    container.add_argument("--swap", action="append", default=[], metavar="NAME=FMU",
                           help="replace a component's FMU before export")
    container.set_defaults(handler=export_fmu_command)
    info = subparsers.add_parser("info", help="list an FMU's ports, parameters and units")
    info.add_argument("fmu", type=Path, help=".fmu file")
    info.add_argument("--json", action="store_true", help="print JSON instead of a table")
    info.set_defaults(handler=info_command)
    validate = subparsers.add_parser("validate", help="check FMUs (fmpy and ehst checks)")
    validate.add_argument("fmus", type=Path, nargs="*",
                          help=".fmu files (default: every built-in FMU)")
    validate.add_argument("--role", default=None,
                          choices=("plant", "mapping", "reference", "controller",
                                   "stabilizer"),
                          help="check this port contract (default: the built-in model's own)")
    validate.set_defaults(handler=validate_command)


def export_ssp_command(args) -> int:
    """``ehst export-ssp SCENARIO -o system.ssp``: print the archive's path."""
    from .ssp import export_ssp, load_any

    try:
        scenario = load_any(args.scenario, args.overrides, args.swap)
        out = args.output if args.output is not None else Path(args.scenario.stem + ".ssp")
        print(export_ssp(scenario, out))
    except (ScenarioError, CosimError, OSError) as error:
        return report_input_error(error)
    return 0


def export_fmu_command(args) -> int:
    """``ehst export-fmu SCENARIO -o loop.fmu``: print the order, the delayed links and the
    FMU's path."""
    from .fmi.container import ContainerExportError, export_fmu
    from .ssp import load_any

    expose = [name.strip() for name in args.expose.split(",") if name.strip()]
    try:
        scenario = load_any(args.scenario, args.overrides, args.swap)
        out = args.output if args.output is not None else Path(args.scenario.stem + ".fmu")
        plan = export_fmu(scenario, out, expose, sequential=not args.parallel)
    except (ScenarioError, CosimError, ContainerExportError, OSError) as error:
        return report_input_error(error)
    for line in plan.describe():
        print(line)
    print(out)
    return 0


def info_command(args) -> int:
    """``ehst info FMU``: ports, parameters, units, defaults, descriptions."""
    from .fmi.inspect import NotAnFmuError, format_info, info_dict, read_info

    try:
        info = read_info(args.fmu)
    except NotAnFmuError as error:
        print_error(str(error))
        return 2
    print(json.dumps(info_dict(info), indent=2) if args.json else format_info(info))
    return 0


def validate_command(args) -> int:
    """``ehst validate [FMU...]``: one ``OK`` line or the problems per FMU; 1 if any."""
    from .fmi.build import BuildError, builtin_fmu, fmu_scripts
    from .fmi.inspect import NotAnFmuError, validation_problems

    try:
        paths = list(args.fmus) or [builtin_fmu(model) for model in fmu_scripts()]
    except BuildError as error:
        print_error(str(error))
        return 1
    failed = False
    for path in paths:
        try:
            problems = validation_problems(path, getattr(args, "role", None))
        except NotAnFmuError as error:
            print_error(str(error))
            return 2
        if problems:
            failed = True
            print(f"{path}: {len(problems)} problem(s)")
            for problem in problems:
                print(f"  {problem}")
        else:
            print(f"{path}: OK")
    return 1 if failed else 0


def cross_check(out_dir, fmus=None) -> list[Path]:
    """``ehst build --cross-check DIR``: write the FMI cross-check layout of every FMU
    (``fmus`` if given, e.g. the ones just built; else the built-in FMUs) under
    ``out_dir``; return the model folders."""
    from .fmi.crosscheck import cross_check as write

    return write(out_dir, fmus)


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise _UsageError(message)


class _UsageError(ValueError):
    pass


@contextlib.contextmanager
def _ssp_aware_cli():
    """ehst.cli with ``load_scenario`` reading .ssp/.ssd too (until cli.py does it)."""
    from . import cli
    from .ssp import load_any

    original = cli.load_scenario
    cli.load_scenario = load_any
    try:
        yield cli
    finally:
        cli.load_scenario = original


def _build_with_cross_check(argv: list[str]) -> int:
    parser = _Parser(prog="ehst build")
    parser.add_argument("--out", default="build/fmus", type=Path)
    parser.add_argument("--cross-check", type=Path, required=True)
    args = parser.parse_args(argv)
    from .fmi.build import BuildError, build_all

    try:
        paths = build_all(args.out)
    except BuildError as error:
        print_error(str(error))
        return 1
    for path in paths:
        print(path)
    for folder in cross_check(args.cross_check, paths):
        print(folder)
    return 0


def main(argv=None) -> int:
    """``python -m ehst.interop_cli COMMAND ...``: see the module docstring."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv and argv[0] in COMMANDS:
            parser = _Parser(prog="ehst")
            register(parser.add_subparsers(dest="command", required=True,
                                           parser_class=_Parser))
            args = parser.parse_args(argv)
            return args.handler(args)
        if argv and argv[0] == "build" and any(a.startswith("--cross-check") for a in argv):
            return _build_with_cross_check(argv[1:])
    except _UsageError as error:
        print_error(f"{error} (see 'ehst {argv[0]} --help')")
        return 2
    except SystemExit as done:  # --help
        return int(done.code or 0)
    with _ssp_aware_cli() as cli:
        return cli.main(argv)


if __name__ == "__main__":  # pragma: no cover
    from .process import exit_without_teardown

    exit_without_teardown(main())
