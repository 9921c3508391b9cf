"""One FMU instance under the master: fmpy's FMU2Slave plus raw ctypes entry points.

The hot loop calls ``fmi2GetReal``/``fmi2SetReal``/``fmi2DoStep`` through function objects with
the master's own argtypes, on value-reference and value arrays prepared once (no list building
per call). Log messages reach ``sink`` through an fmi2 logger callback.
"""

from __future__ import annotations

from ctypes import c_char_p, c_double, c_int, c_size_t, c_void_p
from dataclasses import dataclass

from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

STATUS_NAMES = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")


@dataclass(frozen=True)
class LogMessage:
    """One message an FMU logged through the fmi2 logger callback."""

    component: str
    status: int
    category: str
    message: str

    def __str__(self) -> str:
        return f"[{STATUS_NAMES[self.status][4:]}] {self.component}: {self.message}"



class FmuInstance:
    """One instantiated FMU with raw ctypes entry points for the hot loop."""

    def __init__(self, index: int, name: str, interface, unzip_dir: str, sink: list):
        self.index, self.name, self.interface = index, name, interface
        self.failed = False
        self.failed_status = 0  # the fmi2Status that stopped it, if it failed
        self.pythonfmu = interface.generation_tool.startswith("PythonFMU")
        self.initialized = False
        self.fmu = FMU2Slave(guid=interface.guid, unzipDirectory=unzip_dir,
                             modelIdentifier=interface.model_identifier, instanceName=name)

        def log(env, instance, status, category, message):
            sink.append(LogMessage(name, int(status), _text(category), _text(message)))

        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        dll = self.fmu.dll
        self.get_real = dll["fmi2GetReal"]  # fresh function objects: our own argtypes
        self.set_real = dll["fmi2SetReal"]
        self.do_step = dll["fmi2DoStep"]
        for fn in (self.get_real, self.set_real):
            fn.argtypes, fn.restype = [c_void_p, c_void_p, c_size_t, c_void_p], c_int
        self.do_step.argtypes = [c_void_p, c_double, c_double, c_int]
        self.do_step.restype = c_int

    def instantiate(self) -> None:
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.handle = self.fmu.component

    def free(self) -> None:
        """Terminate (if it ran and did not fail), free the instance, unload the library.

        Exception: a PythonFMU slave that returned fmi2Fatal is left alone (leaked). In
        pythonfmu 0.7 the Fatal comes from ``handle_py_exception``, which already released
        the slave's Python objects without clearing its pointers; fmi2FreeInstance would
        release them a second time and corrupt the interpreter's heap (a later garbage
        collection then crashes the process: measured).
        """
        try:
            if self.initialized and not self.failed:
                self.fmu.terminate()
        except FMICallException:
            pass  # already stopping; the status was logged
        finally:
            if getattr(self, "handle", None) is None:
                self.fmu.freeLibrary()
            elif self.failed_status == 4 and self.pythonfmu:
                _LEAKED.append(self)  # with its callbacks: see the docstring
            else:
                self.fmu.freeInstance()
            self.handle = None


#: PythonFMU instances that returned fmi2Fatal: never freed (see FmuInstance.free).
_LEAKED: list = []


def _text(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    return (c_char_p(value).value or b"").decode("utf-8", "replace")


