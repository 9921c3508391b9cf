"""Ground-motion records: PEER ``.AT2`` / two-column CSV readers and the shaping filter.

The paper's drive-signal generator (Section 2) integrates a target acceleration to a
displacement reference through a shaping filter. Here that filter is applied in the frequency
domain on a zero-padded copy of the record:

    D(w) = -A(w) H(w) / w^2,    H(w) = 1 / (1 + (w_c / w)^(2 n)),    D(0) = 0,

i.e. double integration combined with the squared magnitude of an n-th order Butterworth
high-pass (zero phase, the same as a forward-backward pass of that filter). Removing the
content below ``f_c`` is the baseline correction: it takes out the offset and drift that
direct integration of a recorded acceleration builds up, so the stroke stays bounded and the
displacement returns to rest after the record. The shaped displacement is then represented
by an interpolating quintic spline, whose 1st to 3rd derivatives are the exact velocity,
acceleration and jerk of the reference.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .validation import RecordError

if TYPE_CHECKING:
    from scipy.interpolate import PPoly

STANDARD_GRAVITY = 9.80665  # m/s^2, converts AT2 values in g

_NPTS_DT = re.compile(r"NPTS\s*=\s*(\d+)\s*,?\s*DT\s*=\s*([-+0-9.EeDd]+)", re.IGNORECASE)

# Bounds on a record file from an untrusted source (a real PEER record: ~100 kB, 5000 samples
# at 0.005-0.02 s). Constants, not options: this module is vendored into the FMUs.
MAX_RECORD_BYTES = 32 << 20  # bytes of one record file
MAX_SAMPLES = 1_000_000  # samples of one record
MIN_DT = 1e-4  # s, shortest sample interval (10 kHz)
MAX_DT = 1.0  # s, longest sample interval
_SHOWN = 80  # characters of a malformed token or line quoted in a message


def _read_lines(path: Path) -> list[str]:
    """The lines of the text file ``path`` (at most MAX_RECORD_BYTES, UTF-8)."""
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_RECORD_BYTES + 1)
        if len(data) > MAX_RECORD_BYTES:
            raise RecordError(f"{path}: more than {MAX_RECORD_BYTES} bytes: not a ground-motion "
                              "record")
        return data.decode("utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        detail = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise RecordError(f"{path}: cannot read record: {detail}") from None


def _shown(text: str) -> str:
    """``repr(text)``, cut to _SHOWN characters (tokens and lines come from the file)."""
    text = repr(text)
    return text if len(text) <= _SHOWN else text[:_SHOWN - 3] + "..."


def _check_sampling(path: Path, where: str, npts: int, dt: float) -> None:
    if npts > MAX_SAMPLES:
        raise RecordError(f"{path}: {where}: {npts} samples: more than the limit of "
                          f"{MAX_SAMPLES}")
    if not MIN_DT <= dt <= MAX_DT:
        raise RecordError(f"{path}: {where}: sample interval {dt!r} s: expected "
                          f"{MIN_DT:g} s <= dt <= {MAX_DT:g} s")


def read_at2(path: str | Path) -> tuple[np.ndarray, float]:
    """Read a PEER NGA ``.AT2`` file.

    Returns
    -------
    accel : (NPTS,) ground acceleration in m/s^2 (the file's g values times 9.80665).
    dt : sample interval (s).

    Raises
    ------
    RecordError : naming the file and the line (1-based) that is malformed.
    """
    path = Path(path)
    lines = _read_lines(path)
    if len(lines) < 4:
        raise RecordError(f"{path}: line {len(lines) + 1}: file ends inside the 4-line header")
    match = _NPTS_DT.search(lines[3])
    if match is None:
        raise RecordError(f"{path}: line 4: expected 'NPTS= <n>, DT= <s>' in the header, "
                          f"got {_shown(lines[3].strip())}")
    try:
        npts = int(match.group(1)) if len(match.group(1)) <= 12 else MAX_SAMPLES + 1
        dt = float(match.group(2).replace("D", "E").replace("d", "e"))
    except ValueError:
        raise RecordError(f"{path}: line 4: DT {_shown(match.group(2))} is not a number") from None
    if npts < 2 or not (math.isfinite(dt) and dt > 0.0):
        raise RecordError(f"{path}: line 4: need NPTS >= 2 and DT > 0, got NPTS={npts}, DT={dt}")
    _check_sampling(path, "line 4", npts, dt)
    values: list[float] = []
    for number, line in enumerate(lines[4:], start=5):
        for token in line.split():
            try:
                value = float(token)
            except ValueError:
                raise RecordError(f"{path}: line {number}: {_shown(token)} is not a "
                                  "number") from None
            if not math.isfinite(value):
                raise RecordError(f"{path}: line {number}: non-finite value {_shown(token)}")
            values.append(value)
        if len(values) > npts:
            raise RecordError(f"{path}: line {number}: more values than NPTS={npts}")
    if len(values) != npts:
        raise RecordError(f"{path}: line {len(lines) + 1}: file ends after {len(values)} "
                          f"values, the header promises NPTS={npts}")
    return np.asarray(values) * STANDARD_GRAVITY, dt


def read_csv_record(path: str | Path) -> tuple[np.ndarray, float]:
    """Read a two-column CSV record: time (s), acceleration (m/s^2), uniformly sampled.

    Blank lines and lines starting with ``#`` are skipped; the first other line may be a
    text header. Returns ``(accel, dt)``; raises RecordError naming the file and line.
    """
    path = Path(path)
    lines = _read_lines(path)
    times: list[float] = []
    accel: list[float] = []
    first_data = True
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        cells = [c.strip() for c in text.split(",")]
        try:
            row = [float(c) for c in cells]
        except ValueError:
            if first_data:  # a header line
                first_data = False
                continue
            raise RecordError(f"{path}: line {number}: expected two numbers 'time, "
                              f"acceleration', got {_shown(text)}") from None
        first_data = False
        if len(row) != 2 or not all(math.isfinite(v) for v in row):
            raise RecordError(f"{path}: line {number}: expected two finite numbers "
                              f"'time, acceleration', got {_shown(text)}")
        if times:
            step = row[0] - times[-1]
            if step <= 0.0:
                raise RecordError(f"{path}: line {number}: time {row[0]!r} does not increase")
            if len(times) >= 2 and abs(step - (times[1] - times[0])) > 1e-6 * step:
                raise RecordError(f"{path}: line {number}: non-uniform time step {step!r} s "
                                  f"(expected {times[1] - times[0]!r} s)")
        times.append(row[0])
        accel.append(row[1])
        if len(times) > MAX_SAMPLES:
            raise RecordError(f"{path}: line {number}: more than the limit of {MAX_SAMPLES} "
                              "samples")
    if len(times) < 2:
        raise RecordError(f"{path}: line {len(lines) + 1}: need at least two samples")
    dt = (times[-1] - times[0]) / (len(times) - 1)
    _check_sampling(path, f"lines 1-{len(lines)}", len(times), dt)
    return np.asarray(accel), dt


def read_record(path: str | Path) -> tuple[np.ndarray, float]:
    """Read ``path`` as AT2 (suffix ``.at2``, any case) or two-column CSV; (accel m/s^2, dt s)."""
    if Path(path).suffix.lower() == ".at2":
        return read_at2(path)
    return read_csv_record(path)


def shaped_displacement(
    accel: np.ndarray,
    dt: float,
    highpass: float,
    order: int = 2,
    lead_in: float = 2.0,
    tail: float = 5.0,
    n_out: int | None = None,
) -> np.ndarray:
    """Displacement (m) of the shaped record, sampled at ``dt`` on [0, lead_in + T + tail].

    Parameters
    ----------
    accel : (n,) acceleration (m/s^2) sampled at ``dt`` (s).
    highpass : Butterworth corner frequency f_c of the baseline-correcting high-pass (Hz).
    order : Butterworth order n (the applied magnitude is its square, zero phase).
    lead_in : time (s) before the record's first sample kept in the output (the zero-phase
        filter starts moving before the record does).
    tail : time (s) kept after the record's last sample (the table returns to rest).
    n_out : number of output samples; overrides ``tail`` when given.
    """
    accel = np.asarray(accel, dtype=float)
    n_lead = int(round(lead_in / dt))
    n_tail = int(round(tail / dt))
    pad = int(round(4.0 / (highpass * dt)))  # ~4 corner periods of zeros on each side
    n_total = n_lead + accel.size + n_tail if n_out is None else int(n_out)
    n_fft = 1 << int(math.ceil(math.log2(n_total + 2 * pad)))
    buf = np.zeros(n_fft)
    start = pad + n_lead
    buf[start:start + accel.size] = accel
    w = 2.0 * math.pi * np.fft.rfftfreq(n_fft, dt)
    spectrum = np.fft.rfft(buf)
    disp_spec = np.zeros_like(spectrum)
    wc = 2.0 * math.pi * highpass
    w_pos = w[1:]
    disp_spec[1:] = -spectrum[1:] / w_pos**2 / (1.0 + (wc / w_pos) ** (2 * order))
    disp = np.fft.irfft(disp_spec, n_fft)
    return disp[pad:pad + n_total]


def quintic_pieces(samples: np.ndarray, dt: float) -> PPoly:
    """Interpolating quintic spline of ``samples`` taken at 0, dt, 2 dt, ... as a PPoly."""
    # imported here: scipy.interpolate costs ~0.3 s to import, and only records need it
    from scipy.interpolate import PPoly, make_interp_spline

    t = np.arange(samples.size) * dt
    return PPoly.from_spline(make_interp_spline(t, samples, k=5))
