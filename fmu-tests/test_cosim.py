"""What co-simulation masters found (issue 9): behaviour that depends on how a master drives the
FMU — initial inputs, step sizes, tolerances, reading order, declared dependencies, misuse."""
import math

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from fmuharness import RIGID, set_start_values

RADIUS = 0.2        # contact.radius, m
MASS = 9380.26      # total landing mass, kg (vehicle.md section 2)
G = 9.81


def rot(roll, pitch, yaw):
    """R_GD = R_x(roll) R_y(pitch) R_z(yaw)."""
    cx, sx, cy, sy, cz, sz = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rx @ ry @ rz


class Slave:
    """An FMU2Slave with name-based access."""

    def __init__(self, md, unzipdir, name="cosim", params=None):
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="touchdown", instanceName=name)
        self.s.instantiate()
        set_start_values(self.s, md, RIGID if params is None else params)
        self.t = 0.0

    def set(self, **kv):
        for k, v in kv.items():
            k = k.replace("__", ".")
            f = {"Real": self.s.setReal, "Boolean": self.s.setBoolean, "Integer": self.s.setInteger}[self.types[k]]
            f([self.vr[k]], [v])

    def get(self, *names):
        out = []
        for n in names:
            f = {"Real": self.s.getReal, "Boolean": self.s.getBoolean, "Integer": self.s.getInteger}[self.types[n]]
            out.append(f([self.vr[n]])[0])
        return out if len(out) > 1 else out[0]

    def init(self, tolerance=None, stop=None, **inputs):
        self.s.setupExperiment(tolerance=tolerance, startTime=0.0, stopTime=stop)
        self.s.enterInitializationMode()
        self.set(**inputs)
        self.s.exitInitializationMode()

    def step(self, h):
        self.s.doStep(self.t, h)
        self.t += h

    def free(self):
        self.s.freeInstance()


LEGS = range(1, 5)


@pytest.mark.parametrize("z", [-0.5, 0.0, 0.2, 1.0])
@pytest.mark.parametrize("roll,pitch", [(0.0, 0.0), (3.0, 0.0), (0.0, 3.0)])
def test_vehicle_is_placed_on_the_initial_deck_pose(md, unzipdir, z, roll, pitch):
    """Deck inputs set in initialisation mode place the vehicle: the lowest footpad sphere starts
    exactly init.clearance above the deck plane, no penetration, no force. (Before: deck.z = 0.2 m
    gave 0.2 m penetration and FnTotal 88 MN at t = 0, deck.roll = 1 deg 59 mm on one leg.)"""
    s = Slave(md, unzipdir, params={"modes": 0, "init.clearance": 0.03})
    # outputs read in initialisation mode before the deck inputs are set (as some masters do)
    s.s.setupExperiment(startTime=0.0)
    s.s.enterInitializationMode()
    s.get("FnTotal")
    s.set(deck__z=z, deck__roll=math.radians(roll), deck__pitch=math.radians(pitch))
    s.s.exitInitializationMode()
    n = rot(math.radians(roll), math.radians(pitch), 0.0) @ np.array([0.0, 0.0, 1.0])
    o = np.array([0.0, 0.0, z])
    gaps = []
    for k in LEGS:
        c = np.array(s.get(f"leg[{k}].footX", f"leg[{k}].footY", f"leg[{k}].footZ"))
        gaps.append(float((c - o) @ n) - RADIUS)
        assert s.get(f"leg[{k}].penetration") == 0.0 and s.get(f"leg[{k}].Fn") == 0.0
    assert min(gaps) == pytest.approx(0.03, abs=1e-12)
    assert s.get("FnTotal") == 0.0 and s.get("energy.residual") == 0.0
    assert s.get("body.vz") == pytest.approx(-1.8, abs=1e-12)  # initial velocities in G
    s.free()


