"""What the master knows about an FMU: its model description, grouped into ports.

The master never imports an FMU's Python; everything comes from ``modelDescription.xml`` via
``fmpy.read_model_description``, grouped into ports by the one rule of
:mod:`ehst.fmi.model_ports` (which ``ehst info`` reads with too): structured scalars
``name[1]`` .. ``name[n]`` form one vector port ``name``; a single element stays addressable
as ``name[k]``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from fmpy import read_model_description

from ..archive import ArchiveError, check_fmu
from ..files import file_sha256
from ..fmi.model_ports import Port, group_ports, listed_ports, read_scalars
from .errors import CosimError

#: SHA-256 of an FMU's bytes -> the interface read from them in this process
_READ: dict[str, FmuInterface] = {}


class FmuLoadError(CosimError):
    """A file that is no readable FMI 2.0 co-simulation FMU (the message says why)."""


@dataclass(frozen=True)
class ParameterAssignment:
    """Values written to a parameter (one scalar or a whole vector) before initialization."""

    name: str
    type: str
    vrs: tuple[int, ...]
    values: tuple


@dataclass(frozen=True)
class FmuInterface:
    """Ports, parameters and output dependencies of one FMU file."""

    path: Path
    model_name: str
    model_identifier: str
    guid: str
    ports: dict  # name -> Port (vectors by base name, plus every scalar by its own name)
    dependencies: dict  # output vr -> tuple of input vrs, or None (undeclared: every input)
    default_step_size: float | None
    generation_tool: str = ""
    can_serialize_state: bool = False  # canGetAndSetFMUstate and canSerializeFMUstate

    @classmethod
    def read(cls, path) -> FmuInterface:
        """Read ``path``'s model description; raise :class:`FmuLoadError` if it is unusable.

        Bytes read before in this process (the same SHA-256) give the interface read then:
        ``ehst compare`` resolves its scenario once per controller, and a read costs 13 ms
        per FMU against 1 ms for the digest (measured).
        """
        path = Path(path)
        if not path.is_file():
            raise FmuLoadError(f"no FMU file at '{path}'")
        key = file_sha256(path)
        known = _READ.get(key)
        if known is None:
            known = _READ[key] = cls._read(path)
        return known if known.path == path else dataclasses.replace(known, path=path)

    @classmethod
    def _read(cls, path: Path) -> FmuInterface:
        try:
            check_fmu(path)  # safe member names, bounded sizes, before fmpy reads it
            md = read_model_description(str(path), validate=False)
        except ArchiveError as error:
            raise FmuLoadError(f"'{path}' is not a readable FMU: {error.detail}") from None
        except Exception as error:  # fmpy raises bare Exception, zipfile/lxml their own
            first = str(error).strip().splitlines()[0] if str(error).strip() else type(
                error).__name__
            raise FmuLoadError(f"'{path}' is not a readable FMU: {first}") from None
        if not str(md.fmiVersion).startswith("2.") or md.coSimulation is None:
            raise FmuLoadError(f"'{path}' is not an FMI 2.0 co-simulation FMU "
                               f"(fmiVersion {md.fmiVersion!r})")
        scalars = read_scalars(md)
        inputs = {s.vr for s in scalars if s.causality == "input"}
        dependencies = {}
        for unknown in md.outputs:
            deps = unknown.dependencies
            dependencies[unknown.variable.valueReference] = (
                None if deps is None
                else tuple(d.valueReference for d in deps if d.valueReference in inputs))
        for s in scalars:  # outputs missing from ModelStructure: read as depending on all
            if s.causality == "output":
                dependencies.setdefault(s.vr, None)
        experiment = md.defaultExperiment
        return cls(path, md.modelName, md.coSimulation.modelIdentifier, md.guid,
                   group_ports(scalars), dependencies,
                   None if experiment is None or experiment.stepSize is None
                   else float(experiment.stepSize), md.generationTool or "",
                   bool(md.coSimulation.canGetAndSetFMUstate
                        and md.coSimulation.canSerializeFMUstate))

    def port(self, name: str) -> Port | None:
        """The port (vector or scalar) or single element called ``name``, or None."""
        return self.ports.get(name)

    def ports_of(self, causality: str) -> list[Port]:
        """Top-level ports of a causality (vectors whole, not their elements), in vr order."""
        return [p for p in listed_ports(self.ports) if p.causality == causality]

    def feedthrough(self, output_vr: int) -> tuple[int, ...] | None:
        """Input vrs that output ``output_vr`` depends on directly (None: every input)."""
        return self.dependencies.get(output_vr)
