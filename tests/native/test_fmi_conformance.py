"""One FMI conformance suite over every native FMU the project builds: the controllers (pcvg_fmu/native) and
the plants (plant_models/native), FMI 2 and FMI 3, driven through ctypes directly (no master in between).

The two native frameworks are independent C code; this suite holds them to the same rules (issue 21 item 1):

- the state machine: a call in the wrong state is refused with Error and a logged message, never a crash
  (doStep, exitInitializationMode and terminate before initialisation, a fixed parameter set after it, doStep,
  set, terminate and initialisation after terminate; reset starts again);
- statuses: what doStep and the status getters report;
- logging: a message with ``%`` and other printf specials arrives as its text.  FMI 2's logger is printf-like
  (the message is a format), so every ``%`` goes doubled and nothing else is a conversion; FMI 3's logger takes
  the message as a plain string, so it goes verbatim;
- log categories: the declared ones (``<LogCategories>``) are accepted, an unknown one is refused with Error
  and a message naming it;
- FMI 3 ``eventModeUsed = true`` on an FMU with ``hasEventMode = false``: the FMU refuses to instantiate (FMI
  3.0, fmi3InstantiateCoSimulation: the flag "may only be fmi3True, if hasEventMode = true, otherwise the FMU
  must raise an error");
- FMI 3 intermediate variables: ``nRequiredIntermediateVariables > 0`` is refused at instantiation (FMI 3.0:
  "All variables referenced in this set must be marked with the attribute intermediateUpdate = "true"", and
  none is); ``earlyReturnAllowed`` and an ``intermediateUpdate`` callback are the importer's capabilities and
  are accepted (the FMU never returns early nor calls back);
- ``fmi2GetStatus(fmi2DoStepStatus)``: Discard with a message (FMI 2.0: it "can be called when the fmi2DoStep
  function returned fmi2Pending", which these FMUs never return, and "if a status is required which cannot be
  retrieved by the slave it returns fmi2Discard"); a NULL value pointer is an Error, no crash;
- get / set FMU state and serialize / deserialize: a round trip is bit for bit; NULL pointers are refused;
  a state or serialized bytes of another FMU are refused (the saved state carries a tag naming its FMU);
  freeing a NULL state (``*state == NULL`` or ``state == NULL``) is OK (FMI 2.0 and 3.0: "If a null pointer is
  provided, the call is ignored");
- an unknown value reference is refused with Error and a message naming it; NULL arrays are refused.

``PCVG_CONFORMANCE_FMUS=PcvgPid2_fmi2,TwoLinkArm_fmi3`` runs the suite on those FMUs only (of the folder
``PCVG_TEST_FMU_DIR``): how to hold one FMU, e.g. a deliberately broken copy, to the rules.
"""
import ctypes
import os
import struct
import zipfile
from ctypes import (CDLL, CFUNCTYPE, POINTER, byref, c_bool, c_char_p, c_double, c_int, c_size_t, c_uint,
                    c_uint8, c_void_p)
from pathlib import Path

import pytest

CONTROLLERS = [f"{kind}{n}" for kind in ("PcvgPpcVgfeso", "PcvgPpcVgfesoAs", "PcvgAdrc", "PcvgPid") for n in (2, 6)]
PLANTS = ["TwoLinkArm", "Elfin3Arm"]
URDF = "urdf:two_link"          # plant_models.arms.make.make_plant_fmus(plant_models/data/two_link.urdf)
FMUS = [f"{name}_fmi{v}" for name in CONTROLLERS + PLANTS + [URDF] for v in (2, 3)]
if os.environ.get("PCVG_CONFORMANCE_FMUS"):          # a chosen few (see the module's docstring)
    FMUS = [k.strip() for k in os.environ["PCVG_CONFORMANCE_FMUS"].split(",") if k.strip()]

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
SPECIALS = 'noSuch%s%d%n%%%x%.3f%'     # printf conversions, a "%%" and a lone trailing "%"
BAD_VR = 0x7FFFFFF0


def render_fmi2(message: str) -> str:
    """An FMI 2 log message as printf prints it with no arguments; a conversion other than %% is a failure."""
    out, k = [], 0
    while k < len(message):
        if message[k] == "%":
            assert message[k + 1:k + 2] == "%", f"a printf conversion in an FMI 2 log message: {message!r}"
            k += 1
        out.append(message[k])
        k += 1
    return "".join(out)


# ------------------------------------------------------------------------------------------------ loading
@pytest.fixture(scope="session")
def urdf_fmus(tmp_path_factory):
    from plant_models.arms.make import make_plant_fmus

    urdf = Path(__file__).resolve().parents[2] / "plant_models" / "data" / "two_link.urdf"
    return {p.stem.rsplit("_fmi", 1)[1]: p for p in make_plant_fmus(urdf, tmp_path_factory.mktemp("urdf_fmus"))}


_LOADED: dict = {}


