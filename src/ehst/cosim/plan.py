"""The evaluation plan of a system: value-buffer layout, evaluation order, merged FMI calls.

All connected (and recorded) output scalars live in one float64 buffer. The gauss-seidel order
is a topological order of the scalar dependency graph (:mod:`ehst.cosim.graph`) that prefers
to keep scalars of one FMU and kind together, with runs of one FMU and kind then joined where
the dependencies allow (:func:`merge_runs`); consecutive reads (or writes) of one FMU become
one ``fmi2GetReal``/``fmi2SetReal`` call on a value-reference array, writing straight into (or
reading straight from) the buffer when the slots are contiguous.
"""

from __future__ import annotations

from collections.abc import Callable
from ctypes import c_size_t, c_void_p
from itertools import pairwise
from typing import NamedTuple

import numpy as np

from .errors import AlgebraicLoopError
from .graph import EXTRA, IN, OUT, CycleError, Node, evaluation_order
from .instance import FmuInstance
from .system import System


class PlanCall(NamedTuple):
    """One call of the plan: ``call()`` (an FMI status), the component ``instance`` it is
    made on, its FMI function's ``name`` for messages, and whether it ``reads`` outputs."""

    call: Callable[[], int]
    instance: int
    name: str
    reads: bool = False


class Plan:
    """Value buffer layout and evaluation order of one system (built once, before a run)."""

    def __init__(self, system: System):
        self.system = system
        self.sources = {}  # (comp, input vr) -> (comp, output vr)
        for link in system.links:
            for s, t in zip(link.source_vrs, link.target_vrs, strict=True):
                self.sources[(link.target, t)] = (link.source, s)
        needed = {(link.source, vr) for link in system.links for vr in link.source_vrs}
        needed |= {(r.component, vr) for r in system.recorded if r.causality == "output"
                   for vr in r.vrs}
        needed |= {(w.component, vr) for w in system.watched if w.causality == "output"
                   for vr in w.vrs}  # read at every point for the interlocks
        self.outputs = sorted(needed)
        self.inputs = sorted(self.sources)
        self.jacobi = system.scenario.simulation.algorithm == "jacobi"
        self.order = self._order()
        slots = self.outputs if self.jacobi else contiguous_layout(self.order, self.sources)
        self.slot = {key: i for i, key in enumerate(slots)}
        self.extra = sorted({(r.component, vr) for r in system.recorded
                             if r.causality != "output" for vr in r.vrs})
        for key in self.extra:
            self.slot[key] = len(self.slot)
        self.values = np.zeros(max(len(self.slot), 1))
        self.record_index = np.array([self.slot[(r.component, vr)] for r in system.recorded
                                      for vr in r.vrs], dtype=np.intp)
        self.columns = tuple(c for r in system.recorded for c in r.columns)

    def bind(self, instances: list[FmuInstance], after_read: dict | None = None) -> None:
        """Make the merged FMI calls on the instantiated FMUs. ``after_read`` maps a component
        index to the callables (returning 0, an FMI status) called right after each read of
        its outputs: a step participant's ``override`` (:mod:`ehst.cosim.participants`)."""
        self.instances = instances
        after_read = after_read or {}
        self.propagate = _with_overrides(self._calls(self.order), after_read)
        self.jacobi_transfer = _with_overrides(self._calls(
            [Node(c, vr, OUT) for c, vr in self.outputs]
            + [Node(c, vr, IN) for c, vr in self.inputs]), after_read)
        self.record_extra = self._calls([Node(c, vr, EXTRA) for c, vr in self.extra])

    def _order(self) -> list:
        system = self.system
        nodes = ([Node(c, vr, OUT) for c, vr in self.outputs]
                 + [Node(c, vr, IN) for c, vr in self.inputs])
        edges: dict = {node: [] for node in nodes}
        for (tc, tvr), (sc, svr) in self.sources.items():
            edges[Node(sc, svr, OUT)].append(Node(tc, tvr, IN))
        inputs_of: dict = {}
        for c, vr in self.inputs:
            inputs_of.setdefault(c, []).append(vr)
        for c, vr in self.outputs:
            deps = system.components[c].interface.feedthrough(vr)
            for ivr in inputs_of.get(c, []) if deps is None else deps:
                if Node(c, ivr, IN) in edges:
                    edges[Node(c, ivr, IN)].append(Node(c, vr, OUT))
        nodes.sort(key=lambda node: (node.component, node.kind == OUT, node.vr))
        try:
            order = evaluation_order(nodes, edges, group=lambda node: (node.component, node.kind),
                                     break_cycles=self.jacobi)
        except CycleError as error:
            names: list[str] = []
            for c, vr, _kind in error.cycle:
                name = system.port_name(c, vr)
                if not names or names[-1] != name:
                    names.append(name)
            raise AlgebraicLoopError(names) from None
        return merge_runs(order, edges)

    def _calls(self, nodes: list) -> list:
        """Merge runs of nodes of one FMU and kind into one getReal/setReal call each."""
        calls, run = [], []
        for node in nodes:
            if run and (run[-1].component, run[-1].kind) != (node.component, node.kind):
                calls.append(self._call(run))
                run = []
            run.append(node)
        if run:
            calls.append(self._call(run))
        return calls

    def _call(self, run: list):
        inst = self.instances[run[0].component]
        write = run[0].kind == IN
        vrs = np.array([vr for _, vr, _ in run], dtype=np.uint32)
        keys = [self.sources[(c, vr)] if write else (c, vr) for c, vr, _ in run]
        index = np.array([self.slot[key] for key in keys], dtype=np.intp)
        fn = inst.set_real if write else inst.get_real
        name = "fmi2SetReal" if write else "fmi2GetReal"
        return PlanCall(_make_call(fn, inst, vrs, self.values, index, write), inst.index, name,
                        reads=not write)


