"""Leaks: instances, cycles and whole runs give back memory, file descriptors and folders.

Resident memory (RSS, from ``/proc/self/statm``) and open file descriptors (``/proc/self/fd``)
are read before and after; the bounds below were chosen from measurements on this machine
(the development venv, EhstPlant built by ``ehst.fmi.build.builtin_fmu``):

* one EhstPlant instance alive (extracted, library loaded, initialised, stepped once) costs
  about 0.62 MB of RSS (31 MB for 50);
* after 50 instances are freed, the process keeps about 17 MB the first time (allocator high
  water mark, reused later); each further round of 50 alive-then-freed grows RSS by about
  0.7 MB, i.e. ~14 kB per instantiation: pythonfmu 0.7 keeps one reference to the slave class
  per instantiation (a class object with its functions is left behind each time: measured with
  ``gc.get_objects()``), harmless and small;
* 100 instantiate/initialise/step/free cycles grew RSS by 0.04 MB; 20 master runs of the paper
  loop (5 FMUs, 10 steps) by 1.2 MB (60-135 kB per run, i.e. 12-27 kB per FMU instance, the same
  pythonfmu leak);
* no file descriptor is left open, no extraction folder is left behind.

A real per-instance leak (a slave not released, a library not unloaded, an extraction kept)
costs at least a good part of the 0.62 MB of a live instance, or one descriptor per instance:
the bounds leave several times the measured growth and still catch that.
"""

from __future__ import annotations

import gc
import os
import tempfile

import pytest
from fmu_harness import FmuHarness
from reliability_kit import PAPER_SCENARIO

from ehst.cosim import resolve_system, simulate
from ehst.fmi.build import builtin_fmu
from ehst.scenario import load_scenario

MB = 2 ** 20
PAGE = os.sysconf("SC_PAGE_SIZE")

# Bounds (bytes) and why; the measured figures are in the module docstring.
ALIVE_PER_INSTANCE = 2 * MB  # measured 0.62 MB: a per-instance copy of numpy/scipy or of the
#                              plant's tables would be several MB
RETAINED_PER_INSTANCE = 100 * 1024  # measured ~14 kB (the pythonfmu class reference); an
#                                     instance not released keeps ~600 kB
RETAINED_PER_CYCLE = 50 * 1024  # measured < 1 kB; a leaked instance per cycle is ~600 kB
RETAINED_PER_RUN = 1 * MB  # measured 60-135 kB per paper-loop run; 5 leaked instances ~3 MB
FD_SLACK = 2  # descriptors: measured growth 0; a per-instance leak adds one per instance


def rss() -> int:
    """Resident set size of this process (bytes)."""
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * PAGE


def open_fds() -> int:
    """Number of open file descriptors of this process."""
    return len(os.listdir("/proc/self/fd"))


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """A temporary folder for fmpy's extractions and the master's work folder (so what is
    left behind is ours alone, whatever other processes do in /tmp)."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


@pytest.fixture(scope="module")
def plant_fmu():
    return builtin_fmu("EhstPlant")


def _stepped_plant(path) -> FmuHarness:
    plant = FmuHarness(path, "plant")
    try:
        plant.initialize()
        plant.step(0.0, 5e-4)
    except BaseException:
        plant.close()
        raise
    assert not plant.errors()
    return plant


def _fifty_alive_then_freed(path) -> int:
    """Make 50 stepped instances, all alive at once, free them; return the RSS while alive.
    (Extraction folders are checked to be gone.)"""
    alive = []
    try:
        for _ in range(50):
            alive.append(_stepped_plant(path))
        peak = rss()
    finally:
        for plant in alive:
            plant.close()
    folders = [plant.unzipped for plant in alive]
    del alive
    gc.collect()
    assert not any(os.path.exists(folder) for folder in folders)
    return peak


@pytest.mark.slow
def test_fifty_instances_alive_then_freed(plant_fmu, private_tmp):
    _stepped_plant(plant_fmu).close()  # warm-up: first load, imports, numpy/scipy caches
    gc.collect()
    warm, fds = rss(), open_fds()
    probe = _stepped_plant(plant_fmu)
    assert str(probe.unzipped).startswith(str(private_tmp))  # the folder check below is meaningful
    probe.close()
    peak = _fifty_alive_then_freed(plant_fmu)  # first round: sets the allocator's high water
    assert peak - warm < 50 * ALIVE_PER_INSTANCE
    settled = rss()
    _fifty_alive_then_freed(plant_fmu)
    assert rss() - settled < 50 * RETAINED_PER_INSTANCE
    assert open_fds() - fds <= FD_SLACK
    assert list(private_tmp.iterdir()) == []  # every extraction folder removed


@pytest.mark.slow
def test_hundred_instantiate_step_free_cycles(plant_fmu, private_tmp):
    _stepped_plant(plant_fmu).close()
    gc.collect()
    before, fds = rss(), open_fds()
    for _ in range(100):
        _stepped_plant(plant_fmu).close()
    gc.collect()
    assert rss() - before < 100 * RETAINED_PER_CYCLE
    assert open_fds() - fds <= FD_SLACK
    assert list(private_tmp.iterdir()) == []


def test_master_runs_release_everything(private_tmp, tmp_path):
    system = resolve_system(load_scenario(PAPER_SCENARIO, ["simulation.stop_time=0.005"]))
    csv = tmp_path / "results.csv"
    simulate(system, csv_path=csv).raise_for_failure()  # warm-up
    gc.collect()
    before, fds = rss(), open_fds()
    runs = 5
    for _ in range(runs):
        result = simulate(system, csv_path=csv)
        result.raise_for_failure()
        assert len(result.rows) == 11  # t = 0 .. 5 ms: the runs really ran
    gc.collect()
    assert rss() - before < runs * RETAINED_PER_RUN
    assert open_fds() - fds <= FD_SLACK  # CSV and spool files closed, libraries unloaded
    # work folder and extractions removed; only the live result's row spool is left
    assert [p.name[:10] for p in private_tmp.iterdir()] == ["ehst_rows_"]
    del result
    gc.collect()
    assert list(private_tmp.iterdir()) == []
