"""The exported SSPs in libcosim, a master no one here wrote (libcosimpy's binary, run in a
child process by ``ehst.ssp.libcosim``).

libcosim's fixed-step algorithm is ehst's ``jacobi`` (every FMU steps, then all outputs are
transferred), so with the same FMUs and parameters the two give the same trajectories. Under
that scheme every direct-feedthrough block (mapping, controller, mapping again) adds one
step of loop delay: 1.5 ms around the paper loop. ``ehst export-ssp --set
simulation.algorithm=jacobi`` writes that delay into the archive as the controller's
``loop_delay_steps`` (3), which the controller compensates: the paper's own gains then track
in libcosim (docs/external-tools.md).
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from interop_helpers import PAPER, make_folder, ssd_text, write_text
from numpy.testing import assert_allclose, assert_array_equal

from ehst.cli import main
from ehst.cosim import resolve_system, simulate
from ehst.fmi.build import fmu_scripts
from ehst.scenario import load_scenario
from ehst.ssp import export_ssp, load_ssp_scenario
from ehst.ssp.libcosim import LibcosimError, run_libcosim

STOP = 0.6  # s: long enough to leave the fade-in, short enough for a 2-core CI
#: the paper's gains; the only setting for libcosim is the algorithm the archive is for
PAPER_SETTINGS = [f"simulation.stop_time={STOP}", "reference.duration=1.0",
                  "simulation.algorithm=jacobi"]
#: gains whose loop does not amplify last-bit differences (see tolerant_runs)
TOLERANT = ["controller.c1=150", "controller.c2=7500", "controller.c3=3e5",
            "controller.gamma=200", "controller.valve_compensation=false"]
AXES = ("X", "Y", "Z")


def runs(out, settings):
    """The paper SSP exported for jacobi (the loop_delay_steps ehst computes for jacobi) in
    libcosim, and ehst run on the TOML with the same --sets:
    (libcosim result, ehst metrics, ehst CSV rows)."""
    args = [a for s in settings for a in ("--set", s)]
    assert main(["export-ssp", str(PAPER), "-o", str(out / "paper.ssp"), *args]) == 0
    lib = run_libcosim(out / "paper.ssp", ["reference.pose_ref", "mapping.pose",
                                           "plant.pose_true"], out / "libcosim.csv",
                       timeout=900)
    assert main(["run", str(PAPER), "--out", str(out / "ehst"), *args]) == 0
    metrics = json.loads((out / "ehst" / "metrics.json").read_text())
    from ehst.cosim.recorder import read_results_csv

    columns, rows = read_results_csv(out / "ehst" / "results.csv")
    return lib, metrics, columns, rows


@pytest.fixture(scope="module")
def paper_runs(tmp_path_factory):
    """The paper's gains."""
    return runs(tmp_path_factory.mktemp("paper_libcosim"), PAPER_SETTINGS)


@pytest.fixture(scope="module")
def tolerant_runs(tmp_path_factory):
    """libcosim derives t and h from integer nanoseconds, ehst computes t0 + k h: last-bit
    differences. The compensated loop with the paper's gains amplifies them (the
    trajectories part at the micrometre level after about 0.1 s, measured); with these gains
    they stay at the last bit, and the same transfer order shows as the same trajectory."""
    return runs(tmp_path_factory.mktemp("tolerant_libcosim"), [*PAPER_SETTINGS, *TOLERANT])


def test_the_jacobi_archive_carries_the_loop_delay(tmp_path):
    archive = export_ssp(load_scenario(PAPER, [("simulation.algorithm", "jacobi"),
                                               ("simulation.stop_time", 0.01)]),
                         tmp_path / "paper.ssp")
    scenario = load_ssp_scenario(archive)
    # mapping, controller, mapping: three direct-feedthrough hops, with no --set
    assert dict(scenario.component("controller").parameters)["loop_delay_steps"] == 3


