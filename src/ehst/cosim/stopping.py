"""Stopping a run cleanly on SIGINT or SIGTERM (see :class:`SignalStop`)."""

from __future__ import annotations

import signal
import threading


class SignalStop:
    """Context manager: SIGINT and SIGTERM request a clean stop of :func:`simulate`.

    Pass the manager as ``simulate(..., stop=manager)``: a signal received inside the ``with``
    block only sets a flag, and the master ends the run at the next communication point (the
    row there recorded, the CSV flushed, the FMUs terminated and freed). Outside the main
    thread (where Python cannot handle signals) it does nothing.

    Why not the default handlers: SIGINT raises KeyboardInterrupt wherever the main thread
    is, which during a run is mostly inside a PythonFMU slave's Python code; pythonfmu 0.7
    turns that into fmi2Fatal after releasing the slave's objects (see
    :meth:`ehst.cosim.instance.FmuInstance.free`): no clean stop. SIGTERM's default ends the
    process at once, leaving up to ``flush_seconds`` of rows unwritten and possibly a partial
    last CSV line.
    """

    def __init__(self, signals=(signal.SIGINT, signal.SIGTERM)):
        self.signals = tuple(signals)
        self.received: int | None = None
        self._previous: dict = {}

    def __enter__(self) -> SignalStop:
        if threading.current_thread() is threading.main_thread():
            for number in self.signals:
                self._previous[number] = signal.signal(number, self._receive)
        return self

    def __exit__(self, *exc_info) -> None:
        for number, handler in self._previous.items():
            signal.signal(number, handler)
        self._previous.clear()

    def _receive(self, number, frame) -> None:
        self.received = number

    def __call__(self) -> str | None:
        """The name of the first signal received (e.g. ``'SIGTERM'``), or None."""
        return None if self.received is None else signal.Signals(self.received).name
