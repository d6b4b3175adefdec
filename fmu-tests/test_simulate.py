"""fmpy.simulate_fmu runs: every case, inputs, variable step sizes; physics checks (marker
`physics`) that the real multibody model must satisfy."""
import math

import numpy as np
import pytest
from fmpy import simulate_fmu

from fmuharness import ERROR, RIGID, Raw, rigid, set_start_values

MASS = 9380.26      # total landing mass, kg (vehicle.md section 2)
G = 9.81
WEIGHT = MASS * G   # 92020 N
P0, P = 0.5, (-0.25, -0.15, -0.10)
ALPHA, BETA = (28.7, 24.5, 17.0), (-8.61, -22.05, -27.2)


def f_aftereffect(t):
    return P0 + sum(p * math.tanh(a * t + b) for p, a, b in zip(P, ALPHA, BETA))


OUTS = ["body.z", "body.vz", "body.az", "FnTotal", "thrust.T", "tippedOver", "solver.steps",
        "leg[1].penetration", "leg[1].stroke"]


@pytest.mark.parametrize("case", [1, 2, 3, 4, 5, 6])
def test_every_case_runs(fmu_path, case):
    """Each paper case with its own model (case 1 rigid, 2-6 flexible with 5 or 3 modes), 10 s."""
    r = simulate_fmu(fmu_path, start_values={"case": case}, stop_time=10.0, output_interval=0.05, output=OUTS)
    assert r["time"][0] == 0.0
    assert r["time"][-1] == pytest.approx(10.0, abs=1e-9)
    assert np.all(np.isfinite(r["body.z"])) and np.all(np.isfinite(r["body.vz"]))
    # landed and at rest by 10 s: the deck carries the weight (measured 1.6e-5 .. 3.4e-5 above it,
    # the vehicle still sinking at 0.5-0.8 mm/s as the footpads creep outwards): bounds 1.5e-4
    # and 2.5 mm/s, about 3-4x the figures
    assert r["FnTotal"][-1] == pytest.approx(WEIGHT, rel=1.5e-4)
    assert abs(r["body.vz"][-1]) < 2.5e-3


@pytest.mark.physics
@pytest.mark.parametrize("case", [1, 2, 3, 4, 5, 6])
def test_every_case_lands_stably(fmu_path, case):
    r = simulate_fmu(fmu_path, start_values=rigid(case=case), stop_time=10.0, output_interval=0.01, output=OUTS)
    assert not r["tippedOver"].any()
    # rigid: measured FnTotal 1.8e-5 .. 3.4e-5 above the weight, |vz| 0.48-0.84 mm/s at 10 s
    # (creep); bounds 1.5e-4 and 2.5 mm/s (were 5 % and 1 cm/s)
    assert abs(r["body.vz"][-1]) < 2.5e-3
    assert r["FnTotal"][-1] == pytest.approx(WEIGHT, rel=1.5e-4)
    assert r["solver.steps"][-1] > 0


def test_parameters_reach_the_model(fmu_path):
    # init.vz is the initial CoM velocity; 10 ms of flight at most changes it by g * 0.01
    r = simulate_fmu(fmu_path, start_values=rigid({"init.vz": -2.45, "init.clearance": 0.5}), stop_time=0.01,
                     output_interval=0.01, output=["body.vz"])
    assert r["body.vz"][0] == pytest.approx(-2.45, abs=1e-9)
    assert r["body.vz"][-1] == pytest.approx(-2.45 - G * 0.01, abs=2e-3)


def test_variable_and_noisy_step_sizes_land_on_the_grid(md, unzipdir):
    from fmpy.fmi2 import FMU2Slave
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="touchdown", instanceName="noisy")
    s.instantiate()
    set_start_values(s, md, RIGID)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    rng = np.random.default_rng(1)
    t = 0.0
    for _ in range(50):
        h = float(rng.choice([1e-4, 1e-3, 3.7e-3])) * (1 + 1e-15 * rng.standard_normal())
        s.doStep(t, h)
        t += h
    vr = {v.name: v.valueReference for v in md.modelVariables}
    # the FMU's time is exactly the importer's
    assert s.getRealStatus(2) == t
    z_noisy = s.getReal([vr["body.z"]])[0]
    s.freeInstance()
    r = simulate_fmu(unzipdir, start_values=rigid(), stop_time=t, output_interval=t / 10, output=["body.z"])
    assert z_noisy == pytest.approx(r["body.z"][-1], abs=1e-4)


