"""Dangerous call sequences, each run in its own process by test_robustness.py:
`python scenarios.py NAME UNZIPDIR GUID`. Exit 0 = every call returned the expected status and
the process did not crash."""
import ctypes
import math
import random
import sys
from ctypes import POINTER, byref, c_char, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p

from fmuharness import DISCARD, ERROR, OK, Raw, reals, uints

SCENARIOS = {}


def scenario(f):
    SCENARIOS[f.__name__] = f
    return f


def vrs_of(unzipdir):
    from fmpy import read_model_description
    return {v.name: (v.valueReference, v.type, v.causality) for v in read_model_description(unzipdir).modelVariables}


@scenario
def illegal_state_machine_calls(unzipdir, guid):
    r = Raw(unzipdir, guid)
    L, c = r.lib, r.c
    x = (c_double * 1)()
    z = uints(2002)  # body.z

    def expect_error(status, what):
        assert status == ERROR, f"{what}: status {status}"
        assert r.messages and r.messages[-1][0] == ERROR, f"{what}: no error message"
        assert L.fmi2Reset(c) == OK, f"reset after {what}"

    # in `instantiated`
    expect_error(L.fmi2DoStep(c, 0.0, 0.01, 1), "DoStep in instantiated")
    expect_error(L.fmi2ExitInitializationMode(c), "ExitInitializationMode in instantiated")
    expect_error(L.fmi2GetReal(c, z, 1, x), "GetReal in instantiated")
    expect_error(L.fmi2Terminate(c), "Terminate in instantiated")
    expect_error(L.fmi2CancelStep(c), "CancelStep")
    st = c_int()
    expect_error(L.fmi2GetStatus(c, 0, byref(st)), "GetStatus in instantiated")
    # in `initializationMode`
    assert L.fmi2EnterInitializationMode(c) == OK
    expect_error(L.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), "SetupExperiment in initializationMode")
    assert L.fmi2EnterInitializationMode(c) == OK
    expect_error(L.fmi2EnterInitializationMode(c), "EnterInitializationMode twice")
    assert L.fmi2EnterInitializationMode(c) == OK
    expect_error(L.fmi2DoStep(c, 0.0, 0.01, 1), "DoStep in initializationMode")
    # in `stepComplete`
    r.init()
    expect_error(L.fmi2EnterInitializationMode(c), "EnterInitializationMode in stepComplete")
    r.init()
    expect_error(L.fmi2SetReal(c, uints(2), 1, reals(-2.0)), "set fixed parameter init.vz in stepComplete")
    r.init()
    expect_error(L.fmi2SetReal(c, z, 1, reals(1.0)), "set an output")
    r.init()
    expect_error(L.fmi2GetReal(c, uints(99999), 1, x), "unknown value reference")
    r.init()
    # provided (issue 12 item 3): orders 1..=2 of body.z, 1..=3 of thrust.command; beyond refused
    assert L.fmi2GetRealOutputDerivatives(c, z, 1, (c_int * 1)(1), x) == OK
    expect_error(L.fmi2GetRealOutputDerivatives(c, z, 1, (c_int * 1)(3), x), "GetRealOutputDerivatives order 3")
    r.init()
    assert L.fmi2SetRealInputDerivatives(c, uints(1000), 1, (c_int * 1)(1), reals(1.0)) == OK
    expect_error(L.fmi2SetRealInputDerivatives(c, uints(1000), 1, (c_int * 1)(4), reals(1.0)), "SetRealInputDerivatives order 4")
    r.init()
    dv = (c_double * 1)(1.0)
    # (provided since issue 12: refused when a known is not an input, here parameter 2, init.vz)
    expect_error(L.fmi2GetDirectionalDerivative(c, z, 1, uints(2), 1, dv, x), "GetDirectionalDerivative w.r.t. a parameter")
    # in `terminated`
    r.init()
    assert L.fmi2Terminate(c) == OK
    expect_error(L.fmi2DoStep(c, 0.0, 0.01, 1), "DoStep in terminated")
    # in `error`: DoStep refused until Reset or SetFMUstate
    r.init()
    s = c_void_p()
    assert L.fmi2GetFMUstate(c, byref(s)) == OK
    assert L.fmi2DoStep(c, 0.0, -1.0, 1) == ERROR
    assert L.fmi2DoStep(c, 0.0, 0.01, 1) == ERROR, "error state"
    assert L.fmi2SetFMUstate(c, s) == OK, "SetFMUstate leaves the error state"
    assert L.fmi2DoStep(c, 0.0, 0.01, 1) == OK
    assert L.fmi2FreeFMUstate(c, byref(s)) == OK and not s
    # the status functions
    rs = c_double()
    assert L.fmi2GetRealStatus(c, 2, byref(rs)) == OK and rs.value == 0.01
    bs = c_int(7)
    assert L.fmi2GetBooleanStatus(c, 3, byref(bs)) == OK and bs.value == 0
    assert L.fmi2GetStatus(c, 0, byref(st)) == DISCARD
    r.free()


