"""The envelope plan (docs/envelope.md) and its design, drawn exactly as `touchdown envelope` draws
it (crates/cli/src/commands/envelope/plan.rs): SplitMix64, the top 53 bits plus half a unit for a
uniform, Acklam's inverse normal CDF, the Numerical Recipes erfc for the normal CDF, the same
order of draws. Every arithmetic step is the Rust code's, in the same order, so the values are
the same to the bit."""

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

# Run-section defaults (RunSection::default in plan.rs).
RUN_DEFAULTS = {
    "t_end": 10.0,
    "dt": 1e-3,
    "dt_quiet": 2e-2,
    "impact_window": 0.05,
    "active_stroke_rate": 0.5,
    "active_hold": 0.05,
    "early_stop": True,
    "settle_speed": 0.01,
    "settle_rate_deg": 0.1,
    "settle_hold": 0.5,
    "tip_margin": -0.2,
    "tip_tilt_deg": 20.0,
    "leg_load_window": 5e-3,
}

INPUTS = (
    "thrust.command", "deck.x", "deck.y", "deck.z", "deck.roll", "deck.pitch", "deck.yaw",
    "deck.vx", "deck.vy", "deck.vz", "deck.wx", "deck.wy", "deck.wz", "wind.speed", "wind.direction",
)
CUTOFF_TIME = "thrust.cutoffTime"

MASK = (1 << 64) - 1


class PlanError(ValueError):
    """A plan that cannot run; the message names the key."""


class Rng:
    """SplitMix64 (Steele, Lea and Flood 2014), as plan.rs's Rng."""

    def __init__(self, seed):
        self.s = seed & MASK

    def next_u64(self):
        self.s = (self.s + 0x9E3779B97F4A7C15) & MASK
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def uniform(self):
        return (float(self.next_u64() >> 11) + 0.5) * (1.0 / 9007199254740992.0)

    def below(self, n):
        zone = MASK - MASK % n
        while True:
            x = self.next_u64()
            if x < zone:
                return x % n


