"""summary.json and summary.md of a table, as `touchdown envelope` computes them
(crates/cli/src/commands/envelope/report.rs): the probability of a stable landing with its Wilson
95 % interval, counts per outcome, worst cases, statistics of the key metrics, the parameter
ranking."""

import json
import math

from .landing import OUTCOMES
from .table import METRIC_COLUMNS

Z95 = 1.959963984540054
KEY_METRICS = [
    ("max_leg_load", "peak 5 ms leg load, N"),
    ("max_stroke", "peak stroke, m"),
    ("min_margin", "minimum stability margin, m"),
    ("max_tilt", "maximum tilt, deg"),
    ("settle_time", "settle time, s"),
    ("drift", "CoM drift, m"),
    ("max_main_joint", "peak main-joint force, N"),
]


def wilson(k, n, z=Z95):
    if n == 0:
        return (0.0, 1.0)
    nf = float(n)
    p = k / nf
    z2 = z * z
    denom = 1.0 + z2 / nf
    centre = (p + z2 / (2.0 * nf)) / denom
    half = z * math.sqrt(p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)) / denom
    return (max(centre - half, 0.0), min(centre + half, 1.0))


def _key(x):
    # total_cmp order for the values we meet (no NaN among sorted values)
    return x


def ranks(x):
    idx = sorted(range(len(x)), key=lambda i: (x[i], i))
    r = [0.0] * len(x)
    i = 0
    while i < len(idx):
        j = i
        while j + 1 < len(idx) and x[idx[j + 1]] == x[idx[i]]:
            j += 1
        avg = (i + j) / 2.0 + 1.0
        for k in idx[i:j + 1]:
            r[k] = avg
        i = j + 1
    return r


def pearson(a, b):
    n = len(a)
    if n < 2:
        return math.nan
    ma = sum_seq(a) / n
    mb = sum_seq(b) / n
    sab = saa = sbb = 0.0
    for i in range(n):
        da, db = a[i] - ma, b[i] - mb
        sab += da * db
        saa += da * da
        sbb += db * db
    if saa == 0.0 or sbb == 0.0:
        return math.nan
    return sab / math.sqrt(saa * sbb)


def sum_seq(v):
    """Left-to-right sum (Iterator::sum), not Python's compensated sum."""
    s = 0.0
    for x in v:
        s += x
    return s


def spearman(a, b):
    return pearson(ranks(a), ranks(b))


class Row:
    def __init__(self, plan, f):
        nv = len(plan.vars)
        self.index = int(f[0])
        self.values = [float(x) if x else math.nan for x in f[1:1 + nv]]
        self.outcome = f[1 + nv]
        self.reason = f[2 + nv]
        self.metrics = {}
        for name, x in zip(METRIC_COLUMNS, f[1 + nv:]):
            try:
                self.metrics[name] = float(x) if x else math.nan
            except ValueError:
                self.metrics[name] = math.nan

    def get(self, m):
        return self.metrics.get(m, math.nan)


def _worst(rows, metric, highest, n=5):
    v = [r for r in rows if math.isfinite(r.get(metric))]
    v.sort(key=lambda r: ((-r.get(metric)) if highest else r.get(metric), r.index))
    return [dict(index=r.index, value=r.get(metric), outcome=r.outcome, values=r.values) for r in v[:n]]


def summarise(plan, rows):
    n = len(rows)
    counts = [[o, sum(1 for r in rows if r.outcome == o)] for o in OUTCOMES]
    stable = counts[0][1]
    stats = []
    for m, _ in KEY_METRICS:
        v = sorted(x for x in (r.get(m) for r in rows) if math.isfinite(x))
        k = len(v)
        if k == 0:
            med = math.nan
        elif k % 2 == 1:
            med = v[k // 2]
        else:
            med = 0.5 * (v[k // 2 - 1] + v[k // 2])
        stats.append(dict(name=m, n=k, min=v[0] if v else math.nan, median=med, max=v[-1] if v else math.nan))
    fail = [0.0 if r.outcome == "stable" else 1.0 for r in rows]
    ranking = []
    for k, name in enumerate(plan.vars):
        x = [r.values[k] for r in rows]
        distinct = sorted(set(x))
        groups = []
        if len(distinct) <= 10:
            for d in distinct:
                members = [i for i in range(n) if x[i] == d]
                rate = sum_seq(fail[i] for i in members) / len(members)
                groups.append([d, d, rate, len(members)])
        else:
            idx = sorted(range(n), key=lambda i: (x[i], i))
            for g in range(5):
                members = idx[g * n // 5:(g + 1) * n // 5]
                if not members:
                    continue
                rate = sum_seq(fail[i] for i in members) / len(members)
                groups.append([x[members[0]], x[members[-1]], rate, len(members)])
        rates = [g[2] for g in groups]
        spread = (max(rates) - min(rates)) if rates else 0.0
        wm = [i for i in range(n) if math.isfinite(rows[i].get("min_margin"))]
        ranking.append(dict(name=name, groups=groups, spread=spread, rho_failure=spearman(x, fail),
                            rho_margin=spearman([x[i] for i in wm], [rows[i].get("min_margin") for i in wm])))
    ranking.sort(key=lambda e: (-e["spread"], -(abs(e["rho_margin"]) if math.isfinite(e["rho_margin"]) else 0.0)))
    return dict(title=plan.title, landings=n, counts=counts, stable=stable,
                p_stable=stable / n if n else math.nan, wilson95=list(wilson(stable, n)), variables=list(plan.vars),
                worst_margin=_worst(rows, "min_margin", False), worst_leg_load=_worst(rows, "max_leg_load", True),
                worst_stroke=_worst(rows, "max_stroke", True), stats=stats, ranking=ranking)


def _nulls(o):
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _nulls(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_nulls(v) for v in o]
    return o


def write(plan, s, out_dir):
    with open(out_dir / "summary.json", "w") as f:
        json.dump(_nulls(s), f, indent=2)
        f.write("\n")
    lines = [f"# Landing-stability envelope (Dask): {s['title']}", ""]
    lo, hi = s["wilson95"]
    lines.append(f"**P(stable) = {s['p_stable']:.4f} ({s['stable']} of {s['landings']}), Wilson 95 % interval "
                 f"[{lo:.4f}, {hi:.4f}]**")
    lines += ["", "| outcome | landings |", "|---|---|"] + [f"| {o} | {k} |" for o, k in s["counts"]]
    lines += ["", "| rank | parameter | spread | rho (failure) | rho (min margin) |", "|---|---|---|---|---|"]
    for i, e in enumerate(s["ranking"]):
        lines.append(f"| {i + 1} | {e['name']} | {e['spread']:.3f} | {e['rho_failure']:.5f} | {e['rho_margin']:.5f} |")
    (out_dir / "summary.md").write_text("\n".join(lines) + "\n")
