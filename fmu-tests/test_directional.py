"""fmi2GetDirectionalDerivative (issue 12 item 4): the feedthrough Jacobian of the Real outputs
with respect to the Real inputs between steps, against central differences of the FMU itself
(the state held by fmi2GetFMUstate/fmi2SetFMUstate around each perturbed read); the declared
<ModelStructure><Outputs> as its sparsity; references that are not Real outputs (unknowns) or
Real inputs (knowns) refused with a message."""
import math
from ctypes import POINTER, c_double, c_size_t, c_uint, c_void_p, c_int

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from fmuharness import ERROR, OK, RIGID, Raw, reals, set_start_values, uints

EPS = np.finfo(float).eps
# The central differences' step (cf. crates/sim/tests/directional.rs): per output group, small
# for the contact forces (IMPACT's damping ramps over 1e-4 m), larger for the smooth energies
# (totals of ~300 J: rounding) and the margin; thrust.command in N.
STEPS = {"force": 1e-8, "energy": 1e-7, "margin": 1e-6}


def kind(name):
    return "energy" if name.startswith("energy.") else "margin" if name == "stability.margin" else "force"


class Fmu:
    def __init__(self, md, unzipdir, params):
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="touchdown", instanceName="dd")
        self.s.instantiate()
        set_start_values(self.s, md, params)
        self.t = 0.0
        self.ins = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
        self.outs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        self.declared = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}

    def init(self, **inputs):
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()
        self.set(**inputs)
        self.s.exitInitializationMode()

    def set(self, **kv):
        for k, v in kv.items():
            self.s.setReal([self.vr[k.replace("__", ".")]], [v])

    def step(self, h):
        self.s.doStep(self.t, h)
        self.t += h

    def outputs(self):
        return np.array(self.s.getReal([v.valueReference for v in self.outs]))


def compare(f, label, worst):
    """Every (output, input) pair: the analytic column (one call per input) against central
    differences of the FMU; returns the number of entries at the differences' rounding level."""
    st = f.s.getFMUstate()
    y0 = f.outputs()
    names = [v.name for v in f.outs]
    ix = {n: i for i, n in enumerate(names)}
    e = {n: abs(y0[ix[n]]) for n in ["energy.kinetic", "energy.potential", "energy.strain", "energy.dissipated", "energy.work"]}
    fsum = sum(y0[ix[f"leg[{k}].Fn"]] + y0[ix[f"leg[{k}].Ft"]] for k in range(1, 5)) + y0[ix["body.contactFn"]]
    at_rounding = 0
    for iv in f.ins:
        col = np.array(f.s.getDirectionalDerivative([v.valueReference for v in f.outs], [iv.valueReference], [1.0]))
        x0 = f.s.getReal([iv.valueReference])[0]
        fd = {}
        for k, h0 in STEPS.items():
            h = h0 * (1e6 if iv.name == "thrust.command" else 1.0)
            lo = 0.0 if iv.name == "thrust.command" and x0 - h < 0 else -h
            ys = []
            for dx in (h, lo):
                f.s.setFMUstate(st)
                f.s.setReal([iv.valueReference], [x0 + dx])
                ys.append(f.outputs())
            fd[k] = ((ys[0] - ys[1]) / (h - lo), h - lo)
        f.s.setFMUstate(st)
        for i, n in enumerate(names):
            a = col[i]
            d, w = fd[kind(n)]
            fi = d[i]
            size = max(e.values()) if n.startswith("energy.") else fsum * 30.0 if n.startswith("deck.M") else fsum if (n.startswith("leg[") and not n.endswith("penetration")) or n.startswith("deck.F") or n in ("FnTotal", "body.contactFn") else 0.0
            rnd = 100 * EPS * max(abs(y0[i]), size) / w
            if iv.name not in f.declared[n]:
                assert a == 0.0, (label, n, iv.name, a)
                continue
            diff, big = abs(a - fi), max(abs(a), abs(fi))
            if n == "stability.margin" and diff > 1e-6 * big + rnd:
                # a kink of the margin (two edges at the same distance): the active edge's
                # one-sided derivative
                h = 1e-8
                one = []
                for dx in (h, -h):
                    f.s.setFMUstate(st)
                    f.s.setReal([iv.valueReference], [x0 + dx])
                    one.append((f.outputs()[i] - y0[i]) / dx)
                f.s.setFMUstate(st)
                diff = min(abs(a - one[0]), abs(a - one[1]))
            assert diff <= 1e-6 * big + rnd, (label, n, iv.name, a, fi, rnd)
            if big == 0.0:
                continue
            if rnd > 1e-6 * big:
                at_rounding += 1
                continue
            g = n.split(".")[-1] if n.startswith("leg[") else "deck wrench" if n.startswith("deck.") else n
            worst[g] = max(worst.get(g, 0.0), diff / big)
    f.s.freeFMUstate(st)
    return at_rounding


