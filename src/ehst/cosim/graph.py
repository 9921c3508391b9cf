"""Dependency graph of a co-simulation at scalar level, its evaluation order and its loops.

Nodes are :class:`Node` ``(component index, value reference, kind)`` with kind ``OUT`` (an
output scalar read with fmi2GetReal) or ``IN`` (an input scalar written with fmi2SetReal).
Edges point from what must be known first to what needs it:

* a connection ``A.y -> B.u`` gives ``(A, y, out) -> (B, u, in)``;
* a direct-feedthrough dependency of output ``y`` on input ``u`` of the same FMU (from its
  ModelStructure) gives ``(B, u, in) -> (B, y, out)``.

A cycle in this graph is a true algebraic loop: every link in it is instantaneous.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from typing import NamedTuple

from ..errors import EhstError

OUT, IN, EXTRA = "out", "in", "extra"  # the kinds of a Node


class Node(NamedTuple):
    """A scalar of the plan: ``kind`` OUT (an output read with fmi2GetReal), IN (an input
    written with fmi2SetReal) or EXTRA (a recorded variable no connection reads)."""

    component: int
    vr: int
    kind: str


class CycleError(ValueError, EhstError):
    """The graph has a cycle; ``cycle`` lists its nodes, first node repeated at the end."""

    def __init__(self, cycle):
        self.cycle = list(cycle)
        super().__init__(f"cycle: {self.cycle}")


def evaluation_order(nodes: Sequence[Hashable], edges: Mapping[Hashable, Iterable[Hashable]],
                     group: Callable[[Hashable], Hashable] | None = None,
                     break_cycles: bool = False) -> list:
    """Topological order of ``nodes`` (Kahn's algorithm), deterministic.

    Parameters
    ----------
    nodes : sequence
        Every node; their order breaks ties.
    edges : mapping
        node -> successors (nodes that must come after it).
    group : callable, optional
        Among the ready nodes, one of the same group as the last one placed is preferred, so
        that consecutive nodes of one FMU and kind can be merged into one FMI call.
    break_cycles : bool
        If True, a cycle does not raise: its earliest remaining node is placed as if its
        predecessors were known (used for a best-effort initial propagation under jacobi).

    Raises
    ------
    CycleError
        If the graph has a cycle and ``break_cycles`` is False.
    """
    rank = {node: i for i, node in enumerate(nodes)}
    indegree = dict.fromkeys(nodes, 0)
    for node in nodes:
        for succ in edges.get(node, ()):
            indegree[succ] += 1
    ready = sorted((n for n in nodes if indegree[n] == 0), key=rank.__getitem__)
    placed: list = []
    done: set = set()
    while len(placed) < len(nodes):
        if not ready:
            remaining = [n for n in nodes if n not in done]
            if not break_cycles:
                raise CycleError(find_cycle(remaining, edges))
            ready = [remaining[0]]
        choice = 0
        if group is not None and placed:
            last = group(placed[-1])
            choice = next((i for i, n in enumerate(ready) if group(n) == last), 0)
        node = ready.pop(choice)
        placed.append(node)
        done.add(node)
        for succ in edges.get(node, ()):
            indegree[succ] -= 1
            if indegree[succ] == 0 and succ not in done:
                ready.append(succ)
        ready.sort(key=rank.__getitem__)
    return placed


def find_cycle(nodes: Sequence[Hashable], edges: Mapping[Hashable, Iterable[Hashable]]) -> list:
    """One cycle among ``nodes`` (first node repeated at the end), or [] if there is none."""
    allowed = set(nodes)
    state: dict = {}  # 1: on the current path, 2: finished
    for root in nodes:
        if root in state:
            continue
        path = [root]
        iterators = [iter(edges.get(root, ()))]
        state[root] = 1
        while path:
            succ = next(iterators[-1], None)
            if succ is None:
                state[path.pop()] = 2
                iterators.pop()
                continue
            if succ not in allowed:
                continue
            if state.get(succ) == 1:
                return path[path.index(succ):] + [succ]
            if succ not in state:
                state[succ] = 1
                path.append(succ)
                iterators.append(iter(edges.get(succ, ())))
    return []
