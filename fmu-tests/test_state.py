"""FMU state: get/set and serialization round trips continue bit-identically; serialized states
restore in another process; instances are independent; fmi2Reset equals a fresh instance."""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from fmuharness import rigid, set_start_values

HERE = pathlib.Path(__file__).resolve().parent


def real_outputs(md):
    return [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]


def start(md, unzipdir, name="s", init=True, **params):
    """An instance with `params` set (rigid unless `modes` is given), initialised if `init`,
    else left in initializationMode."""
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="touchdown", instanceName=name)
    s.instantiate()
    set_start_values(s, md, rigid(params))
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    if init:
        s.exitInitializationMode()
    return s


def run(s, outs, t0, n, h=1e-3):
    rows = []
    for i in range(n):
        s.doStep(t0 + i * h, h)
        rows.append(s.getReal(outs))
    return np.array(rows)


def bits(a):
    return np.asarray(a, dtype=np.float64).view(np.uint64)


CASES = [1, 2, 3, 4, 5, 6]


@pytest.mark.parametrize("case", CASES)
def test_get_set_state_round_trip_is_bit_identical(md, unzipdir, case):
    outs = real_outputs(md)
    s = start(md, unzipdir, case=case)
    run(s, outs, 0.0, 20)
    st = s.getFMUstate()
    a = run(s, outs, 0.02, 30)
    s.setFMUstate(st)
    b = run(s, outs, 0.02, 30)
    assert np.array_equal(bits(a), bits(b))
    s.setFMUstate(st)
    c = run(s, outs, 0.02, 30)
    assert np.array_equal(bits(a), bits(c)), "a state restores more than once"
    s.freeFMUstate(st)
    s.freeInstance()


@pytest.mark.parametrize("case", CASES)
def test_serialize_round_trip_is_bit_identical(md, unzipdir, case):
    outs = real_outputs(md)
    s = start(md, unzipdir, case=case)
    run(s, outs, 0.0, 20)
    st = s.getFMUstate()
    data = s.serializeFMUstate(st)
    s.freeFMUstate(st)
    a = run(s, outs, 0.02, 30)
    st2 = s.deSerializeFMUstate(data)
    s.setFMUstate(st2)
    b = run(s, outs, 0.02, 30)
    assert np.array_equal(bits(a), bits(b))
    # serializing the restored state gives the same bytes
    assert s.serializeFMUstate(st2) == data
    s.freeFMUstate(st2)
    s.freeInstance()


# The flexible model (Craig-Bampton basis: 6 + N, 6 + N and 12 + N modal coordinates per leg
# part) in the cases' own mode counts: a state taken mid-impact, through the FMI ABI.
FLEX = [(2, 5), (4, 3)]


@pytest.mark.parametrize("case,modes", FLEX)
def test_flexible_state_round_trips_are_bit_identical(md, unzipdir, case, modes):
    outs = real_outputs(md)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = start(md, unzipdir, "flex", case=case, modes=modes)
    assert s.getInteger([vr["modes"]])[0] == modes
    run(s, outs, 0.0, 20)
    st = s.getFMUstate()
    data = s.serializeFMUstate(st)
    a = run(s, outs, 0.02, 30)
    defl = s.getReal([vr[f"leg[{k}].peakDeflection"] for k in range(1, 5)])
    assert max(defl) > 1e-4, f"the struts deform ({defl})"
    s.setFMUstate(st)
    b = run(s, outs, 0.02, 30)
    assert np.array_equal(bits(a), bits(b)), "get/set"
    st2 = s.deSerializeFMUstate(data)
    s.setFMUstate(st2)
    c = run(s, outs, 0.02, 30)
    assert np.array_equal(bits(a), bits(c)), "serialize/deserialize"
    assert s.serializeFMUstate(st2) == data
    # into a fresh instance of the same model
    t = start(md, unzipdir, "flex2", case=case, modes=modes)
    st3 = t.deSerializeFMUstate(data)
    t.setFMUstate(st3)
    d = run(t, outs, 0.02, 30)
    assert np.array_equal(bits(a), bits(d)), "another instance"
    for x, y in ((s, st), (s, st2), (t, st3)):
        x.freeFMUstate(y)
    s.freeInstance()
    t.freeInstance()


