"""A small fixed-step co-simulation master in fmpy for the deck-landing system
(SystemStructure.ssd / OspSystemStructure.xml beside this file, docs/deck-landing.md):
deckmotion.fmu's twelve deck outputs drive touchdown.fmu's deck inputs of the same names.

At each communication point t: read the deck's outputs at t, set them as touchdown's inputs, then
step both FMUs from t to t + h (touchdown moves the deck on with the given twist within the step).
At initialisation the deck's outputs at t = 0 are set before touchdown leaves initialisation mode,
so the vehicle is placed on the deck pose in force (init.clearance).

    python master_fmpy.py DECKMOTION.fmu TOUCHDOWN.fmu [--t-end 30] [--h 0.001] [--out result.csv]
        [--deck NAME=VALUE ...] [--lander NAME=VALUE ...]

Writes time, body.z, FnTotal, FnTotalMean and the deck's outputs as CSV.
"""
import argparse
import csv
import shutil
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

DECK = ["deck.x", "deck.y", "deck.z", "deck.roll", "deck.pitch", "deck.yaw",
        "deck.vx", "deck.vy", "deck.vz", "deck.wx", "deck.wy", "deck.wz"]
RECORD = ["body.z", "FnTotal", "FnTotalMean"]
# the system's parameters (the same values as SystemStructure.ssd and OspSystemStructure.xml)
# (the deck starts at rest, in its start ramp: masters differ in whether they pass outputs to
# inputs before leaving initialisation, and touchdown places the vehicle on the deck pose then)
DECK_PARAMS = {"sea.Hs": 1.88, "sea.Tp": 8.8, "sea.heading": 90.0, "seed": 1, "time.offset": 0.0, "ramp": 20.0}
LANDER_PARAMS = {"case": 1, "modes": 0}


class Fmu:
    def __init__(self, path, name):
        self.md = read_model_description(path)
        self.dir = extract(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate()

    def vr(self, name):
        if name not in self.vars:
            sys.exit(f"{self.md.modelName}: no variable `{name}`")
        return self.vars[name].valueReference

    def set(self, name, value):
        v = self.vars.get(name)
        if v is None:
            sys.exit(f"{self.md.modelName}: no variable `{name}`")
        if v.type == "Real":
            self.slave.setReal([v.valueReference], [float(value)])
        elif v.type == "Integer":
            self.slave.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            self.slave.setBoolean([v.valueReference], [str(value).lower() in ("1", "true")])
        else:
            self.slave.setString([v.valueReference], [str(value)])

    def get(self, names):
        return self.slave.getReal([self.vr(n) for n in names])

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def parse_sets(items):
    out = {}
    for s in items:
        if "=" not in s:
            sys.exit(f"`{s}`: expected NAME=VALUE")
        k, v = s.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def run(deck_fmu, lander_fmu, t_end=3.0, h=1e-3, deck_params=None, lander_params=None):
    """Run the system; returns the rows (time, body.z, FnTotal, FnTotalMean, deck outputs...)."""
    deck, lander = Fmu(deck_fmu, "deck"), Fmu(lander_fmu, "lander")
    try:
        for f in (deck, lander):
            f.slave.setupExperiment(startTime=0.0, stopTime=t_end)
            f.slave.enterInitializationMode()
        for k, v in {**DECK_PARAMS, **(deck_params or {})}.items():
            deck.set(k, v)
        deck.slave.exitInitializationMode()
        for k, v in {**LANDER_PARAMS, **(lander_params or {})}.items():
            lander.set(k, v)
        d = deck.get(DECK)
        lander.slave.setReal([lander.vr(n) for n in DECK], d)
        lander.slave.exitInitializationMode()
        n = int(round(t_end / h))
        rows = [[0.0] + lander.get(RECORD) + d]
        for k in range(n):
            t = k * h
            d = deck.get(DECK)
            lander.slave.setReal([lander.vr(n_) for n_ in DECK], d)
            deck.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            lander.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            rows.append([(k + 1) * h] + lander.get(RECORD) + deck.get(DECK))
        return rows
    finally:
        deck.close()
        lander.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("deck_fmu")
    ap.add_argument("lander_fmu")
    ap.add_argument("--t-end", type=float, default=30.0)
    ap.add_argument("--h", type=float, default=1e-3)
    ap.add_argument("--out", default="deck_landing_fmpy.csv")
    ap.add_argument("--deck", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--lander", action="append", default=[], metavar="NAME=VALUE")
    a = ap.parse_args()
    if not (a.t_end > 0 and a.h > 0):
        sys.exit("--t-end and --h must be > 0")
    rows = run(a.deck_fmu, a.lander_fmu, a.t_end, a.h, parse_sets(a.deck), parse_sets(a.lander))
    with open(a.out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time"] + RECORD + DECK)
        w.writerows(rows)
    print(f"wrote {a.out}: {len(rows)} rows, peak FnTotal {max(r[2] for r in rows):.1f} N")


if __name__ == "__main__":
    main()
