"""The run table of a sweep: ``--param`` value lists, ``--vary`` distributions, ``--swap``
alternatives, parsed with a small grammar (never ``eval``) and fixed before any run starts."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass

import numpy as np

from ..errors import EhstError
from ..limits import SWEEP_RUNS
from ..scenario.overrides import parse_override


class SweepError(ValueError, EhstError):
    """A sweep that cannot start: bad option, parameter, distribution or scheduler."""


#: name -> (number of arguments or None for one or more, argument check)
_DISTRIBUTIONS = {
    "uniform": 2, "normal": 2, "loguniform": 2, "choice": None,
}
_CALL = re.compile(r"^\s*([a-z]+)\s*\((.*)\)\s*$", re.DOTALL)


@dataclass(frozen=True)
class Distribution:
    """One ``--vary`` distribution: ``kind`` and its arguments (numbers, or values of a choice)."""

    kind: str
    args: tuple

    def sample(self, rng: np.random.Generator, n: int) -> list:
        """``n`` draws from ``rng`` (numpy Generator) as Python scalars."""
        a = self.args
        if self.kind == "uniform":
            return [float(v) for v in rng.uniform(a[0], a[1], n)]
        if self.kind == "normal":
            return [float(v) for v in rng.normal(a[0], a[1], n)]
        if self.kind == "loguniform":
            return [float(v) for v in np.exp(rng.uniform(math.log(a[0]), math.log(a[1]), n))]
        return [a[int(i)] for i in rng.integers(0, len(a), n)]

    def __str__(self) -> str:
        args = ",".join(repr(v) if isinstance(v, str) else str(v) for v in self.args)
        return f"{self.kind}({args})"


def split_top_level(text: str) -> list[str]:
    """Split ``text`` at commas outside brackets and quotes (``1,[2,3],"a,b"`` -> 3 items)."""
    items, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{(":
            depth += 1
        elif ch in "]})":
            depth -= 1
        elif ch == "," and depth == 0:
            items.append(text[start:i])
            start = i + 1
    items.append(text[start:])
    return [item.strip() for item in items]


def _name_and_rest(text: str, option: str, example: str) -> tuple[str, str]:
    name, eq, rest = text.partition("=")
    name = name.strip()
    if not eq or "." not in name or not all(part for part in name.split(".", 1)):
        raise SweepError(f"{option} {text}: expected NAME.PARAM=..., e.g. {example}")
    return name, rest.strip()


def _value(text: str):
    return parse_override(f"x.v={text}")[1]


def parse_param(text: str) -> tuple[str, tuple]:
    """``"plant.payload_mass=500,1000"`` -> ``("plant.payload_mass", (500, 1000))``; each value
    is read as ``--set`` reads it (a TOML value, else a bare string)."""
    name, rest = _name_and_rest(text, "--param", "plant.payload_mass=500,1000,1500")
    items = split_top_level(rest)
    if not rest or any(not item for item in items):
        raise SweepError(f"--param {text}: expected a non-empty comma-separated list of "
                         f"values, e.g. {name}=1,2,3")
    values = tuple(_value(item) for item in items)
    if len(set(map(repr, values))) != len(values):
        raise SweepError(f"--param {text}: a value appears twice")
    return name, values


def parse_swap_values(text: str) -> tuple[str, tuple]:
    """``"controller=Aismc,Smc"`` -> ``("controller", ("Aismc", "Smc"))``: FMU alternatives."""
    name, eq, rest = text.partition("=")
    items = split_top_level(rest)
    if not eq or not name.strip() or "." in name or not rest.strip() or not all(items):
        raise SweepError(f"--swap {text}: expected COMPONENT=FMU[,FMU...], e.g. "
                         "controller=Aismc,Smc,ThreeState")
    return name.strip(), tuple(items)


def parse_distribution(text: str) -> Distribution:
    """Parse ``uniform(a,b)``, ``normal(mu,sigma)``, ``loguniform(a,b)`` or ``choice(v,...)``.

    Raises
    ------
    SweepError
        For anything else (unknown name, wrong number of arguments, non-finite numbers,
        ``a >= b``, ``sigma <= 0``, ``a <= 0`` for loguniform), naming what was expected.
    """
    expected = ("expected uniform(a,b), normal(mu,sigma), loguniform(a,b) or "
                "choice(v1,v2,...)")
    match = _CALL.match(text)
    if not match or match.group(1) not in _DISTRIBUTIONS:
        raise SweepError(f"'{text}': {expected}")
    kind, inner = match.groups()
    items = split_top_level(inner)
    if not inner.strip() or not all(items):
        raise SweepError(f"'{text}': empty argument: {expected}")
    if kind == "choice":
        return Distribution(kind, tuple(_value(item) for item in items))
    if len(items) != _DISTRIBUTIONS[kind]:
        raise SweepError(f"'{text}': {kind} takes {_DISTRIBUTIONS[kind]} numbers, "
                         f"got {len(items)}")
    try:
        a, b = (float(item) for item in items)
    except ValueError:
        raise SweepError(f"'{text}': expected numbers such as 2000 or 7e8") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise SweepError(f"'{text}': expected finite numbers")
    if kind in ("uniform", "loguniform") and not a < b:
        raise SweepError(f"'{text}': expected a < b")
    if kind == "loguniform" and a <= 0:
        raise SweepError(f"'{text}': loguniform needs 0 < a < b")
    if kind == "normal" and not b > 0:
        raise SweepError(f"'{text}': expected sigma > 0")
    return Distribution(kind, (a, b))


def parse_vary(text: str) -> tuple[str, Distribution]:
    """``"plant.payload_mass=uniform(500,1500)"`` -> (name, :class:`Distribution`)."""
    name, rest = _name_and_rest(text, "--vary", "plant.payload_mass=uniform(500,1500)")
    try:
        return name, parse_distribution(rest)
    except SweepError as error:
        raise SweepError(f"--vary {name}: {error}") from None


@dataclass(frozen=True)
class RunSpec:
    """One run of the table: its index, the swept values and the key that names its folder."""

    index: int
    values: tuple  # ((column, value), ...) in column order
    swaps: tuple  # ((component, fmu), ...)
    overrides: tuple  # ((NAME.PARAM, value), ...)
    key: str

    @property
    def label(self) -> str:
        return ", ".join(f"{k}={v}" for k, v in self.values)


def run_table(grid=(), swaps=(), vary=(), samples: int | None = None, seed: int = 0,
              fingerprint: str = "") -> list[RunSpec]:
    """Every run of a sweep, in a fixed order.

    Parameters
    ----------
    grid : sequence of (str, tuple)
        ``NAME.PARAM`` and its values; the full grid (product) is run.
    swaps : sequence of (str, tuple)
        Component and its FMU alternatives (also grid dimensions, column ``COMPONENT.fmu``).
    vary : sequence of (str, Distribution)
        Monte Carlo parameters; ``samples`` draws each, the same draws at every grid point.
    samples : int, optional
        Number of Monte Carlo samples (needed with ``vary``).
    seed : int
        Seed of the numpy Generator that draws the samples.
    fingerprint : str
        Scenario text and base overrides, hashed into every run key so that a changed
        scenario never reuses a finished run of another.
    """
    if not (grid or swaps or vary):
        raise SweepError("nothing to sweep: expected --param, --swap or --vary")
    names = [n for n, _ in grid] + [n for n, _ in vary] + [f"{c}.fmu" for c, _ in swaps]
    if len(set(names)) != len(names):
        raise SweepError("a parameter is swept twice: " + ", ".join(
            sorted({n for n in names if names.count(n) > 1})))
    if vary and not samples:
        raise SweepError("--vary needs --samples N (a positive number of samples)")
    if samples is not None and samples < 1:
        raise SweepError(f"--samples: expected a positive number, got {samples}")
    if samples and not vary:
        raise SweepError("--samples needs at least one --vary NAME.PARAM=DIST")
    count = math.prod(len(values) for _, values in (*grid, *swaps)) * (samples or 1)
    too_many = SWEEP_RUNS.exceeded(count, "the sweep asks for")
    if too_many:
        raise SweepError(too_many)
    rng = np.random.default_rng(seed)
    draws = [dist.sample(rng, samples) for _, dist in vary] if vary else []
    mc_rows = list(zip(*draws, strict=True)) if vary else [()]
    runs = []
    dims = [values for _, values in swaps] + [values for _, values in grid]
    for point in itertools.product(*dims):
        swap_part, grid_part = point[:len(swaps)], point[len(swaps):]
        for draw in mc_rows:
            overrides = tuple(zip([n for n, _ in grid] + [n for n, _ in vary],
                                  list(grid_part) + list(draw), strict=True))
            chosen = tuple((c, f) for (c, _), f in zip(swaps, swap_part, strict=True))
            values = tuple((f"{c}.fmu", f) for c, f in chosen) + overrides
            key = run_key(fingerprint, chosen, overrides)
            runs.append(RunSpec(len(runs), values, chosen, overrides, key))
    return runs


def run_key(fingerprint: str, swaps, overrides) -> str:
    """A stable 16-hex-digit name of one run (scenario fingerprint, swaps, values)."""
    text = json.dumps([fingerprint, [list(s) for s in swaps], [[k, repr(v)] for k, v in overrides]])
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
