"""One FMU instance under the master: fmpy's FMU2Slave plus raw ctypes entry points.

The hot loop calls ``fmi2GetReal``/``fmi2SetReal``/``fmi2DoStep`` through function objects with
the master's own argtypes, on value-reference and value arrays prepared once (no list building
per call). Log messages reach ``sink`` through an fmi2 logger callback.

A PythonFMU's every call takes the GIL (its slave is Python code in this interpreter), so its
three hot-loop functions are called as ``ctypes.PYFUNCTYPE`` functions, which keep the GIL
instead of releasing it for the C++ to take it back at once (0.15-0.2 us less per call,
measured); every other FMU's are called like any ctypes foreign function (GIL released).
"""

from __future__ import annotations

from ctypes import CFUNCTYPE, PYFUNCTYPE, c_char_p, c_double, c_int, c_size_t, c_void_p, cast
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
        prototype = PYFUNCTYPE if self.pythonfmu else CFUNCTYPE  # see the module docstring
        real_io = prototype(c_int, c_void_p, c_void_p, c_size_t, c_void_p)
        step = prototype(c_int, c_void_p, c_double, c_double, c_int)
        self.get_real = real_io(cast(dll.fmi2GetReal, c_void_p).value)
        self.set_real = real_io(cast(dll.fmi2SetReal, c_void_p).value)
        self.do_step = step(cast(dll.fmi2DoStep, c_void_p).value)
        self.handle = None
        self.handle_arg = None  # c_void_p(handle): no conversion per call

    def instantiate(self) -> None:
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.handle = self.fmu.component
        self.handle_arg = c_void_p(self.handle)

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


