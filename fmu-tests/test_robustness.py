"""Illegal calls, NULL arguments, NaN inputs and garbage states: an error status, a message, and
no crash. Each scenario runs in its own process (scenarios.py) so a crash fails only its test."""
import pathlib
import subprocess
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import scenarios  # noqa: E402


@pytest.mark.parametrize("name", sorted(scenarios.SCENARIOS))
def test_scenario_in_subprocess(name, unzipdir, md):
    p = subprocess.run([sys.executable, str(HERE / "scenarios.py"), name, unzipdir, md.guid],
                       capture_output=True, text=True, timeout=600, cwd=HERE)
    assert p.returncode == 0, f"exit {p.returncode}\nstdout:\n{p.stdout[-3000:]}\nstderr:\n{p.stderr[-3000:]}"
    assert f"PASS {name}" in p.stdout
