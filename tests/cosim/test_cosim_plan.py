"""merge_runs: runs of one FMU and kind joined into one FMI call without breaking the order."""

from __future__ import annotations

from ehst.cosim.plan import merge_runs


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
    ref, src = (0, 1, "out"), (2, 1, "out")
    u1, u2, y = (1, 1, "in"), (1, 2, "in"), (1, 9, "out")
    edges = {ref: [u1], src: [u2], u1: [y], u2: [y], y: []}
    order = [ref, u1, src, u2, y]
    merged = merge_runs(order, edges)
    assert _is_topological(merged, edges)
    assert _runs(merged) == [((0, "out"), [1]), ((2, "out"), [1]), ((1, "in"), [1, 2]),
                             ((1, "out"), [9])]


def test_inputs_stay_apart_when_an_output_between_needs_the_first():
    # 1.y1 needs 1.u1 and is needed by 2.u, which feeds 2.y -> 1.u2 (a feedthrough chain)
    u1, y1 = (1, 1, "in"), (1, 8, "out")
    u, y = (2, 1, "in"), (2, 8, "out")
    u2, y2 = (1, 2, "in"), (1, 9, "out")
    edges = {u1: [y1], y1: [u], u: [y], y: [u2], u2: [y2], y2: []}
    order = [u1, y1, u, y, u2, y2]
    assert merge_runs(order, edges) == order


def test_outputs_move_earlier_only_past_nodes_they_do_not_need():
    a1, a2 = (0, 1, "out"), (0, 2, "out")  # FMU 0: two outputs, a2 needs input (0, 5)
    b_in, b_out = (1, 1, "in"), (1, 8, "out")
    a_in = (0, 5, "in")
    edges = {a1: [b_in], b_in: [b_out], b_out: [], a_in: [a2], a2: []}
    movable = [a1, b_in, b_out, a2]  # a2 needs nothing between: joins a1
    assert _runs(merge_runs(movable, {**edges, a_in: []})) == [
        ((0, "out"), [1, 2]), ((1, "in"), [1]), ((1, "out"), [8])]
    edges_b = {a1: [b_in], b_in: [b_out], b_out: [a_in], a_in: [a2], a2: []}
    fixed = [a1, b_in, b_out, a_in, a2]  # a2 needs a_in, which needs b_out: stays
    assert merge_runs(fixed, edges_b) == fixed
