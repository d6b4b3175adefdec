"""Raw ctypes access to touchdown.so for the dangerous-call tests (run in subprocesses).

`Raw(unzipdir, guid)` instantiates through the C ABI with a logger that collects the formatted
messages (fmpy's logger proxy formats the printf-style message), and exposes the raw functions
with their argtypes (`self.lib.fmi2DoStep(...)` returns the status integer; nothing raises).
"""
import ctypes
import pathlib
from ctypes import (POINTER, byref, c_char, c_char_p, c_double, c_int, c_size_t, c_uint,
                    c_void_p)

from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, \
    fmi2CallbackFreeMemoryTYPE, fmi2StepFinishedTYPE

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4

# The FMU's default is `modes = 3` (interface.md): flexible struts. They cost ~10x the rigid
# model's time (the struts' lightly damped 24 Hz bending ringing is resolved, see
# docs/flexible-bodies.md), so the tests of FMI behaviour run the rigid model explicitly by merging
# RIGID into their start values (or setting it before initialisation); the flexible model is
# exercised by the tests that say so (test_simulate.py: default modes, cases with their own model).
RIGID = {"modes": 0}
MODES_VR = 1  # `modes` (modelDescription/variables.toml)


def rigid(start_values=None, **more):
    """`start_values` and `more` with RIGID merged in (an explicit `modes` in them wins)."""
    sv = dict(RIGID)
    sv.update(start_values or {})
    sv.update(more)
    return sv


def set_start_values(slave, md, start_values):
    """Set `start_values` (name -> value) on an fmpy FMU2Slave by variable type."""
    by_name = {v.name: v for v in md.modelVariables}
    for k, v in start_values.items():
        var = by_name[k]
        {"Real": slave.setReal, "Integer": slave.setInteger, "Boolean": slave.setBoolean,
         "String": slave.setString}[var.type]([var.valueReference], [v])

SIGNATURES = {
    "fmi2GetTypesPlatform": (c_char_p, []),
    "fmi2GetVersion": (c_char_p, []),
    "fmi2SetDebugLogging": (c_int, [c_void_p, c_int, c_size_t, POINTER(c_char_p)]),
    "fmi2Instantiate": (c_void_p, [c_char_p, c_int, c_char_p, c_char_p, c_void_p, c_int, c_int]),
    "fmi2FreeInstance": (None, [c_void_p]),
    "fmi2SetupExperiment": (c_int, [c_void_p, c_int, c_double, c_double, c_int, c_double]),
    "fmi2EnterInitializationMode": (c_int, [c_void_p]),
    "fmi2ExitInitializationMode": (c_int, [c_void_p]),
    "fmi2Terminate": (c_int, [c_void_p]),
    "fmi2Reset": (c_int, [c_void_p]),
    "fmi2GetReal": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double)]),
    "fmi2GetInteger": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)]),
    "fmi2GetBoolean": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)]),
    "fmi2GetString": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_char_p)]),
    "fmi2SetReal": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double)]),
    "fmi2SetInteger": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)]),
    "fmi2SetBoolean": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int)]),
    "fmi2SetString": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_char_p)]),
    "fmi2GetFMUstate": (c_int, [c_void_p, POINTER(c_void_p)]),
    "fmi2SetFMUstate": (c_int, [c_void_p, c_void_p]),
    "fmi2FreeFMUstate": (c_int, [c_void_p, POINTER(c_void_p)]),
    "fmi2SerializedFMUstateSize": (c_int, [c_void_p, c_void_p, POINTER(c_size_t)]),
    "fmi2SerializeFMUstate": (c_int, [c_void_p, c_void_p, POINTER(c_char), c_size_t]),
    "fmi2DeSerializeFMUstate": (c_int, [c_void_p, POINTER(c_char), c_size_t, POINTER(c_void_p)]),
    "fmi2GetDirectionalDerivative": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_uint), c_size_t,
                                             POINTER(c_double), POINTER(c_double)]),
    "fmi2SetRealInputDerivatives": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int), POINTER(c_double)]),
    "fmi2GetRealOutputDerivatives": (c_int, [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_int), POINTER(c_double)]),
    "fmi2DoStep": (c_int, [c_void_p, c_double, c_double, c_int]),
    "fmi2CancelStep": (c_int, [c_void_p]),
    "fmi2GetStatus": (c_int, [c_void_p, c_int, POINTER(c_int)]),
    "fmi2GetRealStatus": (c_int, [c_void_p, c_int, POINTER(c_double)]),
    "fmi2GetIntegerStatus": (c_int, [c_void_p, c_int, POINTER(c_int)]),
    "fmi2GetBooleanStatus": (c_int, [c_void_p, c_int, POINTER(c_int)]),
    "fmi2GetStringStatus": (c_int, [c_void_p, c_int, POINTER(c_char_p)]),
}