def _load(request, key: str, fmu_dir, tmp_path_factory):
    if key not in _LOADED:
        name, version = key.rsplit("_fmi", 1)
        path = (request.getfixturevalue("urdf_fmus")[version] if name == URDF
                else Path(fmu_dir) / f"{key}.fmu")
        assert path.exists(), f"{path} was not built"
        folder = tmp_path_factory.mktemp(key.replace(":", "_"))
        with zipfile.ZipFile(path) as z:
            z.extractall(folder)
        _LOADED[key] = (Fmi2 if version == "2" else Fmi3)(folder)
    return _LOADED[key]


@pytest.fixture
def fmu(request, fmu_dir, tmp_path_factory):
    return _load(request, request.param, fmu_dir, tmp_path_factory)


@pytest.fixture
def other_fmu(request, fmu, fmu_dir, tmp_path_factory):
    """Another FMU of the same FMI version (a plant for a controller, a controller for a plant), or None if it
    was not built (PCVG_TEST_FMU_DIR with a chosen few)."""
    mid = fmu.mid.rsplit("_fmi", 1)[0]
    name = "TwoLinkArm" if mid.startswith("Pcvg") else "PcvgPid2"
    key = f"{name}_fmi{fmu.version}"
    if not (Path(fmu_dir) / f"{key}.fmu").exists():
        return None
    return _load(request, key, fmu_dir, tmp_path_factory)


def pytest_generate_tests(metafunc):
    if "fmu" in metafunc.fixturenames:
        wanted = getattr(metafunc.function, "fmi", (2, 3))
        params = [k for k in FMUS if int(k[-1]) in wanted]
        metafunc.parametrize("fmu", params, indirect=True, ids=[k.replace("urdf:", "urdf_") for k in params])


def fmi3_only(f):
    f.fmi = (3,)
    return f


def fmi2_only(f):
    f.fmi = (2,)
    return f


class Binding:
    """The FMU's binary, its model description, and a log of what every instance said."""

    def __init__(self, folder: Path):
        from fmpy import read_model_description

        self.folder = Path(folder)
        self.md = read_model_description(str(folder))
        self.mid = self.md.coSimulation.modelIdentifier
        platform = "linux64" if self.version == 2 else "x86_64-linux"
        self.lib = CDLL(str(folder / "binaries" / platform / f"{self.mid}.so"))
        self.messages: list = []         # (status, category, text as shown)
        self.categories = [c.name for c in self.md.logCategories]
        variables = self.md.modelVariables
        self.inputs = [v for v in variables if v.causality == "input"]
        self.outputs = [v for v in variables if v.causality == "output" and v.type in ("Real", "Float64")]
        self.fixed = [v for v in variables if v.causality == "parameter" and v.variability == "fixed"]
        self.step = self.md.defaultExperiment.stepSize if self.md.defaultExperiment else None
        self.step = float(self.step or 1e-3)
        self.vrs = {v.valueReference for v in variables}
        self._prototypes()

    def count(self, v) -> int:
        n = 1
        for d in getattr(v, "shape", None) or ():
            n *= d
        return n

    def fn(self, name, restype, *argtypes):
        f = getattr(self.lib, name)
        f.restype, f.argtypes = restype, list(argtypes)
        return f

    def last(self):
        assert self.messages, "nothing was logged"
        return self.messages[-1]

    def call(self, name, *args):
        """A status function: the status, checked to be a status."""
        status = getattr(self, name)(*args)
        assert status in (OK, WARNING, DISCARD, ERROR, FATAL), f"{name} returned {status}"
        return status

    def refused(self, name, *args, contains=()):
        """The call fails with Error and logs a message at Error status."""
        before = len(self.messages)
        assert self.call(name, *args) == ERROR, f"{name} was not refused"
        assert len(self.messages) > before, f"{name} was refused without a message"
        status, category, text = self.messages[-1]
        assert status == ERROR and category == "logStatusError" and text, self.messages[-1]
        assert not text.startswith("<not printf-safe"), text
        for piece in contains:
            assert piece in text, (piece, text)
        return text

    # a running instance: instantiated, initialised, inputs set to small non-zero values
    def running(self):
        c = self.instantiate()
        self.initialise(c)
        for k, v in enumerate(self.inputs):
            self.set_reals(c, [v.valueReference], [0.01 * (k + 1)] * self.count(v))
        return c

    def outputs_bits(self, c) -> bytes:
        vrs = [v.valueReference for v in self.outputs]
        values = self.get_reals(c, vrs, sum(self.count(v) for v in self.outputs))
        return struct.pack(f"{len(values)}d", *values)


