"""The FMU as a package: validation, model description, contents."""
import pathlib
import zipfile

from fmpy.validation import validate_fmu


def test_validate_fmu_reports_no_problems(fmu_path):
    assert validate_fmu(fmu_path) == []


def test_contents(fmu_path):
    names = set(zipfile.ZipFile(fmu_path).namelist())
    for n in ["modelDescription.xml", "binaries/linux64/touchdown.so", "documentation/index.html"]:
        assert n in names
    assert any(n.startswith("resources/data/") and n.endswith(".csv") for n in names)


def test_model_description(md):
    cs = md.coSimulation
    assert md.fmiVersion == "2.0"
    assert cs.modelIdentifier == "touchdown"
    assert md.variableNamingConvention == "structured"
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canNotUseMemoryManagementFunctions
    assert float(md.defaultExperiment.startTime) == 0 and float(md.defaultExperiment.stopTime) == 10
    names = {v.name: v for v in md.modelVariables}
    # interface.md names, spot checks of each group
    for n in ["case", "modes", "init.vz", "thrust.p[3]", "vehicle", "thrust.command", "thrust.cutoff",
              "deck.wz", "wind.direction", "body.theta[2]", "leg[4].impulse", "leg[1].peakDeflection",
              "FnTotal", "stability.margin", "tippedOver", "energy.residual", "solver.steps"]:
        assert n in names, n
    for v in md.modelVariables:
        if v.causality == "input":
            assert v.start is not None
        if v.causality == "output":
            assert v.start is None
    outs = [i for i, v in enumerate(md.modelVariables) if v.causality == "output"]
    assert [md.modelVariables.index(u.variable) for u in md.outputs] == outs
    assert [md.modelVariables.index(u.variable) for u in md.initialUnknowns] == outs


def test_log_categories(fmu_path):
    import xml.etree.ElementTree as ET
    root = ET.fromstring(zipfile.ZipFile(fmu_path).read("modelDescription.xml"))
    cats = {c.get("name") for c in root.find("LogCategories")}
    assert {"logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal",
            "logAll", "logContact", "logSolver"} <= cats


def test_inputs_have_no_initial_attribute(fmu_path):
    # fmpy.validate_fmu does not catch this; fmpy's reader also fills in a default, so read the XML
    import xml.etree.ElementTree as ET
    root = ET.fromstring(zipfile.ZipFile(fmu_path).read("modelDescription.xml"))
    inputs = [sv for sv in root.iter("ScalarVariable") if sv.get("causality") == "input"]
    assert len(inputs) == 16
    assert all(sv.get("initial") is None for sv in inputs)


def test_documentation_states_glibc(fmu_path):
    doc = zipfile.ZipFile(fmu_path).read("documentation/index.html").decode()
    assert "glibc 2." in doc
    assert "leg[1].Fn" in doc and "Assumptions" in doc


def _elf_section_names(data):
    """Section names of an ELF64 little-endian file (section header table, .shstrtab)."""
    import struct
    assert data[:4] == b"\x7fELF" and data[4] == 2 and data[5] == 1
    shoff, = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x3A)
    def sh(i):
        return struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize)
    str_off = sh(shstrndx)[4]
    names = []
    for i in range(shnum):
        n = sh(i)[0]
        end = data.index(b"\0", str_off + n)
        names.append(data[str_off + n:end].decode())
    return names


def test_the_shipped_binary_has_no_debug_information(unzipdir):
    """The release profile keeps debug line tables (touchdown bench, profiling); packaging strips
    them (before: the .so in the FMU was 38.6 MB, 4.7 MB without debug information). Its FMI
    exports stay."""
    so = pathlib.Path(unzipdir) / "binaries" / "linux64" / "touchdown.so"
    data = so.read_bytes()
    names = _elf_section_names(data)
    assert ".dynsym" in names and ".text" in names
    assert not [n for n in names if n.startswith(".debug")], names
    assert len(data) < 10_000_000, len(data)


def test_documentation_names_every_binary(fmu_path):
    # one FMU may carry several platforms (scripts/cross/build.sh): each is on the documentation page
    z = zipfile.ZipFile(fmu_path)
    doc = z.read("documentation/index.html").decode()
    binaries = [n for n in z.namelist() if n.startswith("binaries/")]
    assert binaries
    for b in binaries:
        assert f"<code>{b}</code>" in doc, b
