"""python -m touchdown_envelope PLAN.toml --fmu FMU --out-dir DIR [--scheduler ADDR | --workers N]"""

import argparse
import sys

from .plan import PlanError
from .runner import run


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m touchdown_envelope",
                                 description="Run a touchdown envelope plan on a Dask cluster with touchdown.fmu (fmpy).")
    ap.add_argument("plan", help="plan file (TOML, docs/envelope.md)")
    ap.add_argument("--fmu", required=True, help="touchdown.fmu (e.g. target/fmu/touchdown.fmu)")
    ap.add_argument("--out-dir", required=True, help="output folder (an existing table of the plan is resumed)")
    ap.add_argument("--scheduler", default=None, help="address of a Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    ap.add_argument("--partitions", type=int, default=None, help="tasks to split the landings into (default: 4 per worker)")
    ap.add_argument("--restart", action="store_true", help="discard an existing table")
    ap.add_argument("--limit", type=int, default=None, help="run at most N new landings")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    try:
        r = run(a.plan, a.fmu, a.out_dir, scheduler=a.scheduler, workers=a.workers, partitions=a.partitions,
                restart=a.restart, quiet=a.quiet, limit=a.limit)
    except (PlanError, ValueError, FileNotFoundError) as e:
        print(f"touchdown_envelope: error: {e}", file=sys.stderr)
        return 2
    print(f"touchdown_envelope: {r['landings']} landing(s) in the table ({r['ran']} simulated now in {r['wall']:.1f} s)",
          file=sys.stderr)
    return 0 if r["complete"] else 1


if __name__ == "__main__":
    sys.exit(main())