class Fmi2(Binding):
    version = 2
    LOGGER = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p)
    ALLOC = CFUNCTYPE(c_void_p, c_size_t, c_size_t)
    FREE = CFUNCTYPE(None, c_void_p)
    STEP_FINISHED = CFUNCTYPE(None, c_void_p, c_int)

    class Callbacks(ctypes.Structure):
        _fields_ = [("logger", c_void_p), ("allocateMemory", c_void_p), ("freeMemory", c_void_p),
                    ("stepFinished", c_void_p), ("componentEnvironment", c_void_p)]

    def _prototypes(self):
        libc = CDLL(None)
        def logger(env, name, status, category, message):
            try:
                text = render_fmi2(message.decode())
            except AssertionError as e:       # an exception would not leave the callback: keep it as the text
                text = f"<not printf-safe: {e}>"
            self.messages.append((status, category.decode(), text))

        self._logger = self.LOGGER(logger)
        self.callbacks = self.Callbacks(ctypes.cast(self._logger, c_void_p), ctypes.cast(libc.calloc, c_void_p),
                                        ctypes.cast(libc.free, c_void_p), None, None)
        self.token = self.md.guid
        vr = POINTER(c_uint)
        c = c_void_p
        self.fmi2Instantiate = self.fn("fmi2Instantiate", c_void_p, c_char_p, c_int, c_char_p, c_char_p,
                                       POINTER(self.Callbacks), c_int, c_int)
        self.fmi2FreeInstance = self.fn("fmi2FreeInstance", None, c)
        self.setDebugLogging = self.fn("fmi2SetDebugLogging", c_int, c, c_int, c_size_t, POINTER(c_char_p))
        self.fmi2SetupExperiment = self.fn("fmi2SetupExperiment", c_int, c, c_int, c_double, c_double, c_int,
                                           c_double)
        self.enterInit = self.fn("fmi2EnterInitializationMode", c_int, c)
        self.exitInit = self.fn("fmi2ExitInitializationMode", c_int, c)
        self.terminate = self.fn("fmi2Terminate", c_int, c)
        self.reset = self.fn("fmi2Reset", c_int, c)
        self.getReal = self.fn("fmi2GetReal", c_int, c, vr, c_size_t, POINTER(c_double))
        self.setReal = self.fn("fmi2SetReal", c_int, c, vr, c_size_t, POINTER(c_double))
        self.doStep = self.fn("fmi2DoStep", c_int, c, c_double, c_double, c_int)
        self.getState = self.fn("fmi2GetFMUstate", c_int, c, POINTER(c_void_p))
        self.setState = self.fn("fmi2SetFMUstate", c_int, c, c_void_p)
        self.freeState = self.fn("fmi2FreeFMUstate", c_int, c, POINTER(c_void_p))
        self.stateSize = self.fn("fmi2SerializedFMUstateSize", c_int, c, c_void_p, POINTER(c_size_t))
        self.serialize = self.fn("fmi2SerializeFMUstate", c_int, c, c_void_p, POINTER(c_uint8), c_size_t)
        self.deserialize = self.fn("fmi2DeSerializeFMUstate", c_int, c, POINTER(c_uint8), c_size_t,
                                   POINTER(c_void_p))
        self.getStatus = self.fn("fmi2GetStatus", c_int, c, c_int, POINTER(c_int))
        self.getRealStatus = self.fn("fmi2GetRealStatus", c_int, c, c_int, POINTER(c_double))
        self.getIntegerStatus = self.fn("fmi2GetIntegerStatus", c_int, c, c_int, POINTER(c_int))
        self.getBooleanStatus = self.fn("fmi2GetBooleanStatus", c_int, c, c_int, POINTER(c_int))
        self.cancelStep = self.fn("fmi2CancelStep", c_int, c)
        self.fmi2SetTime = self.fn("fmi2SetTime", c_int, c, c_double)

    def instantiate(self, token=None, logging=False, fmu_type=1, name=b"conformance"):
        c = self.fmi2Instantiate(name, fmu_type, (token or self.token).encode(), b"",
                                 byref(self.callbacks), 0, int(logging))
        return c

    def free(self, c):
        self.fmi2FreeInstance(c)

    def initialise(self, c):
        assert self.call("fmi2SetupExperiment", c, 0, 0.0, 0.0, 0, 0.0) == OK
        assert self.call("enterInit", c) == OK
        assert self.call("exitInit", c) == OK, self.messages[-1:]

    def enter_init(self, c):
        return self.call("enterInit", c)

    def get_reals(self, c, vrs, n=None):
        out = (c_double * len(vrs))()
        assert self.call("getReal", c, (c_uint * len(vrs))(*vrs), len(vrs), out) == OK
        return list(out)

    def set_reals(self, c, vrs, values):
        assert self.call("setReal", c, (c_uint * len(vrs))(*vrs), len(vrs), (c_double * len(values))(*values)) == OK

    def set_args(self, c, vr, values):
        return (c, (c_uint * 1)(vr), 1, (c_double * len(values))(*values))

    def get_args(self, c, vr, n):
        return (c, (c_uint * 1)(vr), 1, (c_double * n)())

    def do_step(self, c, t, h):
        return self.call("doStep", c, t, h, 1)

    def set_debug(self, c, on, categories):
        array = (c_char_p * len(categories))(*[s.encode() for s in categories]) if categories else None
        return self.call("setDebugLogging", c, int(on), len(categories), array)


