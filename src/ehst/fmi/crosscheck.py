"""FMI cross-check references for every FMU (``ehst build --cross-check DIR``).

Writes the layout of the FMI cross-check vendor repositories::

    DIR/fmus/2.0/cs/<platform>/ehst/<version>/<Model>/
        <Model>.fmu  <Model>_ref.csv  <Model>_in.csv (if it has inputs)  <Model>_ref.opt
        ReadMe.md

so that ``fmpy.cross_check.validate_vendor_repo.validate_repo(DIR)`` accepts it and any
importing tool can re-simulate each FMU and compare.

The experiment: 0.25 s at the FMUs' fixed step of 0.5 ms (the controllers refuse any other
step), default parameters, 501 rows (under the cross-check's 1000-row guidance and 1 MB
limit). Inputs are smooth sines, the same for every FMU of a unit: amplitude by unit (1 mm,
1 mrad, 2 mA, 20 kN, 1 MPa; a '/s', '/s2', '/s3' unit gets the matching derivative of the
same sine), 2 Hz, phase 0.5 rad per element, 0.2 rad more on measured inputs than on
references (``*_ref``) so that a controller sees a tracking error.

The reference is computed by ehst's own stepping loop on the FMI 2.0 C API (not by fmpy's
``simulate_fmu``) with the cross-check convention: inputs of ``t_k`` are set before the step
from ``t_k`` and held over it; outputs are sampled after each step (so an output with direct
feedthrough at ``t_k+1`` still sees the inputs of ``t_k``), and at ``t_0`` after
initialization with the inputs of ``t_0``.
"""

from __future__ import annotations

import math
import platform
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
from fmpy.util import write_csv  # quoted names, floats that read back exactly

from .. import __version__
from ..archive import safe_extract
from .build import BuildError, builtin_fmu, fmu_scripts
from .ports import VECTOR_ELEMENT

START_TIME = 0.0
STOP_TIME = 0.25  # s
STEP_SIZE = 5e-4  # s: the controllers' sample_time
FREQUENCY = 2.0  # Hz
REL_TOL = 1e-6
#: amplitude of an input sine per base unit (derivatives scale by omega^n)
AMPLITUDES = {"m": 1e-3, "rad": 1e-3, "A": 2e-3, "N": 2e4, "Pa": 1e6}
_DERIVATIVE = re.compile(r"^(.*?)/s(\d?)$")


class CrossCheckError(BuildError):
    """An FMU whose reference cannot be computed (the message names it and the FMI call)."""


def platform_name() -> str:
    """The cross-check platform folder of this machine (linux64, win64, darwin64)."""
    system = {"Linux": "linux", "Windows": "win", "Darwin": "darwin"}.get(platform.system(),
                                                                          "linux")
    return f"{system}64"


def model_dir(out_dir, model: str) -> Path:
    """``out_dir/fmus/2.0/cs/<platform>/ehst/<version>/<model>``."""
    return Path(out_dir) / "fmus" / "2.0" / "cs" / platform_name() / "ehst" / __version__ / model


def input_values(name: str, unit: str | None, t: np.ndarray) -> np.ndarray:
    """The documented input sine of scalar ``name`` in ``unit`` at times ``t`` (s)."""
    base, order = unit or "1", 0
    match = _DERIVATIVE.match(base)
    if match:
        base, order = match.group(1), int(match.group(2) or 1)
    amplitude = AMPLITUDES.get(base, 1e-3)
    element = VECTOR_ELEMENT.match(name)
    k = int(element.group(2)) if element else 1
    port = element.group(1) if element else name
    phase = 0.5 * (k - 1) + (0.0 if port.endswith("_ref") else 0.2)
    omega = 2 * math.pi * FREQUENCY
    return amplitude * omega ** order * np.sin(omega * t + phase + order * math.pi / 2)


def _structured(time: np.ndarray, columns: dict[str, np.ndarray]) -> np.ndarray:
    dtype = [("time", np.float64)] + [(n, np.float64) for n in columns]
    array = np.zeros(len(time), dtype=dtype)
    array["time"] = time
    for name, values in columns.items():
        array[name] = values
    return array


