"""The FMU ships the repository's resources/ and fmi2Instantiate reads resources/vehicle.toml
(not the built-in fallback)."""
import pathlib
import re
import zipfile

import pytest
from fmpy import simulate_fmu

from fmuharness import WARNING, Raw, rigid

ROOT = pathlib.Path(__file__).resolve().parent.parent
G = 9.81
MASS = 9380.26      # total landing mass of resources/vehicle.toml, kg
WEIGHT = MASS * G


def test_the_fmu_ships_the_repository_resources(fmu_path):
    z = zipfile.ZipFile(fmu_path)
    repo = sorted(p.relative_to(ROOT / "resources").as_posix()
                  for p in (ROOT / "resources").rglob("*") if p.is_file())
    assert "vehicle.toml" in repo and any(p.startswith("data/") for p in repo)
    for rel in repo:
        assert z.read(f"resources/{rel}") == (ROOT / "resources" / rel).read_bytes(), rel


def test_instantiate_reads_resources_vehicle_toml(md, unzipdir):
    r = Raw(unzipdir, md.guid, name=b"res", logging_on=1)
    want = str(pathlib.Path(unzipdir) / "resources" / "vehicle.toml")
    assert any(f"vehicle description read from {want}" in m for _, m in r.messages), r.messages
    assert not any(s == WARNING for s, _ in r.messages), r.messages
    r.free()


def _hover_az(fmu):
    r = simulate_fmu(str(fmu), start_values=rigid({"thrust.mode": 2, "thrust.command": WEIGHT, "init.vz": 0.0,
                                                   "init.clearance": 1.0}),
                     stop_time=0.5, output_interval=0.05, output=["body.az"])
    return r["body.az"][-1]


def test_a_modified_vehicle_file_changes_the_model(fmu_path, tmp_path):
    """Repackage the FMU with 1000 kg more cabin mass: hovering on the reference weight, the
    vehicle now sinks at -1000 g / (MASS + 1000)."""
    src = zipfile.ZipFile(fmu_path)
    text = src.read("resources/vehicle.toml").decode()
    pat = re.compile(r"^(mass\s*=\s*)8325\.38\b", re.M)  # the [cabin] mass
    assert pat.search(text), "cabin mass line not found"
    heavy = pat.sub(r"\g<1>9325.38", text, count=1)
    out = tmp_path / "heavy.fmu"
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = heavy.encode() if info.filename == "resources/vehicle.toml" else src.read(info)
            dst.writestr(info.filename, data)
    az_ref = _hover_az(fmu_path)
    az_heavy = _hover_az(out)
    # the reference vehicle hovers: thrust = m g exactly; measured |az| <= 5.5e-9 m/s^2
    # (test_simulate.py's hover test), bound 2e-8 (was 0.05)
    assert abs(az_ref) < 2e-8
    # measured 7.4e-9 relative (the same hanging-leg settling as the reference's 5.5e-9 m/s^2);
    # bound 1e-7 (was 2 %)
    assert az_heavy == pytest.approx(-1000.0 * G / (MASS + 1000.0), rel=1e-7)