class Fmi3(Binding):
    version = 3
    LOGGER = CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)

    def _prototypes(self):
        self._logger = self.LOGGER(lambda env, st, cat, msg: self.messages.append(
            (st, cat.decode(), msg.decode())))
        self.token = self.md.instantiationToken
        vr = POINTER(c_uint)
        c = c_void_p
        self.fmi3InstantiateCoSimulation = self.fn(
            "fmi3InstantiateCoSimulation", c_void_p, c_char_p, c_char_p, c_char_p, c_bool, c_bool, c_bool, c_bool,
            vr, c_size_t, c_void_p, self.LOGGER, c_void_p)
        self.fmi3FreeInstance = self.fn("fmi3FreeInstance", None, c)
        self.setDebugLogging = self.fn("fmi3SetDebugLogging", c_int, c, c_bool, c_size_t, POINTER(c_char_p))
        self.fmi3EnterInitializationMode = self.fn("fmi3EnterInitializationMode", c_int, c, c_bool, c_double,
                                                   c_double, c_bool, c_double)
        self.exitInit = self.fn("fmi3ExitInitializationMode", c_int, c)
        self.terminate = self.fn("fmi3Terminate", c_int, c)
        self.reset = self.fn("fmi3Reset", c_int, c)
        self.getReal = self.fn("fmi3GetFloat64", c_int, c, vr, c_size_t, POINTER(c_double), c_size_t)
        self.setReal = self.fn("fmi3SetFloat64", c_int, c, vr, c_size_t, POINTER(c_double), c_size_t)
        self.fmi3DoStep = self.fn("fmi3DoStep", c_int, c, c_double, c_double, c_bool, POINTER(c_bool),
                                  POINTER(c_bool), POINTER(c_bool), POINTER(c_double))
        self.getState = self.fn("fmi3GetFMUState", c_int, c, POINTER(c_void_p))
        self.setState = self.fn("fmi3SetFMUState", c_int, c, c_void_p)
        self.freeState = self.fn("fmi3FreeFMUState", c_int, c, POINTER(c_void_p))
        self.stateSize = self.fn("fmi3SerializedFMUStateSize", c_int, c, c_void_p, POINTER(c_size_t))
        self.serialize = self.fn("fmi3SerializeFMUState", c_int, c, c_void_p, POINTER(c_uint8), c_size_t)
        self.deserialize = self.fn("fmi3DeserializeFMUState", c_int, c, POINTER(c_uint8), c_size_t,
                                   POINTER(c_void_p))
        self.enterEventMode = self.fn("fmi3EnterEventMode", c_int, c)
        self.enterStepMode = self.fn("fmi3EnterStepMode", c_int, c)
        self.fmi3SetTime = self.fn("fmi3SetTime", c_int, c, c_double)
        self.last_step = None

    INTERMEDIATE = CFUNCTYPE(None, c_void_p, c_double, c_bool, c_bool, c_bool, c_bool, POINTER(c_bool),
                             POINTER(c_double))

    def instantiate(self, token=None, logging=False, event_mode=False, name=b"conformance", early_return=False,
                    required=None, n_required=None, intermediate_update=None):
        n = (len(required) if required else 0) if n_required is None else n_required
        array = (c_uint * len(required))(*required) if required else None
        return self.fmi3InstantiateCoSimulation(name, (token or self.token).encode(), b"", False,
                                                logging, event_mode, early_return, array, n, None, self._logger,
                                                intermediate_update)

    def free(self, c):
        self.fmi3FreeInstance(c)

    def enter_init(self, c):
        return self.call("fmi3EnterInitializationMode", c, False, 0.0, 0.0, False, 0.0)

    def initialise(self, c):
        assert self.enter_init(c) == OK
        assert self.call("exitInit", c) == OK, self.messages[-1:]

    def get_reals(self, c, vrs, n=None):
        n = len(vrs) if n is None else n
        out = (c_double * n)()
        assert self.call("getReal", c, (c_uint * len(vrs))(*vrs), len(vrs), out, n) == OK
        return list(out)

    def set_reals(self, c, vrs, values):
        assert self.call("setReal", c, (c_uint * len(vrs))(*vrs), len(vrs), (c_double * len(values))(*values),
                         len(values)) == OK

    def set_args(self, c, vr, values):
        return (c, (c_uint * 1)(vr), 1, (c_double * len(values))(*values), len(values))

    def get_args(self, c, vr, n):
        return (c, (c_uint * 1)(vr), 1, (c_double * n)(), n)

    def doStep(self, c, t, h, no_set):
        flags = [c_bool(True), c_bool(True), c_bool(True)]
        last = c_double(-1.0)
        status = self.fmi3DoStep(c, t, h, bool(no_set), *(byref(f) for f in flags), byref(last))
        self.last_step = ([f.value for f in flags], last.value)
        return status

    def do_step(self, c, t, h):
        return self.call("doStep", c, t, h, True)

    def set_debug(self, c, on, categories):
        array = (c_char_p * len(categories))(*[s.encode() for s in categories]) if categories else None
        return self.call("setDebugLogging", c, bool(on), len(categories), array)


