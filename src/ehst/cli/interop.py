"""``ehst`` commands on FMUs and SSP archives: ``build`` (and ``--cross-check DIR``),
``export-ssp``, ``export-fmu``, ``info`` and ``validate``.

Exit codes as ``ehst``: 0 done; 1 problems found (``validate``) or a failure (``build``); 2 a
usage or input error (a scenario that does not check, a file that is no FMU).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..errors import EhstError
from ..process import print_error, report_input_error
from ..runs.loading import load_any
from ..scenario.shipped import scenario_file
from .errors import EXIT_FAILED, EXIT_OK, EXIT_USAGE


def register_build(subparsers) -> None:
    """Add ``build`` to an argparse subparsers object."""
    build = subparsers.add_parser("build", help="build every FMU of fmus/")
    build.add_argument("--out", default="build/fmus", type=Path,
                       help="output folder (default build/fmus)")
    build.add_argument("--cross-check", default=None, type=Path, metavar="DIR",
                       help="also write FMI cross-check references (<Model>_ref.csv, _in.csv, "
                            "_ref.opt) into DIR")
    build.set_defaults(handler=build_command)


def add_export_overrides(parser) -> None:
    """--set and --swap of the export commands, applied to the scenario before it is written."""
    parser.add_argument("--set", action="append", default=[], metavar="NAME.KEY=VALUE",
                        dest="overrides", help="override a value before export")
    parser.add_argument("--swap", action="append", default=[], metavar="NAME=FMU",
                        help="replace a component's FMU before export")


def register(subparsers) -> None:
    """Add ``export-ssp``, ``export-fmu``, ``info`` and ``validate`` to an argparse
    subparsers object."""
    from ..fmi.fmu_info import CONTRACTS

    export = subparsers.add_parser("export-ssp", help="write a scenario as an SSP 1.0 archive")
    export.add_argument("scenario", type=scenario_file,
                        help="scenario TOML file (or .ssp/.ssd, or a shipped scenario's name)")
    export.add_argument("-o", "--output", type=Path, default=None,
                        help="archive to write (default <scenario name>.ssp)")
    add_export_overrides(export)
    export.set_defaults(handler=export_ssp_command)
    container = subparsers.add_parser("export-fmu", help="write a scenario as one FMU "
                                      "(an FMU container of its FMUs)")
    container.add_argument("scenario", type=scenario_file,
                           help="scenario TOML file (or .ssp/.ssd, or a shipped scenario's name)")
    container.add_argument("-o", "--output", type=Path, default=None,
                           help="FMU to write (default <scenario name>.fmu)")
    container.add_argument("--expose", default="", metavar="COMP.PARAM,...",
                           help="parameters made settable from the host")
    container.add_argument("--parallel", action="store_true",
                           help="parallel mode (ehst's jacobi) instead of sequential")
    add_export_overrides(container)
    container.set_defaults(handler=export_fmu_command)
    info = subparsers.add_parser("info", help="list an FMU's ports, parameters and units")
    info.add_argument("fmu", help=".fmu file, or a built-in FMU's name (e.g. Sensor), as a "
                      "scenario's fmu = ... names it")
    info.add_argument("--json", action="store_true", help="print JSON instead of a table")
    info.set_defaults(handler=info_command)
    validate = subparsers.add_parser("validate", help="check FMUs (fmpy and ehst checks)")
    validate.add_argument("fmus", nargs="*",
                          help=".fmu files or built-in FMU names (default: every built-in "
                          "FMU)")
    validate.add_argument("--role", default=None, choices=tuple(CONTRACTS),
                          help="check this port contract (default: the built-in model's own)")
    validate.set_defaults(handler=validate_command)


def export_ssp_command(args) -> int:
    """``ehst export-ssp SCENARIO -o system.ssp``: print the archive's path."""
    from ..ssp import export_ssp

    try:
        scenario = load_any(args.scenario, args.overrides, args.swap)
        out = args.output if args.output is not None else Path(args.scenario.stem + ".ssp")
        print(export_ssp(scenario, out))
    except (EhstError, OSError) as error:
        return report_input_error(error)
    return 0


def export_fmu_command(args) -> int:
    """``ehst export-fmu SCENARIO -o loop.fmu``: print the order, the delayed links and the
    FMU's path."""
    from ..ssp.container import export_fmu

    expose = [name.strip() for name in args.expose.split(",") if name.strip()]
    try:
        scenario = load_any(args.scenario, args.overrides, args.swap)
        out = args.output if args.output is not None else Path(args.scenario.stem + ".fmu")
        plan = export_fmu(scenario, out, expose, sequential=not args.parallel)
    except (EhstError, OSError) as error:
        return report_input_error(error)
    for line in plan.describe():
        print(line)
    print(out)
    return 0


def info_command(args) -> int:
    """``ehst info FMU``: ports, parameters, units, defaults, descriptions."""
    from ..fmi.build import BuildError
    from ..fmi.fmu_info import NotAnFmuError, format_info, info_dict, read_info

    try:
        info = read_info(fmu_file(args.fmu))
    except (NotAnFmuError, BuildError) as error:
        print_error(str(error))
        return EXIT_USAGE
    print(json.dumps(info_dict(info), indent=2) if args.json else format_info(info))
    return 0


def fmu_file(given: str) -> Path:
    """The .fmu file ``given`` names: itself, or the built-in FMU of that name (built on
    demand), the way a scenario's ``fmu = ...`` is read (:func:`ehst.scenario.paths.is_fmu_path`);
    BuildError for an unknown name."""
    from ..fmi.build import builtin_fmu
    from ..scenario.paths import is_fmu_path

    return Path(given) if is_fmu_path(given) else builtin_fmu(given)


def validate_command(args) -> int:
    """``ehst validate [FMU...]``: one ``OK`` line or the problems per FMU; 1 if any."""
    from ..fmi.build import BuildError, builtin_fmu, fmu_scripts
    from ..fmi.fmu_info import NotAnFmuError, validation_problems

    try:
        paths = ([fmu_file(given) for given in args.fmus]
                 or [builtin_fmu(model) for model in fmu_scripts()])
    except BuildError as error:
        print_error(str(error))
        return EXIT_FAILED
    failed = False
    for path in paths:
        try:
            problems = validation_problems(path, getattr(args, "role", None))
        except NotAnFmuError as error:
            print_error(str(error))
            return EXIT_USAGE
        if problems:
            failed = True
            print(f"{path}: {len(problems)} problem(s)")
            for problem in problems:
                print(f"  {problem}")
        else:
            print(f"{path}: OK")
    return EXIT_FAILED if failed else EXIT_OK


def build_command(args) -> int:
    """``ehst build [--out DIR] [--cross-check DIR]``: print the FMUs (and folders) written."""
    from ..fmi import build

    try:
        paths = build.build_all(args.out)
        folders = cross_check(args.cross_check, paths) if args.cross_check else []
    except build.BuildError as error:
        print_error(str(error))
        return EXIT_FAILED
    for path in [*paths, *folders]:
        print(path)
    if not build.has_native_loader():
        print("ehst: note: no C compiler ($CC or cc) or no FMI headers: these FMUs load in "
              "Python hosts only (docs/external-tools.md, 'What the host needs')",
              file=sys.stderr)
    return EXIT_OK


def cross_check(out_dir, fmus=None) -> list[Path]:
    """``ehst build --cross-check DIR``: write the FMI cross-check layout of every FMU
    (``fmus`` if given, e.g. the ones just built; else the built-in FMUs) under
    ``out_dir``; return the model folders."""
    from ..fmi.crosscheck import cross_check as write

    return write(out_dir, fmus)
