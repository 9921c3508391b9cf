"""The round-trip loop delay a controller sees, from the wiring, the algorithm and its latency.

A controller FMU with a ``loop_delay_steps`` parameter compensates that many communication
steps between the sampling of a measurement and the step whose valve current it changes.
Where the scenario leaves it unset, :func:`with_loop_delays` computes it and sets it:

* ``gauss-seidel``: every output is evaluated from the inputs of the same communication
  point in dependency order, so the wiring adds nothing: the delay is the controller's own
  ``latency_steps`` (L);
* ``jacobi``: every output is read before any input is written, so each direct-feedthrough
  FMU on the loop adds one step: the delay is L plus the number of direct-feedthrough hops
  round the loop, from the controller's outputs through the other FMUs back to its
  measurement inputs, and through the controller itself when it has direct feedthrough
  (L = 0). The paper loop: mapping, controller, mapping: 3 steps.

The controllers also take ``measurement_delay_steps``, the steps by which the measurement is
older than the reference when both arrive: under jacobi, the direct-feedthrough hops between
the last state on the loop (the plant) and the measurement inputs (the mapping: 1; with a
``Sensor``: 2), less those between a state and the reference inputs (0: the Reference drives
them itself); 0 under gauss-seidel. It is set the same way, where the scenario leaves it
unset. Without it a compensated controller makes the one-step-old measurement track the
reference, and the table itself runs a step of motion ahead (measured, 1 s of the paper
loop under jacobi: pose-error RMS of the plant's true pose 17.5 / 17.5 / 14.2 um with 0,
1.9 / 1.9 / 3.5 um with 1).

Everything comes from the model descriptions' ModelStructure, never from names:

* a *hop* through an FMU goes from an input to an output; it is a direct-feedthrough hop
  (one step under jacobi) if the output declares a dependency on that input, or declares no
  dependency list at all (FMI: every input); an output declaring an empty list depends on
  no input directly, only through the FMU's state: a hop of no step from every input (the
  plant's continuous dynamics);
* a controller with ``latency_steps`` >= 1 has no direct feedthrough, whatever its
  ModelStructure says: its hop is no step, its latency is counted once;
* the *measurement inputs* are the controller's inputs that its own outputs reach through
  the wiring (the reference's are not); a ``truth`` mapping or anything else off the loop
  does not count. Where several measurement inputs see different delays, the largest is
  taken (each input's delay is that of its shortest path).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace

from fmpy import read_model_description

from .interface import ParameterAssignment

LOOP_DELAY = "loop_delay_steps"
LATENCY = "latency_steps"
MEASUREMENT_DELAY = "measurement_delay_steps"


@dataclass(frozen=True)
class LoopDelay:
    """The loop delay of one controller component (``steps`` in communication steps)."""

    component: str
    steps: int
    latency: int  # the controller's latency_steps
    algorithm: str
    given: bool  # True: the scenario set loop_delay_steps itself (then ``steps`` is its value)
    path: tuple[str, ...] = ()  # components round the loop, controller first and last
    feedthrough: tuple[str, ...] = ()  # of those, the direct-feedthrough hops (jacobi steps)
    measurement: int = 0  # steps the measurement is older than the reference (jacobi hops)
    measurement_given: bool = False

    def as_dict(self) -> dict:
        """For run.json."""
        return {"steps": self.steps, "latency_steps": self.latency,
                "algorithm": self.algorithm,
                "source": "scenario" if self.given else "computed",
                "path": list(self.path), "feedthrough_hops": list(self.feedthrough),
                "measurement_delay_steps": self.measurement,
                "measurement_source": "scenario" if self.measurement_given else "computed"}


def with_loop_delays(system):
    """``system`` with ``loop_delay_steps`` set on every controller that has one and whose
    scenario leaves it unset, and ``system.loop_delays`` saying what was found."""
    delays, components = [], list(system.components)
    for index, comp in enumerate(system.components):
        port = comp.interface.port(LOOP_DELAY)
        if port is None or port.causality != "parameter":
            continue
        delay = loop_delay(system, index)
        added = []
        given = next((p for p in comp.parameters if p.name == LOOP_DELAY), None)
        if given is not None:
            delay = replace(delay, steps=int(given.values[0]), given=True)
        else:
            added.append(ParameterAssignment(LOOP_DELAY, port.type, port.vrs, (delay.steps,)))
        measured = comp.interface.port(MEASUREMENT_DELAY)
        if measured is not None and measured.causality == "parameter":
            given = next((p for p in comp.parameters if p.name == MEASUREMENT_DELAY), None)
            if given is not None:
                delay = replace(delay, measurement=int(given.values[0]), measurement_given=True)
            else:
                added.append(ParameterAssignment(MEASUREMENT_DELAY, measured.type, measured.vrs,
                                                 (delay.measurement,)))
        delays.append(delay)
        if added:
            components[index] = replace(comp, parameters=(*comp.parameters, *added))
    if not delays:
        return system
    return replace(system, components=tuple(components), loop_delays=tuple(delays))


def latency_of(comp) -> int:
    """The component's ``latency_steps``: the scenario's value, else its FMU's start value,
    else 0 (an FMU without the parameter)."""
    given = next((p for p in comp.parameters if p.name == LATENCY), None)
    if given is not None:
        return int(given.values[0])
    if comp.interface.port(LATENCY) is None:
        return 0
    md = read_model_description(str(comp.interface.path), validate=False)
    variable = next(v for v in md.modelVariables if v.name == LATENCY)
    return int(variable.start) if variable.start is not None else 0


def loop_delay(system, controller: int) -> LoopDelay:
    """The loop delay of component ``controller`` under the system's algorithm."""
    comp = system.components[controller]
    algorithm = system.scenario.simulation.algorithm
    latency = latency_of(comp)
    jacobi = algorithm == "jacobi"
    hops = _hops(system, controller, latency)
    best = None  # (steps, path, feedthrough) of the loop through the worst measurement input
    outputs = [s.vr for s in _scalars(comp, "output")]
    reached = _reached_inputs(system, controller, outputs, hops)
    reached_inputs = tuple(reached)
    for measured, through in reached.items():
        # the loop closes through the controller: from this input to the output it started at
        candidates = []
        for out_vr, (steps, trail) in through.items():
            own = hops[controller].get((measured, out_vr))
            if own is None:
                continue
            candidates.append((steps + own, trail, own))
        if not candidates:
            continue
        steps, trail, own = min(candidates, key=lambda c: c[0])
        if best is None or steps > best[0]:
            names = tuple(system.components[c].name for c, _ in trail)
            ft = tuple(system.components[c].name for c, w in trail if w)
            if own:
                ft = ft + (comp.name,)
            # the measurement's own age: the hops after the last one through a state
            last_state = max((k for k, (_, w) in enumerate(trail) if not w), default=-1)
            age = sum(w for _, w in trail[last_state + 1:])
            best = (steps, (comp.name, *names, comp.name), ft, age, reached_inputs)
    if best is None:  # no loop through this controller: only its latency
        return LoopDelay(comp.name, latency, latency, algorithm, False)
    steps, path, feedthrough = best[:3]
    if not jacobi:
        return LoopDelay(comp.name, latency, latency, algorithm, False, path, ())
    return LoopDelay(comp.name, latency + steps, latency, algorithm, False, path, feedthrough,
                     measurement=max(0, best[3] - _reference_hops(system, controller, hops,
                                                                  set(best[4]))))


