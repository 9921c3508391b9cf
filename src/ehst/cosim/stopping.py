"""Stopping a run cleanly on SIGINT or SIGTERM (see :class:`SignalStop`), also in the worker
processes of ``ehst compare --jobs N`` (see :class:`SignalRelay`)."""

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


_RELAYED_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_relayed = None  # in a worker process: the shared signal number (0: none) of its SignalRelay


class SignalRelay(SignalStop):
    """Parent side of a pool of run processes: SIGINT and SIGTERM stop every run cleanly.

    Inside the ``with`` block a signal only sets a flag and writes its number into
    :attr:`shared` (a shared-memory int of ``context``); each worker's stop request
    (:func:`relayed_signal`, after :func:`start_relayed_worker`) reads it at every
    communication point, so every run stops at its next one, keeping its files, and the
    parent can wait for them all. Start the workers inside :meth:`spawning`: they begin life
    with SIGINT and SIGTERM ignored (a Ctrl-C to the whole process group then cannot raise
    KeyboardInterrupt in a worker that is starting up; during a run a worker's own
    :class:`SignalStop` still catches it). Outside the main thread it relays nothing.
    """

    def __init__(self, context):
        super().__init__(_RELAYED_SIGNALS)
        self.shared = context.RawValue("i", 0)

    def _receive(self, number, frame) -> None:
        if self.received is None:
            self.received = number
            self.shared.value = number

    def spawning(self):
        """Context manager: processes started inside it inherit SIGINT and SIGTERM ignored.

        The signals are blocked meanwhile, so one that arrives is delivered to the relay when
        the block ends, not lost (as the stdlib's resource tracker starts its process).
        """
        return _Spawning(self)


class _Spawning:
    def __init__(self, relay: SignalRelay):
        self.relay = relay
        self._handlers: dict = {}

    def __enter__(self):
        if threading.current_thread() is not threading.main_thread():
            return self
        signal.pthread_sigmask(signal.SIG_BLOCK, _RELAYED_SIGNALS)
        for number in _RELAYED_SIGNALS:
            self._handlers[number] = signal.signal(number, signal.SIG_IGN)
        return self

    def __exit__(self, *exc_info) -> None:
        if not self._handlers:
            return
        for number, handler in self._handlers.items():
            signal.signal(number, handler)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _RELAYED_SIGNALS)


def start_relayed_worker(shared) -> None:
    """Initializer of a worker process of a :class:`SignalRelay` pool.

    Keeps SIGINT and SIGTERM ignored outside runs (a signal that arrived while it started is
    dropped: the relay has it), remembers ``shared`` for :func:`relayed_signal`, and makes
    the worker leave without native teardown (see :func:`ehst.process.exit_without_teardown`:
    pythonfmu 0.7 can abort at interpreter exit after FMUs were loaded).
    """
    import atexit

    from ..process import exit_without_teardown

    global _relayed
    _relayed = shared
    for number in _RELAYED_SIGNALS:
        signal.signal(number, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _RELAYED_SIGNALS)
    atexit.register(exit_without_teardown, 0)


def relayed_signal() -> str | None:
    """In a worker: the name of the signal its parent's relay received, or None."""
    number = 0 if _relayed is None else _relayed.value
    return signal.Signals(number).name if number else None
