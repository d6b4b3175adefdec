"""systems/deck-landing (SystemStructure.ssd, OspSystemStructure.xml, master_fmpy.py) run by
libcosim (the OSP file), ecos (the SSD packed as an .ssp) and the fmpy master script, with
touchdown.fmu and deckmotion.fmu (crates/deckmotion-fmu, target/fmu/deckmotion.fmu from
fmu-tests/run.sh; the SS4 beam sea of the system files). Checks that the three system descriptions
are loadable, connect all twelve deck inputs, apply the parameters, and agree: body.z within
1e-6 m and FnTotalMean within 0.05 % of its peak (the issue's bounds); the instantaneous FnTotal
too for libcosim. ecos reads outputs after setting the next inputs (test_masters.py), so its
instantaneous FnTotal is compared to 10 %. And the parked vehicle (after the landing, the deck in
full motion from 20 s): FnTotalMean follows m (g + a_deck) within 0.5 % (the issue's bound),
a_deck from the deck's vz outputs. The measured figures are in docs/deck-landing.md.

The deck starts at rest (deckmotion's start ramp): the masters differ in passing outputs to inputs
before leaving initialisation (fmpy's script does; in libcosim touchdown did not see them), and touchdown places the
vehicle on the deck pose in force then."""
import csv
import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

HERE = pathlib.Path(__file__).resolve().parent
SYSTEM = HERE.parent / "systems" / "deck-landing"
DECK_FMU = pathlib.Path(os.environ.get("DECKMOTION_FMU", HERE.parent / "target" / "fmu" / "deckmotion.fmu"))
N, H = 30000, 1e-3
MASS = 9380.26  # the reference vehicle (vehicle.md section 2; Vehicle::total_mass)


@pytest.fixture(scope="module")
def system_dir(tmp_path_factory, fmu_path):
    """A folder with both FMUs beside the OSP file, and the .ssp package."""
    d = tmp_path_factory.mktemp("decksystem")
    if not DECK_FMU.exists():
        pytest.fail(f"{DECK_FMU} not found: build it with fmu-tests/run.sh")
    shutil.copy(DECK_FMU, d / "deckmotion.fmu")
    shutil.copy(fmu_path, d / "touchdown.fmu")
    shutil.copy(SYSTEM / "OspSystemStructure.xml", d)
    with zipfile.ZipFile(d / "deck-landing.ssp", "w") as z:
        z.write(SYSTEM / "SystemStructure.ssd", "SystemStructure.ssd")
        z.write(d / "deckmotion.fmu", "resources/deckmotion.fmu")
        z.write(d / "touchdown.fmu", "resources/touchdown.fmu")
    return d


