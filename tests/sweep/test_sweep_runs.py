"""Sweeps that co-simulate: on a 2-process Dask LocalCluster, in process, and as ``ehst
sweep`` in a child process (bad input, failed runs, skipping finished runs). Short stop times
(0.02-0.05 s of the paper loop) keep the whole module within about a minute."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from numpy.testing import assert_allclose

from ehst.analysis.metrics import run_metrics
from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario
from ehst.sweep import SweepError, read_csv, sweep

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper_random.toml"
SHORT = ["simulation.stop_time=0.05"]


def _direct_metrics(overrides):
    """The same run straight through ehst.cosim in this process (no sweep code)."""
    system = resolve_system(load_scenario(PAPER, overrides))
    result = simulate(system)
    result.raise_for_failure()
    return run_metrics(result, system.scenario.metrics)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "ehst.cli", "sweep", str(PAPER), *args],
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def dask_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("dask")
    seen = []
    table = sweep(PAPER, out, params=["plant.payload_mass=500,1500"], overrides=SHORT,
                  workers=2, progress=lambda done, total, row: seen.append((done, total, row)))
    return out, table, seen


@pytest.mark.dask
@pytest.mark.slow
def test_dask_sweep_table_matches_direct_runs(dask_sweep):
    out, table, seen = dask_sweep
    assert table.columns[:2] == ("run", "plant.payload_mass")
    assert table.columns[-4:] == ("status", "wall_time_s", "error", "key")
    assert list(table.column("plant.payload_mass")) == [500, 1500]
    assert list(table.column("status")) == ["completed", "completed"]
    for row in table.rows:
        direct = _direct_metrics(SHORT + [f"plant.payload_mass={row['plant.payload_mass']}"])
        # the FMUs are deterministic: a worker process gives the same numbers (1e-12: only
        # summation order could differ, and it does not here)
        assert_allclose(row["pose_error.X.rms"], direct["pose_error"]["X"]["rms"], rtol=1e-12)
        assert_allclose(row["acc_error.Z.max"], direct["acc_error"]["Z"]["max"], rtol=1e-12)
    assert [s[0] for s in seen] == [1, 2] and {s[1] for s in seen} == {2}


@pytest.mark.dask
@pytest.mark.slow
def test_dask_sweep_files(dask_sweep):
    out, table, _ = dask_sweep
    on_disk = read_csv(out / "sweep.csv")
    assert on_disk.columns == table.columns
    assert_allclose(on_disk.column("pose_error.Z.rms"), table.column("pose_error.Z.rms"),
                    rtol=1e-15)  # repr() of a float reads back exactly
    data = json.loads((out / "sweep.json").read_text())
    assert data["grid"] == {"plant.payload_mass": [500, 1500]}
    assert data["engine"] == {"local_workers": 2}
    assert [r["values"] for r in data["runs"]] == [{"plant.payload_mass": 500},
                                                   {"plant.payload_mass": 1500}]
    # every run used the FMU files built once before the first run (workers never build)
    from ehst.fmi.build import builtin_fmu

    assert data["fmus"]["plant=EhstPlant"] == str(builtin_fmu("EhstPlant"))
    assert set(data["fmus"]) == {"reference=Reference", "controller=Aismc",
                                 "mapping=DofMapping", "plant=EhstPlant",
                                 "stabilizer=PressureStabilizer"}
    for row in table.rows:
        assert (out / "runs" / row["key"] / "results.csv").is_file()
        assert (out / "runs" / row["key"] / "metrics.json").is_file()


@pytest.mark.dask
@pytest.mark.slow
def test_rerun_skips_finished_runs(dask_sweep):
    out, table, _ = dask_sweep
    before = {row["key"]: (out / "runs" / row["key"] / "row.json").stat().st_mtime_ns
              for row in table.rows}
    seen = []
    again = sweep(PAPER, out, params=["plant.payload_mass=500,1500"], overrides=SHORT,
                  workers=0, progress=lambda d, t, row: seen.append(row))
    assert [row["skipped"] for row in seen] == [True, True]
    assert {k: (out / "runs" / k / "row.json").stat().st_mtime_ns for k in before} == before
    assert_allclose(again.column("pose_error.X.rms"), table.column("pose_error.X.rms"),
                    rtol=0)


@pytest.mark.subprocess
def test_failed_run_is_a_row_and_the_sweep_goes_on(tmp_path):
    # payload_mass = -5 passes the model description (a Real) and is refused by the plant
    # at initialization: a failure inside the run, not a bad option
    done = _cli("--param", "plant.payload_mass=-5,1000", "--set", "simulation.stop_time=0.02",
                "--workers", "0", "--out", str(tmp_path))
    assert done.returncode == 1, done.stderr
    table = read_csv(tmp_path / "sweep.csv")
    assert list(table.column("status")) == ["failed", "completed"]
    assert "payload_mass" in table.rows[0]["error"] and "out of range" in table.rows[0]["error"]
    assert table.rows[0]["pose_error.X.rms"] is None
    assert table.rows[1]["pose_error.X.rms"] > 0
    assert "run 0 failed" in done.stderr


@pytest.mark.parametrize("args, match", [
    (["--param", "plant.nope=1,2"], "--param plant.nope: .*has no 'nope'"),
    (["--param", "nothing.mass=1,2"], "no component 'nothing'"),
    (["--param", "plant.payload_mass="], "non-empty comma-separated list"),
    (["--param", "plant.payload_mass=1,heavy"], "expected a number for Real parameter"),
    (["--vary", "plant.mass=uniform(3,1)", "--samples", "2"], "expected a < b"),
    (["--vary", "plant.mass=beta(1,2)", "--samples", "2"], "expected uniform"),
    (["--param", "plant.mass=1,2", "--scheduler", "tcp://127.0.0.1:9",
      "--connect-timeout", "1"], "--scheduler tcp://127.0.0.1:9: cannot connect"),
    (["--workers", "2"], "nothing to sweep"),
    (["--swap", "controller=Smc,NoSuchFmu", "--param", "plant.mass=1,2"],
     "unknown built-in FMU 'NoSuchFmu'"),
], ids=["unknown-parameter", "unknown-component", "empty-list", "bad-value",
        "bad-bounds", "unknown-distribution", "unreachable-scheduler", "nothing",
        "unknown-fmu"])
@pytest.mark.subprocess
def test_bad_input_is_one_clear_error_before_any_run(tmp_path, args, match):
    out = tmp_path / "out"
    done = _cli(*args, "--out", str(out))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ehst: error: "), done.stderr
    assert __import__("re").search(match, lines[0]), lines[0]
    assert "Traceback" not in done.stderr
    assert not (out / "sweep.csv").exists() and not (out / "runs").exists()


def test_python_api_raises_before_running(tmp_path):
    with pytest.raises(SweepError, match="has no 'nope'"):
        sweep(PAPER, tmp_path, params=[("plant.nope", (1, 2))], workers=0)
    assert not (tmp_path / "runs").exists()


@pytest.mark.subprocess
def test_wired_into_ehst_cli(tmp_path):
    done = subprocess.run([sys.executable, "-m", "ehst.cli", "sweep", str(PAPER), "--param",
                           "plant.nope=1,2", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.startswith("ehst: error: --param plant.nope:"), done.stderr


def _worker_settings():
    import os

    import dask

    return (os.environ.get("MALLOC_TRIM_THRESHOLD_"),
            dask.config.get("distributed.worker.profile.enabled"))


@pytest.mark.dask
@pytest.mark.slow
def test_embedded_cluster_workers_run_without_the_slowing_dask_defaults():
    # Dask's MALLOC_TRIM_THRESHOLD_=65536 and its 10-ms stack profiler made a run in a worker
    # up to 2x slower than in-process (docs/performance.md, benchmark 4): the workers of
    # ehst's own LocalCluster must have neither
    from ehst.sweep.engine import _close, _connect

    client = _connect(None, 1, 30.0)
    try:
        settings = list(client.run(_worker_settings).values())
    finally:
        _close(client, own_cluster=True)
    assert settings == [(None, False)]
