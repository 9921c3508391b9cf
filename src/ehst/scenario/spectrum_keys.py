"""The ``[metrics]`` keys of the response spectra, checked (see docs/scenarios.md).

``response_spectrum`` (true/false) switches them on; any of ``response_spectrum_damping``
(fraction of critical, in (0, 1)), ``response_spectrum_frequencies`` ([min, max] Hz,
0 < min < max, max below the Nyquist frequency of the simulation step) and
``response_spectrum_band`` ([low, high] %, low <= 0 <= high, low < high: the allowed
TRS/RRS - 1) switches them on too.
"""

from __future__ import annotations

import math

SPECTRUM_KEYS = ("response_spectrum", "response_spectrum_damping",
                 "response_spectrum_frequencies", "response_spectrum_band")


def _pair(value) -> bool:
    return (isinstance(value, list) and len(value) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                    and math.isfinite(v) for v in value))


def spectrum_fields(table: dict, problem, step_size: float | None) -> dict:
    """MetricsSpec keyword values from the ``[metrics]`` table; ``problem(key, message)``
    for each bad one (its default is kept then). ``step_size`` (s) bounds the frequencies."""
    out = {}
    on = table.get("response_spectrum")
    if on is not None and not isinstance(on, bool):
        problem("metrics.response_spectrum", f"expected true or false, got {on!r}")
        on = None
    out["response_spectrum"] = bool(on) if on is not None else any(
        key in table for key in SPECTRUM_KEYS[1:])
    damping = table.get("response_spectrum_damping")
    if damping is not None:
        if (isinstance(damping, bool) or not isinstance(damping, (int, float))
                or not 0.0 < damping < 1.0):
            problem("metrics.response_spectrum_damping", "expected a fraction of critical "
                    f"damping in (0, 1), e.g. 0.05, got {damping!r}")
        else:
            out["response_spectrum_damping"] = float(damping)
    frequencies = table.get("response_spectrum_frequencies")
    if frequencies is not None:
        nyquist = 0.5 / step_size if step_size else math.inf
        if not _pair(frequencies) or not 0.0 < frequencies[0] < frequencies[1] < nyquist:
            problem("metrics.response_spectrum_frequencies", "expected [min, max] in Hz with "
                    f"0 < min < max < {nyquist:g} (the Nyquist frequency of the step), "
                    f"got {frequencies!r}")
        else:
            out["response_spectrum_frequencies"] = (float(frequencies[0]),
                                                    float(frequencies[1]))
    band = table.get("response_spectrum_band")
    if band is not None:
        if not _pair(band) or not band[0] <= 0.0 <= band[1] or not band[0] < band[1]:
            problem("metrics.response_spectrum_band", "expected [low, high] in % with "
                    f"low <= 0 <= high and low < high, e.g. [-10, 30], got {band!r}")
        else:
            out["response_spectrum_band"] = (float(band[0]), float(band[1]))
    return out
