"""Before a record is played: what it needs of the table, against the table's limits.

:func:`record_check` finds the scenario's built-in ``Reference`` component playing a record
and the built-in ``EhstPlant`` it drives, builds the same drive signal the FMU will (from
the component parameters, defaults as the FMU's) and the plant's parameters, and returns
the :class:`~ehst.control.record_demand.RecordDemand`. The scenario's ``[interlocks]``
limits on the plant's ``x_act``, ``v_act`` or ``f_act`` (a whole vector, every actuator)
replace the plant's stroke, velocity or force limit where they are tighter: a record the
interlock would stop is refused before it starts. :func:`demand_lines` words it for the
terminal; :func:`refusal` is the one-line reason not to start, or None.

A built-in ``Specimen`` whose ``wrench`` drives the plant's ``f_ext`` adds its reaction to
the actuator forces: with M q'' = J^T f + Q_g + f_ext the actuators supply M q'' - f_ext,
f_ext the specimen's wrench for the record's table motion
(:func:`~ehst.physics.specimen_spectrum.wrench_history`, given to
:func:`~ehst.control.record_demand.record_demand`). Stroke, velocity and the reported
acceleration are the record's own.
"""

from __future__ import annotations

import dataclasses

from ..control.record_demand import RecordDemand, record_demand
from ..control.reference import ReferenceParameters, ReferenceSignal
from ..physics.parameters import PlantParameters
from ..physics.specimen import parameters_from_settings
from ..physics.specimen_spectrum import wrench_history

_UNITS = {"stroke": ("mm", 1e3), "velocity": ("m/s", 1.0), "force": ("kN", 1e-3),
          "valve flow": ("L/min", 6e4)}
#: plant output -> the demand an interlock limit on it tightens
_INTERLOCKED = {"x_act": "stroke", "v_act": "velocity", "f_act": "force"}
_LIMIT_TEXT = {"stroke": "end stops at +-{limit}",
               "velocity": "no-load valve limit {limit}",
               "force": "stall force A Ps {limit}",
               "valve flow": "fully open valve at that load {limit}"}


def reference_parameters(values) -> ReferenceParameters:
    """ReferenceParameters from a Reference component's parameter values (as the FMU reads
    them: ``dofs`` a comma-separated string, ``duration`` 0 for none, empty record paths)."""
    names = {f.name for f in dataclasses.fields(ReferenceParameters)}
    kwargs = {k: v for k, v in values.items() if k in names}
    if isinstance(kwargs.get("dofs"), str):
        kwargs["dofs"] = tuple(d.strip() for d in kwargs["dofs"].split(",") if d.strip())
    if kwargs.get("duration") is not None and float(kwargs["duration"]) <= 0:
        kwargs["duration"] = None
    for axis in "xyz":
        key = f"record_{axis}"
        if key in kwargs:
            kwargs[key] = str(kwargs[key]) or None
    return ReferenceParameters(**kwargs)


def record_check(scenario, specimen: bool = True) -> RecordDemand | None:
    """The demand of the scenario's record on its plant, or None without a played record;
    with the reaction of the specimen on the table (:func:`specimen_on_table`) unless
    ``specimen`` is false.

    Raises the reference's or the plant's ValueError (a bad parameter, an unreadable record)
    as the FMU would.
    """
    reference = next((c for c in scenario.components if c.builtin == "Reference"
                      and c.parameters.get("signal") == "record"), None)
    if reference is None:
        return None
    plant = _plant(scenario)
    fields = {f.name for f in dataclasses.fields(PlantParameters)}
    params = PlantParameters().with_values(**{
        k: float(v) for k, v in (plant.parameters.items() if plant else ()) if k in fields})
    tighter = interlock_limits(scenario, plant.name) if plant is not None else {}
    signal = ReferenceSignal(reference_parameters(reference.parameters))
    on_table = specimen_on_table(scenario, plant.name) if specimen and plant else None
    if on_table is None:
        return record_demand(signal, params, tighter=tighter)
    structure = parameters_from_settings(dict(on_table.parameters))
    return record_demand(signal, params, tighter=tighter,
                         wrench=lambda pose, acc, dt: wrench_history(structure, pose, acc, dt))


