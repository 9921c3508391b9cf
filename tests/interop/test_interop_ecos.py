"""The exported SSPs in Ecos, a second master no one here wrote (ecospy's binary, run in a
child process by ``ehst.ssp.ecos``).

Ecos steps every FMU from the outputs of the previous step (ehst's ``jacobi``), so with the
same FMUs and parameters the plant moves exactly as under ehst's jacobi. What differs is what
it *reports* of a direct-feedthrough output: after transferring the outputs it sets every
input and gets every output once more, so its ``mapping.pose`` at t_k is computed from the
strokes of t_k, where ehst and libcosim report the value the controller received, computed
from the strokes of t_(k-1). That one step is the whole difference between their pose-error
figures (docs/external-tools.md).
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from interop_helpers import PAPER, make_folder, ssd_text, zip_folder
from numpy.testing import assert_allclose, assert_array_equal

from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario
from ehst.ssp import export_ssp
from ehst.ssp.ecos import EcosError, run_ecos

STOP = 0.4  # s: past the fade-in's first swing, short enough for a 2-core CI
#: the archive exported for jacobi (it carries jacobi's loop delay), the paper's gains
SETTINGS = [("simulation.stop_time", STOP), ("reference.duration", 1.0),
            ("simulation.algorithm", "jacobi")]
#: gains whose loop does not amplify last-bit differences (see below)
TOLERANT = [("controller.c1", 150.0), ("controller.c2", 7500.0), ("controller.c3", 3e5),
            ("controller.gamma", 200.0), ("controller.valve_compensation", False)]
RECORD = ["reference.pose_ref", "mapping.pose", "plant.pose_true"]


def runs(out, settings):
    """The exported archive in Ecos, and ehst's jacobi run of the same scenario."""
    archive = export_ssp(load_scenario(PAPER, settings), out / "paper.ssp")
    ecos = run_ecos(archive, RECORD, out / "ecos.csv", timeout=900)
    scenario = load_scenario(PAPER, [*settings, ("record.variables", RECORD)])
    return ecos, simulate(resolve_system(scenario))


@pytest.fixture(scope="module")
def paper_runs(tmp_path_factory):
    return runs(tmp_path_factory.mktemp("paper_ecos"), SETTINGS)


@pytest.fixture(scope="module")
def tolerant_runs(tmp_path_factory):
    """Ecos accumulates its time as t + h where ehst computes t0 + k h: last-bit differences
    of the reference's time. The compensated loop with the paper's gains amplifies them
    (its trajectories part at the micrometre level after about 0.1 s, measured); with these
    gains they stay at the last bit, and the semantics show exactly."""
    return runs(tmp_path_factory.mktemp("tolerant_ecos"), [*SETTINGS, *TOLERANT])


@pytest.mark.subprocess
@pytest.mark.ecos
@pytest.mark.slow
def test_the_plant_moves_in_ecos_exactly_as_under_ehst_jacobi(tolerant_runs):
    ecos, ours = tolerant_runs
    assert ecos.rows.shape[0] == round(STOP / 0.0005) + 1
    # the plant has no direct feedthrough: what Ecos reports is its state; the measured
    # difference is below 1e-16 m (floating point only)
    assert_allclose(ecos.vector("plant.pose_true"), ours.vector("plant.pose_true"),
                    rtol=0, atol=1e-12)


@pytest.mark.subprocess
@pytest.mark.ecos
@pytest.mark.slow
def test_ecos_reports_the_feedthrough_pose_one_step_fresher(tolerant_runs):
    ecos, ours = tolerant_runs
    fresh, consumed = ecos.vector("mapping.pose"), ours.vector("mapping.pose")
    assert_allclose(fresh[:-1], consumed[1:], rtol=0, atol=1e-12)
    # and that is a real difference at the same time stamp (micrometres, not rounding)
    assert np.abs(fresh[1:] - consumed[1:]).max() > 1e-6


