"""Each pass's drive as files the Reference FMU plays: DIR/drive_k/.

``drive_k/`` holds one acceleration record per iterated axis (``x.csv``, ``y.csv``, ``z.csv``:
two columns, time in s and acceleration in m/s^2, the Reference's CSV format) and
``reference.json``: the Reference parameters that play them (paths relative to the folder).
A user takes the folder to another host and sets those parameters on its Reference.
The first pass's folder holds copies of the scenario's own records and its parameters.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from ..files import write_json

RECORD_KEYS = {"X": "record_x", "Y": "record_y", "Z": "record_z"}


def write_first_drive(folder: Path, parameters: dict) -> dict:
    """Copy the records of ``parameters`` (the Reference's, with absolute record paths) into
    ``folder``; write reference.json; return the parameters with the copies' paths."""
    folder.mkdir(parents=True, exist_ok=True)
    played, written = dict(parameters), dict(parameters)
    for key in RECORD_KEYS.values():
        if parameters.get(key):
            source = Path(parameters[key])
            target = folder / source.name
            shutil.copyfile(source, target)
            played[key], written[key] = str(target.resolve()), source.name
    write_json(folder / "reference.json", {"parameters": written})
    return played


def write_drive(folder: Path, drive: np.ndarray, dt: float, axes, parameters: dict) -> dict:
    """Write ``drive`` ((samples, axes) m/s^2 every ``dt`` s from t = 0, columns named by
    ``axes``) as CSV records and reference.json; return the Reference parameters that play
    them: ``parameters`` with the new records, at scale 1 and without a lead-in (the drive
    starts at t = 0, as the run does)."""
    folder.mkdir(parents=True, exist_ok=True)
    played = dict(parameters, scale=1.0, lead_in=0.0)
    written = dict(played)
    for key in RECORD_KEYS.values():
        played.pop(key, None)
        written.pop(key, None)
    time = np.arange(drive.shape[0]) * dt
    for column, axis in enumerate(axes):
        name = f"{axis.lower()}.csv"
        table = np.column_stack([time, drive[:, column]])
        np.savetxt(folder / name, table, fmt="%.17g", delimiter=",",
                   header=f"drive on {axis}: time (s), acceleration (m/s2)")
        played[RECORD_KEYS[axis]] = str((folder / name).resolve())
        written[RECORD_KEYS[axis]] = name
    write_json(folder / "reference.json", {"parameters": written})
    return played
