"""``ehst identify DATA --scenario SCENARIO --out DIR [--parameters NAME,...] [--columns MAP]
[--validate DATA2]``: the plant's parameters from a lab's recorded test.

Writes, in DIR, ``identification.json`` (per parameter: estimate, initial, unit, interval95,
what the data could not separate; the fit's normalised error per signal and actuator),
``scenario.toml`` (SCENARIO with the estimates in its plant component) and
``identification_fit.png``; with ``--validate``, the prediction errors of the identified and
the initial table on DATA2 in identification.json. Bad data: one line, exit code 2, DIR left
empty (docs/identification.md).
"""

from __future__ import annotations

import time
from pathlib import Path

from ..files import write_json
from ..folder_lock import folder_lock
from ..scenario.shipped import scenario_file
from .errors import EXIT_OK, UsageError


def register(subparsers) -> None:
    """Add ``identify`` to an argparse subparsers object."""
    from ..identify.parameters import DEFAULT_PARAMETERS

    cmd = subparsers.add_parser("identify", help="identify the plant's parameters from a "
                                "recorded test")
    cmd.add_argument("data", type=Path, metavar="DATA", help="recorded test (CSV: time, "
                     "i_valve[1..8] and x_act, a_act, p_load, f_act where recorded)")
    cmd.add_argument("--scenario", type=scenario_file, required=True, help="scenario file "
                     "(or a shipped scenario's name) whose plant component gives the initial "
                     "values")
    cmd.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    cmd.add_argument("--parameters", default=",".join(DEFAULT_PARAMETERS), metavar="NAME,...",
                     help="plant parameters to identify (default: "
                     f"{','.join(DEFAULT_PARAMETERS)})")
    cmd.add_argument("--columns", default=None, metavar="SIGNAL=COLUMN,...",
                     help="a lab's column names: COLUMN[k] (or COLUMN with {k}) holds "
                     "SIGNAL of actuator k")
    cmd.add_argument("--validate", type=Path, default=None, metavar="DATA2",
                     help="a second recorded test: prediction error of the identified and "
                     "the initial table")
    cmd.set_defaults(handler=identify_command)


def _initial(scenario_file: Path):
    """(scenario, plant component name, PlantParameters of that component)."""
    from ..identify.scenario_file import plant_component
    from ..physics.parameters import PARAMETER_SPECS, PlantParameters, validate
    from ..scenario import load_scenario

    scenario = load_scenario(scenario_file)
    try:
        plant = plant_component(scenario)
    except ValueError as error:
        raise UsageError(f"--scenario: {error}") from None
    given = scenario.component(plant).parameters
    values = {k: float(v) for k, v in given.items() if k in PARAMETER_SPECS}
    return scenario, plant, validate(PlantParameters(**values))


def identify_command(args) -> int:
    """``ehst identify``: 0, or 2 (one line) on bad data or options."""
    from ..identify.data import parse_column_map, read_recorded_test
    from ..identify.figures import fit_figure
    from ..identify.identification import estimated_parameters, identify, prediction_errors
    from ..identify.scenario_file import identified_scenario_text

    names = [n.strip() for n in args.parameters.split(",") if n.strip()]
    if not names:
        raise UsageError("--parameters: expected at least one parameter name")
    columns = parse_column_map(args.columns)
    scenario, plant, initial = _initial(args.scenario)
    args.out.mkdir(parents=True, exist_ok=True)
    with folder_lock(args.out):
        test = read_recorded_test(args.data, columns)
        held_out = read_recorded_test(args.validate, columns) if args.validate else None
        began = time.perf_counter()
        result = identify(test, initial, names)
        identified = estimated_parameters(result, initial)
        result["scenario"] = str(args.scenario.resolve())
        result["plant_component"] = plant
        if held_out is not None:
            result["validation"] = {
                "record": held_out.source,
                "identified": prediction_errors(held_out, identified),
                "initial": prediction_errors(held_out, initial)}
        result["wall_time_s"] = time.perf_counter() - began
        estimates = {n: e["estimate"] for n, e in result["parameters"].items()
                     if e["identified"]}
        note = (f"ehst identify: {args.scenario.name} with the plant parameters identified "
                f"from {args.data.name}\n(identification.json beside this file gives "
                "intervals and what could not be identified)")
        (args.out / "scenario.toml").write_text(
            identified_scenario_text(args.scenario, plant, estimates, note))
        figure = fit_figure(args.out / "identification_fit.png", test, identified, initial)
        write_json(args.out / "identification.json", result)
    for name, entry in result["parameters"].items():
        shown = (f"{entry['estimate']:.6g}" if entry["identified"]
                 else "not identified")
        print(f"{name}: {shown} {entry['unit']} (initial {entry['initial']:.6g})")
    for path in (args.out / "identification.json", args.out / "scenario.toml", figure):
        print(path)
    return EXIT_OK
