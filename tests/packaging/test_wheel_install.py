"""ehst installed as users install it: the sdist and the wheel built from it (``python -m
build``, as a release is made), the wheel installed with its dependencies into a fresh venv
(no system site-packages, no source tree on its path; the venv inside some other git checkout,
as a user's project venv is), then used from an empty folder: ``--version``, ``build``, a 1-s
run of the shipped paper scenario (its metrics.json equal to the clone's to the bit), a 1-pass
2-s iteration of a shipped record scenario, ``export-fmu`` and ``report``. An install that
leaves out the FMU scripts, a scenario or a record fails here.

The dependencies are pinned to this environment's versions (``pip freeze`` as constraints), so
the bit-for-bit comparison with the clone compares ehst, not two numpy releases; pip takes them
from its cache. The figures (build, venv, install) are printed: ``pytest -s``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tarfile
import time
import zipfile
from pathlib import Path

import pytest
from cli_kit import REPO, run_ehst

import ehst
from ehst.provenance import ehst_release

pytestmark = [pytest.mark.slow, pytest.mark.subprocess]

#: the largest wheel we accept (bytes): it carries code, scripts, scenarios and records only
WHEEL_LIMIT = 15 * 1024 * 1024
SHIPPED_FILES = sorted(
    path.relative_to(REPO) for folder in ("fmus", "scenarios")
    for path in (REPO / folder).rglob("*")
    if path.is_file() and not any(part.startswith((".", "__pycache__"))
                                  for part in path.relative_to(REPO).parts))
PAPER_RUN = ("--set", "simulation.stop_time=1")


def _timed(figures: dict, name: str, command: list[str], **options) -> None:
    """Run ``command`` to its end (CalledProcessError with its output if it fails)."""
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, **options)
    figures[name] = time.perf_counter() - start
    assert done.returncode == 0, f"{' '.join(map(str, command))}:\n{done.stdout}\n{done.stderr}"


@pytest.fixture(scope="module")
def dist(tmp_path_factory) -> dict:
    """``{"sdist": path, "wheel": path, "figures": {...}}``: built from the working tree."""
    out = tmp_path_factory.mktemp("dist")
    figures = {}
    _timed(figures, "python -m build (sdist, then the wheel from it)",
           [sys.executable, "-m", "build", "--outdir", str(out), str(REPO)])
    (sdist,), (wheel,) = out.glob("*.tar.gz"), out.glob("*.whl")
    return {"sdist": sdist, "wheel": wheel, "figures": figures}


@pytest.fixture(scope="module")
def user(dist, tmp_path_factory):
    """The fresh venv with the wheel installed: its ``ehst``, ``python``, an environment with
    an empty FMU cache, an empty working folder."""
    root = tmp_path_factory.mktemp("user")
    checkout = root / "project"  # a user's own git checkout, holding the venv
    subprocess.run(["git", "init", "-q", str(checkout)], check=True)
    subprocess.run(["git", "-C", str(checkout), "-c", "user.name=u", "-c", "user.email=u@u",
                    "commit", "-q", "--allow-empty", "-m", "a project"], check=True)
    venv, figures = checkout / "venv", dist["figures"]
    constraints = root / "constraints.txt"
    frozen = subprocess.run([sys.executable, "-m", "pip", "freeze", "--exclude-editable",
                             "--exclude", "ehst"], capture_output=True, text=True, check=True)
    constraints.write_text("".join(f"{line}\n" for line in frozen.stdout.splitlines()
                                   if "==" in line and " @ " not in line))
    # no pip of its own (ensurepip: 8 s more); this environment's pip installs into it
    _timed(figures, "python -m venv --without-pip",
           [sys.executable, "-m", "venv", "--without-pip", str(venv)])
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV", "EHST_FMU_CACHE")}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    _timed(figures, "pip install the wheel and its dependencies",
           [sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install",
            "-q", "--no-compile", "-c", str(constraints), str(dist["wheel"])], env=env,
           timeout=900)
    env["EHST_FMU_CACHE"] = str(root / "fmu-cache")
    work = root / "work"
    work.mkdir()
    print("\n" + "\n".join(f"{name}: {seconds:.1f} s" for name, seconds in figures.items()))
    yield {"ehst": str(venv / "bin" / "ehst"), "python": str(venv / "bin" / "python"),
           "env": env, "work": work, "cache": root / "fmu-cache", "venv": venv}
    shutil.rmtree(venv)  # 0.6 GB of dependencies: not kept with pytest's last temporary folders


def ehst_as_user(user, *args, timeout=600) -> subprocess.CompletedProcess:
    """``ehst ARGS`` of the fresh venv, in its empty working folder."""
    return subprocess.run([user["ehst"], *map(str, args)], capture_output=True, text=True,
                          cwd=user["work"], env=user["env"], timeout=timeout)


def python_as_user(user, code: str, **extra_env) -> str:
    done = subprocess.run([user["python"], "-c", code], capture_output=True, text=True,
                          cwd=user["work"], env={**user["env"], **extra_env}, check=True)
    return done.stdout


def test_the_wheel_holds_the_fmu_scripts_scenarios_and_records_byte_for_byte(dist):
    size = dist["wheel"].stat().st_size
    print(f"\nwheel: {dist['wheel'].name}, {size} bytes")
    assert size < WHEEL_LIMIT
    with zipfile.ZipFile(dist["wheel"]) as wheel:
        names = set(wheel.namelist())
        for relative in SHIPPED_FILES:
            member = f"ehst/data/{relative.as_posix()}"
            assert member in names, member
            assert wheel.read(member) == (REPO / relative).read_bytes(), member
        assert wheel.read("ehst/data/COMMIT").decode().strip() == ehst_release()["ehst_commit"]
    shipped = {n for n in names if n.startswith("ehst/data/")} - {"ehst/data/COMMIT"}
    assert len(shipped) == len(SHIPPED_FILES)  # nothing else (no dotfiles, no caches)
    assert {n.split("/")[0] for n in names} == {"ehst", f"ehst-{ehst.__version__}.dist-info"}


def test_the_sdist_holds_the_top_level_folders(dist):
    with tarfile.open(dist["sdist"]) as sdist:
        top = sdist.getnames()[0].split("/")[0]
        names = set(sdist.getnames())
        commit = sdist.extractfile(f"{top}/COMMIT").read().decode().strip()
    for relative in SHIPPED_FILES:
        assert f"{top}/{relative.as_posix()}" in names, relative
    assert commit == ehst_release()["ehst_commit"]


def test_the_version_and_nothing_of_the_source_tree(user):
    done = ehst_as_user(user, "--version")
    assert done.returncode == 0, done.stderr
    package = python_as_user(user, "import ehst, os; print(os.path.dirname(ehst.__file__))")
    assert Path(package.strip()).is_relative_to(user["venv"])
    # the commit the wheel was built from, not the one of the checkout the venv lies in
    commit = ehst_release()["ehst_commit"]
    assert commit and done.stdout.startswith(
        f"ehst {ehst.__version__} (commit {commit}) from {package.strip()} (Python ")
    path = python_as_user(user, "import sys; print('\\n'.join(sys.path))").split()
    assert not [entry for entry in path if Path(entry).is_relative_to(REPO)]


def test_build_from_an_empty_folder(user):
    done = ehst_as_user(user, "build", "--out", "fm")
    assert done.returncode == 0, done.stderr
    built = sorted(p.name for p in (user["work"] / "fm").glob("*.fmu"))
    assert len(built) == len(list((REPO / "fmus").glob("*.py"))) and "Aismc.fmu" in built


@pytest.fixture(scope="module")
def paper_runs(user, tmp_path_factory) -> dict:
    """The 1-s paper run of the wheel (by its shipped name) and of the clone (by its file)."""
    done = ehst_as_user(user, "run", "paper_random", *PAPER_RUN, "--out", "paper")
    assert done.returncode == 0, done.stderr
    clone_out = tmp_path_factory.mktemp("clone") / "paper"
    cloned = run_ehst("run", str(REPO / "scenarios/paper_random.toml"), *PAPER_RUN,
                      "--out", str(clone_out), cwd=clone_out.parent, timeout=600)
    assert cloned.returncode == 0, cloned.stderr
    return {"wheel": user["work"] / "paper", "clone": clone_out}


def test_the_paper_run_equals_the_clones_to_the_bit(paper_runs, user):
    wheel = (paper_runs["wheel"] / "metrics.json").read_bytes()
    assert wheel == (paper_runs["clone"] / "metrics.json").read_bytes()
    assert (paper_runs["wheel"] / "results.csv").read_bytes() == (
        paper_runs["clone"] / "results.csv").read_bytes()
    assert json.loads(wheel)["pose_error"]["Z"]["rms"] > 0  # a run that tracked something
    scenario = json.loads((paper_runs["wheel"] / "run.json").read_text())["provenance"][
        "scenario"]
    assert Path(scenario["path"]).is_relative_to(user["venv"])
    assert scenario["text"] == (REPO / "scenarios/paper_random.toml").read_text()


def test_the_cache_keys_are_the_clones(paper_runs, user):
    """The same interpreter computes each FMU's source hash (its cache folder) from the
    installed package and from the source tree: equal, and the wheel's run built into them."""
    code = ("import json; from ehst.fmi.build import fmu_scripts, source_hash; "
            "print(json.dumps({m: [str(p), source_hash(p)] for m, p in fmu_scripts().items()}))")
    installed = json.loads(python_as_user(user, code))
    cloned = json.loads(python_as_user(user, code, PYTHONPATH=str(REPO / "src")))
    assert {Path(p).parent for p, _ in installed.values()} == {
        user["venv"] / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}" /
        "site-packages" / "ehst" / "data" / "fmus"}
    assert {Path(p).parent for p, _ in cloned.values()} == {REPO / "fmus"}
    assert {m: h for m, (_, h) in installed.items()} == {m: h for m, (_, h) in cloned.items()}
    used = {p.parent.name for p in user["cache"].glob("*/*.fmu")}
    assert used and used <= {h for _, h in installed.values()}


def test_iterate_export_and_report_from_an_empty_folder(paper_runs, user):
    iterated = ehst_as_user(user, "iterate", "elcentro", "--iterations", "1", "--set",
                            "simulation.stop_time=2", "--out", "iterated")
    assert iterated.returncode == 0, iterated.stderr
    assert json.loads((user["work"] / "iterated/iteration.json").read_text())
    exported = ehst_as_user(user, "export-fmu", "paper_random", "-o", "loop.fmu")
    assert exported.returncode == 0, exported.stderr
    assert zipfile.is_zipfile(user["work"] / "loop.fmu")
    for folder in ("paper", "iterated"):
        reported = ehst_as_user(user, "report", folder)
        assert reported.returncode == 0, reported.stderr
        assert (user["work"] / folder / "report.html").stat().st_size > 0