def test_directional_derivatives_match_central_differences(md, unzipdir):
    """At four points between steps (in the impact, settled, sliding on a translating deck, on
    a tilted, heaving and rotating deck whose pose the master sets at this point), the analytic
    Jacobian is within 1e-6 relative of the FMU's own central differences (plus their rounding);
    entries not declared in <ModelStructure> are exactly zero; a seed over several knowns gives
    the sum of the columns (J dv)."""
    f = Fmu(md, unzipdir, {**RIGID, "thrust.mode": 2})
    f.init(deck__roll=0.03, deck__pitch=0.01, thrust__command=2e4)
    worst = {}
    n_round = 0
    while f.s.getReal([f.vr["FnTotal"]])[0] == 0.0:
        f.step(1e-3)
    f.step(2e-3)
    n_round += compare(f, "impact", worst)
    for _ in range(30):
        f.step(0.1)
    n_round += compare(f, "settled", worst)
    f.set(deck__vx=0.8, deck__vy=-0.3)
    for _ in range(50):
        f.step(1e-3)
    # the master sets the position input where the deck has moved
    f.set(deck__x=0.8 * 0.05, deck__y=-0.3 * 0.05)
    assert max(f.s.getReal([f.vr[f"leg[{k}].Ft"] for k in range(1, 5)])) > 0.0
    n_round += compare(f, "sliding", worst)
    f.set(deck__z=-0.001, deck__roll=0.02, deck__pitch=-0.015, deck__yaw=0.3, deck__vz=0.4, deck__wx=0.05, deck__wy=-0.08, deck__wz=0.1)
    n_round += compare(f, "tilted deck with twist", worst)
    # J dv over several knowns at once = the sum of the columns
    outs = [v.valueReference for v in f.outs]
    knowns = [v.valueReference for v in f.ins]
    dv = [0.3 * (k % 5 - 2) + 0.1 for k in range(len(knowns))]
    jv = np.array(f.s.getDirectionalDerivative(outs, knowns, dv))
    cols = sum(x * np.array(f.s.getDirectionalDerivative(outs, [r], [1.0])) for r, x in zip(knowns, dv))
    assert np.allclose(jv, cols, rtol=1e-12, atol=0.0)
    print(f"max relative differences: { {g: f'{w:.2e}' for g, w in worst.items()} }; entries at rounding level: {n_round}")
    # the 1e-6 (measured at most 3.9e-7, the margin, and 1.8e-7 for the forces in the
    # Rust test at the same kinds of states)
    assert worst and max(worst.values()) < 1e-6, worst
    f.s.terminate()
    f.s.freeInstance()


def test_directional_derivative_misuse_is_refused_with_a_message(md, unzipdir):
    """Unknowns must be Real outputs, knowns Real inputs: a parameter, an input as unknown, an
    output as known, an unknown reference, a non-finite seed, and the call in Initialization
    Mode give fmi2Error with a message naming the problem, and write nothing."""
    vr = {v.name: v.valueReference for v in md.modelVariables}

    def instance(init=True):
        r = Raw(unzipdir, md.guid)
        L, c = r.lib, r.c
        assert L.fmi2SetInteger(c, uints(1), 1, (c_int * 1)(0)) == OK  # modes = 0 (fmuharness.MODES_VR)
        assert L.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == OK
        assert L.fmi2EnterInitializationMode(c) == OK
        if init:
            assert L.fmi2ExitInitializationMode(c) == OK
        f = L.fmi2GetDirectionalDerivative
        f.restype = c_int
        f.argtypes = [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_uint), c_size_t, POINTER(c_double), POINTER(c_double)]
        return r

    def call(r, unknown, known, dv):
        out = reals(*([12345.0] * len(unknown)))
        st = r.lib.fmi2GetDirectionalDerivative(r.c, uints(*unknown), len(unknown), uints(*known), len(known), reals(*dv), out)
        return st, list(out)

    # (fmi2Error puts an FMI 2.0 instance in its error state: one instance per case)
    r = instance(init=False)
    st, out = call(r, [vr["FnTotal"]], [vr["deck.z"]], [1.0])
    assert st == ERROR and "Initialization Mode" in r.messages[-1][1] and out == [12345.0]
    r.free()
    param = next(v for v in md.modelVariables if v.causality == "parameter" and v.type == "Real")
    cases = [
        ([vr["FnTotal"], param.valueReference], [vr["deck.z"]], [1.0], "the unknowns must be Real outputs"),
        ([vr["deck.z"]], [vr["deck.z"]], [1.0], "the unknowns must be Real outputs"),
        ([vr["FnTotal"]], [vr["FnTotal"]], [1.0], "the knowns must be Real inputs"),
        ([vr["FnTotal"]], [param.valueReference], [1.0], "the knowns must be Real inputs"),
        ([987654], [vr["deck.z"]], [1.0], "no Real variable"),
        ([vr["FnTotal"]], [vr["deck.z"]], [math.nan], "not a finite number"),
    ]
    for unknown, known, dv, text in cases:
        r = instance()
        st, out = call(r, unknown, known, dv)
        assert st == ERROR, (unknown, known)
        assert text in r.messages[-1][1], r.messages[-1]
        assert out == [12345.0] * len(unknown), "nothing written"
        r.free()
    r = instance()
    st, out = call(r, [vr["thrust.T"], vr["body.z"]], [vr["thrust.command"]], [1.0])
    assert st == OK and out == [0.0, 0.0], r.messages[-3:]  # thrust.mode 0: no thrust; body.z: no feedthrough
    r.free()