@pytest.fixture(scope="module")
def fmpy_result(system_dir):
    out = system_dir / "fmpy.csv"
    r = subprocess.run([sys.executable, str(SYSTEM / "master_fmpy.py"), str(system_dir / "deckmotion.fmu"),
                        str(system_dir / "touchdown.fmu"), "--t-end", str(N * H), "--h", str(H), "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = list(csv.reader(open(out)))
    assert rows[0][:4] == ["time", "body.z", "FnTotal", "FnTotalMean"]
    x = np.array([[float(v) for v in row[:4]] for row in rows[2:]])  # after each step
    assert x.shape == (N, 4)
    # the deck moved and the vehicle landed on it
    deck_vz = np.array([float(row[12]) for row in rows[1:]])
    assert rows[0][12] == "deck.vz"
    assert np.ptp(deck_vz) > 0.5 and x[:, 2].max() > 2e5
    return x[:, 1:], deck_vz


def libcosim(system_dir):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from fmpy import read_model_description
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_osp_config_file(osp_path=str(system_dir))
    idx = {i.name.decode(): i.index for i in ex.slave_infos()}
    vr = {v.name: v.valueReference for v in read_model_description(str(system_dir / "touchdown.fmu")).modelVariables}
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    out = []
    for _ in range(N):
        assert ex.step()
        out.append(obs.last_real_values(slave_index=idx["lander"], variable_references=[vr[n] for n in ("body.z", "FnTotal", "FnTotalMean")]))
    return np.array(out)


def ecos(system_dir):
    from ecospy.EcosSimulation import EcosSimulation
    sim = EcosSimulation(ssp_path=str(system_dir / "deck-landing.ssp"), step_size=H)
    sim.init(parameter_set="initialValues")
    out = []
    for _ in range(N):
        sim.step()
        out.append([sim.get_real(f"lander::{n}") for n in ("body.z", "FnTotal", "FnTotalMean")])
    sim.terminate()
    sim.free()
    return np.array(out)


@pytest.mark.parametrize("master", ["libcosim", "ecos"])
def test_the_system_files_agree_with_the_fmpy_master(system_dir, fmpy_result, master):
    x = {"libcosim": libcosim, "ecos": ecos}[master](system_dir)
    ref = fmpy_result[0]
    assert x.shape == ref.shape
    peak = ref[:, 1].max()
    print(f"{master}: |body.z - fmpy| {np.abs(x[:, 0] - ref[:, 0]).max():.3g} m, |FnTotalMean - fmpy| "
          f"{np.abs(x[:, 2] - ref[:, 2]).max() / ref[:, 2].max():.3g} of its peak, |FnTotal - fmpy| {np.abs(x[:, 1] - ref[:, 1]).max() / peak:.3g} of its peak")
    # the bounds (body.z 1e-6 m, FnTotal 0.05 % of its peak; ecos's FnTotal 10 %, see above)
    assert np.abs(x[:, 0] - ref[:, 0]).max() <= 1e-6
    assert np.abs(x[:, 2] - ref[:, 2]).max() <= 5e-4 * ref[:, 2].max()
    assert np.abs(x[:, 1] - ref[:, 1]).max() <= (5e-4 if master == "libcosim" else 1e-1) * peak
    # and a few times the figures measured with deckmotion.fmu (docs/deck-landing.md; the runs are
    # deterministic, the differences come from the masters' initialisation while the deck is in its
    # start ramp): body.z 9.5e-10 m (libcosim), 5.8e-9 m (ecos); FnTotalMean 5.2e-8, 4.5e-7 of its
    # peak; FnTotal 7.0e-7 (libcosim) of its peak
    zb, mb = {"libcosim": (3e-9, 2e-7), "ecos": (2e-8, 2e-6)}[master]
    assert np.abs(x[:, 0] - ref[:, 0]).max() <= zb
    assert np.abs(x[:, 2] - ref[:, 2]).max() <= mb * ref[:, 2].max()
    if master == "libcosim":
        assert np.abs(x[:, 1] - ref[:, 1]).max() <= 3e-6 * peak


def test_the_parked_vehicle_carries_m_g_plus_a_deck(fmpy_result):
    x, vz = fmpy_result
    a = (vz[2:] - vz[:-2]) / (2 * H)  # deck acceleration at t_k (vz at t_0 .. t_N)
    # FnTotalMean of step k (t_k .. t_k+1) against m (g + a) at its middle
    a_mid = 0.5 * (a[:-1] + a[1:])  # at t_k + h/2 for k = 1 .. N-2
    fmean = x[1:N - 1, 2]
    t = np.arange(1, N - 1) * H
    sel = t >= 22.0
    want = MASS * (9.81 + a_mid[sel])
    err = np.abs(fmean[sel] - want).max() / (MASS * 9.81)
    assert np.abs(a_mid[sel]).max() > 0.02 * 9.81, "the deck must heave"
    print(f"parked: |FnTotalMean - m (g + a_deck)| <= {err:.3g} of m g, |a_deck| up to {np.abs(a_mid[sel]).max():.3f} m/s^2")
    assert err <= 5e-3, err  # the bound
    assert err <= 1e-3, err  # about 3 times the 3.1e-4 measured with deckmotion.fmu (docs/deck-landing.md)