# --------------------------------------------------------------------------------------------------- tests
def test_instantiation_refusals(fmu):
    """A wrong GUID / instantiation token, an empty instance name or a wrong interface type: no instance (NULL)
    and an Error message."""
    assert not fmu.instantiate(token="{not-the-token %s %n}")
    status, _, text = fmu.messages[-1]
    assert status == ERROR and text and not text.startswith("<not printf-safe"), text
    for name in (b"", None):                     # FMI: the instance name must be a non-empty string
        before = len(fmu.messages)
        assert not fmu.instantiate(name=name)
        status, _, text = fmu.last()
        assert len(fmu.messages) > before and status == ERROR and "instance name must not be empty" in text, text
    if fmu.version == 2:
        before = len(fmu.messages)
        assert not fmu.instantiate(fmu_type=0)
        assert len(fmu.messages) > before and fmu.messages[-1][0] == ERROR
    c = fmu.instantiate()
    assert c
    fmu.free(c)


@fmi3_only
def test_event_mode_used_is_refused(fmu):
    """hasEventMode = false, so eventModeUsed = true fails fmi3InstantiateCoSimulation with a message."""
    assert not fmu.md.coSimulation.hasEventMode
    before = len(fmu.messages)
    assert not fmu.instantiate(event_mode=True)
    assert len(fmu.messages) > before
    status, category, text = fmu.messages[-1]
    assert status == ERROR and category == "logStatusError"
    assert "fmi3InstantiateCoSimulation" in text and "event mode" in text and "hasEventMode" in text, text
    c = fmu.instantiate(event_mode=False)
    assert c
    fmu.free(c)


def test_state_machine(fmu):
    """Calls in the wrong state are refused with Error and a message; the instance stays usable."""
    c = fmu.instantiate()
    try:
        fmu.refused("doStep", c, 0.0, fmu.step, 1, contains=("DoStep",))           # instantiated
        fmu.refused("exitInit", c, contains=("ExitInitializationMode",))
        fmu.refused("terminate", c, contains=("Terminate",))
        assert fmu.enter_init(c) == OK
        fmu.refused("doStep", c, 0.0, fmu.step, 1, contains=("DoStep",))           # initialization mode
        fmu.refused("terminate", c, contains=("Terminate",))
        if fmu.version == 2:
            fmu.refused("fmi2SetupExperiment", c, 0, 0.0, 0.0, 0, 0.0, contains=("fmi2SetupExperiment",))
        before = len(fmu.messages)
        assert fmu.enter_init(c) == ERROR and len(fmu.messages) > before           # twice
        assert fmu.call("exitInit", c) == OK
        fmu.refused("exitInit", c)                                                   # twice
        for p in fmu.fixed[:3]:                                                      # a fixed parameter, now
            n = fmu.count(p)
            value = fmu.get_reals(c, [p.valueReference], n)
            fmu.refused("setReal", *fmu.set_args(c, p.valueReference, value),
                        contains=("fixed parameter", p.name.split("[")[0]))
        assert fmu.do_step(c, 0.0, fmu.step) == OK
        assert fmu.call("terminate", c) == OK
        # after terminate: no step, no set, no second terminate, no initialisation; reading is allowed
        fmu.refused("doStep", c, fmu.step, fmu.step, 1, contains=("after terminate",))
        u = fmu.inputs[0]
        fmu.refused("setReal", *fmu.set_args(c, u.valueReference, [0.0] * fmu.count(u)))
        fmu.refused("terminate", c)
        before = len(fmu.messages)
        assert fmu.enter_init(c) == ERROR and len(fmu.messages) > before
        fmu.outputs_bits(c)
        # reset: back to instantiated, a whole run again
        assert fmu.call("reset", c) == OK
        fmu.initialise(c)
        assert fmu.do_step(c, 0.0, fmu.step) == OK
        assert fmu.call("terminate", c) == OK
    finally:
        fmu.free(c)


def test_statuses(fmu):
    """doStep's status and what it reports; the status getters (FMI 2); unsupported calls fail with a message."""
    c = fmu.running()
    try:
        h = fmu.step
        for k in range(3):
            assert fmu.do_step(c, k * h, h) == OK
        if fmu.version == 2:
            value, real = c_int(-1), c_double(-1.0)
            assert fmu.call("getRealStatus", c, 2, byref(real)) == OK and real.value == 3 * h  # LastSuccessfulTime
            assert fmu.call("getBooleanStatus", c, 3, byref(value)) == OK and value.value == 0  # fmi2Terminated
            assert fmu.call("getIntegerStatus", c, 0, byref(value)) == DISCARD
            fmu.refused("cancelStep", c)
            fmu.refused("fmi2SetTime", c, 0.0)
        else:
            flags, last = fmu.last_step
            assert flags == [False, False, False] and last == 3 * h
            fmu.refused("enterEventMode", c, contains=("fmi3EnterEventMode",))
            fmu.refused("enterStepMode", c, contains=("fmi3EnterStepMode",))
            fmu.refused("fmi3SetTime", c, 0.0)
        # a step that does not start where the last one ended, and a step <= 0
        fmu.refused("doStep", c, 0.0, h, 1)
        fmu.refused("doStep", c, 3 * h, 0.0, 1)
        assert fmu.do_step(c, 3 * h, h) == OK                                     # still usable
    finally:
        fmu.free(c)


