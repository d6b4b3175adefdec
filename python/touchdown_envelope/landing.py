"""One landing on an FMU instance (fmpy), with the schedule, early stop, metrics and
classification of `touchdown envelope` (crates/cli/src/commands/envelope/landing.rs and
crates/cli/src/summary.rs), step for step, so that a row is the CLI's row to the bit.

The instance is reused: `reset -> setupExperiment -> enterInitializationMode -> set values ->
exitInitializationMode -> doStep...` per landing (fmpy's parameter_variation pattern). Quiet
intervals in which a leg touches down are undone with fmi2GetFMUstate/fmi2SetFMUstate and sampled
finely, as the CLI does with the Simulation's saved state."""

import bisect
import math

from .plan import CUTOFF_TIME, INPUTS

DEG = 180.0 / math.pi  # f64::to_degrees multiplies by the correctly rounded 180/pi


def fmax(a, b):
    """f64::max: NaN loses."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a >= b else b


def _interp(t, y, x):
    n = len(t)
    if x <= t[0]:
        return y[0]
    if x >= t[n - 1]:
        return y[n - 1]
    j = bisect.bisect_right(t, x)
    t0, t1 = t[j - 1], t[j]
    s = (x - t0) / (t1 - t0)
    return y[j - 1] + s * (y[j] - y[j - 1])


def leg_load_peak(t, imp, w):
    """summary::leg_load_peak: peak of the centred window average of the contact force."""
    h = 0.5 * w
    n = len(t)
    lo, hi = t[0] + h, t[n - 1] - h
    if lo > hi:
        return None

    def avg(c):
        return (_interp(t, imp, c + h) - _interp(t, imp, c - h)) / w

    best = avg(lo)

    def consider(c, best):
        if lo <= c <= hi:
            a = avg(c)
            if a > best:
                return a
        return best

    best = consider(hi, best)
    for ti in t:
        best = consider(ti - h, best)
        best = consider(ti + h, best)
    return best


def settle_time(t, speed, rate, smax, rmax):
    """summary::settle_time."""
    n = len(t)

    def ok(i):
        return speed[i] < smax and rate[i] < rmax

    k = None
    for i in range(n - 1, -1, -1):
        if not ok(i):
            k = i
            break
    if k is None:
        return t[0]
    if k == n - 1:
        return None

    def cross(v, thr):
        a, b = v[k], v[k + 1]
        if a < thr:
            return t[k]
        if math.isfinite(a) and a > b:
            return t[k] + (a - thr) / (a - b) * (t[k + 1] - t[k])
        return t[k + 1]

    tc = fmax(cross(speed, smax), cross(rate, rmax))
    return min(max(tc, t[k]), t[k + 1])


class Instance:
    """An FMU instance with the value references the envelope reads."""

    def __init__(self, unzipdir, model_description, name="envelope"):
        from fmpy.fmi2 import FMU2Slave

        md = model_description
        self.vars = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.used = False
        vr = lambda n: self.vars[n].valueReference  # noqa: E731
        self.real_names = ["body.x", "body.y", "body.vx", "body.vy", "body.vz", "body.wx", "body.wy", "body.wz",
                           "body.tilt", "stability.margin"]
        for k in range(1, 5):
            self.real_names += [f"leg[{k}].impulse", f"leg[{k}].stroke", f"leg[{k}].strokeRate",
                                f"leg[{k}].mainJointForce", f"leg[{k}].auxJointForce"]
        self.real_vr = [vr(n) for n in self.real_names]
        self.bool_names = ["tippedOver"] + [f"leg[{k}].inContact" for k in range(1, 5)] + [f"leg[{k}].bottomed" for k in range(1, 5)]
        self.bool_vr = [vr(n) for n in self.bool_names]
        self.steps_vr = [vr("solver.steps")]

    def free(self):
        """Terminate and free the instance. The shared library stays loaded for the life of the
        process (fmpy's freeInstance would also unload it: unloading a Rust library from a
        process whose threads live on is where thread-local destructors bite,
        rust-lang/rust#91979)."""
        try:
            self.fmu.terminate()
        finally:
            self.fmu.fmi2FreeInstance(self.fmu.component)

    def set(self, name, value):
        v = self.vars.get(name)
        if v is None:
            raise KeyError(f"the FMU has no variable `{name}`")
        if v.type == "Real":
            self.fmu.setReal([v.valueReference], [float(value)])
        elif v.type == "Integer":
            if float(value) != int(value):
                raise ValueError(f"`{name}` is an Integer parameter, {value} is not a whole number")
            self.fmu.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean([v.valueReference], [bool(value)])
        else:
            raise ValueError(f"`{name}` is a {v.type} variable")

    def read(self):
        r = self.fmu.getReal(self.real_vr)
        b = self.fmu.getBoolean(self.bool_vr)
        o = dict(zip(self.real_names, r))
        o.update({n: bool(x) for n, x in zip(self.bool_names, b)})
        return o


class Watch:
    """landing.rs Watch."""

    def __init__(self, o, t):
        ninf = -math.inf
        self.stroke = [ninf] * 4
        self.main = [ninf] * 4
        self.aux = [ninf] * 4
        self.max_tilt = ninf
        self.neg_margin = ninf
        self.tipped = False
        self.bottomed = False
        self.last_active = ninf
        self.last_touchdown = t
        self.in_contact = [False] * 4
        self.impulse = [0.0] * 4
        self.settled_since = None
        self.start_xy = (o["body.x"], o["body.y"])
        self.last_xy = self.start_xy
        self.time, self.speed, self.rate = [], [], []
        self.imp = [[], [], [], []]

    def observe(self, o, t, r):
        self.time.append(t)
        vx, vy, vz = o["body.vx"], o["body.vy"], o["body.vz"]
        wx, wy, wz = o["body.wx"], o["body.wy"], o["body.wz"]
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        rate = math.sqrt(wx * wx + wy * wy + wz * wz) * DEG
        self.speed.append(speed)
        self.rate.append(rate)
        active = touched = False
        for k in range(4):
            p = f"leg[{k + 1}]."
            j, inc = o[p + "impulse"], o[p + "inContact"]
            touched |= (not self.in_contact[k]) and (inc or j > self.impulse[k])
            self.in_contact[k] = inc
            self.impulse[k] = j
            self.imp[k].append(j)
            self.stroke[k] = fmax(self.stroke[k], o[p + "stroke"])
            self.main[k] = fmax(self.main[k], o[p + "mainJointForce"])
            self.aux[k] = fmax(self.aux[k], o[p + "auxJointForce"])
            self.bottomed |= o[p + "bottomed"]
            active |= abs(o[p + "strokeRate"]) > r["active_stroke_rate"]
        if active:
            self.last_active = t
        if touched:
            self.last_touchdown = t
        self.max_tilt = fmax(self.max_tilt, o["body.tilt"])
        if -o["stability.margin"] > self.neg_margin:
            self.neg_margin = -o["stability.margin"]
        self.tipped |= o["tippedOver"]
        if speed < r["settle_speed"] and rate < r["settle_rate_deg"]:
            if self.settled_since is None:
                self.settled_since = t
        else:
            self.settled_since = None
        self.last_xy = (o["body.x"], o["body.y"])

    def touched_in(self, o):
        return any((not self.in_contact[k]) and (o[f"leg[{k + 1}].inContact"] or o[f"leg[{k + 1}].impulse"] > self.impulse[k])
                   for k in range(4))


def _failed(msg):
    nan = math.nan
    return dict(stop="failed", failure=msg, t_stop=0.0, steps=0, min_margin=nan, max_tilt=nan, settle_time=None,
                drift=nan, leg_load=[None] * 4, stroke=[nan] * 4, main=[nan] * 4, aux=[nan] * 4, tipped=False,
                bottomed=False)


def run_landing(inst, plan, values):
    """Simulate one landing; returns the metrics dict (never raises for a failing landing)."""
    r = plan.run
    fmu = inst.fmu
    try:
        if inst.used:
            fmu.reset()
        inst.used = True
        fmu.setupExperiment(startTime=0.0, stopTime=r["t_end"])
        fmu.enterInitializationMode()
        inst.set("case", plan.case)
        inst.set("modes", plan.modes)
        if plan.vehicle:
            v = inst.vars["vehicle"]
            fmu.setString([v.valueReference], [str((plan.path.parent / plan.vehicle).resolve())])
        cutoff = None
        command_given = False
        params_set = set()
        for name, val in list(plan.fixed) + list(zip(plan.vars, values)):
            if name == CUTOFF_TIME:
                cutoff = val
            elif name in INPUTS:
                inst.set(name, val)
                command_given |= name == "thrust.command"
            else:
                inst.set(name, val)
                params_set.add(name)
        if cutoff is not None:
            if "thrust.mode" not in params_set:
                inst.set("thrust.mode", 2)
            if not command_given:
                t0 = fmu.getReal([inst.vars["thrust.T0"].valueReference])[0]
                inst.set("thrust.command", t0)
            if cutoff <= 0.0:
                inst.set("thrust.cutoff", True)
                cutoff = None
        fmu.exitInitializationMode()
    except Exception as e:  # the CLI reports this as a failed landing too
        return _failed(f"could not build the simulation: {e}")
    t = 0.0
    o = inst.read()
    w = Watch(o, t)
    w.observe(o, t, r)
    dt, t_end = r["dt"], r["t_end"]
    every = max(int(round(r["dt_quiet"] / dt)), 1)
    n = 0
    failure = None
    fine_until = -math.inf
    saved = None
    stop = None
    while True:
        if t >= t_end:
            stop = "t_end"
            break
        fine = t - w.last_active <= r["active_hold"] or t - w.last_touchdown <= r["impact_window"] or t < fine_until
        n_next = n + (1 if fine else every - n % every)
        t_next = float(n_next) * dt
        on_grid = True
        if t_next >= t_end - 1e-9 * dt:
            t_next = t_end
        if cutoff is not None and cutoff < t_next:
            t_next = cutoff
            on_grid = False
        h = t_next - t
        if not fine:
            if saved is not None:
                fmu.freeFMUstate(saved)
            saved = fmu.getFMUstate()
        try:
            fmu.doStep(t, h, noSetFMUStatePriorToCurrentPoint=False)
        except Exception as e:
            failure = f"integration failed after t = {t} s: {e}"
            stop = "failed"
            break
        o = inst.read()
        if not fine and w.touched_in(o):
            fmu.setFMUstate(saved)
            fine_until = t_next
            continue
        if on_grid:
            n = n_next
        t = t + h
        if cutoff is not None and t >= cutoff:
            inst.set("thrust.cutoff", True)
            cutoff = None
            o = inst.read()
        w.observe(o, t, r)
        if r["early_stop"]:
            if w.settled_since is not None and t - w.settled_since >= r["settle_hold"]:
                stop = "settled"
                break
            if o["stability.margin"] < r["tip_margin"] and o["body.tilt"] > r["tip_tilt_deg"]:
                stop = "tipped"
                break
    if saved is not None:
        fmu.freeFMUstate(saved)
    steps = fmu.getInteger(inst.steps_vr)[0]
    leg_load = [None] * 4
    settle = None
    if len(w.time) >= 2:
        leg_load = [leg_load_peak(w.time, w.imp[k], r["leg_load_window"]) for k in range(4)]
        settle = settle_time(w.time, w.speed, w.rate, r["settle_speed"], r["settle_rate_deg"])
    dx, dy = w.last_xy[0] - w.start_xy[0], w.last_xy[1] - w.start_xy[1]
    return dict(stop=stop, failure=failure, t_stop=w.time[-1], steps=steps, min_margin=-w.neg_margin,
                max_tilt=w.max_tilt, settle_time=settle, drift=math.sqrt(dx * dx + dy * dy), leg_load=leg_load,
                stroke=w.stroke, main=w.main, aux=w.aux, tipped=w.tipped, bottomed=w.bottomed)


OUTCOMES = ("stable", "tipped_over", "bottomed", "leg_overload", "excessive_slide", "solver_failure")


def max_leg_load(m):
    acc = math.nan
    for x in m["leg_load"]:
        if x is not None:
            acc = fmax(acc, x)
    return acc


def classify(m, limits):
    """Outcome::classify."""
    ll = limits.get("leg_load")
    sl = limits.get("slide")
    overload = ll is not None and max_leg_load(m) > ll
    slide = sl is not None and m["drift"] > sl
    if m["failure"] is not None:
        o = "solver_failure"
    elif m["tipped"] or m["min_margin"] < 0.0:
        o = "tipped_over"
    elif m["bottomed"]:
        o = "bottomed"
    elif overload:
        o = "leg_overload"
    elif slide:
        o = "excessive_slide"
    else:
        o = "stable"
    return o, overload, slide
