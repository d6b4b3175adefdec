import math
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class deckheave(Fmi2Slave):
    """Deck heave for touchdown.fmu: z = A (1 - cos w u) E(u), u = t - t0, E a smoothstep over one
    period; outputs the pose and its rate at the end of each step."""

    author = "touchdown fmu-tests"
    description = "Heaving deck (test model)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.amplitude = 0.3
        self.period = 8.0
        self.start = 3.0
        self.z = 0.0
        self.vz = 0.0
        for n in ["amplitude", "period", "start"]:
            self.register_variable(Real(n, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("z", causality=Fmi2Causality.output))
        self.register_variable(Real("vz", causality=Fmi2Causality.output))

    def _z(self, t):
        u = t - self.start
        if u <= 0:
            return 0.0
        x = min(u / self.period, 1.0)
        return self.amplitude * (1 - math.cos(2 * math.pi * u / self.period)) * x * x * (3 - 2 * x)

    def _set(self, t, e=1e-5):
        self.z = self._z(t)
        self.vz = (self._z(t + e) - self._z(t - e)) / (2 * e)

    def exit_initialization_mode(self):
        self._set(0.0)

    def do_step(self, current_time, step_size):
        self._set(current_time + step_size)
        return True
