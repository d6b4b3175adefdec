"""touchdown.fmu in co-simulation masters that this project did not write: the Open Simulation
Platform's libcosim (PyPI libcosimpy 0.0.6) and ecos (PyPI ecospy 0.7.2, which needs Debian's
libtbb12; fmu-tests/setup.sh installs both). Their results must equal fmpy's: case 4 rigid for 3 s
at 1 ms steps, and a two-FMU scenario with a heaving-deck FMU built here with pythonfmu 0.7.0
(fmu-tests/deckheave.py) connected to the deck inputs. Two instances in one process give
bit-identical results to one.

The masters' time grids differ from fmpy's in the last bits (libcosim counts integer nanoseconds,
ecos accumulates t += h), so the internal step sequences differ and the results agree to the
integrator's tolerance: measured |body.z - fmpy| <= 5.6e-7 m and |FnTotal - fmpy| <= 32 N = 1.2e-4
of the 2.68e5 N peak (case 4); bounds 1e-6 m and 5e-4 of the peak (issue 9). In the two-FMU
scenario ecos reads outputs after setting the next inputs: its instantaneous FnTotal is off by
5.6 % of the peak, the order-independent FnTotalMean by 4.3e-8."""
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

HERE = pathlib.Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def deck_fmu(tmp_path_factory):
    """The heaving-deck FMU, built with pythonfmu from fmu-tests/deckheave.py."""
    d = tmp_path_factory.mktemp("deck")
    exe = pathlib.Path(sys.executable).with_name("pythonfmu")
    r = subprocess.run([str(exe), "build", "-f", str(HERE / "deckheave.py"), "-d", str(d)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    return str(d / "deckheave.fmu")


def _vrs(path):
    return {v.name: v.valueReference for v in read_model_description(path).modelVariables}


def _quiet_libcosim():
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)


def libcosim_run(fmu, n, h, names, instances=1, params=None, deck=None):
    """Step a libcosim execution n times; returns, per touchdown instance, an (n, len(names)) array
    of the outputs after each step (last-value observer)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    _quiet_libcosim()
    vr = _vrs(fmu)
    ex = CosimExecution.from_step_size(step_size=int(round(h * 1e9)))
    idx = []
    for k in range(instances):
        i = ex.add_local_slave(local_slave=CosimLocalSlave(fmu_path=fmu, instance_name=f"td{k}"))
        for name, value in (params or {}).items():
            ex.integer_initial_value(i, vr[name], value)
        idx.append(i)
    if deck is not None:
        dvr = _vrs(deck)
        d = ex.add_local_slave(local_slave=CosimLocalSlave(fmu_path=deck, instance_name="deck"))
        for i in idx:
            ex.connect_real_variables(d, dvr["z"], i, vr["deck.z"])
            ex.connect_real_variables(d, dvr["vz"], i, vr["deck.vz"])
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    out = [[] for _ in idx]
    for _ in range(n):
        assert ex.step()
        for j, i in enumerate(idx):
            out[j].append(obs.last_real_values(i, [vr[nm] for nm in names]))
    return [np.array(o) for o in out]


def ecos_run(fmu, n, h, names, instances=1, params=None, deck=None):
    """Step an ecos simulation n times; outputs after each step, per touchdown instance."""
    from ecospy.EcosSimulation import EcosSimulation
    from ecospy.EcosSimulationStructure import EcosSimulationStructure
    ss = EcosSimulationStructure()
    for k in range(instances):
        ss.add_model(f"td{k}", fmu)
    if deck is not None:
        ss.add_model("deck", deck)
        for k in range(instances):
            ss.make_real_connection("deck::z", f"td{k}::deck.z")
            ss.make_real_connection("deck::vz", f"td{k}::deck.vz")
    ss.add_parameter_set("p", {f"td{k}::{name}": v for k in range(instances) for name, v in (params or {}).items()})
    sim = EcosSimulation(structure=ss, step_size=h)
    sim.init(parameter_set="p")
    out = [[] for _ in range(instances)]
    for _ in range(n):
        sim.step()
        for k in range(instances):
            out[k].append([sim.get_real(f"td{k}::{nm}") for nm in names])
    sim.terminate()
    sim.free()
    return [np.array(o) for o in out]


MASTERS = {"libcosim": libcosim_run, "ecos": ecos_run}
CASE4 = {"case": 4, "modes": 0}


@pytest.fixture(scope="module")
def fmpy_case4(fmu_path):
    r = simulate_fmu(fmu_path, start_values=CASE4, stop_time=3.0, step_size=1e-3, output_interval=1e-3,
                     output=["body.z", "FnTotal"])
    assert r["time"][-1] == pytest.approx(3.0)
    return np.column_stack([r["body.z"][1:], r["FnTotal"][1:]])


@pytest.mark.parametrize("master", sorted(MASTERS))
def test_case4_equals_fmpy(fmu_path, fmpy_case4, master):
    (x,) = MASTERS[master](fmu_path, 3000, 1e-3, ["body.z", "FnTotal"], params=CASE4)
    ref = fmpy_case4
    assert x.shape == ref.shape
    peak = ref[:, 1].max()
    assert peak > 2e5
    assert np.abs(x[:, 0] - ref[:, 0]).max() <= 1e-6
    assert np.abs(x[:, 1] - ref[:, 1]).max() <= 5e-4 * peak


@pytest.mark.parametrize("master", sorted(MASTERS))
def test_two_instances_in_one_process_equal_one(fmu_path, master):
    names = ["body.z", "FnTotal", "leg[1].stroke", "energy.residual"]
    (one,) = MASTERS[master](fmu_path, 600, 1e-3, names, params=CASE4)
    a, b = MASTERS[master](fmu_path, 600, 1e-3, names, instances=2, params=CASE4)
    assert np.array_equal(a, one) and np.array_equal(b, one)


def _fmpy_deck_run(fmu_path, n, h):
    """fmpy's FMU2Slave fed with the deck model's values at each step start (fmpy's order)."""
    sys.path.insert(0, str(HERE))
    from deckheave import deckheave
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave
    dk = deckheave(instance_name="ref")
    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ud = extract(fmu_path)
    s = FMU2Slave(guid=md.guid, unzipDirectory=ud, modelIdentifier="touchdown", instanceName="ref")
    s.instantiate()
    s.setInteger([vr["modes"]], [0])
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    out = []
    for k in range(n):
        t = k * h
        dk._set(t)
        s.setReal([vr["deck.z"], vr["deck.vz"]], [dk.z, dk.vz])
        s.doStep(t, h)
        out.append(s.getReal([vr["FnTotalMean"], vr["body.z"], vr["FnTotal"]]))
    s.terminate()
    s.freeInstance()
    return np.array(out)


@pytest.mark.parametrize("master", sorted(MASTERS))
def test_heaving_deck_fmu_scenario_equals_fmpy(fmu_path, deck_fmu, master):
    """A pythonfmu deck-motion FMU drives deck.z/deck.vz (0.3 m heave, 8 s period, from 3 s) for
    19.2 s at 5 ms. The order-independent FnTotalMean equals fmpy's within 5e-4 of its peak
    (measured 4.3e-8), body.z within 1e-6 m (measured 6e-9 m)."""
    h, n = 5e-3, 3840
    ref = _fmpy_deck_run(fmu_path, n, h)
    (x,) = MASTERS[master](fmu_path, n, h, ["FnTotalMean", "body.z", "FnTotal"], params={"modes": 0}, deck=deck_fmu)
    peak = ref[:, 0].max()
    assert np.abs(x[:, 0] - ref[:, 0]).max() <= 5e-4 * peak
    assert np.abs(x[:, 1] - ref[:, 1]).max() <= 1e-6
    # the deck did heave the parked vehicle: load between m (g -/+ A w^2)
    tail = ref[int(11.0 / h):, 0]
    assert tail.max() > 93000 and tail.min() < 91000
