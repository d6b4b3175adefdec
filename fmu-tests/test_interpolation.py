"""Input interpolation and output derivatives (issue 12 item 3) through fmpy's FMU2Slave:
fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives and the capability flags.

Convergence oracle: a smooth deck heave deck.z = A sin(w t) (deck.vz consistent) fed at every
communication step with its value only (zero-order hold; the deck moves on with the twist) or
with its first and second derivatives; errors of body.z and FnTotal at common 0.1 s points
against a 0.1 ms reference, for h = 50, 20, 10, 5 ms. Two references, one of each kind, agree
with each other (checked) so the reference is not just the code under test.

Run: `bash fmu-tests/run.sh -q -k interpolation` (prints the measured errors and slopes with -s)."""
import math


import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from fmuharness import logging_callbacks, set_start_values
from test_cosim import Slave


class LoggedSlave(Slave):
    """A Slave that keeps its messages (fmuharness.logging_callbacks: one dispatcher for every
    instance, as fmpy's logger proxy holds a single logger)."""

    def __init__(self, md, unzipdir, name, params):
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.messages = []
        self.cb = logging_callbacks(self.messages)
        self.s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="touchdown", instanceName=name)
        self.s.instantiate(callbacks=self.cb, loggingOn=True)
        set_start_values(self.s, md, params)
        self.t = 0.0

A = 0.02                 # heave amplitude, m
W = 4.0 * math.pi        # 2 Hz
T_END = 0.6              # s
SAMPLE = 0.1             # common points (a multiple of every h), s
PARAMS = {"modes": 0, "solver.tolerance": 1e-9}
HS = [0.05, 0.02, 0.01, 0.005]


def heave(t):
    s, c = math.sin(W * t), math.cos(W * t)
    return A * s, A * W * c, -A * W * W * s, -A * W ** 3 * c


def run(md, unzipdir, h, order):
    """body.z and FnTotal at every SAMPLE point; the heave fed every h with derivatives of
    deck.z and deck.vz up to `order` (0: zero-order hold)."""
    s = Slave(md, unzipdir, name=f"heave{h}-{order}", params=PARAMS)
    z, vz, az, jz = heave(0.0)
    s.init(deck__z=z, deck__vz=vz)
    n = round(T_END / h)
    every = round(SAMPLE / h)
    out = []
    vr = [s.vr["deck.z"], s.vr["deck.vz"]]
    for i in range(n):
        t = i * h
        z, vz, az, jz = heave(t)
        s.set(deck__z=z, deck__vz=vz)
        if order >= 1:
            # deck.z's first derivative is deck.vz, deck.vz's the acceleration ...
            d = [(1, [vz, az]), (2, [az, jz])][:order]
            for o, (dz, dvz) in d:
                s.s.setRealInputDerivatives(vr, [o, o], [dz, dvz])
        s.step(h)
        if (i + 1) % every == 0:
            out.append(s.get("body.z", "FnTotal"))
    s.free()
    return np.array(out)


@pytest.fixture(scope="module")
def references(md, unzipdir):
    return run(md, unzipdir, 1e-4, 0), run(md, unzipdir, 1e-4, 2)


def slope(hs, errs):
    return np.polyfit(np.log(hs), np.log(errs), 1)[0]


def test_the_capability_flags_are_declared(md):
    assert md.coSimulation.canInterpolateInputs is True
    assert md.coSimulation.maxOutputDerivativeOrder == 2