@pytest.mark.physics
@pytest.mark.parametrize("z", [-0.5, 1.0])
def test_a_raised_or_lowered_deck_lands_like_level_ground(md, unzipdir, z):
    """Touchdown speed and peak FnTotal do not depend on the deck's height. (Before: deck.z = -0.5 m
    landed at 3.45 m/s instead of 1.69 m/s, deck.z = 1 m threw the vehicle up at 4.6 m/s.)
    Adaptive steps: the error scale includes |q|, so the runs agree to the tolerance level
    (measured: peak FnTotal within 2.2 N of 3.04e5 N = 7e-6, body.z - deck.z within 3.5e-7 m);
    bounds 3e-5 and 1.5e-6 m."""
    res = []
    for dz in [0.0, z]:
        s = Slave(md, unzipdir)
        s.init(deck__z=dz)
        peak, vmax = 0.0, -1e9
        for _ in range(600):
            s.step(1e-3)
            peak = max(peak, s.get("FnTotal"))
            vmax = max(vmax, s.get("body.vz"))
        res.append((peak, vmax, s.get("body.z") - dz))
        s.free()
    (p0, v0, z0), (p1, v1, z1) = res
    assert p1 == pytest.approx(p0, rel=3e-5)
    assert v1 < 0.1 and v0 < 0.1, "never thrown upwards"
    assert z1 == pytest.approx(z0, abs=1.5e-6)


@pytest.mark.parametrize("modes", [0, 3])
def test_every_positive_step_size_succeeds(md, unzipdir, modes):
    """h = 1e-15 .. 1e-7 s in and out of contact succeed with fmi2OK (the FMU raises otherwise),
    and the instance steps on. (Before: h <= 1e-10 s in contact returned fmi2Discard and the FMU
    refused every further step.)"""
    for clearance, t0 in [(0.1, 0.01), (0.0, 0.1)]:
        s = Slave(md, unzipdir, params={"modes": modes, "init.clearance": clearance})
        s.init()
        while s.t < t0 - 1e-12:
            s.step(1e-3)
        assert (s.get("FnTotal") > 0) == (clearance == 0.0)
        for h in [1e-15, 1e-13, 1e-10, 1e-7]:
            s.step(h)
        s.step(1e-3)
        assert s.get("solver.steps") > 0
        s.free()


def test_an_accumulated_time_grid_reaches_the_stop_time(md, unzipdir):
    """OMSimulator's grid: 3000 steps of 1 ms accumulated as t += h, then the 2.2e-13 s sliver to
    the stop time 3 s; then a step below the time resolution at t = 3 s (1e-17 s)."""
    s = Slave(md, unzipdir)
    s.init(stop=3.0 + 1e-16)
    for _ in range(3000):
        s.step(1e-3)
    sliver = 3.0 - s.t
    assert 0 < sliver < 1e-12
    s.step(sliver)
    assert s.s.getRealStatus(2) == 3.0  # fmi2LastSuccessfulTime
    s.s.doStep(3.0, 1e-17)
    s.free()


@pytest.mark.parametrize("modes", [0, 3])
def test_the_master_step_does_not_change_the_results(md, unzipdir, modes):
    """Issue 9 item 3: the outputs at common times do not depend on the master's communication
    step (before issue 12 the flexible FnTotal at 0.5 s was 119 417 / 115 520 / 113 328 / 113 060
    N for h = 0.1 / 1 / 10 / 50 ms). The default vehicle for 2 s with h = 1, 10 and 50 ms
    accumulated as t += h, and one 2 s step: FnTotal and the contact impulses (whose 5 ms
    differences are the leg loads) at every 50 ms and at the end. Measured through the
    Simulation API (crates/sim/tests/grid_independence.rs, 10 s, 0.1-50 ms): within 8e-10 of the
    peaks. Measured here: FnTotal within 4.7e-11 of its peak, impulses within 5.2e-14 of theirs
    (the times accumulated as t += h differ in the last bits); bounds about 4x: 2e-10 and 2e-13
    (the issue asked for 0.5 %)."""
    names = ["FnTotal"] + [f"leg[{k}].impulse" for k in LEGS]

    def run(h, t_end=2.0):
        s = Slave(md, unzipdir, params={"modes": modes})
        s.init()
        rec = {}
        while s.t < t_end - 1e-12:
            s.step(min(h, t_end - s.t))
            k = round(s.t / 0.05)
            if abs(s.t - 0.05 * k) < 1e-9:
                rec[k] = np.array(s.get(*names))
        s.free()
        return rec

    fine = run(1e-3)
    peak_fn = max(v[0] for v in fine.values())
    peak_imp = max(np.max(v[1:]) for v in fine.values())
    for h in [1e-2, 5e-2, 2.0]:
        other = run(h)
        assert set(other) <= set(fine) and 40 in other
        for k, v in other.items():
            assert abs(v[0] - fine[k][0]) <= 2e-10 * peak_fn, (h, k * 0.05, v[0], fine[k][0])
            assert np.max(np.abs(v[1:] - fine[k][1:])) <= 2e-13 * peak_imp, (h, k * 0.05)


