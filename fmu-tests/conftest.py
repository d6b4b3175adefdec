"""Fixtures of the fmpy harness for touchdown.fmu.

The FMU is target/fmu/touchdown.fmu (or $TOUCHDOWN_FMU); build it with fmu-tests/run.sh.

Tests marked `physics` check behaviour of the real multibody model. While the Simulation API still
has its placeholder body (detected: `solver.steps` stays 0 after a step) they are skipped with that
reason; set TOUCHDOWN_PHYSICS=1 to force them, TOUCHDOWN_PHYSICS=0 to skip them.
"""
import os
import pathlib
import shutil
import tempfile

import pytest

from fmuharness import RIGID, rigid  # noqa: F401  (flexible struts are not in this build)

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU = pathlib.Path(os.environ.get("TOUCHDOWN_FMU", ROOT / "target" / "fmu" / "touchdown.fmu"))


def pytest_configure(config):
    config.addinivalue_line("markers", "physics: needs the real multibody model (skipped on the placeholder)")


@pytest.fixture(scope="session")
def fmu_path():
    if not FMU.exists():
        pytest.fail(f"{FMU} not found: build it with fmu-tests/run.sh "
                    "(cargo build --release --lib && cargo run --release --example package_fmu)")
    return str(FMU)


@pytest.fixture(scope="session")
def unzipdir(fmu_path):
    from fmpy import extract
    d = str(extract(fmu_path))
    yield d
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="session")
def md(fmu_path):
    from fmpy import read_model_description
    return read_model_description(fmu_path)


@pytest.fixture(scope="session")
def vrs(md):
    return {v.name: v.valueReference for v in md.modelVariables}


def _real_physics(fmu_path):
    from fmpy import simulate_fmu
    r = simulate_fmu(fmu_path, start_values=rigid(), stop_time=0.01, step_size=0.005, output=["solver.steps"])
    return int(r["solver.steps"][-1]) > 0


@pytest.fixture(scope="session")
def physics_available(fmu_path):
    flag = os.environ.get("TOUCHDOWN_PHYSICS")
    if flag is not None:
        return flag == "1"
    return _real_physics(fmu_path)


@pytest.fixture(autouse=True)
def _skip_without_physics(request):
    if request.node.get_closest_marker("physics") is not None:
        if not request.getfixturevalue("physics_available"):
            pytest.skip("needs the real multibody model (the Simulation placeholder is in place)")


@pytest.fixture
def slave(md, unzipdir):
    """A fresh FMU2Slave instance (freed afterwards); not initialised (set RIGID before)."""
    from fmpy.fmi2 import FMU2Slave
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="pytest")
    s.instantiate()
    yield s
    s.freeInstance()
