"""A fixed-step co-simulation master on fmpy's FMU2Slave.

Usage::

    sim = Cosimulation(step_size=1e-3)
    sim.add_fmu("controller", "dist/fmus/PcvgPpcVgfeso2.fmu")
    sim.add_fmu("plant", "dist/fmus/TwoLinkArm.fmu")
    sim.connect("plant.q[1]", "controller.q[1]")
    sim.connect("controller.tau[1]", "plant.tau[1]")
    sim.set_reference(PaperTwoLinkReference(), "controller")
    sim.record(["plant.q[1]", "controller.tau[1]"])
    data = sim.run(10.0)            # numpy structured array: "time", "plant.q[1]", ...

Order of a macro step [t, t + h]
--------------------------------
``order="gauss-seidel"`` (default): the FMUs step one after the other in the
order they were added; each first takes its inputs from the outputs as they
are at that moment.  With the controller first, the controller samples q(t)
and the plant then integrates [t, t + h] with the torque sampled at t: a
zero-delay sample and hold, exactly the pure-Python loop of
:mod:`pcvg_fmu.simulation`.

``order="jacobi"``: every FMU takes its inputs from the outputs at the start
of the macro step, then all step (in parallel, in principle).  The plant then
integrates [t, t + h] with the torque computed at t - h: one communication
step of extra delay in the loop, which at h = Ts = 1 ms costs phase margin
and changes the results.

Recording
---------
A row at time t holds each *sampled* FMU's outputs as computed at the sample
t (read after its doStep from t: a controller's output is held from t on) and
each *continuous* FMU's outputs at t (read after its inputs at t are set and
before its doStep, so direct feedthrough, such as the plant's ``ddq`` from
``tau``, uses the inputs at t).  An FMU is sampled when it has a
``sample_period`` parameter, or when added with ``sampled=True``.

Python blocks
-------------
:meth:`Cosimulation.add_block` puts a Python function in the loop as one more
stage: ``fn(t, inputs) -> outputs`` with named inputs and outputs that
:meth:`~Cosimulation.connect` wires like an FMU's (``"ctrl.tau[1]"``).  It
takes its turn in the stepping order like an FMU that is sampled at t: in
Gauss-Seidel order a block added before the plant sees the plant's outputs
at t and its outputs reach the plant for [t, t + h].

Resources
---------
(The folders' lifetime is :mod:`pcvg_fmu.fmi.extraction`'s.)  Each FMU is extracted into its own temporary folder (``pcvg_<name>_*``, in
``$PCVG_EXTRACT_DIR`` if set),
which :meth:`Cosimulation.close` removes once the instance is freed, with the
``sys.path`` entry pythonfmu's binary added for it.  A folder that Python
modules were imported from stays until the interpreter exits: pythonfmu keeps
the first import of an FMU's bundled packages for the whole process, and
those may still read package data or import submodules from there.  That is
one folder per distinct FMU build, not per instantiation.  The logger handed
to the FMUs is one ctypes callback for the process; each Cosimulation has its
own callback structure, released at close once its FMUs are freed
(:mod:`pcvg_fmu.fmi.callbacks`).  FMU
states are checked: a freed state, or one of another Cosimulation, is refused
with :class:`ValueError` (an FMU would dereference a dangling pointer).

Errors
------
Any FMI status above warning stops the run with :class:`CosimError`, which
carries the FMU's name, the FMI function, the status and the FMU's own log
messages.  An FMU that failed is not called again (a second call after a
fatal status can crash the process).
"""
from __future__ import annotations

import math
import os
import re
import tempfile

from fmpy.fmi1 import FMICallException
from dataclasses import dataclass, field

import numpy as np

from . import callbacks, pythonfmu_exit
from .extraction import (EXTRACT_DIR_ENV, _EXTRACTED, _release_folder, _this_platform_only,  # noqa: F401
                         extracted_folders, extraction_root)
from ..progress import null_progress

__all__ = ["Cosimulation", "CosimError", "CosimState", "FmuInstance", "PythonBlock", "extracted_folders",
           "extraction_root", "EXTRACT_DIR_ENV"]

