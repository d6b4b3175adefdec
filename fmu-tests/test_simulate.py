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


@pytest.mark.physics
@pytest.mark.parametrize("case", [1, 2, 3, 4, 5, 6])
def test_every_case_lands_stably(fmu_path, case):
    r = simulate_fmu(fmu_path, start_values=rigid(case=case), stop_time=10.0, output_interval=0.01, output=OUTS)
    assert not r["tippedOver"].any()
    assert abs(r["body.vz"][-1]) < 0.01
    assert r["FnTotal"][-1] == pytest.approx(WEIGHT, rel=0.05)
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
    assert np.max(np.abs(r["body.az"][late])) < 0.05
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
    """Deck heaving 0.3 m (amplitude) at 8 s period: the footpads stay on it and the final contact
    force balances weight plus mass times deck acceleration."""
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
    h, t, worst = 5e-3, 0.0, 0.0
    n = int(round(10.0 / h))
    for i in range(n):
        t = i * h
        s.setReal([vr["deck.z"], vr["deck.vz"]], [A * math.sin(w * t), A * w * math.cos(w * t)])
        s.doStep(t, h)
        worst = max(worst, max(s.getReal(pens)))
    t_end = n * h
    fn = s.getReal([vr["FnTotal"]])[0]
    contact = s.getBoolean([vr[f"leg[{k}].inContact"] for k in range(1, 5)])
    s.freeInstance()
    assert worst < 0.05
    assert all(contact)
    a_deck = -A * w * w * math.sin(w * t_end)
    assert fn == pytest.approx(MASS * (G + a_deck), rel=0.10)


@pytest.mark.physics
def test_wind_direction_and_speed_inputs(fmu_path):
    # wind towards +y at 10 m/s pushes the parked vehicle to +y (footpads creep, vehicle.md 5)
    r = simulate_fmu(fmu_path, start_values=rigid({"case": 1, "wind.enable": True, "wind.direction": 90.0,
                                                   "wind.speed": 10.0}),
                     stop_time=5.0, output_interval=0.01, output=["body.y", "tippedOver"])
    assert r["body.y"][-1] > 0.0
    assert not r["tippedOver"].any()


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
    assert r["leg[1].peakDeflection"][-1] > 1e-5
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
