"""deckmotion.fmu (crates/deckmotion-fmu: touchdown-deckmotion's DeckMotion on the generic FMI layer
touchdown-fmi2), packaged by fmu-tests/run.sh into target/fmu/deckmotion.fmu (or $DECKMOTION_FMU).

- fmpy's validation of the archive finds nothing;
- its outputs are DeckMotion::sample bit for bit: the oracle is the example
  crates/deckmotion-fmu/examples/deck_samples.rs, which calls touchdown-deckmotion directly (not
  the FMU), for the same parameters at the same times (two step sizes, two start times);
- FMU states: get/set and serialize/deserialize (into a fresh instance with other parameters)
  give the same outputs again, bit for bit, and the parameters come back;
- bad parameters: fmi2Error with a logged message naming the parameter (at fmi2SetReal for a
  non-finite value, at fmi2ExitInitializationMode for one out of range); fixed parameters cannot be
  set after initialisation.
"""
import os
import pathlib
import subprocess

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from fmuharness import logging_callbacks

ROOT = pathlib.Path(__file__).resolve().parent.parent
DECK_FMU = pathlib.Path(os.environ.get("DECKMOTION_FMU", ROOT / "target" / "fmu" / "deckmotion.fmu"))
ORACLE = ROOT / "target" / "release" / "examples" / "deck_samples"
# a sea and ship other than the defaults (every kind of parameter: Real, Integer, lever arm, speed)
PARAMS = {"sea.Hs": 1.88, "sea.Tp": 8.8, "sea.heading": 135.0, "seed": 7, "ship.speed": 2.0,
          "lever.x": -12.0, "lever.y": 5.0, "time.offset": 3.0, "ramp": 10.0, "sea.frequencies": 60}


@pytest.fixture(scope="module")
def deck():
    if not DECK_FMU.exists():
        pytest.fail(f"{DECK_FMU} not found: build it with fmu-tests/run.sh")
    md = read_model_description(str(DECK_FMU))
    d = extract(str(DECK_FMU))
    yield md, d


class Deck:
    """An fmpy FMU2Slave of deckmotion.fmu with a logger that keeps the messages."""

    def __init__(self, deck, name="deck"):
        md, d = deck
        self.md = md
        self.vars = {v.name: v for v in md.modelVariables}
        self.outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        self.messages = []
        self.cb = logging_callbacks(self.messages)
        self.s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                           instanceName=name)
        self.s.instantiate(callbacks=self.cb, loggingOn=True)

    def set(self, params):
        for k, x in params.items():
            v = self.vars[k]
            {"Real": self.s.setReal, "Integer": self.s.setInteger, "String": self.s.setString}[v.type](
                [v.valueReference], [x])

    def get(self, names):
        return self.s.getReal([self.vars[n].valueReference for n in names])

    def init(self, params, t0=0.0):
        self.s.setupExperiment(startTime=t0)
        self.s.enterInitializationMode()
        self.set(params)
        self.s.exitInitializationMode()

    def run(self, t0, h, n):
        """Steps from t0 (communication points t0 + k h, as fmpy's master computes them): the outputs
        after each step."""
        out = []
        for k in range(n):
            self.s.doStep(currentCommunicationPoint=t0 + k * h, communicationStepSize=h)
            out.append(self.get(self.outputs))
        return np.array(out)

    def free(self, errored=False):
        if not errored:  # (an instance in the error state cannot terminate)
            self.s.terminate()
        self.s.freeInstance()


def oracle(t0, h, n, params):
    r = subprocess.run([str(ORACLE), repr(t0), repr(h), str(n)] + [f"{k}={v}" for k, v in params.items()],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    return lines[0].split(",")[1:], np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])


def test_fmpy_validation_finds_nothing():
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(DECK_FMU)) == []
    md = read_model_description(str(DECK_FMU))
    assert md.coSimulation.modelIdentifier == "deckmotion"


@pytest.mark.parametrize("t0,h,n", [(0.0, 1e-3, 3000), (2.5, 0.05, 400)])
def test_outputs_are_deckmotion_sample_bit_for_bit(deck, t0, h, n):
    names, want = oracle(t0, h, n, PARAMS)
    f = Deck(deck)
    try:
        f.init(PARAMS, t0)
        assert f.outputs == names
        got = f.run(t0, h, n)
    finally:
        f.free()
    assert np.array_equal(want[:, 0], t0 + np.arange(n) * h + h)
    assert np.abs(got[:, names.index("deck.z")]).max() > 0.05, "the deck must move"
    # bit for bit (the bound is 0: the FMU's outputs are DeckMotion::sample at the same time)
    assert np.array_equal(got, want[:, 1:]), np.abs(got - want[:, 1:]).max()


