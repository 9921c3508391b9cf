"""Figures drawn in forked processes (ehst.analysis.plots.draw_all): the same files as drawn
serially, each exactly once, and a child's failure is reported, not lost."""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np
import pytest

from ehst.analysis.plots import PlotError, _time_plot, draw_all


def _figures(folder: Path, count: int) -> list:
    time = np.linspace(0.0, 3.0, 601)
    return [partial(_time_plot, folder / f"f{k}.png", f"figure {k}", "y", time,
                    np.sin((k + 1) * time), {"run": (time, np.cos((k + 1) * time))})
            for k in range(count)]


@pytest.mark.parametrize("jobs", [2, 3])
def test_figures_drawn_in_several_processes_are_the_serial_ones(tmp_path, jobs):
    serial, forked = tmp_path / "serial", tmp_path / "forked"
    serial.mkdir()
    forked.mkdir()
    draw_all(_figures(serial, 5), jobs=1)
    draw_all(_figures(forked, 5), jobs=jobs)
    names = sorted(p.name for p in serial.iterdir())
    assert names == [f"f{k}.png" for k in range(5)]
    assert sorted(p.name for p in forked.iterdir()) == names
    for name in names:  # Agg's PNG carries no time stamp: the same figure, the same bytes
        assert (forked / name).read_bytes() == (serial / name).read_bytes()


def test_each_figure_is_drawn_once(tmp_path):
    marks = tmp_path / "marks"
    marks.mkdir()

    def mark(k):  # a file per call: a figure drawn twice would fail to create it again
        (marks / f"{k}").open("x").close()

    draw_all([partial(mark, k) for k in range(7)], jobs=3)
    assert sorted(int(p.name) for p in marks.iterdir()) == list(range(7))


def test_a_failing_figure_in_a_child_is_reported(tmp_path):
    def fail():
        raise OSError("disk full")

    figures = _figures(tmp_path, 2)
    # with jobs=2 the child draws the figures of odd index: the failing one
    with pytest.raises(PlotError, match="1 of 1 figure processes failed"):
        draw_all([figures[0], partial(fail), figures[1]], jobs=2)
    assert (tmp_path / "f0.png").is_file() and (tmp_path / "f1.png").is_file()
