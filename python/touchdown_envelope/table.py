"""landings.csv as `touchdown envelope` writes it (crates/cli/src/commands/envelope/table.rs):
the same columns, numbers in the same text (the shortest text that reads back to the same double,
spelled as the Rust `ryu` crate spells it; integral values below 2^53 as integers), an absent
value as an empty field; rows appended as they finish, read back to resume, rewritten in index
order at the end."""

import csv
import io
import math
import os
from decimal import Decimal

METRIC_COLUMNS = [
    "outcome", "reason", "stop", "t_stop", "steps", "min_margin", "max_tilt", "settle_time", "drift", "max_leg_load",
    "leg_load_1", "leg_load_2", "leg_load_3", "leg_load_4", "max_stroke",
    "stroke_1", "stroke_2", "stroke_3", "stroke_4",
    "main_joint_1", "main_joint_2", "main_joint_3", "main_joint_4",
    "aux_joint_1", "aux_joint_2", "aux_joint_3", "aux_joint_4",
    "tipped", "bottomed", "overload", "slide", "settled", "max_main_joint", "max_aux_joint",
]


def ryu(v):
    """ryu::Buffer::format(v) for a finite double."""
    if v == 0.0:
        return "-0.0" if math.copysign(1.0, v) < 0 else "0.0"
    sign = "-" if v < 0 else ""
    d = Decimal(repr(abs(v))).normalize()
    _, digits, k = d.as_tuple()
    m = "".join(str(x) for x in digits)
    length = len(m)
    kk = length + k
    if 0 <= k and kk <= 16:
        return sign + m + "0" * k + ".0"
    if 0 < kk <= 16:
        return sign + m[:kk] + "." + m[kk:]
    if -5 < kk <= 0:
        return sign + "0." + "0" * (-kk) + m
    if length == 1:
        return sign + m + "e" + str(kk - 1)
    return sign + m[0] + "." + m[1:] + "e" + str(kk - 1)


def num(v):
    """writer::push_f64, and an empty field for a non-finite value."""
    if v is None or not math.isfinite(v):
        return ""
    if float(v).is_integer() and abs(v) < 9007199254740992.0 and not (v == 0.0 and math.copysign(1.0, v) < 0):
        return str(int(v))
    return ryu(float(v))


def header(plan):
    return ["index"] + list(plan.vars) + METRIC_COLUMNS


def row_fields(index, values, outcome, m, overload, slide):
    from .landing import fmax, max_leg_load

    def fold(a):
        acc = math.nan
        for x in a:
            acc = fmax(acc, x)
        return acc

    f = [str(index)] + [num(v) for v in values]
    f += [outcome, m["failure"] or "", m["stop"], num(m["t_stop"]), str(m["steps"]), num(m["min_margin"]),
          num(m["max_tilt"]), num(m["settle_time"]), num(m["drift"]), num(max_leg_load(m))]
    f += [num(x) for x in m["leg_load"]]
    f.append(num(fold(m["stroke"])))
    f += [num(x) for x in m["stroke"]]
    f += [num(x) for x in m["main"]]
    f += [num(x) for x in m["aux"]]
    f += ["1" if m["tipped"] else "0", "1" if m["bottomed"] else "0", "1" if overload else "0", "1" if slide else "0",
          "1" if m["settle_time"] is not None else "0", num(fold(m["main"])), num(fold(m["aux"]))]
    return f


def csv_line(fields):
    s = io.StringIO()
    csv.writer(s, lineterminator="\n").writerow(fields)
    return s.getvalue()


def read_rows(path, hdr):
    """Rows of an existing table by index, and the byte length of its good part (a last line
    without its newline is dropped, as are lines with the wrong number of fields)."""
    with open(path, "rb") as f:
        data = f.read()
    good = data[: data.rfind(b"\n") + 1]
    rows = {}
    reader = csv.reader(io.StringIO(good.decode("utf-8")))
    first = next(reader, None)
    if first is None:
        return rows, 0
    if first != hdr:
        raise ValueError(f"`{path}` has the columns {','.join(first)} but this plan's table has {','.join(hdr)}")
    for r in reader:
        if len(r) == len(hdr) and r[0].isdigit():
            rows[int(r[0])] = r
    return rows, len(good)


def write_sorted(path, hdr, rows):
    tmp = str(path) + ".tmp"
    with open(tmp, "w", newline="") as f:
        f.write(csv_line(hdr))
        for i in sorted(rows):
            f.write(csv_line(rows[i]))
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
