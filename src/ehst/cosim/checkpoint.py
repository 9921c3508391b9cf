"""Checkpoints of a run, to restart it where it stopped with bit-identical results.

A checkpoint taken at communication point ``t_k`` (before the FMUs step from it) holds
every FMU's state serialised by ``fmi2SerializeFMUstate`` (after its step to ``t_k``), the
master's state (``k`` and the value buffer of connected outputs it holds) and the state of
each step participant (:mod:`ehst.cosim.participants`: the recorder's position, i.e. rows
recorded and bytes of the CSV; the interlocks' hold counters, onset readings and trip; the
trip hold's progress), plus a fingerprint of what ran (scenario text, --set and --swap
values, FMU files, step size, stop time) so that a resume of something else is refused.

File: ``<folder>/checkpoint-<k>.npz`` (numpy's zip of arrays, read with
``allow_pickle=False``): ``meta`` (UTF-8 JSON: step, format, fingerprint), ``values``
(float64), ``state<i>`` (uint8, the i-th component's serialised state) and
``part.<key>.<name>`` (a participant's arrays). A file of another format (an older ehst's) is
refused with one line. Written to a temporary name, fsynced, then renamed: a
checkpoint file is complete or absent. The recorder's files are fsynced before it, so the rows
it points to are on disk. Older checkpoint files are removed once the new one is in place.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..files import file_sha256

FORMAT = 4  # 2: the value buffer laid out by contiguous_layout; 3: the participants' states;
# 4: under jacobi the point's row is taken after the checkpoint, as under gauss-seidel
_NAME = re.compile(r"^checkpoint-(\d+)\.npz$")


@dataclass(frozen=True)
class Checkpoint:
    """The state of a run at communication point ``t_step``."""

    step: int  # k: the run goes on with communication point t_k
    values: np.ndarray  # the master's value buffer (connected and recorded scalars)
    states: tuple[bytes, ...]  # serialised FMU state, one per component in system order
    fingerprint: dict  # what ran (see fingerprint())
    parts: dict = field(default_factory=dict)  # participant key -> its state() (arrays)

    @property
    def rows(self) -> int:
        """Rows recorded before it (the spool holds exactly these)."""
        return int(self.parts["recorder"]["rows"][0])

    @property
    def csv_bytes(self) -> int:
        """Length of results.csv holding exactly these rows (0: no CSV)."""
        return int(self.parts["recorder"]["csv_bytes"][0])


@dataclass(frozen=True)
class Checkpointing:
    """Where and how often :func:`~ehst.cosim.master.simulate` writes checkpoints."""

    folder: Path
    every_steps: int  # communication steps between two checkpoints (> 0)
    fingerprint: dict


def fingerprint(system, overrides=(), swaps=()) -> dict:
    """What a resumed run must share with the checkpointed one (JSON-able)."""
    sim = system.scenario.simulation
    source = Path(system.scenario.source)
    return {
        "format": FORMAT,
        "scenario": str(source),
        "scenario_sha256": file_sha256(source) if source.is_file() else None,
        "overrides": list(overrides), "swaps": list(swaps),
        "fmus": {c.name: file_sha256(c.interface.path) for c in system.components},
        "start_time": sim.start_time, "stop_time": sim.stop_time,
        "step_size": sim.step_size, "algorithm": sim.algorithm,
        "columns": sum(len(r.columns) for r in system.recorded),
    }


def differences(recorded: dict, now: dict) -> list[str]:
    """What changed between two fingerprints, one phrase each ([] if nothing)."""
    changes = []
    if recorded.get("format") != now["format"]:
        return [f"checkpoint format {recorded.get('format')} (expected {now['format']})"]
    if recorded["scenario_sha256"] != now["scenario_sha256"]:
        changes.append(f"the scenario file {now['scenario']} changed")
    for name, digest in now["fmus"].items():
        if recorded["fmus"].get(name) != digest:
            changes.append(f"component '{name}': its FMU file changed")
    for key in ("overrides", "swaps", "start_time", "stop_time", "step_size", "algorithm",
                "columns"):
        if recorded.get(key) != now[key]:
            changes.append(f"{key} {recorded.get(key)!r} is now {now[key]!r}")
    return changes


def write_checkpoint(folder: Path, checkpoint: Checkpoint) -> Path:
    """Write ``checkpoint`` atomically into ``folder``; remove older checkpoint files."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    final = folder / f"checkpoint-{checkpoint.step:010d}.npz"
    partial = folder / f".checkpoint-{checkpoint.step:010d}.npz.part"
    meta = {"step": checkpoint.step, "format": FORMAT, "fingerprint": checkpoint.fingerprint}
    arrays = {"meta": np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8),
              "values": np.asarray(checkpoint.values, dtype=float)}
    for i, state in enumerate(checkpoint.states):
        arrays[f"state{i}"] = np.frombuffer(state, dtype=np.uint8)
    for key, part in checkpoint.parts.items():
        for name, array in part.items():
            arrays[f"part.{key}.{name}"] = np.asarray(array)
    with open(partial, "wb") as handle:
        np.savez(handle, **arrays)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(partial, final)
    _fsync_folder(folder)
    for older in folder.iterdir():
        match = _NAME.match(older.name)
        if match and int(match.group(1)) < checkpoint.step:
            older.unlink()
    return final


def latest_checkpoint(folder: Path) -> Checkpoint | None:
    """The checkpoint of ``folder`` with the highest step, or None if there is none."""
    folder = Path(folder)
    if not folder.is_dir():
        return None
    found = sorted((int(m.group(1)), p) for p in folder.iterdir()
                   if (m := _NAME.match(p.name)))
    if not found:
        return None
    return read_checkpoint(found[-1][1])


def read_checkpoint(path: Path) -> Checkpoint:
    """Read one checkpoint file (ValueError if it is not one)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(bytes(data["meta"]).decode())
            found = meta.get("format", meta["fingerprint"].get("format"))
            if found != FORMAT:
                raise _OtherFormat(f"{path}: a checkpoint of format {found}, written by another "
                                   f"version of ehst: this one reads format {FORMAT} only")
            states = []
            while f"state{len(states)}" in data.files:
                states.append(bytes(data[f"state{len(states)}"]))
            parts: dict[str, dict[str, np.ndarray]] = {}
            for name in data.files:
                if name.startswith("part."):
                    key, _, array = name[len("part."):].partition(".")
                    parts.setdefault(key, {})[array] = np.array(data[name])
            return Checkpoint(int(meta["step"]), np.array(data["values"]), tuple(states),
                              meta["fingerprint"], parts)
    except _OtherFormat:
        raise
    except (OSError, KeyError, ValueError, AttributeError) as error:
        raise ValueError(f"{path}: not a readable checkpoint ({error})") from None


class _OtherFormat(ValueError):
    """A checkpoint file of another format (its message is the whole story)."""


def _fsync_folder(folder: Path) -> None:
    try:
        handle = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(handle)
    except OSError:
        pass
    finally:
        os.close(handle)