@pytest.mark.subprocess
@pytest.mark.libcosim
@pytest.mark.slow
def test_paper_loop_in_libcosim_agrees_with_ehst_jacobi(paper_runs):
    lib, metrics, columns, rows = paper_runs
    assert lib.rows.shape[0] == round(STOP / 0.0005) + 1
    error = lib.vector("reference.pose_ref")[:, :3] - lib.vector("mapping.pose")[:, :3]
    rms = np.sqrt(np.mean(error ** 2, axis=0))
    # row by row, as libcosim's rows are compared here: metrics.json's aligned pose_error is
    # at the plant's own time, its as-received figures are the row-by-row ones
    ours = [metrics["pose_error_as_received"][axis]["rms"] for axis in AXES]
    # pose-error RMS on X, Y, Z as ehst's jacobi run. Not to 1 %: the compensated loop with
    # the paper's gains is chaotic at the micrometre level (measured: ehst's own jacobi run
    # with the payload mass changed by 4e-16 relative moves it by 0.5 / 0.7 / 3.4 % over
    # 0.3 s), and libcosim's nanosecond time base differs from ehst's in the last bit;
    # 20 % is the spread measured over 0.6 s (17 / 10 / 1.5 %)
    assert_allclose(rms, ours, rtol=0.2)


@pytest.mark.subprocess
@pytest.mark.libcosim
@pytest.mark.slow
def test_libcosim_steps_the_same_trajectory_as_ehst_jacobi(tolerant_runs):
    lib, _, columns, rows = tolerant_runs
    # same FMUs, same transfer order; the measured difference is below 1e-16 m; 1e-12 m
    # allows for floating-point reordering only
    pose = rows[:, [1 + columns.index(f"mapping.pose[{k}]") for k in range(1, 7)]]
    assert_allclose(lib.vector("mapping.pose"), pose, rtol=0, atol=1e-12)


@pytest.mark.subprocess
@pytest.mark.libcosim
@pytest.mark.slow
def test_the_loop_tracks_in_libcosim(paper_runs):
    lib, _, _, _ = paper_runs
    reference = lib.vector("reference.pose_ref")[:, :3]
    error = reference - lib.vector("plant.pose_true")[:, :3]  # the table's true motion
    ratio = np.sqrt(np.mean(error ** 2, axis=0)) / np.sqrt(np.mean(reference ** 2, axis=0))
    # the paper's accuracy: below 1 % of the motion on every excited axis (gauss-seidel
    # gets about 0.1-0.3 %; compensated, the 3 steps of delay cost a factor of about 2)
    assert np.all(ratio < 0.01), ratio
    assert np.all(np.isfinite(lib.rows))


def test_the_carried_loop_delay_is_what_makes_the_paper_gains_track_under_jacobi():
    """Why the archive carries the loop delay: uncompensated, the paper's gains track an
    order of magnitude worse under jacobi (the table's true pose; docs/external-tools.md)."""
    rms = []
    for extra in ([], [("controller.loop_delay_steps", 0),
                       ("controller.measurement_delay_steps", 0),
                       ("controller.delay_identification", False)]):
        scenario = load_scenario(PAPER, [("simulation.stop_time", 0.3),
                                         ("reference.duration", 1.0),
                                         ("simulation.algorithm", "jacobi"), *extra,
                                         ("record.variables", ["plant.pose_true"])])
        result = simulate(resolve_system(scenario))
        error = (result.vector("reference.pose_ref")[:, :3]
                 - result.vector("plant.pose_true")[:, :3])
        rms.append(np.sqrt(np.mean(error ** 2, axis=0)))
    compensated, uncompensated = rms
    assert np.all(uncompensated > 3.0 * compensated), (compensated, uncompensated)