def _fn_series(md, unzipdir, tolerance, params, n=300):
    s = Slave(md, unzipdir, params={"modes": 0, "case": 4, **params})
    s.init(tolerance=tolerance)
    out = []
    for _ in range(n):
        s.step(1e-3)
        out.append(s.get("FnTotal"))
    s.free()
    return np.array(out)


def test_a_loose_master_tolerance_does_not_replace_the_default(md, unzipdir):
    """OMSimulator always passes tolerance 1e-4 to fmi2SetupExperiment. It is looser than the
    default 1e-6, so it is not used: the run is bit-identical to one without a master tolerance.
    (Before it was adopted: case 4 rigid, 3 s at 1 ms, FnTotal 710 N from the 1e-9 reference
    against 30 N at 1e-6.) With solver.acceptMasterTolerance it is used; a tighter one always is."""
    base = _fn_series(md, unzipdir, None, {})
    assert np.array_equal(_fn_series(md, unzipdir, 1e-4, {}), base)
    assert not np.array_equal(_fn_series(md, unzipdir, 1e-4, {"solver.acceptMasterTolerance": True}), base)
    assert not np.array_equal(_fn_series(md, unzipdir, 1e-7, {}), base)
    assert np.array_equal(_fn_series(md, unzipdir, 1e-7, {"solver.tolerance": 1e-6}), base)


def test_the_tolerance_in_force_is_logged_and_unusable_ones_are_rejected(md, unzipdir):
    from fmuharness import ERROR, OK, Raw
    r = Raw(unzipdir, md.guid, logging_on=1)
    L, c = r.lib, r.c
    assert L.fmi2SetupExperiment(c, 1, 1e-4, 0.0, 0, 0.0) == OK
    assert any("1e-4 is looser and is not used" in m for _, m in r.messages), r.messages[-3:]
    assert L.fmi2Reset(c) == OK
    assert L.fmi2SetupExperiment(c, 1, 1e-12, 0.0, 0, 0.0) == ERROR
    assert "1e-10..1e-1" in r.messages[-1][1], r.messages[-1]
    r.free()


def _heaving_deck_run(md, unzipdir, order, h=5e-3, A=0.3, P=8.0, t0=3.0, T=19.2):
    """The rigid vehicle lands (3 s to park), then the deck heaves z = A (1 - cos w u) E(u), with a
    smoothstep envelope E over one period (no acceleration step at the start). `order`: "before"
    sets each step's deck inputs just before fmi2DoStep (fmpy); "after" sets the next step's inputs
    right after fmi2DoStep, before reading the outputs (ecos)."""
    w = 2 * math.pi / P

    def z(t):
        u = t - t0
        if u <= 0:
            return 0.0
        x = min(u / P, 1.0)
        return A * (1 - math.cos(w * u)) * x * x * (3 - 2 * x)

    def deck(t, e=1e-5):
        return z(t), (z(t + e) - z(t - e)) / (2 * e), (z(t + e) - 2 * z(t) + z(t - e)) / (e * e)

    s = Slave(md, unzipdir)
    s.init()
    rows = []
    n = int(round(T / h))
    for i in range(n):
        t = i * h
        if order == "before" or i == 0:
            zz, vz, _ = deck(t)
            s.set(deck__z=zz, deck__vz=vz)
        s.s.doStep(t, h)
        if order == "after":
            zz, vz, _ = deck((i + 1) * h)
            s.set(deck__z=zz, deck__vz=vz)
        rows.append([(i + 1) * h, s.get("FnTotalMean"), s.get("FnTotal")] + [s.get(f"leg[{k}].FnMean") for k in LEGS])
    s.free()
    return np.array(rows), deck


