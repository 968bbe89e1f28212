"""A first-order lag, T dy/dt = u - y, as a Co-Simulation FMU built by PythonFMU
(`python -m pythonfmu build -f Lag.py`): each step is the exact solution for an input held
over it, so a step of any size is exact."""

import math

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Lag(Fmi2Slave):
    """y follows u with time constant T."""

    author = "ce150-fmi examples"
    description = "first-order lag T dy/dt = u - y, exact for a held input"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.T, self.y0 = 0.5, 0.0
        self.u, self.y = 0.0, 0.0
        self.register_variable(Real("T", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        self.register_variable(Real("y0", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def exit_initialization_mode(self):
        self.y = self.y0

    def do_step(self, current_time, step_size):
        a = math.exp(-step_size / self.T)
        self.y = a * self.y + (1.0 - a) * self.u
        return True
