"""Run an envelope plan on a Dask distributed cluster with touchdown.fmu through fmpy.

The pattern of fmpy's own parameter_variation example: the pending landings are split into
partitions; each partition is one task that extracts the FMU (once per worker process), makes ONE
FMU instance, runs its landings one after the other (fmi2Reset between them) and frees the
instance at the end. Rows come back as the partitions finish and are appended to landings.csv,
so a killed run resumes where it stopped; at the end the table is rewritten in index order and
summary.json / summary.md are written. The FMU starts no threads of its own: the parallelism is
Dask's worker processes (one thread each by default)."""

import hashlib
import os
import shutil
import tempfile
import time
from pathlib import Path

from . import plan as planmod
from . import summary as summod
from . import table as tablemod
from .landing import Instance, classify, run_landing

_EXTRACTED = {}


def _extract(fmu_bytes):
    """The FMU (its bytes, scattered to every worker) unzipped once per worker process, cached by
    its hash: workers need no shared file system."""
    from fmpy import extract

    key = hashlib.sha256(fmu_bytes).hexdigest()
    d = _EXTRACTED.get(key)
    if d is None or not os.path.isdir(d):
        tmp = tempfile.mkdtemp(prefix="touchdown-envelope-")
        fmu = os.path.join(tmp, "touchdown.fmu")
        with open(fmu, "wb") as f:
            f.write(fmu_bytes)
        d = extract(fmu, unzipdir=os.path.join(tmp, "fmu"))
        _EXTRACTED[key] = d
    return d


def run_partition(fmu_bytes, plan_text, plan_path, items):
    """One Dask task: landings `items` = [(index, values), ...] on one FMU instance. Returns their
    row fields. The plan travels as text (`plan_path` only names it and anchors a relative
    `[model] vehicle`, which the workers must then be able to read)."""
    from fmpy import read_model_description

    p = planmod.parse(plan_text, plan_path)
    unzipdir = _extract(fmu_bytes)
    md = read_model_description(unzipdir)
    inst = Instance(unzipdir, md, name=f"envelope-{items[0][0] if items else 0}")
    rows = []
    try:
        for index, values in items:
            m = run_landing(inst, p, values)
            o, overload, slide = classify(m, p.limits)
            rows.append(tablemod.row_fields(index, values, o, m, overload, slide))
    finally:
        inst.free()
    return rows


def run(plan_path, fmu_path, out_dir, scheduler=None, workers=2, partitions=None, restart=False, quiet=False,
        limit=None):
    """Run the plan; returns a dict with the counts and timing. `scheduler`: a Dask scheduler
    address (None: a LocalCluster of `workers` single-threaded worker processes)."""
    from dask.distributed import Client, LocalCluster, as_completed

    plan_path = Path(plan_path).resolve()
    fmu_path = str(Path(fmu_path).resolve())
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    p = planmod.load(plan_path)
    rows_design = planmod.design(p)
    hdr = tablemod.header(p)
    path = out_dir / "landings.csv"
    if restart and path.exists():
        path.unlink()
    done, good = tablemod.read_rows(path, hdr) if path.exists() else ({}, 0)
    with open(path, "ab") as f:
        f.truncate(good)
        if good == 0:
            f.write(tablemod.csv_line(hdr).encode())
    pending = [(i, rows_design[i]) for i in range(len(rows_design)) if i not in done]
    if limit is not None:
        pending = pending[:limit]
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    start = time.perf_counter()
    try:
        nparts = partitions or max(1, min(len(pending), 4 * max(1, len(client.scheduler_info()["workers"]))))
        chunks = [pending[k::nparts] for k in range(nparts)] if pending else []
        fmu_data = client.scatter(Path(fmu_path).read_bytes(), broadcast=True)
        text = plan_path.read_text()
        futures = [client.submit(run_partition, fmu_data, text, str(plan_path), c, pure=False) for c in chunks if c]
        finished = len(done)
        with open(path, "a", newline="") as f:
            for fut in as_completed(futures):
                for r in fut.result():
                    f.write(tablemod.csv_line(r))
                    done[int(r[0])] = r
                f.flush()
                finished = len(done)
                if not quiet:
                    el = time.perf_counter() - start
                    print(f"\r{finished}/{len(rows_design)} landings, {el:.0f} s", end="", flush=True)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    wall = time.perf_counter() - start
    if not quiet:
        print()
    complete = len(done) == len(rows_design)
    if complete:
        tablemod.write_sorted(path, hdr, done)
        s = summod.summarise(p, [summod.Row(p, done[i]) for i in sorted(done)])
        summod.write(p, s, out_dir)
        shutil.copyfile(plan_path, out_dir / "plan.toml")
    return dict(landings=len(done), ran=len(pending), wall=wall, complete=complete)
