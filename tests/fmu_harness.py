"""An FMU instance driven through fmpy the way a user would, with ports by name."""

from __future__ import annotations

import shutil
from ctypes import c_char_p

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

__all__ = ["FMICallException", "FmuHarness", "InitializationRefused"]


class InitializationRefused(Exception):
    """The FMU logged an fmi2Error-level message while initializing (a refused parameter)."""


class FmuHarness:
    """One FMU instance driven through fmpy the way a user would, with ports by name."""

    def __init__(self, path, instance_name="instance"):
        self.description = read_model_description(str(path))
        self.unzipped = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.fmu = FMU2Slave(guid=self.description.guid, unzipDirectory=self.unzipped,
                             modelIdentifier=self.description.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)

    def _log(self, env, name, status, category, message):
        self.messages.append((status, message.decode() if isinstance(message, bytes)
                              else c_char_p(message).value.decode()))

    def names(self, port):
        """Scalar names of a port: the vector ``port[1..n]`` or the scalar ``port``."""
        if port in self.vr:
            return [port]
        names, k = [], 1
        while f"{port}[{k}]" in self.vr:
            names.append(f"{port}[{k}]")
            k += 1
        if not names:
            raise KeyError(port)
        return names

    def set(self, port, values):
        names = self.names(port)
        values = np.broadcast_to(np.asarray(values, dtype=object), (len(names),))
        kind = self.variables[names[0]].type
        refs = [self.vr[n] for n in names]
        if kind == "Real":
            self.fmu.setReal(refs, [float(v) for v in values])
        elif kind == "Integer":
            self.fmu.setInteger(refs, [int(v) for v in values])
        elif kind == "Boolean":
            self.fmu.setBoolean(refs, [bool(v) for v in values])
        else:
            self.fmu.setString(refs, [str(v) for v in values])

    def get(self, port):
        return np.array(self.fmu.getReal([self.vr[n] for n in self.names(port)]))

    def initialize(self, **parameters):
        self.fmu.setupExperiment(startTime=0.0)
        for name, value in parameters.items():
            self.set(name, value)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        if self.errors():
            raise InitializationRefused("; ".join(self.errors()))

    def step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def errors(self):
        return [m for status, m in self.messages if status >= 2]

    def close(self):
        try:
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.unzipped, ignore_errors=True)