@pytest.mark.physics
def test_hover_with_thrust_command_equal_to_weight(fmu_path):
    r = simulate_fmu(fmu_path, start_values=rigid({"thrust.mode": 2, "thrust.command": WEIGHT, "init.vz": 0.0,
                                                   "init.clearance": 1.0}),
                     stop_time=2.0, output_interval=0.01, output=["body.az", "thrust.T", "FnTotal"])
    late = r["time"] > 0.1
    # thrust = m g exactly (WEIGHT is the model's mass times g): measured max |az| 1.79e-7 m/s^2
    # after 0.1 s (the hanging legs' settling), 0 once they have settled. Since issue 12 the 10 ms
    # samples lie inside the integrator's steps and body.az there is the second derivative of the
    # step's quintic interpolant (5.5e-9 at the step ends; the tolerance's acceleration scale,
    # tol / h^2, is ~1e-2 m/s^2); bound 6e-7 (was 2e-8 landing on the samples, 0.05 before that)
    assert np.max(np.abs(r["body.az"][late])) < 6e-7
    assert np.all(r["FnTotal"] == 0)
    assert r["thrust.T"][-1] == pytest.approx(WEIGHT, rel=1e-9)


@pytest.mark.physics
def test_cutoff_at_first_contact_follows_the_aftereffect(md, unzipdir):
    from fmpy.fmi2 import FMU2Slave
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="touchdown", instanceName="cutoff")
    s.instantiate()
    set_start_values(s, md, RIGID)
    s.setInteger([vr["thrust.mode"]], [2])
    s.setReal([vr["init.clearance"]], [0.05])
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    T_c = WEIGHT
    s.setReal([vr["thrust.command"]], [T_c])
    contacts = [vr[f"leg[{k}].inContact"] for k in range(1, 5)]
    h, t, t_c = 1e-3, 0.0, None
    worst = 0.0
    while t < 3.0 - 1e-12:
        if t_c is None and any(s.getBoolean(contacts)):
            s.setBoolean([vr["thrust.cutoff"]], [True])
            t_c = t
        s.doStep(t, h)
        t += h
        if t_c is not None:
            T = s.getReal([vr["thrust.T"]])[0]
            want = T_c * f_aftereffect(t - t_c)
            err = abs(T - want) / max(abs(want), 1e-3 * T_c)
            worst = max(worst, err)
    s.freeInstance()
    assert t_c is not None and 0.02 < t_c < 0.04, t_c   # 0.05 m at 1.8 m/s
    assert worst < 1e-6


@pytest.mark.physics
def test_heaving_deck(md, unzipdir):
    """Deck heaving z = A sin(w t) (A = 0.3 m, 8 s period), set every 5 ms as a master does: the
    body rides with the deck, and the deck carries m (g + a_deck), a_deck = -A w^2 sin(w t), at
    crests (10 s, 18 s) and the trough (14 s) after the landing has settled. The deck's
    acceleration is 1.9 % of g: a model ignoring the deck inputs fails the 1e-3 bound. Measured
    (crates/sim/tests/deck_heave.rs, the same run through the Simulation API): -1.9e-4,
    +2.1e-4, -2.1e-4 of m (g + a_deck), averaged over +-0.25 s; bound 1e-3 (5x)."""
    from fmpy.fmi2 import FMU2Slave
    vr = {v.name: v.valueReference for v in md.modelVariables}
    A, w = 0.3, 2 * math.pi / 8.0
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="touchdown", instanceName="deck")
    s.instantiate()
    set_start_values(s, md, RIGID)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    pens = [vr[f"leg[{k}].penetration"] for k in range(1, 5)]
    h, worst = 5e-3, 0.0
    n = int(round(22.0 / h))
    hist = []
    for i in range(n):
        t = i * h
        s.setReal([vr["deck.z"], vr["deck.vz"]], [A * math.sin(w * t), A * w * math.cos(w * t)])
        s.doStep(t, h)
        worst = max(worst, max(s.getReal(pens)))
        fn, z = s.getReal([vr["FnTotalMean"], vr["body.z"]])
        te = (i + 1) * h
        deck_z = A * math.sin(w * t) + A * w * math.cos(w * t) * h
        hist.append((te, fn, z - deck_z))
    contact = s.getBoolean([vr[f"leg[{k}].inContact"] for k in range(1, 5)])
    s.freeInstance()
    assert worst < 0.05
    assert all(contact)
    hist = np.array(hist)
    forces, accs, heights = [], [], []
    for tc in (10.0, 14.0, 18.0):
        sel = (hist[:, 0] > tc - 0.25 + 1e-9) & (hist[:, 0] <= tc + 0.25 + 1e-9)
        f = hist[sel, 1].mean()      # each FnTotalMean is the exact mean over its step
        a = A * w * (math.cos(w * (tc + 0.25)) - math.cos(w * (tc - 0.25))) / 0.5   # mean a_deck
        assert f == pytest.approx(MASS * (G + a), rel=1e-3), (tc, f, MASS * (G + a))
        forces.append(f)
        accs.append(a)
        heights.append(hist[sel, 2].mean())
    # crest-trough difference m (a_trough - a_crest) = 3.45 kN: measured +1.1 %, bound 5 %
    assert forces[1] - forces[0] == pytest.approx(MASS * (accs[1] - accs[0]), rel=0.05)
    # the body rides 0.6 m with the deck; its height above it changes by the legs' extra
    # compression at the trough only (measured 8.1 mm): bound 2 cm
    assert max(heights) - min(heights) < 0.02


