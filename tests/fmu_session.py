"""A thin layer over FMPy's FMU2Slave for step-by-step tests: variables by name, and every
message the FMU sends to its logger kept for assertions."""

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy import calloc, free

__all__ = ["Slave", "FMICallException"]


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
