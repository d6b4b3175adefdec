"""Co-simulate two touchdown.fmu with fmpy (cases 1, 2, 4, 6; 1 ms steps) and compare every output bitwise. Usage: .venv/bin/python tools/compare_fmus.py A.fmu B.fmu (exit 1 on any difference)."""
import sys
import numpy as np
from fmpy import simulate_fmu, read_model_description

a_path, b_path = sys.argv[1], sys.argv[2]
md = read_model_description(a_path)
outputs = [v.name for v in md.modelVariables if v.causality == "output"]
bad = 0
for case, stop in [(1, 3.0), (2, 2.0), (4, 2.0), (6, 2.0)]:
    res = []
    for p in (a_path, b_path):
        r = simulate_fmu(p, start_time=0.0, stop_time=stop, output_interval=1e-3, output=outputs,
                         start_values={"case": case}, validate=False)
        res.append(r)
    ra, rb = res
    diff = [n for n in ["time"] + outputs if np.ascontiguousarray(ra[n]).tobytes() != np.ascontiguousarray(rb[n]).tobytes()]
    print(f"case {case}, 0..{stop} s at 1 ms: {len(ra)} rows, {len(outputs)} outputs; bitwise different: {diff}")
    bad += len(diff)
sys.exit(1 if bad else 0)