def norm_cdf(x):
    z = abs(x) / math.sqrt(2.0)
    t = 1.0 / (1.0 + 0.5 * z)
    poly = -z * z - 1.26551223 + t * (1.00002368 + t * (0.37409196 + t * (0.09678418 + t * (-0.18628806 + t * (
        0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))))
    erfc = t * math.exp(poly)
    return 1.0 - 0.5 * erfc if x >= 0.0 else 0.5 * erfc


_A = (-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02, 1.383577518672690e+02,
      -3.066479806614716e+01, 2.506628277459239e+00)
_B = (-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02, 6.680131188771972e+01,
      -1.328068155288572e+01)
_C = (-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00, -2.549732539343734e+00,
      4.374664141464968e+00, 2.938163982698783e+00)
_D = (7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00, 3.754408661907416e+00)


def norm_inv(p):
    A, B, C, D = _A, _B, _C, _D
    plow = 0.02425
    if p < plow:
        q = math.sqrt(-2.0 * math.log(p))
        return (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5]) / (
            (((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    if p <= 1.0 - plow:
        q = p - 0.5
        r = q * q
        return (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q / (
            ((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    q = math.sqrt(-2.0 * math.log(1.0 - p))
    return -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5]) / (
        (((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)


@dataclass
class Dist:
    kind: str
    a: float = 0.0  # min or mean
    b: float = 0.0  # max or sd
    lo: float = 0.0
    hi: float = 0.0

    def at(self, u):
        if self.kind == "uniform":
            return self.a + (self.b - self.a) * u
        if self.kind == "normal":
            return self.a + self.b * norm_inv(u)
        mean, sd = self.a, self.b
        ca, cb = norm_cdf((self.lo - mean) / sd), norm_cdf((self.hi - mean) / sd)
        return min(max(mean + sd * norm_inv(ca + (cb - ca) * u), self.lo), self.hi)


def grid_values(v):
    name = v["name"]
    if "values" in v:
        vals = [float(x) for x in v["values"]]
    elif all(k in v for k in ("min", "max", "count")):
        a, b, n = float(v["min"]), float(v["max"]), int(v["count"])
        if n < 2 or a == b:
            raise PlanError(f"[[vary]] `{name}`: needs count >= 2 and min != max")
        vals = [b if i + 1 == n else a + (b - a) * float(i) / float(n - 1) for i in range(n)]
    else:
        raise PlanError(f"[[vary]] `{name}`: give either `values = [...]` or `min`, `max` and `count`")
    if not vals or any(not math.isfinite(x) for x in vals):
        raise PlanError(f"[[vary]] `{name}`: values must be finite and not empty")
    return vals


def dist_of(v):
    name = v["name"]
    d = v.get("dist", "uniform")
    if d == "uniform":
        return Dist("uniform", float(v["min"]), float(v["max"]))
    if d == "normal":
        return Dist("normal", float(v["mean"]), float(v["sd"]))
    if d == "truncnormal":
        return Dist("truncnormal", float(v["mean"]), float(v["sd"]), float(v["min"]), float(v["max"]))
    raise PlanError(f"[[vary]] `{name}`: dist = `{d}`: expected uniform, normal or truncnormal")


@dataclass
class Plan:
    path: Path
    raw: dict
    kind: str
    case: int
    modes: int
    vehicle: str
    fixed: list  # (name, value)
    vars: list  # names, in column order
    run: dict
    limits: dict
    boundary: dict = field(default=None)

    @property
    def title(self):
        return self.raw.get("title", "")


def load(path):
    """Read and check a plan file (the checks the Dask path needs; `touchdown envelope` checks
    more, and is the reference)."""
    path = Path(path)
    return parse(path.read_text(), path)


def parse(text, path):
    """Check a plan given as text; `path` names it in messages and anchors its relative paths."""
    path = Path(path)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise PlanError(f"plan `{path}`: {e}") from e
    known = {"title", "model", "fixed", "design", "vary", "run", "limits", "boundary", "plots"}
    for k in raw:
        if k not in known:
            raise PlanError(f"plan `{path}`: unknown key `{k}`")
    design = raw.get("design") or {}
    kind = design.get("kind")
    if kind not in ("grid", "monte_carlo", "latin_hypercube", "boundary"):
        raise PlanError(f"[design] kind = `{kind}`: expected grid, monte_carlo, latin_hypercube or boundary")
    if kind == "boundary":
        raise PlanError("[design] kind = boundary: the Dask path runs grid and random designs (use `touchdown envelope` for a boundary search)")
    model = raw.get("model") or {}
    run = dict(RUN_DEFAULTS)
    for k, v in (raw.get("run") or {}).items():
        if k not in run:
            raise PlanError(f"[run] unknown key `{k}`")
        run[k] = v if k == "early_stop" else float(v)
    fixed = []
    for k, v in (raw.get("fixed") or {}).items():
        fixed.append((k, float(v) if not isinstance(v, bool) else (1.0 if v else 0.0)))
    vary = raw.get("vary") or []
    names = [v["name"] for v in vary]
    for n in [n for n, _ in fixed] + names:
        if n.startswith("vehicle."):
            raise PlanError(f"`{n}`: vehicle-file keys are not supported on the Dask path yet (the FMU takes a vehicle file: write one and set [model] vehicle)")
    return Plan(path=path, raw=raw, kind=kind, case=int(model.get("case", 0)), modes=int(model.get("modes", 0)),
                vehicle=str(model.get("vehicle", "")), fixed=fixed, vars=names, run=run,
                limits=raw.get("limits") or {}, boundary=raw.get("boundary"))


def design(plan):
    """One list of values (in plan.vars order) per landing, as plan.rs's design()."""
    vary = plan.raw.get("vary") or []
    if plan.kind == "grid":
        axes = [grid_values(v) for v in vary]
        total = 1
        for ax in axes:
            total *= len(ax)
        rows = []
        for i in range(total):
            rem = i
            row = [0.0] * len(axes)
            for k in range(len(axes) - 1, -1, -1):
                row[k] = axes[k][rem % len(axes[k])]
                rem //= len(axes[k])
            rows.append(row)
        return rows
    dists = [dist_of(v) for v in vary]
    n = int(plan.raw["design"]["samples"])
    rng = Rng(int(plan.raw["design"]["seed"]))
    if plan.kind == "monte_carlo":
        return [[d.at(rng.uniform()) for d in dists] for _ in range(n)]
    rows = [[0.0] * len(dists) for _ in range(n)]
    for k, d in enumerate(dists):
        perm = list(range(n))
        for i in range(n - 1, 0, -1):
            j = rng.below(i + 1)
            perm[i], perm[j] = perm[j], perm[i]
        for i in range(n):
            u = (float(perm[i]) + rng.uniform()) / float(n)
            rows[i][k] = d.at(u)
    return rows