@pytest.mark.physics
def test_mean_contact_forces_do_not_depend_on_the_reading_order(md, unzipdir):
    """leg[k].FnMean and FnTotalMean (impulse over the last step / its length) are the same whether
    the master reads outputs before or after setting the next inputs, and the parked vehicle on a
    heaving deck carries m (g + a_deck) at crest and trough. The instantaneous FnTotal read after a
    new deck.vz jumps by 4e7 N per m/s (contact damping, direct feedthrough): here by 3.7e4 N,
    39 % of the load. Measured: the mean outputs agree exactly; within 2.6e-4 of m (g + a_deck)
    (the suspension's own response, (w / w_n)^2); bound 6e-4 (issue 9 asks 0.3 %)."""
    a, deck = _heaving_deck_run(md, unzipdir, "before")
    b, _ = _heaving_deck_run(md, unzipdir, "after")
    scale = np.abs(a[:, 1]).max()
    assert np.abs(a[:, 1] - b[:, 1]).max() <= 1e-9 * scale
    assert np.abs(a[:, 3:] - b[:, 3:]).max() <= 1e-9 * scale
    assert np.allclose(a[:, 3:].sum(axis=1), a[:, 1], rtol=1e-12, atol=0)
    assert np.abs(a[:, 2] - b[:, 2]).max() > 0.2 * MASS * G, "the instantaneous force does depend on the order"
    h = 5e-3
    for tc in [11.0, 15.0, 19.0]:          # crest, trough, crest (a_deck = -/+ A w^2 cos)
        i = int(np.argmin(np.abs(a[:, 0] - h / 2 - tc)))
        tmid = a[i, 0] - h / 2
        a_deck = deck(tmid)[2]
        assert abs(a_deck) > 0.18
        expected = MASS * (G + a_deck)
        assert a[i, 1] == pytest.approx(expected, rel=6e-4), (tmid, a_deck)


PERTURB = {"deck.x": 0.01, "deck.y": 0.01, "deck.z": 1e-4, "deck.roll": 1e-3, "deck.pitch": 1e-3,
           "deck.yaw": 1e-3, "deck.vx": 1e-3, "deck.vy": 1e-3, "deck.vz": 1e-3, "deck.wx": 1e-3,
           "deck.wy": 1e-3, "deck.wz": 1e-3, "thrust.command": 100.0, "thrust.cutoff": True,
           "wind.speed": 1.0, "wind.direction": 10.0}


