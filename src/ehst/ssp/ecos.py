"""Run an SSP archive in Ecos (NTNU-IHB's co-simulation engine, via its ``ecospy`` wheel).

:func:`run_ecos` starts ``python -m ehst.ssp.ecos`` in a child process, which loads the
archive with Ecos's own SSP reader (``EcosSimulation(ssp_path=...)``), initializes it with
the archive's shared parameter set (``init(parameter_set="default")``, the name every ehst
export gives all its components' sets), steps it with Ecos's fixed-step algorithm and writes
the requested variables as CSV, sampled after initialization and after every step.

What Ecos does with the archive (ecospy 0.7, read from Ecos's ``ssp.cpp``, ``ssp_loader.cpp``,
``simulation.cpp`` and ``fixed_step_algorithm.cpp``):

* parameter sets are applied **by name only**, at ``init(parameter_set=NAME)``, to every
  component holding a set of that name; ``init()`` without a name applies none;
* the step is the caller's (``EcosSimulation(step_size=...)``): the ``osp:FixedStepAlgorithm``
  annotation is not read; this wrapper passes it on;
* units are not read; ``suppressUnitConversion`` is not read; linear transformations are;
* its fixed step is **Jacobi**: every FMU sets its inputs, steps and gets its outputs (in
  parallel threads), then all connections transfer; ehst's ``jacobi`` gives the same
  trajectories;
* after the transfer it sets every input and gets every output once more, so what a listener
  (this recorder, Ecos's CSV writer) sees of a direct-feedthrough output at t_k is computed
  from the inputs of t_k, one step fresher than the value its consumers received: ehst's
  jacobi, and libcosim, report the consumed value, computed from the inputs of t_(k-1);
* at initialization it propagates the initial values through the connections once per
  component, in initialization mode.

Ecos's native library needs ``libtbb.so.12`` from the ``tbb`` wheel, which pip installs into
``<prefix>/lib``, off the loader's search path: :func:`preload_tbb` loads it first (by its
full path, global symbols), so that the loader finds it by its soname and no
``LD_LIBRARY_PATH`` is needed.

This module needs ``ecospy`` and ``tbb`` (both in ehst's ``test`` extra).
"""

from __future__ import annotations

import ctypes
import sys
from pathlib import Path

import numpy as np

from ..errors import EhstError
from .export import PARAMETER_SET
from .host_process import HostResult, default_experiment, host_main, host_parser, run_host_child

TBB_SONAME = "libtbb.so.12"


class EcosError(RuntimeError, EhstError):
    """Ecos could not load or run the system (the message is Ecos's)."""


def tbb_library() -> Path | None:
    """The ``libtbb.so.12`` the ``tbb`` wheel installed, or None if there is none."""
    from importlib import metadata

    try:
        files = metadata.distribution("tbb").files or []
    except metadata.PackageNotFoundError:
        files = []
    for entry in files:
        if Path(str(entry)).name == TBB_SONAME:
            path = Path(entry.locate()).resolve()
            if path.is_file():
                return path
    candidate = Path(sys.prefix) / "lib" / TBB_SONAME
    return candidate if candidate.is_file() else None


def preload_tbb() -> None:
    """Load the tbb wheel's ``libtbb.so.12`` into this process (before ``import ecospy``).

    Raises
    ------
    EcosError
        If the tbb wheel's library is not installed.
    """
    library = tbb_library()
    if library is None:
        raise EcosError(f"Ecos needs {TBB_SONAME}: install the 'tbb' wheel "
                        "(pip install tbb, part of ehst's test extra)")
    ctypes.CDLL(str(library), mode=ctypes.RTLD_GLOBAL)