def test_state_round_trips(deck):
    h, n = 0.01, 300
    a = Deck(deck, "a")
    b = Deck(deck, "b")
    try:
        a.init(PARAMS)
        a.run(0.0, h, n)
        st = a.s.getFMUstate()
        blob = a.s.serializeFMUstate(st)
        first = a.run(n * h, h, n)
        a.s.setFMUstate(st)
        again = a.run(n * h, h, n)
        assert np.array_equal(first, again)
        # a fresh instance with other parameters takes the serialized state: time and parameters
        b.init({"sea.Hs": 3.0, "seed": 2})
        st_b = b.s.deSerializeFMUstate(blob)
        b.s.setFMUstate(st_b)
        assert b.get(["sea.Hs", "lever.x", "time.offset"]) == [1.88, -12.0, 3.0]
        assert b.s.getInteger([b.vars["seed"].valueReference, b.vars["sea.frequencies"].valueReference]) == [7, 60]
        from_b = b.run(n * h, h, n)
        assert np.array_equal(first, from_b)
        # a corrupted image is refused
        bad = bytearray(blob)
        bad[len(bad) // 2] ^= 0xFF
        a.s.freeFMUstate(st)
        b.s.freeFMUstate(st_b)
        with pytest.raises(FMICallException):
            b.s.deSerializeFMUstate(bytes(bad))
        assert "fmi2DeSerializeFMUstate" in b.messages[-1][1], b.messages[-1]
    finally:
        a.free()
        b.free(errored=True)


@pytest.mark.parametrize("name,value,when", [("sea.Hs", -1.0, "exit"), ("sea.Tp", float("nan"), "set"),
                                              ("sea.frequencies", 10, "exit"), ("sea.spreading", 7, "exit"),
                                              ("mode", 1, "exit")])
def test_a_bad_parameter_is_an_error_naming_it(deck, name, value, when):
    f = Deck(deck)
    want = "replay.file" if name == "mode" else name  # mode = 1 needs a record file
    try:
        f.s.setupExperiment(startTime=0.0)
        f.s.enterInitializationMode()
        if when == "set":
            with pytest.raises(FMICallException):
                f.set({name: value})
        else:
            f.set({name: value})
            with pytest.raises(FMICallException):
                f.s.exitInitializationMode()
        errors = [m for s, m in f.messages if s == 3]
        assert errors and f"`{want}`" in errors[-1], f.messages
    finally:
        f.s.freeInstance()


def test_fixed_parameters_cannot_be_set_after_initialisation(deck):
    f = Deck(deck)
    try:
        f.init({})
        with pytest.raises(FMICallException):
            f.set({"sea.Hs": 2.0})
        assert "`sea.Hs` is a fixed parameter" in f.messages[-1][1], f.messages
    finally:
        f.s.freeInstance()


def test_replay_reads_its_record_from_the_resources_and_is_deckmotion_sample(deck, tmp_path):
    """mode = 1 with a relative replay.file: read from the FMU's resources/ directory (here the
    extracted FMU's, where the test writes the record); the outputs equal the oracle's for the same
    record given by its absolute path, bit for bit."""
    md, d = deck
    unz = tmp_path / "unzipped"
    import shutil
    shutil.copytree(d, unz)
    (unz / "resources").mkdir(exist_ok=True)
    t = np.arange(0.0, 20.0 + 1e-9, 0.1)
    rec = np.column_stack([t, 0.1 * np.sin(0.5 * t), 0.05 * np.cos(0.7 * t), 0.8 * np.sin(0.9 * t + 0.3),
                           0.02 * np.sin(0.6 * t), 0.01 * np.cos(0.8 * t), 0.005 * np.sin(0.2 * t)])
    lines = ["time,surge,sway,heave,roll,pitch,yaw"] + [",".join(repr(float(x)) for x in row) for row in rec]
    (unz / "resources" / "record.csv").write_text("\n".join(lines) + "\n")
    params = {"mode": 1, "lever.x": -12.0, "lever.y": 5.0}
    names, want = oracle(0.0, 0.01, 1500, {**params, "replay.file": str(unz / "resources" / "record.csv")})
    f = Deck((md, str(unz)))
    try:
        f.init({**params, "replay.file": "record.csv"})
        got = f.run(0.0, 0.01, 1500)
    finally:
        f.free()
    assert np.abs(got[:, names.index("deck.z")]).max() > 0.5, "the replayed heave must come through"
    assert np.array_equal(got, want[:, 1:]), np.abs(got - want[:, 1:]).max()