def _reference_hops(system, controller: int, hops: list[dict], measured: set) -> int:
    """Jacobi steps between a state and the controller's other (reference) inputs: the
    direct-feedthrough hops back from each to an output that depends on its FMU's state or
    on nothing; the largest (0 when a stateful source drives them directly)."""
    drivers = _drivers(system)
    references = [s.vr for s in _scalars(system.components[controller], "input")
                  if s.vr not in measured]
    return max((_input_age(drivers, hops, controller, vr, frozenset()) for vr in references),
               default=0)


def output_age(system, component: str, port: str) -> int:
    """Jacobi steps by which the output ``component.port`` is older than the last state it
    comes from (the largest over a vector's elements): 0 under gauss-seidel, for an output of
    a state, and for one of an FMU that drives nothing through; the metrics' alignment."""
    if system.scenario.simulation.algorithm != "jacobi":
        return 0
    index = system.index(component)
    found = system.components[index].interface.port(port)
    if found is None:
        return 0
    hops, drivers = _hops(system, -1, 0), _drivers(system)
    return max(_out_age(drivers, hops, index, s.vr, frozenset()) for s in found.scalars)


def _drivers(system) -> dict:
    """(component, input vr) -> (component, output vr) of the link that drives it."""
    drivers = {}
    for link in system.links:
        for s, t in zip(link.source_vrs, link.target_vrs, strict=True):
            drivers[(link.target, t)] = (link.source, s)
    return drivers