def reference_result(fmu, inputs: np.ndarray | None, stop_time: float = STOP_TIME,
                     step_size: float = STEP_SIZE) -> np.ndarray:
    """Outputs of ``fmu`` at every step from START_TIME to ``stop_time`` (see module doc)."""
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu), validate=False)
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    in_vars = {v.name: v.valueReference for v in md.modelVariables if v.causality == "input"}
    in_names = [] if inputs is None else list(inputs.dtype.names[1:])
    in_vrs = [in_vars[n] for n in in_names]
    out_vrs = [v.valueReference for v in outputs]
    n_steps = round((stop_time - START_TIME) / step_size)
    rows = np.empty((n_steps + 1, len(outputs)))
    unzipped = str(safe_extract(fmu, tempfile.mkdtemp(prefix="ehst_crosscheck_")))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="crosscheck")
    try:
        slave.instantiate()
        slave.setupExperiment(startTime=START_TIME, stopTime=stop_time)
        slave.enterInitializationMode()
        if in_vrs:
            slave.setReal(in_vrs, [float(inputs[n][0]) for n in in_names])
        slave.exitInitializationMode()
        rows[0] = slave.getReal(out_vrs)
        for k in range(n_steps):
            if in_vrs:
                slave.setReal(in_vrs, [float(inputs[n][k]) for n in in_names])
            slave.doStep(currentCommunicationPoint=START_TIME + k * step_size,
                         communicationStepSize=step_size)
            rows[k + 1] = slave.getReal(out_vrs)
        slave.terminate()
        slave.freeInstance()
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)
    time = START_TIME + np.arange(n_steps + 1) * step_size
    return _structured(time, {v.name: rows[:, j] for j, v in enumerate(outputs)})


def input_table(fmu, stop_time: float = STOP_TIME,
                step_size: float = STEP_SIZE) -> np.ndarray | None:
    """The ``_in.csv`` table of ``fmu`` (None if it has no inputs)."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu), validate=False)
    variables = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    if not variables:
        return None
    n_steps = round((stop_time - START_TIME) / step_size)
    time = START_TIME + np.arange(n_steps + 1) * step_size
    return _structured(time, {v.name: input_values(v.name, v.unit or (
        v.declaredType.unit if v.declaredType is not None else None), time)
        for v in variables})


def write_opt(path: Path, stop_time: float = STOP_TIME, step_size: float = STEP_SIZE) -> None:
    """``<Model>_ref.opt``: StartTime, StopTime, StepSize, RelTol."""
    Path(path).write_text(f"StartTime, {START_TIME!r}\nStopTime, {stop_time!r}\n"
                          f"StepSize, {step_size!r}\nRelTol, {REL_TOL!r}\n", encoding="utf-8")


_README = """# {model} (ehst {version})

Reference generated by `ehst build --cross-check DIR` with ehst's own FMI 2.0 stepping loop:
{stop:g} s at a fixed communication step of {step:g} s, default parameters.
{inputs}
Outputs are sampled at t0 after initialization and after every step; inputs of t_k are set
before the step from t_k and held over it. The FMU needs Python 3 with numpy and scipy on
the importing host (its resources/requirements.txt).
"""


def cross_check(out_dir, fmus=None, stop_time: float = STOP_TIME) -> list[Path]:
    """Write the cross-check folder of every FMU; return the model folders written.

    Parameters
    ----------
    out_dir : str or Path
        The vendor-repository root (``fmus/2.0/cs/...`` is created under it).
    fmus : iterable of Path, optional
        The FMUs (default: every built-in FMU, built on demand).
    stop_time : float
        s, the experiment's length (default 0.25 s: 501 rows).

    Raises
    ------
    CrossCheckError
        (a :class:`~ehst.fmi.build.BuildError`) if an FMU fails while computing its reference.
    """
    paths = [Path(p) for p in fmus] if fmus is not None else [
        builtin_fmu(model) for model in fmu_scripts()]
    written = []
    for fmu in paths:
        model = fmu.stem
        folder = model_dir(out_dir, model)
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(fmu, folder / f"{model}.fmu")
        inputs = input_table(fmu, stop_time)
        if inputs is not None:
            write_csv(folder / f"{model}_in.csv", inputs)
        try:
            reference = reference_result(fmu, inputs, stop_time)
        except Exception as error:  # fmpy raises FMICallException or a bare Exception
            raise CrossCheckError(f"cross-check reference of '{fmu}' failed: {error}") from None
        write_csv(folder / f"{model}_ref.csv", reference)
        write_opt(folder / f"{model}_ref.opt", stop_time)
        text = ("Inputs: `" + model + "_in.csv`, smooth sines (see ehst.fmi.crosscheck)."
                if inputs is not None else "No inputs.")
        (folder / "ReadMe.md").write_text(_README.format(
            model=model, version=__version__, stop=stop_time, step=STEP_SIZE, inputs=text),
            encoding="utf-8")
        written.append(folder)
    return written
