"""A thin layer over FMPy's FMU3Slave and FMU3Model for step-by-step tests of the FMI 3.0
archives: variables by name, and every message the FMU sends to its logger kept for
assertions (FMI 3.0's logger is not variadic: the text arrives as it is)."""

from fmpy.fmi3 import FMU3Model, FMU3Slave

__all__ = ["Slave3", "Model3"]


class _Instance:
    def __init__(self, cls, model_description, unzip_dir, interface, token=None, instance_name="test"):
        self.md = model_description
        self.messages: list[tuple[int, str, str]] = []
        self.variables = {v.name: v for v in model_description.modelVariables}
        self.fmu = cls(
            guid=model_description.instantiationToken if token is None else token,
            unzipDirectory=str(unzip_dir),
            modelIdentifier=interface.modelIdentifier,
            instanceName=instance_name,
        )
        self._instantiated = False

    def _log(self, _env, status, category, message):
        self.messages.append((
            status,
            (category or b"").decode("utf-8", "replace"),
            (message or b"").decode("utf-8", "replace"),
        ))

    def log_text(self) -> str:
        return "\n".join(m for _, _, m in self.messages)

    def vr(self, name):
        return self.variables[name].valueReference

    def set(self, **values):
        for name, value in values.items():
            var = self.variables[name]
            if var.type == "Float64":
                self.fmu.setFloat64([var.valueReference], [float(value)])
            elif var.type == "Int32":
                self.fmu.setInt32([var.valueReference], [int(value)])
            elif var.type == "Enumeration":
                self.fmu.setInt64([var.valueReference], [int(value)])
            elif var.type == "Boolean":
                self.fmu.setBoolean([var.valueReference], [bool(value)])
            else:
                raise TypeError(f"{name}: cannot set a {var.type}")

    def get(self, *names) -> list[float]:
        return self.fmu.getFloat64([self.vr(n) for n in names])

    def initialize(self, start_values=None, start_time=0.0, stop_time=None):
        """Instantiate (if needed), apply start values in initialization mode, and leave it."""
        if not self._instantiated:
            self.instantiate()
        self.fmu.enterInitializationMode(startTime=start_time, stopTime=stop_time)
        if start_values:
            self.set(**start_values)
        self.fmu.exitInitializationMode()

    def free(self):
        if self._instantiated:
            self.fmu.freeInstance()
            self._instantiated = False
        else:
            self.fmu.freeLibrary()


class Slave3(_Instance):
    """One Co-Simulation instance of an extracted FMI 3.0 FMU."""

    def __init__(self, model_description, unzip_dir, token=None, instance_name="test"):
        super().__init__(FMU3Slave, model_description, unzip_dir, model_description.coSimulation,
                         token, instance_name)

    def instantiate(self, logging_on=False, event_mode_used=False):
        self.fmu.instantiate(loggingOn=logging_on, eventModeUsed=event_mode_used, logMessage=self._log)
        self._instantiated = True

    def step(self, t, h):
        """fmi3DoStep; returns (eventHandlingNeeded, terminateSimulation, earlyReturn,
        lastSuccessfulTime)."""
        return self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)


class Model3(_Instance):
    """One Model Exchange instance of an extracted FMI 3.0 FMU."""

    def __init__(self, model_description, unzip_dir, token=None, instance_name="test"):
        super().__init__(FMU3Model, model_description, unzip_dir, model_description.modelExchange,
                         token, instance_name)

    def instantiate(self, logging_on=False):
        self.fmu.instantiate(loggingOn=logging_on, logMessage=self._log)
        self._instantiated = True
