import math
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

NAMES = ["deck.x", "deck.y", "deck.z", "deck.roll", "deck.pitch", "deck.yaw",
         "deck.vx", "deck.vy", "deck.vz", "deck.wx", "deck.wy", "deck.wz"]
PARAMS = ["sea.Hs", "sea.Tp", "sea.heading", "time.offset", "ramp"]


class deckmotion(Fmi2Slave):
    """A stand-in for deckmotion.fmu with its variable names (crates/deckmotion/variables.toml),
    so that systems/deck-landing can be run in the masters until deckmotion.fmu is built: a deck
    heaving z = r(t) A sin(w t) and rolling r(t) 0.04 A sin(w t + 0.7) rad (A = Hs/2, w = 2 pi / Tp,
    r deckmotion's start ramp (1 - cos(pi t / ramp)) / 2); its outputs at the end of each step.
    seed and heading are accepted and unused."""

    author = "touchdown fmu-tests"
    description = "Stand-in deck motion with deckmotion.fmu's variable names (test model)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.p = {"sea.Hs": 2.5, "sea.Tp": 8.0, "sea.heading": 180.0, "time.offset": 0.0, "ramp": 20.0}
        self.seed = 1
        self.v = {n: 0.0 for n in NAMES}
        for n in PARAMS:
            self.register_variable(Real(n, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                                        getter=lambda n=n: self.p[n], setter=lambda x, n=n: self.p.__setitem__(n, x)))
        self.register_variable(Integer("seed", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        for n in NAMES:
            self.register_variable(Real(n, causality=Fmi2Causality.output, getter=lambda n=n: self.v[n]))

    def _set(self, t):
        a, w, tr = self.p["sea.Hs"] / 2, 2 * math.pi / self.p["sea.Tp"], self.p["ramp"]
        u = t + self.p["time.offset"]
        if tr > 0 and u < tr:
            r, dr = (0.5 * (1 - math.cos(math.pi * u / tr)), 0.5 * math.pi / tr * math.sin(math.pi * u / tr)) if u > 0 else (0.0, 0.0)
        else:
            r, dr = 1.0, 0.0
        for n, amp, ph, in [("z", a, 0.0), ("roll", 0.04 * a, 0.7)]:
            x, v = amp * math.sin(w * u + ph), amp * w * math.cos(w * u + ph)
            self.v["deck." + n] = r * x
            self.v["deck." + ("vz" if n == "z" else "wx")] = dr * x + r * v

    def exit_initialization_mode(self):
        self._set(0.0)

    def do_step(self, current_time, step_size):
        self._set(current_time + step_size)
        return True