def test_state_serialized_in_another_process_restores_here(md, unzipdir, tmp_path):
    out = tmp_path / "state.bin"
    ref = tmp_path / "ref.json"
    code = f"""
import json, sys
sys.path.insert(0, {str(HERE)!r})
import numpy as np
from fmpy import read_model_description
from test_state import start, run, real_outputs
md = read_model_description({unzipdir!r})
outs = real_outputs(md)
s = start(md, {unzipdir!r}, case=5)
run(s, outs, 0.0, 25)
st = s.getFMUstate()
open({str(out)!r}, 'wb').write(s.serializeFMUstate(st))
a = run(s, outs, 0.025, 25)
json.dump([[x.hex() for x in row] for row in a.tolist()], open({str(ref)!r}, 'w'))
"""
    subprocess.run([sys.executable, "-c", code], check=True, timeout=600)
    outs = real_outputs(md)
    s = start(md, unzipdir, "other", case=5)
    st = s.deSerializeFMUstate(out.read_bytes())
    s.setFMUstate(st)
    b = run(s, outs, 0.025, 25)
    want = [[float.fromhex(x) for x in row] for row in json.load(open(ref))]
    assert np.array_equal(bits(b), bits(want))
    s.freeFMUstate(st)
    s.freeInstance()


def test_two_instances_are_independent(md, unzipdir):
    outs = real_outputs(md)
    solo = start(md, unzipdir, "solo", case=1)
    a_ref = run(solo, outs, 0.0, 30)
    solo.freeInstance()
    a = start(md, unzipdir, "a", case=1)
    b = start(md, unzipdir, "b", case=3, **{"init.vz": -2.45})
    rows_a = []
    for i in range(30):
        a.doStep(i * 1e-3, 1e-3)
        b.doStep(i * 1e-3, 1e-3)
        rows_a.append(a.getReal(outs))
    assert np.array_equal(bits(rows_a), bits(a_ref))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    assert a.getReal([vr["init.vz"]])[0] == -1.8
    assert b.getReal([vr["init.vz"]])[0] == -2.45
    a.freeInstance()
    b.freeInstance()


def test_reset_equals_a_fresh_instance(md, unzipdir):
    outs = real_outputs(md)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fresh = start(md, unzipdir, "fresh")
    ref = run(fresh, outs, 0.0, 20)
    fresh.freeInstance()
    s = start(md, unzipdir, "reused", case=6, **{"init.vz": -3.0})
    run(s, outs, 0.0, 10)
    s.reset()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    assert s.getReal([vr["init.vz"]])[0] == -1.8, "parameters back to their defaults"
    assert s.getInteger([vr["case"]])[0] == 0
    assert s.getInteger([vr["modes"]])[0] == 3, "modes back to its default"
    set_start_values(s, md, rigid())  # the rigid model: the test is about the state, not physics
    s.exitInitializationMode()
    again = run(s, outs, 0.0, 20)
    assert np.array_equal(bits(again), bits(ref))
    s.freeInstance()


def test_case_with_explicit_modes_keeps_the_explicit_value(md, unzipdir):
    # read back in initializationMode: the parameters' values, without building a (flexible) model
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="touchdown", instanceName="c2m3")
    s.instantiate()
    set_start_values(s, md, {"case": 2, "modes": 3})
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    assert s.getInteger([vr["modes"]])[0] == 3
    s.freeInstance()
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="touchdown", instanceName="c2")
    s.instantiate()
    set_start_values(s, md, {"case": 2})
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    assert s.getInteger([vr["modes"]])[0] == 5
    s.freeInstance()
