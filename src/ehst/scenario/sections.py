"""The checks of a scenario's ``[metrics]`` and ``[interlocks]`` tables, and the helpers every
scenario check shares (:mod:`ehst.scenario.loader` checks the rest of the file)."""

from __future__ import annotations

import math

from ..physics.kinematics import AXES
from .model import DEFAULT_HOLD_RATES, InterlockSpec, LimitSpec, MetricsSpec, VariableRef
from .overrides import no_component
from .spectrum_keys import SPECTRUM_KEYS, spectrum_fields

METRICS_KEYS = ("enabled", "reference_pose", "pose", "reference_acc", "acc", "band_hz",
                "start_time") + SPECTRUM_KEYS
INTERLOCK_KEYS = ("enabled", "pose_error_max", "hold_time", "limit", "on_trip", "ramp_time",
                  "settle_time", "hold_rates")
ON_TRIP = ("stop", "hold")
LIMIT_KEYS = ("variable", "max_abs", "min", "max", "hold_time")
GRID_TOLERANCE = 1e-9  # relative: a time that is a whole number of steps up to rounding


class SectionChecks:
    """The ``[metrics]`` and ``[interlocks]`` checks of the scenario checker (a mixin: it uses
    the checker's ``problem``, ``table``, ``number``, ``ref`` and ``unknown_keys``)."""

    def metrics(self, table, components: dict, simulation) -> MetricsSpec:
        if table is None:
            return MetricsSpec(enabled=False)
        if not isinstance(table, dict):
            self.problem("metrics", f"expected a table, got {kind_of(table)}")
            return MetricsSpec(enabled=False)
        self.unknown_keys(table, "metrics.", METRICS_KEYS)
        defaults = MetricsSpec()
        enabled = table.get("enabled", True)
        if not isinstance(enabled, bool):
            self.problem("metrics.enabled", f"expected true or false, got {kind_of(enabled)}")
            enabled = False
        refs = {}
        for key in ("reference_pose", "pose", "reference_acc", "acc"):
            if key in table:
                refs[key] = self.ref(table[key], f"metrics.{key}", components)
            else:
                refs[key] = getattr(defaults, key)
                if enabled and refs[key].component not in components:
                    self.problem(f"metrics.{key}", f"the default {refs[key]} names "
                                 + no_component(refs[key].component, components)
                                 + ": set it, or set metrics.enabled = false")
        band = table.get("band_hz", list(defaults.band_hz))
        if (not isinstance(band, list) or len(band) != 2
                or any(isinstance(b, bool) or not isinstance(b, (int, float)) for b in band)
                or not 0 < band[0] < band[1] or not math.isfinite(band[1])):
            self.problem("metrics.band_hz", f"expected [low, high] in Hz with 0 < low < high, "
                         f"got {band!r}")
            band = list(defaults.band_hz)
        start = self.number(table, "metrics", "start_time", default=0.0)
        if simulation is not None and start is not None and not (
                simulation.start_time <= start < simulation.stop_time):
            self.problem("metrics.start_time", "expected a time in [start_time, stop_time) = "
                         f"[{simulation.start_time!r}, {simulation.stop_time!r}) s, "
                         f"got {start!r}")
        if None in refs.values():
            return MetricsSpec(enabled=False)
        spectra = spectrum_fields(table, self.problem,
                                  simulation.step_size if simulation is not None else None)
        return MetricsSpec(enabled, band_hz=(float(band[0]), float(band[1])),
                           start_time=start if start is not None else 0.0, **refs, **spectra)


    def interlocks(self, table, components: dict, metrics: MetricsSpec) -> InterlockSpec:
        if table is None:
            return InterlockSpec()
        if not isinstance(table, dict):
            self.problem("interlocks", f"expected a table, got {kind_of(table)}")
            return InterlockSpec()
        self.unknown_keys(table, "interlocks.", INTERLOCK_KEYS)
        enabled = table.get("enabled", True)
        if not isinstance(enabled, bool):
            self.problem("interlocks.enabled", f"expected true or false, got {kind_of(enabled)}")
            enabled = True
        bound = None
        if "pose_error_max" in table:
            bound = self.pose_error_bound(table["pose_error_max"])
            if bound is not None and not metrics.enabled:
                self.problem("interlocks.pose_error_max", "bounds |reference_pose - pose| of "
                             "the [metrics] signals: expected a [metrics] table naming them")
        hold = self.hold_time(table, "interlocks")
        items = table.get("limit", [])
        if not isinstance(items, list):
            self.problem("interlocks.limit", "expected an array of tables [[interlocks.limit]] "
                         f"with 'variable' and 'max_abs' (or 'min'/'max'), got {kind_of(items)}")
            items = []
        limits = []
        for index, item in enumerate(items):
            limit = self.limit(item, f"interlocks.limit[{index}]", components)
            if limit is not None:
                limits.append(limit)
        on_trip = table.get("on_trip", "stop")
        if on_trip not in ON_TRIP:
            self.problem("interlocks.on_trip", f"expected one of {', '.join(ON_TRIP)}, got "
                         f"{on_trip!r}")
            on_trip = "stop"
        times = {}
        for key, default, strict in (("ramp_time", 0.5, True), ("settle_time", 0.5, False)):
            value = self.number(table, "interlocks", key, default=default)
            if value is not None and (value <= 0 if strict else value < 0):
                self.problem(f"interlocks.{key}", f"expected a time {'>' if strict else '>='} "
                             f"0 (s), got {value!r}")
                value = None
            times[key] = default if value is None else float(value)
        rates, given = self.hold_rates(table, components, metrics)
        return InterlockSpec(enabled, bound, hold, tuple(limits), on_trip, times["ramp_time"],
                             times["settle_time"], rates, given)

    def hold_rates(self, table: dict, components: dict,
                   metrics: MetricsSpec) -> tuple[tuple[VariableRef, ...], bool]:
        """(velocity, acceleration, jerk refs the hold brings to rest, given or default)."""
        if "hold_rates" not in table:
            component = metrics.reference_pose.component
            return tuple(VariableRef(component, name) for name in DEFAULT_HOLD_RATES), False
        items = table["hold_rates"]
        if not isinstance(items, list) or len(items) > 3:
            self.problem("interlocks.hold_rates", "expected an array of up to 3 "
                         "'component.variable' (velocity, acceleration, jerk of the reference "
                         f"pose), got {kind_of(items)} {items!r}")
            return (), True
        refs = [self.ref(item, f"interlocks.hold_rates[{i}]", components)
                for i, item in enumerate(items)]
        return tuple(ref for ref in refs if ref is not None), True

    def pose_error_bound(self, value) -> tuple[float, ...] | None:
        key = "interlocks.pose_error_max"
        values = value if isinstance(value, list) else [value]
        if isinstance(value, list) and len(values) != len(AXES):
            values = []
        if not values or any(isinstance(v, bool) or not isinstance(v, (int, float))
                             or not math.isfinite(v) or v <= 0 for v in values):
            self.problem(key, "expected a positive number (m for X Y Z, rad for Rx Ry Rz) or "
                         f"an array of {len(AXES)} ({' '.join(AXES)}), got {kind_of(value)} "
                         f"{value!r}")
            return None
        return tuple(float(v) for v in values) * (len(AXES) if len(values) == 1 else 1)

    def hold_time(self, table: dict, prefix: str) -> float:
        hold = self.number(table, prefix, "hold_time", default=0.0)
        if hold is not None and hold < 0:
            self.problem(f"{prefix}.hold_time", f"expected a time >= 0 (s), got {hold!r}")
            hold = None
        return 0.0 if hold is None else hold

    def limit(self, item, prefix: str, components: dict) -> LimitSpec | None:
        if not isinstance(item, dict):
            self.problem(prefix, "expected a table with 'variable' and 'max_abs' (or 'min'/"
                         f"'max'), got {kind_of(item)}")
            return None
        self.unknown_keys(item, prefix + ".", LIMIT_KEYS)
        if "variable" not in item:
            self.problem(f"{prefix}.variable", "missing: expected 'component.variable'")
            ref = None
        else:
            ref = self.ref(item["variable"], f"{prefix}.variable", components)
        hold = self.hold_time(item, prefix)
        bounds = {}
        for key in ("max_abs", "min", "max"):
            if key in item:
                bounds[key] = self.number(item, prefix, key)
        if None in bounds.values() or ref is None:
            return None
        if not bounds or ("max_abs" in bounds and len(bounds) > 1):
            self.problem(prefix, "expected either 'max_abs' or one or both of 'min' and 'max', "
                         f"got {', '.join(bounds) or 'none of them'}")
            return None
        if "max_abs" in bounds:
            if bounds["max_abs"] <= 0:
                self.problem(f"{prefix}.max_abs", "expected a positive number, got "
                             f"{bounds['max_abs']!r}")
                return None
            low, high = -bounds["max_abs"], bounds["max_abs"]
        else:
            low, high = bounds.get("min", -math.inf), bounds.get("max", math.inf)
            if not low < high:
                self.problem(f"{prefix}.max", f"expected max > min = {low!r}, got {high!r}")
                return None
        return LimitSpec(ref, low, high, hold, prefix)


def whole_steps(duration: float, step: float) -> bool:
    """True if ``duration`` is a whole number of ``step`` (up to rounding)."""
    ratio = duration / step
    if not math.isfinite(ratio):  # e.g. 1e300 / 1e-300
        return False
    return abs(ratio - round(ratio)) <= GRID_TOLERANCE * max(1.0, abs(ratio))


def kind_of(value) -> str:
    """What a TOML value is, for a message: 'a number', 'an array', ..."""
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "an array", dict: "a table"}.get(type(value), type(value).__name__)