@pytest.mark.physics
def test_deck_heave_with_derivatives_converges_an_order_faster_than_zero_order_hold(md, unzipdir, references):
    ref_zoh, ref = references
    # The two 0.1 ms references (held inputs; second derivatives) agree to the held one's own
    # error: body.z 1.85e-5 m, FnTotal 2.8e3 N measured, as the Rust test measures for held
    # inputs on 0.1 ms sub-steps against the polynomial (2.1e-5 m, 3.3e3 N: first order in the
    # sub-step; the held deck's velocity jumps excite the stiff contact mode,
    # crates/sim/tests/input_interpolation.rs); bounds 3 x.
    dref = np.abs(ref_zoh - ref).max(axis=0)
    print(f"\nreferences (0.1 ms held vs with derivatives): |d body.z| {dref[0]:.3e} m, |d FnTotal| {dref[1]:.3e} N")
    assert dref[0] < 5.5e-5 and dref[1] < 8.5e3, dref
    errs = {}
    for order in (0, 1, 2):
        e = np.array([np.abs(run(md, unzipdir, h, order) - ref).max(axis=0) for h in HS])
        errs[order] = e
        print(f"order {order}: body.z errors {[f'{x:.2e}' for x in e[:, 0]]} m, slope {slope(HS, e[:, 0]):.2f}; "
              f"FnTotal errors {[f'{x:.2e}' for x in e[:, 1]]} N, slope {slope(HS, e[:, 1]):.2f}")
    sl = {o: (slope(HS, errs[o][:, 0]), slope(HS, errs[o][:, 1])) for o in errs}
    # Measured slopes (body.z, FnTotal): held 1.21, 0.68; first derivatives 2.17, 1.57; first
    # and second 3.03, 2.58. The criterion: with derivatives at least one order faster.
    (s0z, s0f), (s1z, s1f), (s2z, s2f) = sl[0], sl[1], sl[2]
    assert s2z >= s0z + 1.0 and s2f >= s0f + 1.0, sl
    # first derivatives only (a quadratic deck path): 0.96 and 0.89 orders faster; bound 0.7
    assert s1z >= s0z + 0.7 and s1f >= s0f + 0.7, sl
    # the held inputs' own order (first: the held velocity), within 0.3 of the measured
    assert 0.9 < s0z < 1.5 and 0.4 < s0f < 1.0, sl
    # At 5 ms: errors 6.08e-4 m / 4.72e3 N held, 2.67e-7 m / 6.73 N with both derivatives; bounds
    # 3 x the measured ones with derivatives.
    assert errs[2][-1, 0] < 8e-7 and errs[2][-1, 1] < 20.0, errs[2][-1]


@pytest.mark.physics
def test_output_derivatives(md, unzipdir):
    """body.z's derivatives are body.vz and body.az (exact); FnTotal's first derivative (the
    chain rule along the motion) against a central difference of the output over +-20 us steps;
    the derivatives not provided are refused (fmi2Error) naming the variable."""
    s = LoggedSlave(md, unzipdir, "outder", PARAMS)
    z, vz, az, jz = heave(0.0)
    s.init(deck__z=z, deck__vz=vz)
    vr = [s.vr["deck.z"], s.vr["deck.vz"]]
    s.s.setRealInputDerivatives(vr + vr, [1, 1, 2, 2], [vz, az, az, jz])
    tc, d = 0.05, 5e-6
    # the polynomial set at t = 0 stays in force (not set again) through these steps
    s.step(tc - d)
    f_minus = s.get("FnTotal")
    s.step(d)
    bz, bvz = s.vr["body.z"], s.vr["body.vz"]
    d1, d2, dv = s.s.getRealOutputDerivatives([bz, bz, bvz], [1, 2, 1])
    vz_now, az_now = s.get("body.vz", "body.az")
    assert d1 == vz_now and d2 == az_now and dv == az_now
    (rate,) = s.s.getRealOutputDerivatives([s.vr["FnTotal"]], [1])
    s.step(d)
    f_plus = s.get("FnTotal")
    fd = (f_plus - f_minus) / (2 * d)
    print(f"\nd FnTotal/dt at {tc} s: {rate:.6e} N/s, central difference {fd:.6e} N/s")
    # the central difference's error is h^2/6 |F^(3)|: measured 0.22 % (1.3 % over +-20 us); bound 1 %
    assert abs(rate - fd) < 1e-2 * abs(fd), (rate, fd)
    refused = [("leg[1].mainJointForce", 1), ("body.az", 1), ("FnTotal", 2), ("body.vz", 2), ("energy.work", 1)]
    for name, order in refused:
        with pytest.raises(Exception):
            s.s.getRealOutputDerivatives([s.vr[name]], [order])
        assert s.messages and s.messages[-1][0] == 3 and f"`{name}`" in s.messages[-1][1], s.messages[-1:]
        s.s.reset()  # fmi2Error puts the instance in `error`
        s.t = 0.0
        s.init(deck__z=z, deck__vz=vz)
    for name, order in [("deck.roll", 1), ("deck.z", 4), ("wind.speed", 1)]:
        with pytest.raises(Exception):
            s.s.setRealInputDerivatives([s.vr[name]], [order], [0.1])
        assert s.messages and s.messages[-1][0] == 3 and f"`{name}`" in s.messages[-1][1], s.messages[-1:]
        s.s.reset()
        s.init(deck__z=z, deck__vz=vz)
    s.free()


