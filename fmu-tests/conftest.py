"""Fixtures of the fmpy harness for touchdown.fmu.

The FMU is target/fmu/touchdown.fmu (or $TOUCHDOWN_FMU); build it with fmu-tests/run.sh.

Tests marked `physics` check behaviour of the multibody model (select or deselect them with
`-m physics` / `-m "not physics"`); they always run by default.
"""
import os
import pathlib
import shutil
import tempfile

import pytest

from fmuharness import RIGID, rigid  # noqa: F401  (FMI-behaviour tests run the rigid model: fast)

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU = pathlib.Path(os.environ.get("TOUCHDOWN_FMU", ROOT / "target" / "fmu" / "touchdown.fmu"))


def pytest_configure(config):
    config.addinivalue_line("markers", "physics: checks the behaviour of the multibody model")


@pytest.fixture(scope="session")
def fmu_path():
    if not FMU.exists():
        pytest.fail(f"{FMU} not found: build it with fmu-tests/run.sh "
                    "(cargo build --release --workspace && target/release/touchdown package)")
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


@pytest.fixture
def slave(md, unzipdir):
    """A fresh FMU2Slave instance (freed afterwards); not initialised (set RIGID before)."""
    from fmpy.fmi2 import FMU2Slave
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="pytest")
    s.instantiate()
    yield s
    s.freeInstance()