@fmi2_only
def test_do_step_status_is_for_an_asynchronous_step_only(fmu):
    """fmi2GetStatus(fmi2DoStepStatus) and (fmi2PendingStatus): Discard with a message, value untouched: doStep
    never returned fmi2Pending (FMI 2.0: "Can be called when the fmi2DoStep function returned fmi2Pending" and
    "If a status is required which cannot be retrieved by the slave it returns fmi2Discard"); the same after an
    OK step, a refused step and a failed call of another function."""
    c = fmu.running()
    try:
        value = c_int(-1)
        for setup in ("fresh", "stepped", "refused step", "refused set"):
            if setup == "stepped":
                assert fmu.do_step(c, 0.0, fmu.step) == OK
            elif setup == "refused step":
                fmu.refused("doStep", c, 0.0, fmu.step, 1)
            elif setup == "refused set":
                fmu.refused("setReal", *fmu.set_args(c, BAD_VR, [0.0]))
            for kind in (0, 1):                                     # fmi2DoStepStatus, fmi2PendingStatus
                before = len(fmu.messages)
                assert fmu.call("getStatus", c, kind, byref(value)) == DISCARD, setup
                assert value.value == -1 and len(fmu.messages) > before, setup
                status, category, text = fmu.last()
                assert status == DISCARD and category == "logStatusDiscard" and "fmi2Pending" in text, text
    finally:
        fmu.free(c)


@fmi2_only
def test_status_getters_refuse_a_null_value_pointer(fmu):
    """Every fmi2Get*Status with value = NULL: Error and a message, no crash."""
    in_child(fmu, "_null_status_pointers")


def _null_status_pointers(fmu):
    c = fmu.running()
    assert fmu.do_step(c, 0.0, fmu.step) == OK
    fmu.getStringStatus = fmu.fn("fmi2GetStringStatus", c_int, c_void_p, c_int, POINTER(c_char_p))
    for name, kinds in (("getStatus", (0, 1, 2, 3)), ("getRealStatus", (2,)), ("getIntegerStatus", (0,)),
                        ("getBooleanStatus", (3,)), ("getStringStatus", (1,))):
        for kind in kinds:
            fmu.refused(name, c, kind, None, contains=("NULL",))
    assert fmu.do_step(c, fmu.step, fmu.step) == OK
    fmu.free(c)


@fmi3_only
def test_intermediate_variable_requests(fmu):
    """requiredIntermediateVariables names variables with intermediateUpdate = "true" (FMI 3.0: "All variables
    referenced in this set must be marked with the attribute intermediateUpdate"), and none of these FMUs has one
    (providesIntermediateUpdate = false): nRequiredIntermediateVariables > 0 fails instantiation with a message.
    earlyReturnAllowed and an intermediateUpdate callback are what the importer can handle: accepted, unused."""
    assert not fmu.md.coSimulation.providesIntermediateUpdate
    assert not any(getattr(v, "intermediateUpdate", False) for v in fmu.md.modelVariables)
    output = fmu.outputs[0].valueReference
    for kw in (dict(required=[output]), dict(required=[fmu.inputs[0].valueReference, output]),
               dict(required=None, n_required=1)):
        before = len(fmu.messages)
        assert not fmu.instantiate(**kw), kw
        assert len(fmu.messages) > before, kw
        status, category, text = fmu.last()
        assert status == ERROR and category == "logStatusError", text
        assert "fmi3InstantiateCoSimulation" in text and "requiredIntermediateVariables" in text, text
    calls = []
    callback = fmu.INTERMEDIATE(lambda *args: calls.append(args))
    c = fmu.instantiate(early_return=True, intermediate_update=callback)
    assert c
    try:
        fmu.initialise(c)
        assert fmu.do_step(c, 0.0, fmu.step) == OK
        flags, last = fmu.last_step
        assert flags == [False, False, False] and last == fmu.step             # no early return
        assert not calls                                                        # never called back
    finally:
        fmu.free(c)


def test_log_messages_are_text(fmu):
    """A message with printf specials arrives as its text: FMI 2 doubles every '%', FMI 3 passes it verbatim.

    The same text on every FMU: an unknown log category, named in the refusal."""
    c = fmu.instantiate()
    try:
        text = fmu.refused("setDebugLogging", c, 1, 1, (c_char_p * 1)(SPECIALS.encode()))
        assert text == f'fmi{fmu.version}SetDebugLogging: unknown log category "{SPECIALS}"'
    finally:
        fmu.free(c)


