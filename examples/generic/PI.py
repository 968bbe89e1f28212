"""A discrete PI controller, u = kp e + ki ∫e with e = r - y, as a Co-Simulation FMU built by
PythonFMU (`python -m pythonfmu build -f PI.py`); the integral is summed over each step with
the error held (forward Euler), and the output is clamped to [u_min, u_max]."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class PI(Fmi2Slave):
    """u from the reference r and the measurement y."""

    author = "ce150-fmi examples"
    description = "discrete PI controller with a clamped output"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.kp, self.ki, self.u_min, self.u_max = 2.0, 4.0, -10.0, 10.0
        self.r, self.y, self.u, self.integral = 0.0, 0.0, 0.0, 0.0
        tunable = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
        for name in ("kp", "ki", "u_min", "u_max"):
            self.register_variable(Real(name, **tunable))
        self.register_variable(Real("r", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.input))
        self.register_variable(Real("u", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        e = self.r - self.y
        self.integral += step_size * e
        self.u = min(self.u_max, max(self.u_min, self.kp * e + self.ki * self.integral))
        return True
