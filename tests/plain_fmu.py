"""FMUs built by plain pythonfmu (not by ehst), as a user brings their own, for the tests."""

from __future__ import annotations

from pathlib import Path


def build_plain_fmu(script: Path, dest: Path, **options) -> Path:
    """pythonfmu's FmuBuilder on ``script`` into ``dest`` (no execution tool, fixed steps
    unless ``options`` say otherwise), from the installed pythonfmu: once a process has
    loaded an FMU, ``import pythonfmu`` may find that FMU's copy, without the export binaries,
    and the builder then writes an FMU with no shared library
    (:func:`ehst.fmi.build.pythonfmu_builder`)."""
    from ehst.fmi.build import pythonfmu_builder

    settings = {"needsExecutionTool": False, "canHandleVariableCommunicationStepSize": False}
    return Path(pythonfmu_builder().build_FMU(Path(script), dest=Path(dest),
                                              **(settings | options)))