def test_log_categories(fmu):
    """The declared categories are accepted; an unknown one is refused with Error, naming it."""
    assert {"logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logAll"} <= set(
        fmu.categories)
    c = fmu.instantiate()
    try:
        assert fmu.set_debug(c, True, []) == OK
        for category in fmu.categories:
            assert fmu.set_debug(c, True, [category]) == OK, fmu.messages[-1:]
        assert fmu.set_debug(c, True, fmu.categories) == OK
        assert fmu.set_debug(c, False, fmu.categories) == OK
        fmu.refused("setDebugLogging", c, 1, 2, (c_char_p * 2)(b"logAll", b"logNoSuchThing"),
                    contains=('"logNoSuchThing"', "unknown log category"))
        fmu.refused("setDebugLogging", c, 1, 1, None)                       # n = 1, categories NULL
        fmu.initialise(c)                                                   # the instance is unharmed
    finally:
        fmu.free(c)


def test_unknown_value_reference(fmu):
    """An unknown value reference is refused by get and set with Error and a message naming it."""
    unknown = max(fmu.vrs) + 1
    c = fmu.running()
    try:
        for vr in (unknown, BAD_VR):
            assert vr not in fmu.vrs
            fmu.refused("getReal", *fmu.get_args(c, vr, 1), contains=(f"valueReference {vr}",))
            fmu.refused("setReal", *fmu.set_args(c, vr, [0.0]), contains=(f"valueReference {vr}",))
        assert fmu.do_step(c, 0.0, fmu.step) == OK
    finally:
        fmu.free(c)


def test_null_arrays(fmu):
    """get / set with NULL value references or values (and nvr > 0): Error and a message, no crash."""
    in_child(fmu, "_null_arrays")


def _null_arrays(fmu):
    c = fmu.running()
    u = fmu.inputs[0]
    n = fmu.count(u)
    for name in ("getReal", "setReal"):
        args = list(fmu.get_args(c, u.valueReference, n))
        fmu.refused(name, *[args[0], None, *args[2:]], contains=("NULL",))
        fmu.refused(name, *[*args[:3], None, *args[4:]], contains=("NULL",))
    assert fmu.do_step(c, 0.0, fmu.step) == OK
    fmu.free(c)


def test_state_round_trip(fmu):
    """getFMUstate / setFMUstate and serialize / deserialize give back the same run, bit for bit."""
    h, n = fmu.step, 5
    c = fmu.running()
    other = fmu.running()
    state, copy, again = c_void_p(), c_void_p(), c_void_p()
    try:
        for k in range(n):
            assert fmu.do_step(c, k * h, h) == OK
        assert fmu.call("getState", c, byref(state)) == OK and state.value
        size = c_size_t(0)
        assert fmu.call("stateSize", c, state, byref(size)) == OK and size.value > 0
        blob = (c_uint8 * size.value)()
        assert fmu.call("serialize", c, state, blob, size.value) == OK
        for k in range(n, 2 * n):
            assert fmu.do_step(c, k * h, h) == OK
        ahead = fmu.outputs_bits(c)
        assert fmu.call("setState", c, state) == OK                       # back, and the same steps again
        for k in range(n, 2 * n):
            assert fmu.do_step(c, k * h, h) == OK
        assert fmu.outputs_bits(c) == ahead
        # the bytes into a fresh state, set on another instance: the same run there
        assert fmu.call("deserialize", other, blob, size.value, byref(copy)) == OK and copy.value
        assert fmu.call("setState", other, copy) == OK
        assert fmu.call("getState", other, byref(again)) == OK
        blob2 = (c_uint8 * size.value)()
        assert fmu.call("serialize", other, again, blob2, size.value) == OK
        assert bytes(blob2) == bytes(blob)
        for k in range(n, 2 * n):
            assert fmu.do_step(other, k * h, h) == OK
        assert fmu.outputs_bits(other) == ahead
        # bytes that are not a state: refused
        fmu.refused("deserialize", other, blob, size.value - 1, byref(again))
        for s, owner in ((state, c), (copy, other), (again, other)):
            assert fmu.call("freeState", owner, byref(s)) == OK and not s.value
    finally:
        fmu.free(c)
        fmu.free(other)