@pytest.mark.parametrize("identify", [False, True])
def test_paper_gains_need_the_delay_compensated_under_jacobi(identify):
    """The paper's own gains diverge under jacobi unless the controller identifies (or is
    told) the loop delay: here it is not told (both delays 0, where the master would set
    3 and 1)."""
    scenario = load_scenario(PAPER, [("simulation.stop_time", 0.2),
                                     ("simulation.algorithm", "jacobi"),
                                     ("controller.loop_delay_steps", 0),
                                     ("controller.measurement_delay_steps", 0),
                                     ("controller.delay_identification", identify),
                                     ("interlocks.pose_error_max", 1.0),  # no trip
                                     ("record.variables", ["mapping.pose"])])
    result = simulate(resolve_system(scenario))
    reference = result.vector("reference.pose_ref")[:, :3]
    error = reference - result.vector("mapping.pose")[:, :3]
    ratio = np.sqrt(np.mean(error ** 2, axis=0)) / np.sqrt(np.mean(reference ** 2, axis=0))
    # measured over the 0.2 s (interlock off): identified before it rings, 0.2-2.3 % of the
    # motion; not compensated, the loop rings at 13-59 %
    if identify:
        assert np.all(ratio < 0.1), ratio
    else:
        assert np.all(ratio > 0.1), ratio


SINGLE = """
[simulation]
stop_time = 0.05
step_size = 0.0005
algorithm = "jacobi"
[components.it]
fmu = "MODEL"
[record]
variables = ["it.*"]
"""


@pytest.mark.parametrize("model", sorted(fmu_scripts()), ids=sorted(fmu_scripts()))
@pytest.mark.subprocess
@pytest.mark.libcosim
def test_each_fmu_runs_in_libcosim_with_its_defaults(tmp_path, model):
    """Only the SSD's connectors (the documented ports) and the FMU's defaults: no other
    configuration, and libcosim computes what ehst does."""
    toml = write_text(tmp_path, "single.toml", SINGLE.replace("MODEL", model), {})
    archive = export_ssp(load_scenario(toml), tmp_path / f"{model}.ssp")
    ours = simulate(resolve_system(load_ssp_scenario(archive)))
    assert ours.ok
    outputs = sorted({c.split("[")[0] for c in ours.columns})
    lib = run_libcosim(archive, outputs, tmp_path / "lib.csv", timeout=300)
    assert set(lib.columns) == set(ours.columns)
    for column in ours.columns:
        # same FMU, same steps; libcosim derives t and h from integer nanoseconds, so the
        # stiff plant sees last-bit differences of h (measured: up to 4e-11 relative)
        assert_allclose(lib.column(column), ours.column(column), rtol=1e-9, atol=1e-15,
                        err_msg=column)
    assert np.all(np.isfinite(lib.rows))


@pytest.mark.subprocess
@pytest.mark.libcosim
def test_libcosim_applies_the_first_parameter_set_and_ignores_units(tmp_path, test_fmus):
    """What libcosim ignores, on a system made for the purpose: the second binding of
    'src' (scale = 3) and the m/s -> m mismatch of speed -> g.u, which ehst refuses."""
    folder = tmp_path / "sys"
    make_folder(folder, test_fmus, ssd_text(start="speed"))
    lib = run_libcosim(folder, ["src.y", "src.speed", "g.y"], tmp_path / "lib.csv",
                       timeout=300)
    k = np.round(lib.rows[:, 0] / 0.001)
    assert_array_equal(lib.column("src.y"), 2.0 * (k + 1))  # first set only: scale 2
    speed = lib.column("src.speed")
    # jacobi transfer: g sees speed of the previous step (and at t0 the initial value)
    expected = 10.0 * np.concatenate(([speed[0]], speed[:-1]))
    assert_array_equal(lib.column("g.y"), expected)
    shutil.rmtree(folder)


@pytest.mark.subprocess
@pytest.mark.libcosim
def test_a_controller_refuses_another_step_in_libcosim_and_says_why(tmp_path):
    archive = export_ssp(load_scenario(PAPER, [("simulation.stop_time", 0.01)]),
                         tmp_path / "paper.ssp")
    with pytest.raises(LibcosimError, match=r"controller: step at t = 0 s failed: "
                       r"communication step 0.001 s differs from the controller's "
                       r"sample_time 0.0005 s"):
        run_libcosim(archive, ["mapping.pose"], tmp_path / "lib.csv", step_size=0.001,
                     timeout=300)