def test_declared_output_dependencies_are_exact(md, unzipdir):
    """<ModelStructure><Outputs> declares, per output, the inputs it depends on at the same
    instant. Between two steps, change each input alone: exactly the declared Real outputs change
    (Booleans and the Integer may stay, but no undeclared one changes). The state makes every
    dependence visible: parked on a tilted, moving deck (all four legs in contact), thrust.mode 2
    before cut-off, wind on. "Changed" means by more than 1e-12 relative (round-off of a translated
    deck in stability.margin stays far below). (Before there were no dependencies: a master had to
    assume every output depends on every input; OMSimulator reported an algebraic loop.)"""
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    declared = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    assert set(declared) == {v.name for v in outputs}
    assert {u.variable.name for u in md.initialUnknowns} == {v.name for v in outputs}
    s = Slave(md, unzipdir, params={"modes": 0, "thrust.mode": 2, "wind.enable": True})
    s.init(deck__roll=0.02, deck__pitch=-0.03, thrust__command=3e4, wind__speed=2.0)
    for _ in range(1500):
        s.step(1e-3)
    s.set(deck__vz=0.01, deck__wx=0.002, deck__wy=-0.001, deck__vx=0.003)
    s.step(1e-3)
    # one more step with the inputs unchanged: the integrator steps at its own pace (issue 12),
    # so this communication point lies inside an internal step, where the outputs come from the
    # step's interpolant (right after an input change it lands on the point: a step's end)
    s.step(1e-3)
    assert all(s.get(f"leg[{k}].inContact") for k in LEGS)
    st = s.s.getFMUstate()

    def read():
        return {v.name: s.get(v.name) for v in outputs}

    base = read()
    seen = set()
    for inp in inputs:
        s.s.setFMUstate(st)
        assert read() == base
        cur = s.get(inp.name)
        s.set(**{inp.name.replace(".", "__"): (True if inp.type == "Boolean" else cur + PERTURB[inp.name])})
        now = read()
        changed = {n for n in base if abs(float(now[n]) - float(base[n])) > 1e-12 * max(1.0, abs(float(base[n])))}
        reals = {v.name for v in outputs if v.type == "Real"}
        assert changed <= {o for o in declared if inp.name in declared[o]}, (inp.name, changed)
        # (The cabin is clear of the deck here, so its contact force is 0 whatever the inputs:
        # its dependencies are checked on a vehicle lying on the deck, below.)
        missing = {o for o in reals if inp.name in declared[o]} - changed - {"body.contactFn"}
        assert not missing, (inp.name, missing)
        seen |= changed
    s.s.freeFMUstate(st)
    s.free()
    # the state-only outputs depend on no input
    for n in ["body.z", "body.vz", "body.az", "leg[1].stroke", "leg[1].mainJointForce", "FnTotalMean", "energy.kinetic"]:
        assert declared[n] == set() and n not in seen


@pytest.mark.physics
def test_cabin_contact_dependencies_are_exact(md, unzipdir):
    """body.contactFn is declared to depend on the deck pose and twist: on a vehicle that has
    tipped over (case 4 rigid at -8 m/s on a slightly tilted deck, so that a translation of the
    deck changes the heights under the cabin as a tilt does, and moving and rotating, so that its
    yaw matters; the cabin's nose rim on the deck
    from about 2.3 s), changing each input alone between two steps changes body.contactFn exactly
    for the declared inputs."""
    declared = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}["body.contactFn"]
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    s = Slave(md, unzipdir, params={"case": 4, "modes": 0, "init.vx": -8.0})
    s.init(deck__roll=0.02, deck__pitch=-0.03)
    for _ in range(4000):
        s.step(1e-3)
    # a moving, rotating deck (as in the test above: the yaw of a rotating deck matters), slow
    # enough that the contact damping (1e7 N s/m: 3.9 mm/s of approach is the 39 kN the cabin
    # carries) does not lift the cabin off
    s.set(deck__vz=1e-4, deck__wx=2e-6, deck__wy=-1e-6, deck__vx=3e-5)
    s.step(1e-3)
    base = s.get("body.contactFn")
    assert base > 1e4, "the cabin rests on the deck"
    st = s.s.getFMUstate()
    for inp in inputs:
        s.s.setFMUstate(st)
        cur = s.get(inp.name)
        s.set(**{inp.name.replace(".", "__"): (True if inp.type == "Boolean" else cur + PERTURB[inp.name])})
        changed = abs(s.get("body.contactFn") - base) > 1e-12 * base
        assert changed == (inp.name in declared), (inp.name, changed)
    s.s.freeFMUstate(st)
    s.free()


EXTREME = [("deck.x", 1e20), ("deck.z", 1e155), ("deck.vz", 1e200), ("deck.wz", 1e100), ("deck.yaw", 1e300),
           ("thrust.command", 1e300), ("wind.direction", 1e300)]