@scenario
def null_arguments(unzipdir, guid):
    r = Raw(unzipdir, guid)
    L, c = r.lib, r.c
    N = None
    x = (c_double * 1)()
    # NULL component: every function says error and nothing crashes
    assert L.fmi2SetDebugLogging(N, 1, 0, N) == ERROR
    assert L.fmi2SetupExperiment(N, 0, 0.0, 0.0, 0, 0.0) == ERROR
    for f in ["fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset",
              "fmi2CancelStep"]:
        assert getattr(L, f)(N) == ERROR, f
    for f in ["fmi2GetReal", "fmi2SetReal"]:
        assert getattr(L, f)(N, uints(2002), 1, x) == ERROR, f
    assert L.fmi2DoStep(N, 0.0, 0.01, 1) == ERROR
    assert L.fmi2GetFMUstate(N, N) == ERROR
    assert L.fmi2SetFMUstate(N, N) == ERROR
    assert L.fmi2FreeFMUstate(N, N) == ERROR
    assert L.fmi2DeSerializeFMUstate(N, N, 0, N) == ERROR
    L.fmi2FreeInstance(N)
    # NULL arrays with n > 0 are errors, with n = 0 legal
    r.init()
    assert L.fmi2GetReal(c, N, 0, N) == OK
    assert L.fmi2SetReal(c, N, 0, N) == OK
    assert L.fmi2GetReal(c, N, 1, x) == ERROR
    assert L.fmi2Reset(c) == OK
    r.init()
    assert L.fmi2GetReal(c, uints(2002), 1, N) == ERROR
    assert L.fmi2Reset(c) == OK
    r.init()
    assert L.fmi2SetReal(c, uints(1000), 1, N) == ERROR
    assert L.fmi2Reset(c) == OK
    assert L.fmi2SetString(c, uints(0), 1, (c_char_p * 1)(None)) == ERROR
    assert L.fmi2Reset(c) == OK
    assert L.fmi2SetDebugLogging(c, 1, 1, N) == ERROR
    assert L.fmi2Reset(c) == OK
    assert L.fmi2SetDebugLogging(c, 1, 0, N) == OK
    # NULL state pointers
    assert L.fmi2GetFMUstate(c, N) == ERROR
    assert L.fmi2Reset(c) == OK
    assert L.fmi2SetFMUstate(c, N) == ERROR
    assert L.fmi2Reset(c) == OK
    s = c_void_p()
    assert L.fmi2FreeFMUstate(c, byref(s)) == OK, "freeing *NULL is a no-op"
    assert L.fmi2GetFMUstate(c, byref(s)) == OK
    assert L.fmi2SerializedFMUstateSize(c, s, N) == ERROR
    assert L.fmi2Reset(c) == OK
    assert L.fmi2SerializeFMUstate(c, s, N, 100) == ERROR
    assert L.fmi2Reset(c) == OK
    assert L.fmi2SerializeFMUstate(c, s, (c_char * 4)(), 4) == ERROR, "buffer too small"
    assert L.fmi2Reset(c) == OK
    assert L.fmi2FreeFMUstate(c, byref(s)) == OK
    # instantiate with NULL pieces
    cb = byref(r.callbacks)
    assert not L.fmi2Instantiate(N, 1, r.guid, r.uri, cb, 0, 0)
    assert not L.fmi2Instantiate(b"x", 1, N, r.uri, cb, 0, 0)
    assert not L.fmi2Instantiate(b"x", 1, r.guid, r.uri, N, 0, 0)
    assert not L.fmi2Instantiate(b"x", 0, r.guid, r.uri, cb, 0, 0), "model exchange refused"
    assert not L.fmi2Instantiate(b"x", 1, b"{bad}", r.uri, cb, 0, 0), "wrong GUID refused"
    assert not L.fmi2Instantiate(b"x", 1, r.guid, b"http://example/resources", cb, 0, 0)
    assert any("GUID" in m for _, m in r.messages)
    r.free()


