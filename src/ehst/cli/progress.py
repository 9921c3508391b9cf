"""The progress bar of ``ehst``: one line on stderr, redrawn in place on a terminal."""

from __future__ import annotations

import sys
import time as _time


class ProgressBar:
    """``draw(fraction, label, detail)`` redraws ``\\r<label>[#####     ] <detail>`` on a
    terminal (and does nothing elsewhere); ``close()`` ends the line if one was drawn."""

    def __init__(self, stream=None, width: int = 30):
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.terminal = self.stream.isatty()
        self.started = _time.monotonic()
        self.drawn = False

    @property
    def elapsed(self) -> float:
        """Wall time (s) since the bar was made."""
        return _time.monotonic() - self.started

    def draw(self, fraction: float, label: str = "", detail: str = "") -> None:
        if not self.terminal:
            return
        bar = "#" * int(fraction * self.width)
        self.stream.write(f"\r{label}[{bar:<{self.width}}] {detail}")
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()


class RunProgress:
    """``progress(done, total)`` of one run: percent and simulated time, at most every 0.1 s."""

    def __init__(self, label: str, duration: float, bar: ProgressBar):
        self.label, self.duration, self.bar = label, duration, bar
        self.last = 0.0

    def __call__(self, done: int, total: int) -> None:
        now = _time.monotonic()
        if now - self.last < 0.1 and done < total:
            return
        self.last = now
        fraction = done / total if total else 1.0
        self.bar.draw(fraction, f"{self.label} ", f"{100 * fraction:5.1f} % t = "
                      f"{fraction * self.duration:.3f} s, {self.bar.elapsed:.1f} s")

    def close(self) -> None:
        self.bar.close()


def run_progress(label: str, duration: float) -> RunProgress | None:
    """A :class:`RunProgress` on stderr if it is a terminal, else None (no output)."""
    bar = ProgressBar(sys.stderr)
    return RunProgress(label, duration, bar) if bar.terminal else None


class SweepProgress:
    """``progress(done, total, row)`` of a sweep: the bar on a terminal, else one line per run."""

    def __init__(self, bar: ProgressBar):
        self.bar = bar
        self.failed = 0

    def __call__(self, done: int, total: int, row: dict) -> None:
        self.failed += row.get("status") != "completed"
        text = f"sweep {done}/{total} runs, {self.failed} failed, {self.bar.elapsed:.0f} s"
        if self.bar.terminal:
            self.bar.draw(done / max(total, 1), "", text)
        else:
            state = "skipped (done before)" if row.get("skipped") else row.get("status")
            self.bar.stream.write(f"ehst: {text}: run {row['run']} {state}\n")
            self.bar.stream.flush()

    def close(self) -> None:
        self.bar.close()