def _plant(scenario):
    """The scenario's built-in ``EhstPlant`` component, or None."""
    return next((c for c in scenario.components if c.builtin == "EhstPlant"), None)


def carries_specimen(scenario) -> bool:
    """True when a built-in ``Specimen`` drives the scenario's built-in plant's ``f_ext``
    (the record check then adds its reaction)."""
    plant = _plant(scenario)
    return plant is not None and specimen_on_table(scenario, plant.name) is not None


def specimen_on_table(scenario, plant: str):
    """The built-in ``Specimen`` component whose ``wrench`` drives ``plant``'s ``f_ext``,
    or None."""
    specimens = {c.name: c for c in scenario.components
                 if (c.builtin or "").lower() == "specimen"}
    for conn in scenario.connections:
        if (conn.source.component in specimens and conn.target.component == plant
                and conn.source.variable.split("[")[0] == "wrench"
                and conn.target.variable.split("[")[0] == "f_ext"):
            return specimens[conn.source.component]
    return None


def interlock_limits(scenario, plant: str) -> dict:
    """Demand name -> (the tightest |limit| in SI, the interlock's key) of the scenario's
    enabled ``[interlocks]`` limits on component ``plant``'s x_act, v_act or f_act."""
    found: dict = {}
    if not scenario.interlocks.enabled:
        return found
    for limit in scenario.interlocks.limits:
        name = _INTERLOCKED.get(limit.variable.variable)
        if limit.variable.component != plant or name is None:
            continue
        bound = max(0.0, min(-limit.low, limit.high))
        if bound < found.get(name, (float("inf"), ""))[0]:
            found[name] = (bound, limit.key)
    return found


def demand_lines(demand: RecordDemand, bare: RecordDemand | None = None) -> list[str]:
    """What the record needs at its scale against each limit, and the largest scale;
    ``bare``: the demand without the specimen on the table, whose force peak the force
    line compares (``(specimen included: +x kN)``)."""
    lines = [f"record at scale {demand.scale:g} needs (limits from the plant parameters):"]
    for d in demand.demands:
        unit, k = _UNITS[d.name]
        limit = (f"interlock {d.source} at +-{k * d.limit:.4g} {unit}" if d.source else
                 _LIMIT_TEXT[d.name].format(limit=f"{k * d.limit:.4g} {unit}"))
        verdict = "ok" if d.fits else "TOO MUCH"
        lines.append(f"  {d.name:11s} {k * d.peak:10.4g} {unit:6s} on {d.actuator}  "
                     f"({limit}: {100 * d.peak / d.limit:.0f} %, {verdict})"
                     + _specimen_share(d, bare))
    acc = ", ".join(f"{a} {v:.3g}" for a, v in zip("XYZ", demand.peak_acceleration[:3],
                                                   strict=True))
    lines.append(f"  acceleration {acc} m/s2 peak (limited by the force)")
    lines.append(f"  largest scale that fits: {demand.largest_scale:.4g} ({demand.limiting})")
    return lines


def _specimen_share(d, bare: RecordDemand | None) -> str:
    """`` (specimen included: +x kN)`` on the force line when ``bare`` is given."""
    if bare is None or d.name != "force":
        return ""
    without = next(b for b in bare.demands if b.name == "force")
    return f" (specimen included: {1e-3 * (d.peak - without.peak):+.1f} kN)"


def refusal(demand: RecordDemand) -> str | None:
    """One line naming the limit the record exceeds at its scale and the scale that fits."""
    worst = demand.first_exceeded()
    if worst is None:
        return None
    unit, k = _UNITS[worst.name]
    beyond = (f"the interlock {worst.source}'s" if worst.source else "the table's")
    return (f"the record at scale {demand.scale:g} needs {k * worst.peak:.4g} {unit} of "
            f"{worst.name} on {worst.actuator}, beyond {beyond} {k * worst.limit:.4g} "
            f"{unit}: the largest scale that fits is {demand.largest_scale:.4g} "
            f"(set reference.scale)")