def in_child(fmu, check: str):
    """Run the check ``check``(fmu) in a fresh interpreter of its own that loads the FMU again and ends as any
    process does (a normal exit, atexit handlers and library unloading included): a crash, during the check or
    at exit, fails the test instead of ending the session, and is never hidden."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[2]
    proc = subprocess.run([sys.executable, "-c", "from tests.native.test_fmi_conformance import child_main; child_main()",
                           str(fmu.folder), str(fmu.version), check], cwd=root, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode >= 0, f"the FMU crashed (signal {-proc.returncode})\n{proc.stderr[-8000:]}"
    assert proc.returncode == 0, proc.stderr[-8000:]


def child_main():
    """The child of :func:`in_child`: argv = folder, FMI version, check name."""
    import sys

    folder, version, check = sys.argv[1:4]
    fmu = (Fmi2 if version == "2" else Fmi3)(Path(folder))
    globals()[check](fmu)


def test_state_null_pointers(fmu):
    """NULL where a state, a state pointer, a size pointer or the bytes belong: Error and a message, no crash."""
    in_child(fmu, "_null_pointers")


def _null_pointers(fmu):
    c = fmu.running()
    state = c_void_p()
    try:
        assert fmu.call("getState", c, byref(state)) == OK
        size = c_size_t(0)
        assert fmu.call("stateSize", c, state, byref(size)) == OK
        blob = (c_uint8 * size.value)()
        assert fmu.call("serialize", c, state, blob, size.value) == OK
        fmu.refused("getState", c, None)
        fmu.refused("setState", c, None)
        fmu.refused("stateSize", c, state, None)
        fmu.refused("serialize", c, None, blob, size.value)
        fmu.refused("serialize", c, state, None, size.value)
        fmu.refused("deserialize", c, blob, size.value, None)
        other = c_void_p()
        fmu.refused("deserialize", c, None, size.value, byref(other))
        assert not other.value
        assert fmu.call("freeState", c, byref(state)) == OK and not state.value
        assert fmu.call("freeState", c, byref(state)) == OK      # a NULL state: "the call is ignored"
        assert fmu.do_step(c, 0.0, fmu.step) == OK
    finally:
        fmu.free(c)


def test_a_state_of_another_fmu_is_refused(fmu, other_fmu):
    """The saved state names the FMU it belongs to: setFMUstate, serialize and getFMUstate (overwriting) refuse a
    state that is not one of this FMU, deserialize refuses bytes that are not; this FMU's own are accepted."""
    c = fmu.running()
    state, blank = c_void_p(), (c_uint8 * 65536)()                 # zeros: no FMU's state
    try:
        assert fmu.call("getState", c, byref(state)) == OK
        size = c_size_t(0)
        assert fmu.call("stateSize", c, state, byref(size)) == OK
        blob = (c_uint8 * size.value)()
        assert fmu.call("serialize", c, state, blob, size.value) == OK
        foreign = c_void_p(ctypes.addressof(blank))
        fmu.refused("setState", c, foreign, contains=("not a state of this FMU",))
        fmu.refused("serialize", c, foreign, blob, size.value, contains=("not a state of this FMU",))
        fmu.refused("getState", c, byref(foreign), contains=("not a state of this FMU",))
        forged = (c_uint8 * size.value)(*blob)
        forged[0] ^= 0xFF                                           # the tag is the first thing in the bytes
        copy = c_void_p()
        fmu.refused("deserialize", c, forged, size.value, byref(copy), contains=("not a", "state of this FMU"))
        assert not copy.value
        if other_fmu is not None:                                   # a real state of another FMU
            o = other_fmu.running()
            theirs = c_void_p()
            try:
                assert other_fmu.call("getState", o, byref(theirs)) == OK
                fmu.refused("setState", c, theirs, contains=("not a state of this FMU",))
                their_size = c_size_t(0)
                assert other_fmu.call("stateSize", o, theirs, byref(their_size)) == OK
                their_blob = (c_uint8 * their_size.value)()
                assert other_fmu.call("serialize", o, theirs, their_blob, their_size.value) == OK
                fmu.refused("deserialize", c, their_blob, their_size.value, byref(copy))
                assert not copy.value
                assert other_fmu.call("freeState", o, byref(theirs)) == OK
            finally:
                other_fmu.free(o)
        assert fmu.call("deserialize", c, blob, size.value, byref(copy)) == OK and copy.value   # its own: fine
        assert fmu.call("setState", c, copy) == OK
        assert fmu.do_step(c, 0.0, fmu.step) == OK
        for s in (state, copy):
            assert fmu.call("freeState", c, byref(s)) == OK
    finally:
        fmu.free(c)


def test_freeing_a_null_state_is_ignored(fmu):
    """freeFMUstate with *state == NULL or state == NULL: OK, nothing happens (FMI 2.0 fmi2FreeFMUstate and FMI
    3.0 fmi3FreeFMUState: "If a null pointer is provided, the call is ignored")."""
    in_child(fmu, "_free_null_states")


def _free_null_states(fmu):
    c = fmu.running()
    empty = c_void_p()
    assert fmu.call("freeState", c, byref(empty)) == OK and not empty.value
    assert fmu.call("freeState", c, None) == OK
    assert fmu.do_step(c, 0.0, fmu.step) == OK
    fmu.free(c)


def test_both_builders_share_one_flag_set():
    """The controllers' builder (pcvg_fmu.fmi.ccompiler) and the plants' (plant_models.native.build) compile
    with the same flags, warnings included: written in both (neither package imports the other), kept equal here."""
    from pcvg_fmu.fmi.ccompiler import CFLAGS as CONTROLLER_CFLAGS
    from plant_models.native.build import CFLAGS as PLANT_CFLAGS

    assert CONTROLLER_CFLAGS == PLANT_CFLAGS
    for flag in ("-std=c99", "-pedantic", "-Wall", "-Wextra", "-ffp-contract=off", "-fno-fast-math",
                 "-fvisibility=hidden"):
        assert flag in PLANT_CFLAGS, flag
