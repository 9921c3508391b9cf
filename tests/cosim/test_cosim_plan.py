"""merge_runs: runs of one FMU and kind joined into one FMI call without breaking the order;
contiguous_layout: the value buffer laid out so that runs of writes read one block."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ehst.cosim import resolve_system
from ehst.cosim.graph import Node
from ehst.cosim.plan import Plan, contiguous_layout, merge_runs
from ehst.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def _is_topological(order, edges) -> bool:
    position = {node: i for i, node in enumerate(order)}
    return all(position[a] < position[b] for a, succs in edges.items() for b in succs)


def _runs(order) -> list:
    runs = []
    for c, vr, kind in order:
        if runs and runs[-1][0] == (c, kind):
            runs[-1][1].append(vr)
        else:
            runs.append(((c, kind), [vr]))
    return runs


def test_inputs_of_one_fmu_join_when_nothing_between_needs_them():
    # 0: reference -> 1.u1 ; 2: source -> 1.u2 ; 1.y depends on both; 3.in <- 1.y
    ref, src = Node(0, 1, "out"), Node(2, 1, "out")
    u1, u2, y = Node(1, 1, "in"), Node(1, 2, "in"), Node(1, 9, "out")
    edges = {ref: [u1], src: [u2], u1: [y], u2: [y], y: []}
    order = [ref, u1, src, u2, y]
    merged = merge_runs(order, edges)
    assert _is_topological(merged, edges)
    assert _runs(merged) == [((0, "out"), [1]), ((2, "out"), [1]), ((1, "in"), [1, 2]),
                             ((1, "out"), [9])]


def test_inputs_stay_apart_when_an_output_between_needs_the_first():
    # 1.y1 needs 1.u1 and is needed by 2.u, which feeds 2.y -> 1.u2 (a feedthrough chain)
    u1, y1 = Node(1, 1, "in"), Node(1, 8, "out")
    u, y = Node(2, 1, "in"), Node(2, 8, "out")
    u2, y2 = Node(1, 2, "in"), Node(1, 9, "out")
    edges = {u1: [y1], y1: [u], u: [y], y: [u2], u2: [y2], y2: []}
    order = [u1, y1, u, y, u2, y2]
    assert merge_runs(order, edges) == order


def test_outputs_move_earlier_only_past_nodes_they_do_not_need():
    a1, a2 = Node(0, 1, "out"), Node(0, 2, "out")  # FMU 0: two outputs, a2 needs input (0, 5)
    b_in, b_out = Node(1, 1, "in"), Node(1, 8, "out")
    a_in = Node(0, 5, "in")
    edges = {a1: [b_in], b_in: [b_out], b_out: [], a_in: [a2], a2: []}
    movable = [a1, b_in, b_out, a2]  # a2 needs nothing between: joins a1
    assert _runs(merge_runs(movable, {**edges, a_in: []})) == [
        ((0, "out"), [1, 2]), ((1, "in"), [1]), ((1, "out"), [8])]
    edges_b = {a1: [b_in], b_in: [b_out], b_out: [a_in], a_in: [a2], a2: []}
    fixed = [a1, b_in, b_out, a_in, a2]  # a2 needs a_in, which needs b_out: stays
    assert merge_runs(fixed, edges_b) == fixed


def _reads(component, n):
    return [Node(component, vr, "out") for vr in range(n)]


def _writes(component, n, sources):
    nodes = [Node(component, vr, "in") for vr in range(n)]
    return nodes, {(component, vr): source for vr, source in enumerate(sources)}


def test_a_write_from_two_read_runs_finds_them_side_by_side():
    # reads: A (2 values), B (3), C (2); the write W takes all of A then all of C
    w, sources = _writes(9, 4, [(0, 0), (0, 1), (2, 0), (2, 1)])
    order = _reads(0, 2) + _reads(1, 3) + _reads(2, 2) + w
    layout = contiguous_layout(order, sources)
    assert layout == [(0, 0), (0, 1), (2, 0), (2, 1), (1, 0), (1, 1), (1, 2)]


def test_a_write_from_the_end_of_one_run_and_the_start_of_another():
    w, sources = _writes(9, 2, [(1, 2), (0, 0)])  # the last of B, then the first of A
    order = _reads(0, 2) + _reads(1, 3) + w
    assert contiguous_layout(order, sources) == [(1, 0), (1, 1), (1, 2), (0, 0), (0, 1)]


def test_conflicting_and_cyclic_wishes_keep_the_first_and_every_read_once():
    w1, s1 = _writes(8, 2, [(0, 1), (1, 0)])  # A then B
    w2, s2 = _writes(9, 2, [(0, 1), (2, 0)])  # A then C: conflicts with the first
    w3, s3 = _writes(7, 2, [(1, 1), (0, 0)])  # B then A: would close a cycle
    order = _reads(0, 2) + _reads(1, 2) + _reads(2, 2) + w1 + w2 + w3
    layout = contiguous_layout(order, {**s1, **s2, **s3})
    assert layout == [(0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (2, 1)]


def test_a_write_that_no_arrangement_makes_one_block_leaves_the_read_order():
    w, sources = _writes(9, 2, [(0, 0), (1, 0)])  # leaves A in its middle
    order = _reads(0, 2) + _reads(1, 2) + w
    assert contiguous_layout(order, sources) == [(0, 0), (0, 1), (1, 0), (1, 1)]


def test_every_write_of_the_paper_loop_reads_one_block_of_the_buffer():
    plan = Plan(resolve_system(load_scenario(SCENARIOS / "paper_random.toml")))
    writes = 0
    for run in _runs(plan.order):
        (component, kind), vrs = run
        if kind != "in":
            continue
        slots = [plan.slot[plan.sources[(component, vr)]] for vr in vrs]
        assert np.all(np.diff(slots) == 1), (component, slots)
        writes += 1
    assert writes == 5  # mapping x/v/a, controller, mapping u_dof, stabilizer, plant