def load(unzipdir):
    lib = ctypes.CDLL(str(pathlib.Path(unzipdir) / "binaries" / "linux64" / "touchdown.so"))
    for name, (res, args) in SIGNATURES.items():
        f = getattr(lib, name)
        f.restype = res
        f.argtypes = args
    return lib


def uints(*v):
    return (c_uint * len(v))(*v)


def reals(*v):
    return (c_double * len(v))(*v)


# fmpy's logger proxy (fmpy/logging.c, which formats the variadic message) keeps ONE logger in a
# C global, replaced by every addLoggerProxy call: with a logger per instance, every instance's
# messages went to the last registered one, and once that one's Python object was freed the next
# message from any instance called freed memory (a segfault in logging.so, seen with fmpy 0.3.x).
# So one dispatcher lives as long as the process and routes each message by the instance's
# componentEnvironment to its own handler.
_HANDLERS = {}


def _dispatch(env, inst, status, cat, msg):
    handler = _HANDLERS.get(env)
    if handler is not None:
        handler(status, msg.decode("utf-8", "replace"))


_DISPATCH = fmi2CallbackLoggerTYPE(_dispatch)


def logging_callbacks(messages):
    """fmi2CallbackFunctions whose logger appends (status, message) to `messages` (a list)."""
    from fmpy.logging import addLoggerProxy
    key = len(_HANDLERS) + 1
    _HANDLERS[key] = lambda status, msg: messages.append((status, msg))
    cb = fmi2CallbackFunctions(_DISPATCH, fmi2CallbackAllocateMemoryTYPE(), fmi2CallbackFreeMemoryTYPE(),
                               fmi2StepFinishedTYPE(), key)
    addLoggerProxy(byref(cb))
    return cb


class Raw:
    def __init__(self, unzipdir, guid, name=b"raw", logging_on=0):
        self.lib = load(unzipdir)
        self.messages = []
        self.callbacks = logging_callbacks(self.messages)
        self.guid = guid.encode()
        self.uri = (pathlib.Path(unzipdir) / "resources").as_uri().encode()
        self.c = self.lib.fmi2Instantiate(name, 1, self.guid, self.uri, byref(self.callbacks), 0, logging_on)

    def init(self, stop=None, rigid=True):
        """Setup, enter and exit initialisation; `rigid`: set `modes = 0` first (see RIGID)."""
        L, c = self.lib, self.c
        if rigid:
            assert L.fmi2SetInteger(c, uints(MODES_VR), 1, (c_int * 1)(RIGID["modes"])) == OK, self.messages[-3:]
        assert L.fmi2SetupExperiment(c, 0, 0.0, 0.0, stop is not None, stop or 0.0) == OK
        assert L.fmi2EnterInitializationMode(c) == OK
        assert L.fmi2ExitInitializationMode(c) == OK

    def get_real(self, *vr):
        out = (c_double * len(vr))()
        assert self.lib.fmi2GetReal(self.c, uints(*vr), len(vr), out) == OK, self.messages[-3:]
        return list(out)

    def free(self):
        self.lib.fmi2FreeInstance(self.c)
        self.c = None