def _with_overrides(calls: list, after_read: dict) -> list:
    """``calls`` with the overrides of ``after_read`` after each read of their component."""
    out = []
    for call in calls:
        out.append(call)
        if call.reads:
            out += [PlanCall(override, call.instance, "override")
                    for override in after_read.get(call.instance, ())]
    return out


def _make_call(fn, inst: FmuInstance, vrs: np.ndarray, values: np.ndarray, index: np.ndarray,
               write: bool) -> Callable[[], int]:
    """The call: ctypes argument objects made once (the handle: at instantiation)."""
    n = c_size_t(len(vrs))
    vr_ptr = c_void_p(vrs.ctypes.data)
    contiguous = bool(np.all(np.diff(index) == 1)) if len(vrs) > 1 else True
    if contiguous:
        ptr = c_void_p(values.ctypes.data + values.itemsize * int(index[0]))

        def direct(keep=(vrs, values)):  # keep: the arrays the raw pointers point into
            return fn(inst.handle_arg, vr_ptr, n, ptr)
        direct.arguments = (fn, inst, vr_ptr, n, ptr)  # for the loop to call fn itself
        return direct
    buffer = np.zeros(len(vrs))
    buf_ptr = c_void_p(buffer.ctypes.data)
    if write:
        def gather_and_set():
            np.take(values, index, out=buffer)
            return fn(inst.handle_arg, vr_ptr, n, buf_ptr)
        gather_and_set.keep = (vrs, buffer, values)
        return gather_and_set

    def get_and_scatter():
        status = fn(inst.handle_arg, vr_ptr, n, buf_ptr)
        values[index] = buffer
        return status
    get_and_scatter.keep = (vrs, buffer, values)
    return get_and_scatter


def _runs(nodes: list) -> list[list]:
    """``nodes`` split into runs of one FMU and kind (one FMI call each, as Plan._calls)."""
    runs: list[list] = []
    for node in nodes:
        if runs and (runs[-1][-1].component, runs[-1][-1].kind) == (node.component, node.kind):
            runs[-1].append(node)
        else:
            runs.append([node])
    return runs