#: Recorded columns of a Python reference are named "<REFERENCE_PREFIX>.q_ref[i]" etc.
REFERENCE_PREFIX = "reference"

#: fmi2Error: from this status on an FMU is not called again.
FMI_ERROR = 3

class CosimState(dict):
    """What :meth:`Cosimulation.get_state` returns: a dict (``time``, ``k``, ``values``, ``fmus``,
    ``blocks``) that knows the Cosimulation it came from and whether it was freed."""

    __slots__ = ("owner", "serial", "freed")

    def __init__(self, data: dict, owner: int, serial: int):
        super().__init__(data)
        self.owner, self.serial, self.freed = owner, serial, False


_VAR = re.compile(r"^(?P<fmu>[A-Za-z_][A-Za-z0-9_]*)\.(?P<var>.+)$")


class CosimError(RuntimeError):
    """An FMU reported an error (or worse); the message includes the FMU's log."""

    def __init__(self, fmu: str, function: str, status: int, messages=(), time: float | None = None):
        label = {2: "discard", 3: "error", 4: "fatal"}.get(status, str(status))
        when = f" at t = {time:g} s" if time is not None else ""
        log = "; ".join(messages) if messages else "no log message"
        super().__init__(f"FMU '{fmu}': {function} returned {label}{when}: {log}")
        self.fmu, self.function, self.status, self.messages, self.time = fmu, function, status, list(messages), time
        self.partial = None


def _split(ref: str) -> tuple[str, str]:
    m = _VAR.match(ref)
    if not m:
        raise ValueError(f"{ref!r}: expected '<fmu>.<variable>', e.g. 'plant.q[1]'")
    return m.group("fmu"), m.group("var")


@dataclass
class FmuInstance:
    """One loaded FMU in the master."""

    name: str
    path: str
    model_description: object
    slave: object
    unzip_dir: str
    vr: dict
    causality: dict
    sampled: bool
    booleans: set = field(default_factory=set)
    messages: list = field(default_factory=list)
    failed: bool = False
    initialised: bool = False
    freed: bool = False
    #: The per-step calls without fmpy's per-call wrapping (:class:`_RawCalls`), set when the loop is planned.
    raw: object = None

    def value_reference(self, var: str) -> int:
        try:
            return self.vr[var]
        except KeyError:
            close = [v for v in self.vr if v.split("[")[0] == var.split("[")[0]][:6]
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise ValueError(f"FMU '{self.name}' has no variable {var!r}{hint}") from None


class _RawCalls:
    """The per-step FMI 2 calls of one FMU with ctypes arrays built once.

    fmpy's ``setReal``/``getReal``/``doStep`` build their ctypes arrays and check the status in Python on
    every call; the master's step calls the same library functions (whose argument types fmpy has set)
    directly, with arrays made when the loop is planned, and checks the status itself.  Semantics are the
    same: the values passed and read are the same doubles.
    """

    def __init__(self, slave, read_vrs, read_bools):
        from ctypes import c_double, c_int, c_uint

        dll = slave.dll
        self.comp = slave.component
        self._set_real, self._get_real = dll.fmi2SetReal, dll.fmi2GetReal
        self._get_boolean, self.do_step = dll.fmi2GetBoolean, dll.fmi2DoStep
        self._c_uint, self._c_double = c_uint, c_double
        self._reals = ((c_uint * len(read_vrs))(*read_vrs), len(read_vrs), (c_double * len(read_vrs))())
        self._bools = ((c_uint * len(read_bools))(*read_bools), len(read_bools), (c_int * len(read_bools))())
        self._sets = {}

    def set_real(self, key, vrs, values) -> int:
        entry = self._sets.get(key)
        if entry is None or entry[1] != len(vrs):
            entry = self._sets[key] = ((self._c_uint * len(vrs))(*vrs), len(vrs), (self._c_double * len(vrs))())
        arr, n, buf = entry
        buf[:] = values
        return self._set_real(self.comp, arr, n, buf)

    def get_real(self):
        arr, n, buf = self._reals
        return self._get_real(self.comp, arr, n, buf), buf[:]

    def get_boolean(self):
        arr, n, buf = self._bools
        return self._get_boolean(self.comp, arr, n, buf), [float(b) for b in buf]


