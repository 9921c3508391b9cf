"""``ehst iterate``'s pre-test options: --pretest, --pretest-level, --pretest-band,
--pretest-duration (docs/scenarios.md, "Drive iteration")."""

from __future__ import annotations

import math

from ..drive_iteration.pretest_signal import PretestSettings
from .errors import UsageError

_DEFAULTS = PretestSettings()


def add_pretest_options(cmd) -> None:
    """Add the pre-test's options to the ``iterate`` parser."""
    cmd.add_argument("--pretest", action="store_true",
                     help="before pass 1, identify the table with a low-level pink noise "
                     "on the iterated axes (DIR/pretest/); pass 1 plays the target "
                     "corrected by its inverse")
    cmd.add_argument("--pretest-level", type=float, default=_DEFAULTS.level * 1e3,
                     metavar="MM", help="the pre-test's RMS displacement on each axis, mm "
                     f"(default {_DEFAULTS.level * 1e3:g})")
    cmd.add_argument("--pretest-band", default=",".join(f"{f:g}" for f in _DEFAULTS.band_hz),
                     metavar="LOW,HIGH", help="the pink noise's band, Hz (default "
                     f"{_DEFAULTS.band_hz[0]:g},{_DEFAULTS.band_hz[1]:g})")
    cmd.add_argument("--pretest-duration", type=float, default=_DEFAULTS.duration,
                     metavar="S", help="the pre-test's length, s (default "
                     f"{_DEFAULTS.duration:g}: 19 Welch averages of 4 s)")


def _band(text: str) -> tuple[float, float]:
    try:
        low, high = (float(x) for x in text.split(","))
    except ValueError:
        low = high = math.nan
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 < low < high):
        raise UsageError(f"--pretest-band: expected LOW,HIGH in Hz with 0 < LOW < HIGH, "
                         f"got {text!r}")
    return low, high


def pretest_settings(args, dt: float) -> PretestSettings | None:
    """The pre-test's settings from the options (None without --pretest); UsageError names
    a bad one. ``dt``: the passes' sample step (s), whose Nyquist frequency bounds the band."""
    band = _band(args.pretest_band)
    level, duration = args.pretest_level, args.pretest_duration
    if not (math.isfinite(level) and level > 0.0):
        raise UsageError(f"--pretest-level: expected MM > 0, got {level:g}")
    if band[1] >= 0.5 / dt:
        raise UsageError(f"--pretest-band: expected HIGH below the Nyquist frequency "
                         f"{0.5 / dt:g} Hz, got {band[1]:g}")
    if not (math.isfinite(duration) and duration >= 8.0):
        raise UsageError(f"--pretest-duration: expected S >= 8 (two 4-s Welch segments), "
                         f"got {duration:g}")
    if not args.pretest:
        return None
    return PretestSettings(level=level * 1e-3, band_hz=band, duration=duration)