def test_fmu_state_keeps_the_input_polynomials(md, unzipdir):
    """Get/set and serialize/deserialize of the FMU state with input derivatives in force (set
    once, not again): the runs from the restored states are bit-identical to the original, and
    differ from a run whose derivatives were dropped."""
    def series(s, n=40, h=0.0025):
        out = []
        for _ in range(n):
            s.step(h)
            out.append(s.get("body.z", "FnTotal", "deck.Fz"))
        return np.array(out)

    a = LoggedSlave(md, unzipdir, "stateA", PARAMS)
    z, vz, az, jz = heave(0.0)
    a.init(deck__z=z, deck__vz=vz)
    vr = [a.vr["deck.z"], a.vr["deck.vz"]]
    a.s.setRealInputDerivatives(vr + vr, [1, 1, 2, 2], [vz, az, az, jz])
    a.s.setRealInputDerivatives([a.vr["thrust.command"]], [1], [1e4])
    series(a, 7)
    t_saved = a.t
    st = a.s.getFMUstate()
    blob = a.s.serializeFMUstate(st)
    first = series(a)
    a.s.setFMUstate(st)
    a.t = t_saved
    assert np.array_equal(series(a), first)
    b = LoggedSlave(md, unzipdir, "stateB", PARAMS)
    b.init()
    st_b = b.s.deSerializeFMUstate(blob)
    b.s.setFMUstate(st_b)
    b.t = t_saved
    assert np.array_equal(series(b), first)
    # derivatives dropped (set to 0) at the saved point: another motion
    a.s.setFMUstate(st)
    a.t = t_saved
    a.s.setRealInputDerivatives(vr + vr, [1, 1, 2, 2], [0.0, 0.0, 0.0, 0.0])
    dropped = series(a)
    assert np.abs(dropped[:, 0] - first[:, 0]).max() > 1e-5
    a.s.freeFMUstate(st)
    b.s.freeFMUstate(st_b)
    a.free()
    b.free()


def test_derivatives_set_in_initialization_mode_act_from_the_start(md, unzipdir):
    """fmi2SetRealInputDerivatives is allowed where fmi2SetReal is: set in initialisation mode,
    the derivatives act from the start time, as when set right after it."""
    z, vz, _, _ = heave(0.0)
    acc = 2.0  # a deck acceleration, m/s^2 (deck.z order 2 and deck.vz order 1, consistent)
    runs = []
    for when in ("init", "after", "never"):
        s = LoggedSlave(md, unzipdir, f"init-{when}", PARAMS)
        vr = [s.vr["deck.z"], s.vr["deck.vz"]]
        s.s.setupExperiment(startTime=0.0)
        s.s.enterInitializationMode()
        s.set(deck__z=z, deck__vz=vz)
        if when == "init":
            s.s.setRealInputDerivatives(vr, [2, 1], [acc, acc])
        s.s.exitInitializationMode()
        if when == "after":
            s.s.setRealInputDerivatives(vr, [2, 1], [acc, acc])
        out = []
        for _ in range(20):
            s.step(0.005)
            out.append(s.get("body.z", "FnTotal"))
        runs.append(np.array(out))
        s.free()
    assert np.array_equal(runs[0], runs[1])
    assert np.abs(runs[0][:, 0] - runs[2][:, 0]).max() > 1e-4, "the derivatives act"