@dataclass
class PythonBlock:
    """A Python function in the loop: ``fn(t, inputs: list[float]) -> outputs (n floats)``."""

    name: str
    fn: object
    inputs: tuple
    outputs: tuple
    sampled: bool = True
    failed: bool = False

    def __post_init__(self):
        # The master addresses a block's variables like an FMU's: a name -> "value reference" (its position).
        self.vr = {v: k for k, v in enumerate(self.outputs)}
        self.vr.update({v: len(self.outputs) + k for k, v in enumerate(self.inputs)})
        self.causality = {**{v: "output" for v in self.outputs}, **{v: "input" for v in self.inputs}}
        self.booleans = set()
        self.messages = []
        self.initialised = True

    def value_reference(self, var: str) -> int:
        try:
            return self.vr[var]
        except KeyError:
            raise ValueError(f"block '{self.name}' has no variable {var!r} (it has "
                             f"{', '.join(self.vr)})") from None


def _as_structured(table: np.ndarray, names) -> np.ndarray:
    out = np.empty(table.shape[0], dtype=[(c, float) for c in names])
    for j, c in enumerate(names):
        out[c] = table[:, j]
    return out


class Cosimulation:
    """Fixed-step master: FMUs, named connections, a reference, recording.

    Parameters
    ----------
    step_size : float
        Communication step (s).
    start_time : float
    order : {"gauss-seidel", "jacobi"}
    """

    def __init__(self, step_size: float, start_time: float = 0.0, order: str = "gauss-seidel"):
        if not (isinstance(step_size, (int, float)) and math.isfinite(step_size) and step_size > 0):
            raise ValueError(f"step_size = {step_size}: must be finite and > 0")
        if order not in ("gauss-seidel", "jacobi"):
            raise ValueError(f"order = {order!r}: must be 'gauss-seidel' or 'jacobi'")
        self.step_size = float(step_size)
        self.start_time = float(start_time)
        self.order = order
        self.fmus: dict[str, FmuInstance] = {}
        self.connections: list[tuple[str, str, str, str]] = []
        self.reference = None
        self.reference_target = None
        self.recorded: list[str] = []
        self.time = self.start_time
        self._k = 0
        self._tmpdirs = []
        self._callbacks = None
        self._env = callbacks.register(self)   # this Cosimulation's componentEnvironment for the logger
        self._states: dict = {}            # serial -> CosimState not yet freed
        self._closed = False
        self._initialised = False
        self._snap = {}
        self._offsets = {}
        self._pending_parameters = {}
        self._orphan_messages = []

    # ------------------------------------------------------------- building
    def add_fmu(self, name: str, path, parameters: dict | None = None, sampled: bool | None = None) -> FmuInstance:
        """Load an FMU under ``name`` and set its ``parameters`` (variable name -> value)."""
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", name):
            raise ValueError(f"FMU name {name!r}: use letters, digits and '_'")
        if name in self.fmus:
            raise ValueError(f"an FMU named {name!r} is already added")
        if name == REFERENCE_PREFIX:
            raise ValueError(f"the FMU name {name!r} is reserved for the columns of a Python reference")
        path = os.fspath(path)
        if not os.path.isfile(path):
            raise FileNotFoundError(f"no FMU file at {path} (build the FMUs with 'pcvg build')")
        md = read_model_description(path)
        if md.fmiVersion != "2.0":
            raise ValueError(f"{path}: an FMI {md.fmiVersion} FMU; this master runs FMI 2.0 co-simulation FMUs "
                             "(the native controllers have an FMI 2.0 twin, *_fmi2.fmu)")
        if md.coSimulation is None:
            raise ValueError(f"{path}: not a co-simulation FMU")
        if self._closed:
            raise ValueError("this Cosimulation is closed: make a new one")
        tmp = tempfile.mkdtemp(prefix=f"pcvg_{name}_", dir=extraction_root())
        _EXTRACTED.add(tmp)
        try:
            unzip = str(extract(path, unzipdir=tmp, include=_this_platform_only))
        except BaseException:
            _release_folder(tmp)
            raise
        if os.path.isfile(os.path.join(unzip, "resources", "slavemodule.txt")):
            pythonfmu_exit.install()     # its binary's PyState, released once before exit (issue 8)
        self._tmpdirs.append(tmp)
        vr = {v.name: v.valueReference for v in md.modelVariables if v.type in ("Real", "Boolean")}
        booleans = {v.valueReference for v in md.modelVariables if v.type == "Boolean"}
        causality = {v.name: v.causality for v in md.modelVariables}
        if sampled is None:
            sampled = "sample_period" in vr
        try:
            slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                              instanceName=name)
        except BaseException:
            self._tmpdirs.remove(tmp)
            _release_folder(tmp)
            raise
        inst = FmuInstance(name, path, md, slave, unzip, vr, causality, sampled, booleans)
        self.fmus[name] = inst
        try:
            self._call(inst, "instantiate", callbacks=self._logger_callbacks(), loggingOn=True)
        except CosimError:
            # No instance to free: a failed instantiation keeps nothing but its loaded library.
            del self.fmus[name]
            self._tmpdirs.remove(tmp)
            _release_folder(tmp)
            raise
        self._pending_parameters[name] = dict(parameters or {})
        for key in self._pending_parameters[name]:
            inst.value_reference(key)
        return inst

    def add_block(self, name: str, fn, inputs, outputs) -> PythonBlock:
        """Add a Python function to the loop: ``fn(t, inputs) -> outputs`` (lists of floats, in the given order).

        Connect to and from it by ``"<name>.<variable>"`` like an FMU; its
        outputs can be recorded.  An exception inside ``fn`` stops the run
        with a :class:`CosimError` naming the block.
        """
        if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", name):
            raise ValueError(f"block name {name!r}: use letters, digits and '_'")
        if name in self.fmus or name == REFERENCE_PREFIX:
            raise ValueError(f"the name {name!r} is already taken")
        if not callable(fn):
            raise TypeError(f"block {name!r}: fn must be callable")
        block = PythonBlock(name, fn, tuple(inputs), tuple(outputs))
        if len(set(block.inputs) | set(block.outputs)) != len(block.inputs) + len(block.outputs):
            raise ValueError(f"block {name!r}: variable names must be distinct")
        self.fmus[name] = block
        self._pending_parameters[name] = {}
        return block

    def _logger_callbacks(self):
        """This Cosimulation's callback structure: the process's logger, with this Cosimulation as environment."""
        if self._callbacks is None:
            self._callbacks = callbacks.structure(self._env)
        return self._callbacks

    def _log(self, instance_name, status, message) -> None:
        name = instance_name.decode("utf-8", "replace") if instance_name else "?"
        text = message.decode("utf-8", "replace") if message else ""
        inst = self.fmus.get(name)
        if inst is not None and not isinstance(inst, PythonBlock):
            inst.messages.append(text)
        elif status >= 2:
            self._orphan_messages.append(f"{name}: {text}")

    def connect(self, source: str, destination: str, offset: float = 0.0) -> None:
        """Connect an output to an input: ``connect("controller.tau[1]", "plant.tau[1]")``.

        ``offset`` is added on the way (destination = source + offset), e.g. to
        zero a joint's encoder at a home pose as a drive would.
        """
        sf, sv = _split(source)
        df, dv = _split(destination)
        for f in (sf, df):
            if f not in self.fmus:
                raise ValueError(f"no FMU named {f!r} (added: {', '.join(self.fmus) or 'none'})")
        self.fmus[sf].value_reference(sv)
        self.fmus[df].value_reference(dv)
        if self.fmus[df].causality.get(dv) != "input":
            raise ValueError(f"{destination}: not an input")
        if any((c[2], c[3]) == (df, dv) for c in self.connections):
            raise ValueError(f"{destination}: already connected")
        if not math.isfinite(offset):
            raise ValueError(f"offset = {offset}: must be finite")
        self.connections.append((sf, sv, df, dv))
        self._offsets[(df, dv)] = float(offset)

    def set_reference(self, reference, target: str, names=("q_ref", "dq_ref", "ddq_ref")) -> None:
        """Feed a Python reference (``evaluate(t) -> (q, dq, ddq)``) to ``target``'s inputs ``q_ref[i]`` etc."""
        if target not in self.fmus:
            raise ValueError(f"no FMU named {target!r}")
        n = reference.n_joints
        self._ref_vrs = [self.fmus[target].value_reference(f"{base}[{i + 1}]") for base in names for i in range(n)]
        self._ref_names = [f"{REFERENCE_PREFIX}.{base}[{i + 1}]" for base in names for i in range(n)]
        self.reference, self.reference_target = reference, target

    def record(self, signals) -> None:
        """Signals to record, as ``"<fmu>.<variable>"`` (``"plant.q[1]"``) or ``"<fmu>.*"`` for all its outputs."""
        for s in signals:
            f, v = _split(s)
            if f == REFERENCE_PREFIX:
                continue
            if f not in self.fmus:
                raise ValueError(f"no FMU named {f!r}")
            if v == "*":
                self.recorded += [f"{f}.{n}" for n, c in self.fmus[f].causality.items() if c == "output"]
            else:
                self.fmus[f].value_reference(v)
                self.recorded.append(s)

    # ------------------------------------------------------------ FMI calls
    def _call(self, inst: FmuInstance, function: str, *args, **kwargs):
        """Every FMI call of the master goes through here: any status above warning becomes a CosimError."""
        if inst.failed:
            raise CosimError(inst.name, function, 3, inst.messages + ["the FMU failed before; not called again"],
                             self.time)
        if inst.freed:
            raise ValueError(f"FMU '{inst.name}' was freed when its Cosimulation closed: {function} refused")
        try:
            return getattr(inst.slave, function)(*args, **kwargs)
        except FMICallException as exc:
            raise self._failure(inst, function, exc.status) from None
        except Exception as exc:
            if function != "instantiate":
                raise
            # fmpy reports a NULL instance with a plain Exception: the FMU's log (logging is on) says why
            inst.failed = True
            raise CosimError(inst.name, "fmi2Instantiate", FMI_ERROR,
                             inst.messages or [f"the FMU could not be instantiated ({exc})"]) from None

    def initialize(self) -> None:
        """setupExperiment, parameters, enter/exit initialisation mode for every FMU."""
        self._check_open("initialize")
        for name, inst in self.fmus.items():
            if isinstance(inst, PythonBlock):
                inst.values = [0.0] * (len(inst.outputs) + len(inst.inputs))
                continue
            self._call(inst, "setupExperiment", None, self.start_time)
            self._call(inst, "enterInitializationMode")
            params = self._pending_parameters.get(name, {})
            if params:
                self._call(inst, "setReal", [inst.vr[k] for k in params], [float(v) for v in params.values()])
            self._call(inst, "exitInitializationMode")
            inst.initialised = True
        self._plan()
        self._initialised = True

    def _plan(self) -> None:
        """Precompute, per FMU, which value references to read and write each step."""
        self._stages = []
        for name, inst in self.fmus.items():
            mine = [c for c in self.connections if c[2] == name]
            in_vrs = [inst.vr[dv] for _, _, _, dv in mine]
            sources = [(sf, self.fmus[sf].vr[sv], self._offsets[(df, dv)]) for sf, sv, df, dv in mine]
            self._stages.append((inst, in_vrs, sources))
        needed = {name: [] for name in self.fmus}
        for sf, sv, _, _ in self.connections:
            vr = self.fmus[sf].vr[sv]
            if vr not in needed[sf]:
                needed[sf].append(vr)
        for s in self.recorded:
            f, v = _split(s)
            vr = self.fmus[f].vr[v]
            if vr not in needed[f]:
                needed[f].append(vr)
        # Reals first, then Booleans (read as 0.0 / 1.0): one getReal and at most one getBoolean per read.
        for name, vrs in needed.items():
            bools = self.fmus[name].booleans
            needed[name] = [v for v in vrs if v not in bools] + [v for v in vrs if v in bools]
        self._read_vrs = {name: [v for v in vrs if v not in self.fmus[name].booleans] for name, vrs in needed.items()}
        self._read_bools = {name: [v for v in vrs if v in self.fmus[name].booleans] for name, vrs in needed.items()}
        self._pos = {name: {vr: k for k, vr in enumerate(vrs)} for name, vrs in needed.items()}
        self._stepper = None
        for name, inst in self.fmus.items():
            if not isinstance(inst, PythonBlock) and hasattr(inst.slave, "dll"):
                inst.raw = _RawCalls(inst.slave, self._read_vrs[name], self._read_bools[name])
        self._values = {}
        for inst in self.fmus.values():
            self._values[inst.name] = []
            self._read(inst)
        self._rec_index = []
        for s in self.recorded:
            f, v = _split(s)
            self._rec_index.append((f, self._pos[f][self.fmus[f].vr[v]]))

    def _inputs_for(self, sources):
        return [self._values[sf][self._pos[sf][vr]] + off for sf, vr, off in sources]

    def _read(self, inst):
        if isinstance(inst, PythonBlock):
            self._values[inst.name] = [inst.values[vr] for vr in self._read_vrs[inst.name]]
            return
        vrs, bools = self._read_vrs[inst.name], self._read_bools[inst.name]
        raw = inst.raw
        if raw is not None and not (inst.failed or inst.freed):
            values = []
            if vrs:
                status, values = raw.get_real()
                if status > 1:
                    raise self._failure(inst, "getReal", status)
            if bools:
                status, flags = raw.get_boolean()
                if status > 1:
                    raise self._failure(inst, "getBoolean", status)
                values = values + flags
            self._values[inst.name] = values
            return
        if bools:
            values = self._call(inst, "getReal", vrs) if vrs else []
            self._values[inst.name] = list(values) + [float(b) for b in self._call(inst, "getBoolean", bools)]
        elif vrs:
            self._values[inst.name] = self._call(inst, "getReal", vrs)

    def step(self) -> list[float]:
        """One macro step from ``self.time``; returns the recorded row for that time."""
        t, h = self.time, self.step_size
        ref_values = None
        if self.reference is not None:
            q, dq, ddq = self.reference.evaluate(t - self.start_time)
            ref_values = [*q, *dq, *ddq]
        jacobi = self.order == "jacobi"
        if jacobi:
            staged = [(inst, in_vrs, self._inputs_for(sources)) for inst, in_vrs, sources in self._stages]
        for k, (inst, in_vrs, sources) in enumerate(self._stages):
            values = staged[k][2] if jacobi else self._inputs_for(sources)
            if ref_values is not None and inst.name == self.reference_target:
                in_vrs, values = in_vrs + self._ref_vrs, values + ref_values     # one setReal for both
            if isinstance(inst, PythonBlock):
                self._run_block(inst, t, in_vrs, values)
                self._read(inst)
                self._snap[inst.name] = self._values[inst.name]
                continue
            raw = inst.raw if not (inst.failed or inst.freed) else None
            if in_vrs:
                if raw is not None:
                    status = raw.set_real(k, in_vrs, values)
                    if status > 1:
                        raise self._failure(inst, "setReal", status)
                else:
                    self._call(inst, "setReal", in_vrs, values)
            if not inst.sampled:
                self._read(inst)
                row_values = self._values[inst.name]
                self._do_step(inst, raw, t, h)
                self._read(inst)
                self._snap[inst.name] = row_values
            else:
                self._do_step(inst, raw, t, h)
                self._read(inst)
                self._snap[inst.name] = self._values[inst.name]
        row = [t] + (ref_values or []) + [self._snap[f][i] for f, i in self._rec_index]
        self._k += 1
        self.time = self.start_time + self._k * h
        return row

    def _do_step(self, inst, raw, t, h) -> None:
        if raw is None:
            self._call(inst, "doStep", t, h)
            return
        status = raw.do_step(raw.comp, t, h, 1)
        if status > 1:
            raise self._failure(inst, "doStep", status)

    def _failure(self, inst, function, status) -> CosimError:
        """The one status checker's verdict on a status above warning, whichever path made the call (fmpy's
        calls in :meth:`_call`, the raw calls of :class:`_RawCalls`, the C stepper): the FMU is not called again
        after an error or a fatal (a discard is recoverable), and the error names it, the function, the status,
        its log and the time."""
        inst.failed = status >= FMI_ERROR
        return CosimError(inst.name, function, status, inst.messages, self.time)

    def get(self, name: str, variables) -> list[float]:
        """Current values of ``name``'s Real ``variables`` (through the status checker)."""
        inst = self.fmus[name]
        vrs = [inst.value_reference(v) for v in variables]
        if isinstance(inst, PythonBlock):
            return [inst.values[vr] for vr in vrs]
        return list(self._call(inst, "getReal", vrs))

    def _run_block(self, block, t, in_vrs, values) -> None:
        for vr, v in zip(in_vrs, values):
            block.values[vr] = v
        n_out = len(block.outputs)
        try:
            out = [float(v) for v in block.fn(t, block.values[n_out:])]
        except Exception as exc:
            block.failed = True
            raise CosimError(block.name, "block", 3, [f"{type(exc).__name__}: {exc}"], t) from exc
        if len(out) != n_out:
            block.failed = True
            raise CosimError(block.name, "block", 3, [f"returned {len(out)} values, expected {n_out}"], t)
        block.values[:n_out] = out

    def columns(self) -> list[str]:
        return ["time"] + (list(self._ref_names) if self.reference is not None else []) + list(self.recorded)

    def run(self, stop_time: float, progress=None, label: str = "co-simulation") -> np.ndarray:
        """Step from the current time to ``stop_time``; returns the recorded rows as a structured array.

        Rows are at the communication points t0, t0 + h, ..., the last one before ``stop_time``.
        """
        self._check_open("run")
        if not self._initialised:
            self.initialize()
        n = int(round((stop_time - self.time) / self.step_size))
        if n < 1:
            raise ValueError(f"stop_time = {stop_time}: must be at least one step after t = {self.time}")
        names = self.columns()
        table = np.empty((n, len(names)))
        progress = progress or null_progress
        stepper = self._c_stepper()
        if stepper is not None:
            return self._run_in_c(stepper, n, names, table, progress, label)
        k = 0
        try:
            with progress(n, label) as bar:
                for k in range(n):
                    table[k] = self.step()
                    if not k % 100:
                        bar.update(k)
                k = n
        except CosimError as exc:
            exc.partial = _as_structured(table[:k], names)    # the rows before the failure
            raise
        return _as_structured(table, names)

    #: Steps per block handed to the C stepper (between two progress updates).
    C_BLOCK = 1000

    def _c_stepper(self):
        """The C stepper of this loop (:mod:`.stepper`) if every participant is an FMI 2 FMU it can call."""
        cached = getattr(self, "_stepper", None)
        if cached is not None:
            return cached
        from . import stepper

        if not self.fmus or not stepper.available():
            return None
        if any(isinstance(i, PythonBlock) or i.raw is None or i.failed or i.freed for i in self.fmus.values()):
            return None
        self._stepper = stepper.Stepper(self)
        return self._stepper

    def _run_in_c(self, stepper, n, names, table, progress, label):
        k = 0
        with progress(n, label) as bar:
            while k < n:
                block = min(self.C_BLOCK, n - k)
                done, failure = stepper.run_block(self._k, block, table[k:k + block])
                k += done
                self._k += done
                self.time = self.start_time + self._k * self.step_size
                if failure is not None:
                    exc = self._failure(*failure)
                    exc.partial = _as_structured(table[:k], names)
                    raise exc
                bar.update(k)
        return _as_structured(table, names)

    # ----------------------------------------------------------- FMU state
    def get_state(self) -> CosimState:
        """Every FMU's FMU state plus the master's own (time, cached values).

        Free it with :meth:`free_state` when no longer needed (close frees the
        ones left).  Only this Cosimulation can restore it, and only until freed.
        """
        self._check_open("get_state")
        fmus = {}
        try:
            for name, inst in self.fmus.items():
                if not isinstance(inst, PythonBlock):
                    fmus[name] = self._call(inst, "getFMUstate")
        except Exception:
            for name, fmu_state in fmus.items():      # the states already taken
                try:
                    self._call(self.fmus[name], "freeFMUstate", fmu_state)
                except Exception:
                    pass
            raise
        state = CosimState({"time": self.time, "k": self._k, "values": {k: list(v) for k, v in self._values.items()},
                            "fmus": fmus,
                            "blocks": {name: list(b.values) for name, b in self.fmus.items()
                                       if isinstance(b, PythonBlock)}},
                           owner=self._env, serial=callbacks.next_serial())
        self._states[state.serial] = state
        return state

    def _check_open(self, function: str) -> None:
        if self._closed:
            raise ValueError(f"{function}: this Cosimulation is closed")

    def _check_state(self, state, function: str) -> None:
        """Refuse a state the FMUs cannot take: freed, of another Cosimulation, or not a state at all."""
        self._check_open(function)
        if not isinstance(state, CosimState):
            raise ValueError(f"{function}: expected a state from get_state(), got {type(state).__name__}")
        if state.owner != self._env:
            raise ValueError(f"{function}: state #{state.serial} belongs to another Cosimulation")
        if state.freed or state.serial not in self._states:
            raise ValueError(f"{function}: state #{state.serial} (t = {state['time']:g} s) was freed "
                             "by free_state or close")

    def set_state(self, state: CosimState) -> None:
        """Restore a state from :meth:`get_state` (ValueError if freed or of another Cosimulation)."""
        self._check_state(state, "set_state")
        for name, inst in self.fmus.items():
            if isinstance(inst, PythonBlock):
                inst.values[:] = state["blocks"][name]
                continue
            self._call(inst, "setFMUstate", state["fmus"][name])
        self.time, self._k = state["time"], state["k"]
        self._values = {k: list(v) for k, v in state["values"].items()}

    def free_state(self, state: CosimState) -> None:
        """Free the FMU states of ``state``; it cannot be restored afterwards."""
        self._check_state(state, "free_state")
        state.freed = True
        del self._states[state.serial]
        for name, fmu_state in state["fmus"].items():
            self._call(self.fmus[name], "freeFMUstate", fmu_state)

    # ------------------------------------------------------------- closing
    def close(self) -> None:
        """Free the states left, terminate and free every FMU that has not failed; remove the extracted files.

        Every FMU is closed even if one fails to; the failures are then raised
        together as one :class:`CosimError` (a failed FMU is left alone: a
        further call may crash it).  Each FMU's folder is removed unless modules
        were imported from it (then at exit; see the module docstring).  A
        closed Cosimulation refuses further use with :class:`ValueError`.
        """
        errors = []
        for state in list(self._states.values()):          # states left: free them while the FMUs live
            state.freed = True
            for name, fmu_state in state["fmus"].items():
                inst = self.fmus.get(name)
                if inst is not None and not inst.failed:
                    try:
                        self._call(inst, "freeFMUstate", fmu_state)
                    except Exception:
                        pass
        self._states.clear()
        keep_callbacks = False
        for inst in self.fmus.values():
            if isinstance(inst, PythonBlock):
                continue
            if not inst.failed:
                for function in (("terminate", "freeInstance") if inst.initialised else ("freeInstance",)):
                    try:
                        self._call(inst, function)
                    except CosimError as exc:
                        errors.append(exc)
                        break
                else:
                    inst.freed = True
            # fmpy's freeInstance also unloads the library; a failed or unfreed instance keeps its
            # library loaded and may still hold the callback structure.
            keep_callbacks = keep_callbacks or not inst.freed
            if inst.unzip_dir in self._tmpdirs:
                self._tmpdirs.remove(inst.unzip_dir)
                _release_folder(inst.unzip_dir)
        self.fmus.clear()
        self._closed = True
        for tmp in self._tmpdirs:          # none expected: every folder belongs to an instance
            _release_folder(tmp)
        self._tmpdirs.clear()
        callbacks.release(self._env, keep=keep_callbacks)
        self._callbacks = None
        if errors:
            first = errors[0]
            raise CosimError(first.fmu, first.function, first.status,
                             [str(e) for e in errors], first.time)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        try:
            self.close()
        except CosimError:
            if exc_type is None:
                raise          # a clean run whose FMUs failed to close: say so
            # otherwise the run's own error is the one to see
        return False
