"""Compare the C harness's outputs (bit patterns, fmu-tests/cross/harness.c `run` or `replay`) of one
platform with the reference platform's.

A value passes when |a - b| <= REL * max(|a|, |b|, S), where S is the largest magnitude that any
output of the same unit reaches in the reference (the config file gives the units): relative to
the value, with a floor for values that are zero up to round-off (body.ay of a landing in the x-z
plane is 1e-16 m/s2 noise; its difference is compared with the accelerations of the run, not with
the noise). Prints how many values are bit-identical, the largest difference relative to the value
alone and with the floor, and where.

Usage: python3 compare.py CONFIG REFERENCE.txt OTHER.txt LABEL REL   (exit 1 if a value fails)
"""
import math
import struct
import sys

config, ref_path, other_path, label, rel_max = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], float(sys.argv[5])
unit = {}
for line in open(config):
    p = line.split()
    if p and p[0] == "out":
        unit[p[2]] = p[3]


def read(path):
    with open(path) as f:
        names = f.readline().split()[1:]
        rows = []
        for line in f:
            parts = line.split()
            rows.append((parts[0], [struct.unpack("<d", int(h, 16).to_bytes(8, "little"))[0] for h in parts[1:]]))
    return names, rows


names, ref = read(ref_path)
names2, other = read(other_path)
if names != names2 or [r[0] for r in ref] != [r[0] for r in other]:
    sys.exit(f"{label}: different outputs or rows ({len(names)}x{len(ref)} vs {len(names2)}x{len(other)})")
scale_of_unit = {}
for j, name in enumerate(names):
    s = max(abs(r[1][j]) for r in ref if math.isfinite(r[1][j]))
    scale_of_unit[unit[name]] = max(scale_of_unit.get(unit[name], 0.0), s)
n = identical = 0
worst_value = (0.0, "", "")
worst = (0.0, "", "")
failures = []
for (row, a_row), (_, b_row) in zip(ref, other):
    for j, name in enumerate(names):
        a, b = a_row[j], b_row[j]
        n += 1
        if struct.pack("<d", a) == struct.pack("<d", b):
            identical += 1
            continue
        if not (math.isfinite(a) and math.isfinite(b)):
            failures.append((name, row, a, b))
            continue
        d = abs(a - b)
        r_value = d / max(abs(a), abs(b))
        r = d / max(abs(a), abs(b), scale_of_unit[unit[name]])
        if r_value > worst_value[0]:
            worst_value = (r_value, name, row)
        if r > worst[0]:
            worst = (r, name, row)
        if r > rel_max:
            failures.append((name, row, a, b))
msg = f"{label}: {identical} of {n} values bit-identical"
if identical < n:
    msg += (f"; largest difference {worst[0]:.2g} relative to max(value, the unit's scale)"
            f" ({worst[1]} at {worst[2]}), {worst_value[0]:.2g} relative to the value alone ({worst_value[1]} at {worst_value[2]})")
print(msg)
if failures:
    for name, row, a, b in failures[:5]:
        print(f"  {name} at {row}: {a!r} vs {b!r}")
    print(f"{label}: {len(failures)} values differ by more than {rel_max:g} relative")
    sys.exit(1)
