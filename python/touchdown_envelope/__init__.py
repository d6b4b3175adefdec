"""touchdown_envelope: the landing-stability envelope of `touchdown envelope`, run on a Dask
distributed cluster with touchdown.fmu through fmpy (docs/envelope.md, *On a cluster*).

    python -m touchdown_envelope PLAN.toml --fmu target/fmu/touchdown.fmu --out-dir DIR
        [--scheduler tcp://host:8786 | --workers 2] [--partitions N] [--restart]

The plan format, the design, the sampling schedule, the early stop, the metrics, the
classification and the table are those of the command line; the same plan gives the same rows.
"""

from .plan import PlanError, design, load
from .runner import run, run_partition

__all__ = ["PlanError", "design", "load", "run", "run_partition"]