@pytest.mark.physics
def test_wind_direction_and_speed_inputs(fmu_path):
    # wind towards +y at 10 m/s pushes the parked vehicle to +y (footpads creep, vehicle.md 5)
    # In steady creep the footpads slide at the body's speed v under friction F_w: Adams'
    # regularised law mu(v) = mu_s w (3 - w^2) / 2, w = v / v_s, with mu(v) m g = F_w
    # = rho Cw S V^2 / 2 gives v = 3.176 mm/s in closed form (crates/sim/tests/ledger_oracle.rs:
    # measured 3.169 mm/s over 20-30 s, -2.4e-3). Bound 1e-2.
    r = simulate_fmu(fmu_path, start_values=rigid({"case": 1, "wind.enable": True, "wind.direction": 90.0,
                                                   "wind.speed": 10.0}),
                     stop_time=30.0, output_interval=0.1, output=["body.x", "body.y", "tippedOver"])
    assert not r["tippedOver"].any()
    fw = 0.5 * 1.29 * 0.9 * 45.3 * 10.0 ** 2
    mu = fw / WEIGHT
    lo, hi = 0.0, 1.0
    for _ in range(100):
        m = 0.5 * (lo + hi)
        lo, hi = (m, hi) if 0.3 * m * (3 - m * m) < mu else (lo, m)
    v_pred = 0.5 * (lo + hi) * 0.1
    late = r["time"] >= 20.0 - 1e-9
    t, y = r["time"][late], r["body.y"][late]
    v = (y[-1] - y[0]) / (t[-1] - t[0])
    assert v == pytest.approx(v_pred, rel=1e-2)
    assert abs(r["body.x"][-1] - r["body.x"][0]) < 1e-3 * abs(r["body.y"][-1] - r["body.y"][0])


def test_fmpy_input_signals_with_events(fmu_path):
    """fmpy applies inputs at step starts and inserts extra steps at input events (float-noisy
    communication points): the run must complete on the importer's grid."""
    sig = np.array([(0.0, 0.0, False, 0.0), (0.0123, 0.0, True, 0.01), (0.5, 0.1, True, 0.02)],
                   dtype=[("time", np.float64), ("deck.z", np.float64), ("thrust.cutoff", np.bool_),
                          ("thrust.command", np.float64)])
    r = simulate_fmu(fmu_path, start_values=rigid({"thrust.mode": 2}), stop_time=0.3, step_size=1e-3 / 3,
                     output_interval=1e-3 / 3, input=sig, output=["body.z", "thrust.T"])
    assert r["time"][-1] == pytest.approx(0.3, abs=1e-9)
    assert np.all(np.diff(r["time"]) >= 0)
    assert np.all(np.isfinite(r["body.z"]))