def contiguous_layout(order: list, sources: dict) -> list[tuple[int, int]]:
    """The value-buffer slots ``(comp, vr)`` of the outputs ``order`` reads: its runs of
    reads (one fmi2GetReal each, kept whole and in their own order), arranged so that a run
    of writes whose sources are the end of one read run followed by whole runs and the start
    of another finds them side by side, and is written straight from the buffer instead of
    being gathered (the paper loop: the controller's 42 inputs from the reference and the
    mapping, the plant's currents from the mapping and the stabilizer). Read runs without
    such a constraint keep the order of ``order``; a constraint that conflicts with one
    already taken (or would close a cycle) is dropped.
    """
    reads = [[node[:2] for node in run] for run in _runs(order) if run[0].kind == OUT]
    run_of = {key: (r, k) for r, run in enumerate(reads) for k, key in enumerate(run)}
    after: dict[int, int] = {}  # read run -> the read run that must follow it
    before: dict[int, int] = {}
    for run in _runs(order):
        if run[0].kind != IN:
            continue
        places = [run_of.get(sources.get(node[:2])) for node in run]
        if None in places:
            continue
        pairs = _following_runs(places, reads)
        if pairs is not None:
            _take_if_consistent(pairs, after, before)
    layout = []
    for r in range(len(reads)):
        if r in before:
            continue  # placed behind its predecessor
        while r is not None:
            layout += reads[r]
            r = after.get(r)
    return layout


def _take_if_consistent(pairs, after: dict, before: dict) -> None:
    """Add every ``(a, b)`` (b right after a) of ``pairs`` to ``after``/``before``, or none
    of them if one conflicts with what is there or closes a cycle."""
    new_after, new_before = dict(after), dict(before)
    for a, b in pairs:
        if new_after.get(a, b) != b or new_before.get(b, a) != a:
            return
        head = a
        while head in new_before:  # the chain that ends in a must not start at b
            head = new_before[head]
        if head == b:
            return
        new_after[a], new_before[b] = b, a
    after.update(new_after)
    before.update(new_before)


def _following_runs(places: list, reads: list) -> list[tuple[int, int]] | None:
    """The (read run, read run that must follow it) pairs that make the sources at
    ``places`` ((run, index) each, in write order) one ascending block; None if no
    arrangement can (a gap, or a run entered or left in its middle)."""
    pairs = []
    for (r0, k0), (r1, k1) in pairwise(places):
        if r1 == r0 and k1 == k0 + 1:
            continue
        if r1 == r0 or k0 != len(reads[r0]) - 1 or k1 != 0:
            return None
        pairs.append((r0, r1))
    return pairs


def merge_runs(order: list, edges: dict) -> list:
    """``order`` with runs of one FMU and kind joined where the dependencies allow, so that
    they become one FMI call.

    A run of inputs ``(c, vr, "in")`` moves later, to just before the next run of inputs of
    the same FMU, if nothing in between needs it (its successors are outputs of ``c``); a
    run of outputs moves earlier, to just after the previous run of outputs of the same
    FMU, if nothing in between is needed for it. Every node keeps all its predecessors
    before it and its successors after it, so the values transferred are the same (e.g.
    the paper loop: the controller's 24 reference and 18 measurement inputs in one
    fmi2SetReal, the plant's i_valve and i_offset in one).
    """
    runs: list[list] = []
    for node in order:
        if runs and (runs[-1][0].component, runs[-1][0].kind) == (node.component, node.kind):
            runs[-1].append(node)
        else:
            runs.append([node])
    predecessors: dict = {}
    for node, succs in edges.items():
        for succ in succs:
            predecessors.setdefault(succ, []).append(node)
    merged = True
    while merged:
        merged = False
        for i, first in enumerate(runs):
            key = (first[0].component, first[0].kind)
            j = next((j for j in range(i + 1, len(runs))
                      if (runs[j][0].component, runs[j][0].kind) == key), None)
            if j is None:
                continue
            between = {node for run in runs[i + 1:j] for node in run}
            if key[1] == IN:
                if any(succ in between for node in first for succ in edges.get(node, ())):
                    continue
                runs[j][:0] = first
                del runs[i]
            else:
                if any(pred in between for node in runs[j]
                       for pred in predecessors.get(node, ())):
                    continue
                first.extend(runs[j])
                del runs[j]
            merged = True
            break
    return [node for run in runs for node in run]


def check_order(system: System) -> None:
    """Raise AlgebraicLoopError if ``system`` has no gauss-seidel order (a cycle of
    direct-feedthrough dependencies); nothing otherwise (jacobi breaks such cycles)."""
    Plan(system)


def plan_order(system: System) -> list[str]:
    """The gauss-seidel evaluation order as ``'set comp.var'``/``'get comp.var'`` strings
    (for inspection and tests; raises AlgebraicLoopError for a loop)."""
    return [("get " if kind == OUT else "set ") + system.scalar_name(c, vr)
            for c, vr, kind in Plan(system).order]