@scenario
def nan_inputs(unzipdir, guid):
    vrs = vrs_of(unzipdir)
    r = Raw(unzipdir, guid)
    L, c = r.lib, r.c
    r.init()
    assert L.fmi2DoStep(c, 0.0, 0.01, 1) == OK
    s = c_void_p()
    assert L.fmi2GetFMUstate(c, byref(s)) == OK
    real_inputs = [(n, v[0]) for n, v in vrs.items() if v[2] == "input" and v[1] == "Real"]
    assert len(real_inputs) == 15
    for name, vr in real_inputs:
        for bad in [math.nan, math.inf, -math.inf]:
            before = r.get_real(vr, 2002)
            n0 = len(r.messages)
            assert L.fmi2SetReal(c, uints(vr), 1, reals(bad)) == ERROR, name
            assert any(name in m for _, m in r.messages[n0:]), (name, r.messages[n0:])
            assert r.get_real(vr, 2002) == before, f"{name}: state changed"
            assert L.fmi2SetFMUstate(c, s) == OK
    # NaN parameters before initialisation, too
    assert L.fmi2Reset(c) == OK
    assert L.fmi2SetReal(c, uints(vrs["init.vz"][0]), 1, reals(math.nan)) == ERROR
    assert any("init.vz" in m for _, m in r.messages[-2:])
    # an importer can go on after reset
    assert L.fmi2Reset(c) == OK
    r.init()
    assert L.fmi2DoStep(c, 0.0, 0.01, 1) == OK
    assert L.fmi2FreeFMUstate(c, byref(s)) == OK
    r.free()