def run_ecos(ssp, variables, out_csv, stop_time: float | None = None,
             step_size: float | None = None, parameter_set: str | None = PARAMETER_SET,
             timeout: float | None = None) -> HostResult:
    """Run ``ssp`` in Ecos in a child process; return the recorded ``variables``.

    Parameters
    ----------
    ssp : str or Path
        An SSP archive (Ecos reads archives and folders).
    variables : iterable of str
        ``component.variable`` names; a vector ``component.port`` stands for ``port[1..n]``.
    out_csv : str or Path
        Where the child writes the samples (``time`` in s, then one column per scalar).
    stop_time : float, optional
        s; default: the SSD's DefaultExperiment stopTime.
    step_size : float, optional
        s; default: the SSD's ``osp:FixedStepAlgorithm`` step.
    parameter_set : str or None
        The set Ecos applies at ``init`` (None: none).
    timeout : float, optional
        s of wall time before the child is killed.

    Raises
    ------
    EcosError
        If Ecos fails (its message) or the child dies.
    """
    extra = ("--parameter-set", parameter_set or "")
    return run_host_child("ehst.ssp.ecos", "Ecos", EcosError, ssp, variables, out_csv,
                          stop_time, step_size, timeout, extra)


def _simulate(ssp: Path, variables: list[str], stop_time: float, step_size: float | None,
              parameter_set: str | None):
    """In this process: run Ecos, return (columns, rows)."""
    preload_tbb()
    from ecospy import EcosLib, EcosSimulation

    EcosLib.set_log_level("warn")
    h = step_size if step_size is not None else default_experiment(ssp)[1]
    if h is None:
        raise EcosError("no step size: give --step-size or an osp:FixedStepAlgorithm "
                        "annotation")
    n_steps = round(stop_time / h)
    try:
        sim = EcosSimulation(step_size=h, ssp_path=str(Path(ssp).resolve()))
    except Exception as error:  # ecospy raises bare Exception with Ecos's message
        raise EcosError(f"Ecos cannot load '{ssp}': {error}") from None
    try:
        names = _scalar_names(ssp, variables)
        rows = np.empty((n_steps + 1, 1 + len(names)))
        if not sim.init(parameter_set=parameter_set or None):
            raise EcosError(f"Ecos could not initialize: {EcosLib.get_last_error()}")

        def sample(i: int) -> None:
            rows[i, 0] = i * h
            for j, name in enumerate(names):
                component, _, variable = name.partition(".")
                rows[i, 1 + j] = sim.get_real(f"{component}::{variable}")

        try:
            sample(0)
        except Exception as error:  # an unknown variable: Ecos's message names it
            raise EcosError(str(error)) from None
        for i in range(1, n_steps + 1):
            sim.step()
            sample(i)
        sim.terminate()
    finally:
        sim.free()
    return tuple(names), rows


def _scalar_names(ssp, variables: list[str]) -> list[str]:
    """``component.port`` expanded to ``component.port[1..n]`` from the SSD's connectors."""
    from xml.etree import ElementTree

    from ..archive import read_member
    from .xmlns import q

    ssp = Path(ssp)
    text = ((ssp / "SystemStructure.ssd").read_bytes() if ssp.is_dir()
            else read_member(ssp, "SystemStructure.ssd"))
    root = ElementTree.fromstring(text)
    connectors: dict[str, list[str]] = {}
    for component in root.iter(q("ssd", "Component")):
        connectors[component.get("name")] = [c.get("name") for c in
                                             component.iter(q("ssd", "Connector"))]
    names = []
    for ref in variables:
        component, _, variable = ref.partition(".")
        if component not in connectors:
            raise EcosError(f"'{ref}': the archive has no component '{component}'")
        known = connectors[component]
        found = [variable] if variable in known else [
            n for n in known if n.startswith(variable + "[")]
        if not found:
            raise EcosError(f"'{ref}': component '{component}' has no connector '{variable}'")
        names += [f"{component}.{n}" for n in found]
    return names


def main(argv=None) -> int:
    """``python -m ehst.ssp.ecos SSP --out CSV --variables a.x,b.y [--stop-time T]``."""
    parser = host_parser("ehst.ssp.ecos", "Ecos")
    parser.add_argument("--parameter-set", default=PARAMETER_SET,
                        help=f"the parameter set Ecos applies (default '{PARAMETER_SET}'; "
                        "'' for none)")
    args = parser.parse_args(argv)
    return host_main(args, "ecos", EcosError, lambda ssp, variables, stop, step: _simulate(
        ssp, variables, stop, step, args.parameter_set))


if __name__ == "__main__":  # pragma: no cover
    from ..process import exit_without_teardown

    exit_without_teardown(main())