def test_default_modes_run_the_flexible_model(md, unzipdir):
    """The default `modes = 3` (interface.md) initialises the flexible struts: a landing step
    deforms the main struts (`leg[k].peakDeflection` > 0), which the rigid model never does."""
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    r = Raw(unzipdir, md.guid, name=b"flexible")
    L, c = r.lib, r.c
    r.init(rigid=False)
    for k in range(5):
        assert L.fmi2DoStep(c, k * 0.01, 0.01, 1) == 0, r.messages[-3:]
    steps, d1, fn = r.get_real(vrs["solver.steps"], vrs["leg[1].peakDeflection"], vrs["FnTotal"])
    assert steps > 0 and fn > 0
    assert 1e-5 < d1 < 0.05, d1
    r.free()
    r = Raw(unzipdir, md.guid, name=b"rigid")
    r.init()
    for k in range(5):
        assert r.lib.fmi2DoStep(r.c, k * 0.01, 0.01, 1) == 0
    assert r.get_real(vrs["leg[1].peakDeflection"])[0] == 0.0
    r.free()


@pytest.mark.physics
@pytest.mark.parametrize("case", [2, 4])
def test_cases_run_with_their_own_flexible_model(fmu_path, case):
    """Cases 2 (5 modes) and 4 (3 modes) with their own model over the impact (0.3 s): finite,
    landing, the energy ledger closed (residual < 0.1 % of the initial kinetic energy)."""
    outs = OUTS + ["energy.residual", "energy.kinetic", "leg[1].peakDeflection"]
    r = simulate_fmu(fmu_path, start_values={"case": case}, stop_time=0.3, output_interval=0.01, output=outs)
    assert np.all(np.isfinite(r["body.z"])) and r["FnTotal"][-1] > 0
    # peak main-strut deflection: 3.1-4.2 mm in cases 2-6 over 10 s (crates/sim/tests/flex_ledger.rs);
    # regression band 0.5x..2x (the old > 1e-5 spanned 3.7 decades)
    assert 1.5e-3 < r["leg[1].peakDeflection"][-1] < 8e-3
    ke0 = r["energy.kinetic"][0]
    assert np.max(np.abs(r["energy.residual"])) < 1e-3 * ke0


TIP_OUTS = ["body.z", "body.tilt", "body.contactFn", "FnTotal", "tippedOver", "tippedOverTime",
            "energy.kinetic", "energy.residual", "body.theta[2]"]


@pytest.mark.physics
@pytest.mark.parametrize("vx,modes", [(-8.0, 0), (-12.0, 0), (-8.0, 3)])
def test_tip_over_runs_to_rest_at_1_ms(fmu_path, vx, modes):
    """Issue 17: case 4 with a large lateral touchdown velocity tips over; fmpy at 1 ms steps
    through the tip-over to 10 s (fmpy raises on any status but fmi2OK) and the vehicle lies on
    its side, the cabin's nose rim on the deck. Measured (Simulation API, the same model): tilt
    97.27 deg, tipped over at 1.99 s (-8 m/s) / 1.70 s (-12 m/s), ledger within 2e-4 of KE0."""
    r = simulate_fmu(fmu_path, start_values={"case": 4, "modes": modes, "init.vx": vx}, stop_time=10.0,
                     step_size=1e-3, output_interval=1e-3, output=TIP_OUTS)
    assert r["time"][-1] == pytest.approx(10.0, abs=1e-9)
    assert len(r["time"]) == 10001
    assert r["tippedOver"][-1]
    tip = r["tippedOverTime"][-1]
    assert 1.0 < tip < 3.0
    # latched from the tip-over on, with its time; -1 before
    assert np.all(r["tippedOver"][r["time"] > tip + 1e-3])
    assert np.all(r["tippedOverTime"][~r["tippedOver"]] == -1.0)
    assert 88.0 < r["body.tilt"][-1] < 100.0
    assert r["body.contactFn"][-1] > 1e4
    # lying still, the deck carries the weight (footpads and cabin)
    assert (r["FnTotal"][-1] + r["body.contactFn"][-1]) == pytest.approx(WEIGHT, rel=0.03)
    ke0 = r["energy.kinetic"][0]
    assert np.max(np.abs(r["energy.residual"])) < 1e-3 * ke0