@scenario
def garbage_states(unzipdir, guid):
    r = Raw(unzipdir, guid)
    L, c = r.lib, r.c
    r.init()
    assert L.fmi2DoStep(c, 0.0, 0.01, 1) == OK
    s = c_void_p()
    assert L.fmi2GetFMUstate(c, byref(s)) == OK
    n = c_size_t()
    assert L.fmi2SerializedFMUstateSize(c, s, byref(n)) == OK
    buf = (c_char * n.value)()
    assert L.fmi2SerializeFMUstate(c, s, buf, n.value) == OK
    good = bytes(buf)
    rng = random.Random(7)
    candidates = [b"", b"\0", good[:8], good[: len(good) // 2], good[:-1], good + b"\0"]
    candidates += [bytes(rng.getrandbits(8) for _ in range(k)) for k in [1, 8, 16, 64, 256, len(good), 4096]]
    candidates += [good[:i] for i in range(0, len(good), max(1, len(good) // 40))]
    for _ in range(40):
        b = bytearray(good)
        b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        candidates.append(bytes(b))
    for g in candidates:
        t = c_void_p()
        arr = (c_char * max(1, len(g))).from_buffer_copy(g or b"\0")
        st = L.fmi2DeSerializeFMUstate(c, arr if g else None, len(g), byref(t))
        assert st == ERROR, f"garbage of {len(g)} bytes accepted"
        assert not t, "no state allocated on error"
        assert L.fmi2Reset(c) == OK
    # the good image still works afterwards, in the same instance
    t = c_void_p()
    assert L.fmi2DeSerializeFMUstate(c, buf, n.value, byref(t)) == OK
    assert L.fmi2SetFMUstate(c, t) == OK
    assert L.fmi2DoStep(c, 0.01, 0.01, 1) == OK
    # a foreign pointer given as a state is refused
    junk = (c_char * 256)()
    assert L.fmi2SetFMUstate(c, ctypes.cast(junk, c_void_p)) == ERROR
    assert L.fmi2FreeFMUstate(c, byref(t)) == OK
    assert L.fmi2FreeFMUstate(c, byref(s)) == OK
    r.free()


@scenario
def format_strings_are_data(unzipdir, guid):
    # a %n in the vehicle path must not reach printf as a format
    r = Raw(unzipdir, guid)
    L, c = r.lib, r.c
    assert L.fmi2SetString(c, uints(0), 1, (c_char_p * 1)(b"/nonexistent/%n%n%s%s.toml")) == ERROR
    assert any("%n%n%s%s" in m for _, m in r.messages), r.messages
    r.free()


@scenario
def debug_logging_categories(unzipdir, guid):
    r = Raw(unzipdir, guid)
    L, c = r.lib, r.c
    cats = (c_char_p * 1)(b"logSolver")
    assert L.fmi2SetDebugLogging(c, 1, 1, cats) == OK
    r.init()
    n0 = len(r.messages)
    assert L.fmi2DoStep(c, 0.0, 0.01, 1) == OK
    assert any(s == OK and "internal steps" in m for s, m in r.messages[n0:]), r.messages
    assert L.fmi2SetDebugLogging(c, 0, 0, None) == OK
    n0 = len(r.messages)
    assert L.fmi2DoStep(c, 0.01, 0.01, 1) == OK
    assert len(r.messages) == n0, "logging off: no debug messages"
    assert L.fmi2SetDebugLogging(c, 1, 1, (c_char_p * 1)(b"noSuchCategory")) == ERROR
    assert "noSuchCategory" in r.messages[-1][1]
    r.free()


@scenario
def step_failure_is_discard(unzipdir, guid):
    """A step the integrator cannot take returns fmi2Discard: the FMU stays at its last good state
    (fmi2LastSuccessfulTime, outputs), refuses fmi2DoStep until fmi2SetFMUstate/fmi2Reset, and
    goes on from a restored state. Provoked with an unphysical contact (damping 1e13 N s/m reached
    over d_max = 1e-15 m, nominal 1e7 over 1e-4: a damping force that jumps from 0 to 1e13 v
    within a femtometre) after 0.05 m of free fall: at touchdown (t = 0.026 s) the step size falls
    below h_min = 1e-12 s. (Stiffness 1e20 N/m^2 with damping 1e13 no longer fails since the
    session-2 integrator: it copes.)"""
    vrs = vrs_of(unzipdir)
    r = Raw(unzipdir, guid)
    L, c = r.lib, r.c
    names = ["contact.damping", "contact.dmax", "init.clearance"]
    assert L.fmi2SetReal(c, uints(*[vrs[n][0] for n in names]), 3, reals(1e13, 1e-15, 0.05)) == OK
    r.init()
    outs = [vrs[n][0] for n in ["body.z", "body.vz", "leg[1].penetration", "FnTotal"]]
    h, t = 0.01, 0.0
    s = c_void_p()
    while True:
        assert L.fmi2GetFMUstate(c, byref(s)) == OK
        before = r.get_real(*outs)
        n0 = len(r.messages)
        st = L.fmi2DoStep(c, t, h, 1)
        if st == DISCARD:
            break
        assert st == OK, (st, r.messages[-3:])
        t += h
        assert t < 1.0, "no step failure provoked"
    assert any(status == DISCARD and "integration failed" in m and "fmi2LastSuccessfulTime" in m
               for status, m in r.messages[n0:]), r.messages[n0:]
    lst = c_double()
    assert L.fmi2GetRealStatus(c, 2, byref(lst)) == OK
    assert lst.value == t, (lst.value, t)
    assert r.get_real(*outs) == before, "outputs of the last good state"
    # stepFailed: no further step (an error), then SetFMUstate makes the instance usable again
    assert L.fmi2DoStep(c, t, h, 1) == ERROR
    assert L.fmi2SetFMUstate(c, s) == OK
    assert r.get_real(*outs) == before
    ok_steps, tt = 0, t
    while tt < t + h - 1e-12:
        st = L.fmi2DoStep(c, tt, h / 10, 1)
        if st == DISCARD:
            assert L.fmi2GetRealStatus(c, 2, byref(lst)) == OK and lst.value == tt
            break
        assert st == OK, (st, r.messages[-3:])
        tt += h / 10
        ok_steps += 1
    assert ok_steps >= 1, "the restored instance steps on"
    assert L.fmi2Terminate(c) == OK
    # a reset instance with the nominal stiffness runs
    assert L.fmi2Reset(c) == OK
    r.init()
    for k in range(5):
        assert L.fmi2DoStep(c, k * h, h, 1) == OK
    assert L.fmi2FreeFMUstate(c, byref(s)) == OK
    r.free()


@scenario
def many_instances(unzipdir, guid):
    insts = [Raw(unzipdir, guid, name=f"i{k}".encode()) for k in range(20)]
    for k, r in enumerate(insts):
        assert r.lib.fmi2SetReal(r.c, uints(2), 1, reals(-1.0 - 0.1 * k)) == OK
        r.init()
    for step in range(5):
        for r in insts:
            assert r.lib.fmi2DoStep(r.c, step * 0.01, 0.01, 1) == OK
    vz = [r.get_real(2)[0] for r in insts]
    assert vz == [-1.0 - 0.1 * k for k in range(20)]
    for r in insts:
        r.free()


if __name__ == "__main__":
    name, unzipdir, guid = sys.argv[1:4]
    SCENARIOS[name](unzipdir, guid)
    print("PASS", name)
