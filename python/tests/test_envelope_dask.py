"""The Dask path of the envelope (python/touchdown_envelope) against `touchdown envelope`: the same
plan gives the same table, row for row and field for field, and the same summary; the design is
drawn to the same bits; a resumed Dask run gives the same table. Needs target/release/touchdown
and target/fmu/touchdown.fmu (scripts/test.sh builds both before running these tests)."""

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from touchdown_envelope import plan as planmod  # noqa: E402
from touchdown_envelope import runner  # noqa: E402
from touchdown_envelope.table import num, ryu  # noqa: E402

EXE = ROOT / "target" / "release" / "touchdown"
FMU = ROOT / "target" / "fmu" / "touchdown.fmu"

# Parameters only: case 4 rigid, a Latin hypercube with a normal, a truncated normal and a
# uniform variable, 3 s with the early stop.
PLAN = """
[model]
case = 4
modes = 0
[design]
kind = "latin_hypercube"
samples = 6
seed = 7
[[vary]]
name = "init.vx"
dist = "normal"
mean = -1.5
sd = 0.5
[[vary]]
name = "init.vz"
dist = "truncnormal"
mean = -2.0
sd = 0.5
min = -3.0
max = -1.0
[[vary]]
name = "contact.muDynamic"
min = 0.3
max = 0.5
[run]
t_end = 3.0
[limits]
leg_load = 2.5e5
"""

# Inputs at t = 0 (wind speed) and the thrust cut-off time.
PLAN_INPUTS = PLAN.replace("[run]", """[[vary]]
name = "wind.speed"
min = 0.0
max = 15.0
[[vary]]
name = "thrust.cutoffTime"
min = 0.0
max = 0.3
[run]""")


def cli(plan_path, out):
    r = subprocess.run([str(EXE), "envelope", str(plan_path), "--out-dir", str(out), "--jobs", "2", "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out


def table(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def cluster():
    """One LocalCluster of 2 single-threaded worker processes for the module's tests."""
    from dask.distributed import LocalCluster

    c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    yield c.scheduler_address
    c.close()


@pytest.fixture(scope="module")
def built():
    if not EXE.exists() or not FMU.exists():
        pytest.fail(f"build first: {EXE} and {FMU} (scripts/test.sh does)")


def test_formatting_is_the_cli_s():
    # ryu's spellings (crates/cli writer::push_f64 and the ryu crate's rules)
    for v, s in [(0.001, "0.001"), (1e-5, "0.00001"), (1e-6, "1e-6"), (1.2345e-7, "1.2345e-7"), (1e16, "1e16"),
                 (123456.789, "123456.789"), (-2.5, "-2.5"), (0.1 + 0.2, "0.30000000000000004"), (5e-324, "5e-324"),
                 (1.7976931348623157e308, "1.7976931348623157e308")]:
        assert ryu(v) == s, v
    assert num(4.0) == "4" and num(-0.0) == "-0.0" and num(math.nan) == "" and num(2.0 ** 53) == "9007199254740992.0"


def test_generator_reference_values():
    # SplitMix64's first output for seed 0 (the reference implementation's) and the Rust unit
    # test's seed-1234567 sequence (crates/cli/src/commands/envelope/plan.rs)
    assert planmod.Rng(0).next_u64() == 0xE220A8397B1DCDAF
    r = planmod.Rng(1234567)
    assert [r.next_u64() for _ in range(3)] == [6457827717110365317, 3203168211198807973, 9817491932198370423]
    assert abs(planmod.norm_inv(0.975) - 1.959963984540054) < 1e-8


def test_dask_rows_equal_the_cli(built, cluster, tmp_path):
    plan = tmp_path / "plan.toml"
    plan.write_text(PLAN)
    a = cli(plan, tmp_path / "cli")
    r = runner.run(plan, FMU, tmp_path / "dask", scheduler=cluster, partitions=3, quiet=True)
    assert r["complete"] and r["ran"] == 6
    ta, tb = table(a / "landings.csv"), table(tmp_path / "dask" / "landings.csv")
    assert len(ta) == 6
    for x, y in zip(ta, tb):
        assert x == y, {k: (x[k], y[k]) for k in x if x[k] != y[k]}
    # the same text, byte for byte
    assert (a / "landings.csv").read_bytes() == (tmp_path / "dask" / "landings.csv").read_bytes()
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((tmp_path / "dask" / "summary.json").read_text())
    assert sa == sb
    # the plan's leg-load limit made at least one overload and left stable landings
    outcomes = {x["outcome"] for x in ta}
    assert "stable" in outcomes and "leg_overload" in outcomes, outcomes


def test_dask_resume_gives_the_same_table(built, cluster, tmp_path):
    plan = tmp_path / "plan.toml"
    plan.write_text(PLAN)
    full = runner.run(plan, FMU, tmp_path / "full", scheduler=cluster, quiet=True)
    part = runner.run(plan, FMU, tmp_path / "part", scheduler=cluster, quiet=True, limit=2)
    assert not part["complete"] and part["landings"] == 2
    with open(tmp_path / "part" / "landings.csv", "a") as f:
        f.write("5,-1.2")  # a write cut short
    rest = runner.run(plan, FMU, tmp_path / "part", scheduler=cluster, quiet=True)
    assert full["complete"] and rest["complete"] and rest["ran"] == 4
    assert (tmp_path / "part" / "landings.csv").read_bytes() == (tmp_path / "full" / "landings.csv").read_bytes()


def test_dask_rows_equal_the_cli_with_inputs(built, cluster, tmp_path):
    plan = tmp_path / "plan.toml"
    plan.write_text(PLAN_INPUTS)
    a = cli(plan, tmp_path / "cli")
    runner.run(plan, FMU, tmp_path / "dask", scheduler=cluster, quiet=True)
    assert (a / "landings.csv").read_bytes() == (tmp_path / "dask" / "landings.csv").read_bytes()


def test_unsupported_plans_are_refused(tmp_path):
    p = tmp_path / "b.toml"
    p.write_text(PLAN.replace('name = "contact.muDynamic"', 'name = "vehicle.legs.aux.mass"'))
    with pytest.raises(planmod.PlanError, match="vehicle.legs.aux.mass"):
        planmod.load(p)
    p.write_text(PLAN.replace('kind = "latin_hypercube"', 'kind = "boundary"'))
    with pytest.raises(planmod.PlanError, match="boundary"):
        planmod.load(p)