@pytest.mark.subprocess
@pytest.mark.ecos
@pytest.mark.slow
def test_pose_error_in_ecos_equals_ehst_jacobi_within_the_loop_s_own_spread(paper_runs):
    ecos, ours = paper_runs
    # the pose error of the table, on the same footing in both hosts (the plant's own pose)
    theirs = ecos.vector("reference.pose_ref")[:, :3] - ecos.vector("plant.pose_true")[:, :3]
    mine = ours.vector("reference.pose_ref")[:, :3] - ours.vector("plant.pose_true")[:, :3]
    rms = np.sqrt(np.mean(theirs ** 2, axis=0))
    # not to 1 %: the compensated loop with the paper's gains is chaotic at the micrometre
    # level (ehst's own run moves by up to 3.4 % when the payload mass changes by 4e-16
    # relative), and Ecos's time base differs from ehst's in the last bit (see tolerant_runs)
    assert_allclose(rms, np.sqrt(np.mean(mine ** 2, axis=0)), rtol=0.2)
    reference = ecos.vector("reference.pose_ref")[:, :3]
    assert np.all(rms < 0.01 * np.sqrt(np.mean(reference ** 2, axis=0)))  # paper accuracy


@pytest.mark.subprocess
@pytest.mark.ecos
def test_ecos_applies_parameter_sets_by_name_and_ignores_units(tmp_path, test_fmus):
    """On a system made for the purpose: 'src' holds sets 'first' (scale 2, offset 1) and
    'second' (scale 3), 'g' a set 'gain' (k = 10); speed (m/s) -> g.u (m) is refused by ehst."""
    folder = tmp_path / "sys"
    make_folder(folder, test_fmus, ssd_text(start="speed"))
    archive = zip_folder(folder, tmp_path / "foreign.ssp")
    shutil.rmtree(folder)
    named = run_ecos(archive, ["src.y", "src.speed", "g.y"], tmp_path / "first.csv",
                     parameter_set="first", timeout=300)
    k = np.round(named.rows[:, 0] / 0.001)
    assert_array_equal(named.column("src.y"), 2.0 * (k + 1))  # set 'first' only
    # g's set has another name: not applied, k stays 2; and Ecos reports g.y from the
    # speed of the same step (its extra set/get after the transfer)
    assert_array_equal(named.column("g.y"), 2.0 * named.column("src.speed"))
    other = run_ecos(archive, ["src.y", "g.y"], tmp_path / "gain.csv", parameter_set="gain",
                     timeout=300)
    assert_array_equal(other.column("src.y"), k)  # scale 1, offset 0: FMU defaults
    assert_array_equal(other.column("g.y"), 10.0 * k)


@pytest.mark.subprocess
@pytest.mark.ecos
def test_the_export_gives_ecos_one_set_for_the_whole_system(tmp_path):
    scenario = load_scenario(PAPER, [("simulation.stop_time", 0.05),
                                     ("reference.rms", 0.0005)])
    archive = export_ssp(scenario, tmp_path / "paper.ssp")
    applied = run_ecos(archive, ["reference.pose_ref"], tmp_path / "a.csv", timeout=300)
    ignored = run_ecos(archive, ["reference.pose_ref"], tmp_path / "b.csv",
                       parameter_set=None, timeout=300)
    ours = simulate(resolve_system(scenario)).vector("reference.pose_ref")
    assert_allclose(applied.vector("reference.pose_ref"), ours, rtol=0, atol=1e-15)
    # without the name Ecos applies nothing: the reference's default RMS, another signal
    assert np.abs(ignored.vector("reference.pose_ref") - ours).max() > 1e-9


@pytest.mark.subprocess
@pytest.mark.ecos
def test_an_unknown_variable_is_named(tmp_path):
    archive = export_ssp(load_scenario(PAPER, [("simulation.stop_time", 0.002)]),
                         tmp_path / "paper.ssp")
    with pytest.raises(EcosError, match=r"'mapping.nothing': component 'mapping' has no "
                       r"connector 'nothing'"):
        run_ecos(archive, ["mapping.nothing"], tmp_path / "x.csv", timeout=300)
