"""A thin layer over FMPy's FMU2Slave for step-by-step tests: variables by name, and every
message the FMU sends to its logger kept for assertions; and `simulate_logged`, FMPy's
`simulate_fmu` with a logger of the test's own that leaves FMPy's logging as it found it."""

from ctypes import byref

from fmpy import calloc, free, simulate_fmu
from fmpy.fmi1 import FMICallException, printLogMessage
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

__all__ = ["Slave", "FMICallException", "simulate_logged"]

# FMPy's printer as a C callback that lives as long as the process (see simulate_logged).
_FMPY_PRINTER = fmi2CallbackLoggerTYPE(printLogMessage)


def simulate_logged(fmu, **kwargs):
    """`simulate_fmu(fmu, logger=…, **kwargs)`, every (status, category, message) kept; returns
    (result, messages).

    FMPy formats an FMI 1/2 FMU's variadic log messages in its native `logging` library, which
    forwards them to one process-wide logger: `simulate_fmu(logger=…)` makes that the ctypes
    callback of the given function and never puts the default back, while every FMU FMPy later
    instantiates with its default callbacks still logs through it. Once `simulate_fmu` returns
    the callback is freed, and the next such FMU that logs calls freed code (an exported SSP
    package's fmucontainer FMU, which logs while it instantiates, crashed the suite so). Here
    the process-wide logger is FMPy's printer again when the run ends."""
    messages = []

    def logger(_env, _instance, status, category, message):
        messages.append((status, (category or b"").decode(), (message or b"").decode()))

    try:
        result = simulate_fmu(str(fmu), logger=logger, **kwargs)
    finally:
        default = fmi2CallbackFunctions()
        default.logger = _FMPY_PRINTER
        addLoggerProxy(byref(default))
    return result, messages


class Slave:
    """One Co-Simulation instance of an extracted FMU."""

    def __init__(self, model_description, unzip_dir, guid=None, instance_name="test"):
        self.md = model_description
        self.messages: list[tuple[int, str, str]] = []
        self.variables = {v.name: v for v in model_description.modelVariables}
        self.fmu = FMU2Slave(
            guid=model_description.guid if guid is None else guid,
            unzipDirectory=str(unzip_dir),
            modelIdentifier=model_description.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._instantiated = False

    def _log(self, _env, _instance, status, category, message):
        # The exporter passes the text as the format string with '%' escaped as '%%'.
        text = (message or b"").decode("utf-8", "replace").replace("%%", "%")
        self.messages.append((status, (category or b"").decode("utf-8", "replace"), text))

    def log_text(self) -> str:
        return "\n".join(m for _, _, m in self.messages)

    def instantiate(self, logging_on=False):
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=logging_on)
        self._instantiated = True

    def initialize(self, start_values=None, start_time=0.0, stop_time=None):
        """Instantiate (if needed), apply start values, and enter step mode at start_time."""
        if not self._instantiated:
            self.instantiate()
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.fmu.enterInitializationMode()
        if start_values:
            self.set(**start_values)
        self.fmu.exitInitializationMode()

    def vr(self, name):
        return self.variables[name].valueReference

    def set(self, **values):
        for name, value in values.items():
            var = self.variables[name]
            if var.type == "Real":
                self.fmu.setReal([var.valueReference], [float(value)])
            elif var.type in ("Integer", "Enumeration"):
                self.fmu.setInteger([var.valueReference], [int(value)])
            elif var.type == "Boolean":
                self.fmu.setBoolean([var.valueReference], [bool(value)])
            else:
                raise TypeError(f"{name}: cannot set a {var.type}")

    def get(self, *names) -> list[float]:
        return self.fmu.getReal([self.vr(n) for n in names])

    def step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def free(self):
        if self._instantiated:
            self.fmu.freeInstance()
            self._instantiated = False
        else:
            self.fmu.freeLibrary()