def _input_age(drivers, hops, component: int, vr: int, seen: frozenset) -> int:
    """Jacobi steps between a state and what drives input ``vr`` (0 when nothing does)."""
    source = drivers.get((component, vr))
    if source is None or source in seen:
        return 0
    return _out_age(drivers, hops, *source, seen | {source})


def _out_age(drivers, hops, component: int, out: int, seen: frozenset) -> int:
    """Jacobi steps between a state and output ``out``: 0 through a state, else one more
    than the oldest input it depends on."""
    through = [(i, w) for (i, o), w in hops[component].items() if o == out]
    if not through or any(w == 0 for _, w in through):
        return 0
    return 1 + max(_input_age(drivers, hops, component, i, seen) for i, _ in through)


def _scalars(comp, causality: str):
    return [p.scalars[0] for p in comp.interface.ports.values()
            if not p.vector and p.causality == causality and p.type == "Real"]


def _hops(system, controller: int, latency: int) -> list[dict]:
    """Per component: (input vr, output vr) -> steps under jacobi (1 direct feedthrough,
    0 through the state); pairs that do not depend on each other are absent."""
    result = []
    for index, comp in enumerate(system.components):
        inputs = [s.vr for s in _scalars(comp, "input")]
        pairs: dict = {}
        for out in _scalars(comp, "output"):
            deps = comp.interface.feedthrough(out.vr)
            if index == controller and latency >= 1:
                deps = ()  # the latency holds every output: no direct feedthrough
            if deps is None:
                pairs.update({(i, out.vr): 1 for i in inputs})
            elif deps:
                pairs.update({(i, out.vr): 1 for i in deps})
            else:
                pairs.update({(i, out.vr): 0 for i in inputs})
        result.append(pairs)
    return result


def _reached_inputs(system, controller: int, outputs: list[int], hops: list[dict]) -> dict:
    """Controller input vr -> {controller output vr: (steps, trail)}: the fewest jacobi steps
    from that output through the wiring to that input (0-1 breadth-first search), with the
    trail of (component, hop steps) passed through."""
    targets: dict = {}  # (component, output vr) -> [(component, input vr)]
    for link in system.links:
        for s, t in zip(link.source_vrs, link.target_vrs, strict=True):
            targets.setdefault((link.source, s), []).append((link.target, t))
    by_input: list[dict] = [{} for _ in system.components]
    for index, pairs in enumerate(hops):
        for (i, o), w in pairs.items():
            by_input[index].setdefault(i, []).append((o, w))
    reached: dict = {}
    for start in outputs:
        seen: dict = {(controller, start): 0}
        queue = deque([((controller, start), 0, ())])
        while queue:
            (c, vr), steps, trail = queue.popleft()
            if steps > seen.get((c, vr), steps):
                continue
            for tc, tvr in targets.get((c, vr), ()):
                if tc == controller:
                    known = reached.setdefault(tvr, {})
                    if start not in known or steps < known[start][0]:
                        known[start] = (steps, trail)
                    continue
                for out, w in by_input[tc].get(tvr, ()):
                    key, total = (tc, out), steps + w
                    if total < seen.get(key, total + 1):
                        seen[key] = total
                        step = (*trail, (tc, w))
                        if w:
                            queue.append((key, total, step))
                        else:
                            queue.appendleft((key, total, step))
    return reached


def loop_delay_record(system) -> dict:
    """For run.json: component -> what its ``loop_delay_steps`` is and where it came from."""
    return {delay.component: delay.as_dict() for delay in system.loop_delays}
