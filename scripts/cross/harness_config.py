"""Write the C harness's configuration (fmu-tests/cross/harness.c) from an FMU's modelDescription.xml:
the GUID, case = 4 and modes = 0 (the paper's case 4, rigid), the `vehicle` String parameter (for
the panic probe) and every Real output with its unit (compare.py groups outputs by unit).

Usage: python3 harness_config.py FMU CONFIG_OUT
"""
import sys
import xml.etree.ElementTree as ET
import zipfile

fmu, out = sys.argv[1], sys.argv[2]
root = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
svs = {sv.get("name"): sv for sv in root.iter("ScalarVariable")}
lines = [f"guid {root.get('guid')}"]
for name, value in [("case", 4), ("modes", 0)]:
    sv = svs[name]
    assert sv.find("Integer") is not None, name
    lines.append(f"int {sv.get('valueReference')} {value}")
lines.append(f"string {svs['vehicle'].get('valueReference')}")
n = 0
for name, sv in svs.items():
    if sv.get("causality") == "output" and sv.find("Real") is not None:
        unit = sv.find("Real").get("unit") or "-"
        lines.append(f"out {sv.get('valueReference')} {name} {unit}")
        n += 1
assert n > 0, "no Real outputs"
open(out, "w").write("\n".join(lines) + "\n")
print(f"{out}: {n} Real outputs")