def _finite_outputs(md, r):
    from ctypes import c_double
    from fmuharness import OK, uints
    outs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    buf = (c_double * len(outs))()
    assert r.lib.fmi2GetReal(r.c, uints(*[v.valueReference for v in outs]), len(outs), buf) == OK
    return [v.name for v, x in zip(outs, buf) if not math.isfinite(x)]


@pytest.mark.parametrize("name,value", EXTREME)
def test_extreme_finite_inputs_are_rejected_naming_the_input(md, unzipdir, name, value):
    """Before: deck.x = 1e20 gave stability.margin = -inf with fmi2OK, deck.z = 1e155 inf/NaN
    forces, deck.vz = 1e200 NaN friction. Now the value is refused (fmi2Error, a message naming
    the input and its range) and, after fmi2Reset, the instance is usable."""
    from fmuharness import ERROR, OK, Raw, reals, uints
    vr = {v.name: v.valueReference for v in md.modelVariables}
    r = Raw(unzipdir, md.guid)
    L, c = r.lib, r.c
    r.init()
    assert L.fmi2DoStep(c, 0.0, 1e-3, 1) == OK
    assert L.fmi2SetReal(c, uints(vr[name]), 1, reals(value)) == ERROR
    assert name in r.messages[-1][1] and "range" in r.messages[-1][1], r.messages[-1]
    assert L.fmi2Reset(c) == OK
    r.init()
    assert L.fmi2DoStep(c, 0.0, 1e-3, 1) == OK
    assert _finite_outputs(md, r) == []
    r.free()


def test_after_fmi2OK_no_output_is_non_finite(md, unzipdir):
    """Inputs at the ends of their accepted ranges, in random combinations: every call returns
    fmi2OK, fmi2Discard or (a rejected input) fmi2Error, and after fmi2OK every output is finite."""
    from fmuharness import DISCARD, ERROR, OK, Raw, reals, uints
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ends = {"deck.x": 1e5, "deck.y": 1e5, "deck.z": 1e5, "deck.vx": 100.0, "deck.vz": 100.0, "deck.wx": 10.0,
            "deck.wz": 10.0, "deck.yaw": 1e4, "deck.roll": 0.99, "thrust.command": 1e8, "wind.direction": 1e6,
            "wind.speed": 100.0}
    rng = np.random.default_rng(9)
    statuses = set()
    for trial in range(12):
        r = Raw(unzipdir, md.guid)
        L, c = r.lib, r.c
        r.init()
        t = 0.0
        for k in range(6):
            names = rng.choice(sorted(ends), size=3, replace=False)
            vals = [float(ends[n] * rng.choice([-1.0, 1.0, 0.5])) if n not in ("thrust.command", "wind.speed") else float(ends[n] * rng.random()) for n in names]
            st = L.fmi2SetReal(c, uints(*[vr[n] for n in names]), len(names), reals(*vals))
            statuses.add(("set", st))
            if st != OK:
                assert st == ERROR
                break
            st = L.fmi2DoStep(c, t, 1e-3, 1)
            statuses.add(("step", st))
            assert st in (OK, DISCARD), st
            if st != OK:
                break
            t += 1e-3
            assert _finite_outputs(md, r) == [], (trial, k, list(zip(names, vals)))
        r.free()
    assert ("step", OK) in statuses


def test_the_placement_is_logged(md, unzipdir):
    """fmi2ExitInitializationMode logs where the vehicle was placed (category logEvents)."""
    from fmuharness import OK, Raw, reals, uints
    vr = {v.name: v.valueReference for v in md.modelVariables}
    r = Raw(unzipdir, md.guid, logging_on=1)
    L, c = r.lib, r.c
    assert L.fmi2SetReal(c, uints(vr["deck.z"]), 1, reals(0.2)) == OK
    r.init()
    msg = [m for _, m in r.messages if "vehicle placed" in m]
    assert msg and "leg " in msg[0] and "0.2" in msg[0] and "above the deck plane" in msg[0], r.messages[-4:]
    r.free()
