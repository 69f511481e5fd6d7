"""The master's macro steps in C (``pcvg_fmu/native/stepper.c``), for loops made of FMI 2 FMUs only.

:meth:`pcvg_fmu.fmi.master.Cosimulation.run` hands a block of steps to :func:`run_block` when every
participant is an FMU whose library fmpy loaded (no Python block), the C compiler was there to build the
stepper once per machine, and ``PCVG_MASTER_STEPPER`` is not ``0``.  The C function makes the calls
:meth:`Cosimulation.step` makes, in the same order and with the same doubles (the Python reference is
evaluated here, step by step, before the block), so the rows are the same bit for bit; what it saves is
the interpreter's time between FMI calls, which dominates a loop of native FMUs.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
from ctypes import POINTER, c_double, c_int, c_long, c_uint, c_void_p
from pathlib import Path

__all__ = ["available", "Stepper", "ENV"]

#: ``PCVG_MASTER_STEPPER=0`` keeps every step in Python (to compare, or to debug).
ENV = "PCVG_MASTER_STEPPER"
SOURCE = Path(__file__).resolve().parent.parent / "native" / "stepper.c"
_CALLS = {1: "setReal", 2: "doStep", 3: "getReal", 4: "getBoolean"}
_LIB: list = []          # [CDLL or None], once per process


class _Stage(ctypes.Structure):
    _fields_ = [("component", c_void_p), ("set_real", c_void_p), ("get_real", c_void_p), ("get_boolean", c_void_p),
                ("do_step", c_void_p), ("sampled", c_int), ("n_in", c_int), ("in_vrs", POINTER(c_uint)),
                ("in_src", POINTER(c_int)), ("in_off", POINTER(c_double)), ("ref_target", c_int),
                ("n_real", c_int), ("real_vrs", POINTER(c_uint)), ("n_bool", c_int), ("bool_vrs", POINTER(c_uint)),
                ("bool_buf", POINTER(c_int)), ("base", c_int), ("in_buf", POINTER(c_double)),
                ("staged", POINTER(c_double))]


def cache_dir() -> Path:
    """Where the compiled stepper is kept: ``$PCVG_CACHE_DIR``, else ``$XDG_CACHE_HOME/pcvg-fmu`` or
    ``~/.cache/pcvg-fmu`` (a build product, remade when its source changes)."""
    if os.environ.get("PCVG_CACHE_DIR"):
        return Path(os.environ["PCVG_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "pcvg-fmu"


def _library():
    """The compiled stepper (built into :func:`cache_dir` once per source version), or None."""
    if _LIB:
        return _LIB[0]
    lib = None
    try:
        from .ccompiler import compile_shared, find_compiler

        if find_compiler() is not None and SOURCE.is_file():
            digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:16]
            path = cache_dir() / f"stepper_{digest}.so"
            if not path.is_file():
                path.parent.mkdir(parents=True, exist_ok=True)
                partial = path.with_name(f"{path.name}.{os.getpid()}.partial")
                compile_shared([SOURCE], partial)
                os.replace(partial, path)          # atomic: a parallel process sees the old file or this one
            lib = ctypes.CDLL(str(path))
            fn = lib.pcvg_run_steps
            fn.restype = c_long
            fn.argtypes = [POINTER(_Stage), c_int, c_int, c_double, c_double, c_long, c_long, POINTER(c_double), c_int,
                           POINTER(c_double), POINTER(c_double), c_int, POINTER(c_int), c_int, POINTER(c_double),
                           POINTER(c_int), POINTER(c_int), POINTER(c_int)]
    except Exception:               # no compiler, a failed compile: the Python steps do the same work
        lib = None
    _LIB.append(lib)
    return lib


def available() -> bool:
    return os.environ.get(ENV, "1") != "0" and _library() is not None


def _address(fn) -> int:
    return ctypes.cast(fn, c_void_p).value


def _array(ctype, values):
    values = list(values)
    return (ctype * max(1, len(values)))(*values)


class Stepper:
    """The C view of one planned :class:`~pcvg_fmu.fmi.master.Cosimulation` (built at its first run)."""

    def __init__(self, sim):
        self.sim = sim
        self.names = [inst.name for inst, _, _ in sim._stages]
        self.base, base = {}, 0
        for name in self.names:
            self.base[name] = base
            base += len(sim._read_vrs[name]) + len(sim._read_bools[name])
        self.n_pool = base
        self.pool = (c_double * max(1, base))()
        self.snap = (c_double * max(1, base))()
        self.n_ref = len(sim._ref_vrs) if sim.reference is not None else 0
        self.keep = []                 # every ctypes array the structures point to
        self.stages = (_Stage * len(self.names))()
        for k, (inst, in_vrs, sources) in enumerate(sim._stages):
            dll = inst.slave.dll
            ref_target = sim.reference is not None and inst.name == sim.reference_target
            vrs = list(in_vrs) + (list(sim._ref_vrs) if ref_target else [])
            arrays = dict(in_vrs=_array(c_uint, vrs),
                          in_src=_array(c_int, [self.base[sf] + sim._pos[sf][vr] for sf, vr, _ in sources]),
                          in_off=_array(c_double, [off for _, _, off in sources]),
                          real_vrs=_array(c_uint, sim._read_vrs[inst.name]),
                          bool_vrs=_array(c_uint, sim._read_bools[inst.name]),
                          bool_buf=_array(c_int, [0] * len(sim._read_bools[inst.name])),
                          in_buf=_array(c_double, [0.0] * len(vrs)), staged=_array(c_double, [0.0] * len(in_vrs)))
            self.keep.append(arrays)
            st = self.stages[k]
            st.component = inst.slave.component
            st.set_real, st.get_real = _address(dll.fmi2SetReal), _address(dll.fmi2GetReal)
            st.get_boolean, st.do_step = _address(dll.fmi2GetBoolean), _address(dll.fmi2DoStep)
            st.sampled, st.n_in, st.ref_target = int(inst.sampled), len(in_vrs), int(ref_target)
            st.n_real, st.n_bool = len(sim._read_vrs[inst.name]), len(sim._read_bools[inst.name])
            st.base = self.base[inst.name]
            for field, arr in arrays.items():
                setattr(st, field, ctypes.cast(arr, POINTER(arr._type_)))
        self.rec = _array(c_int, [self.base[f] + i for f, i in sim._rec_index])
        self.n_rec = len(sim._rec_index)
        self.fail = (c_int(), c_int(), c_int())

    def run_block(self, k0: int, steps: int, out):
        """Steps k0 .. k0 + steps - 1 into ``out`` (steps x columns); returns (steps done, failure or None).

        The failure is ``(instance, FMI function name, status)``; the pool and snapshot are written back to
        the Cosimulation either way, as its Python steps would have left them.
        """
        import numpy as np

        sim = self.sim
        for name in self.names:
            b = self.base[name]
            self.pool[b:b + len(sim._values[name])] = list(sim._values[name])
            snap = sim._snap.get(name)
            if snap is not None:
                self.snap[b:b + len(snap)] = list(snap)
        start, h = sim.start_time, sim.step_size
        ref = np.zeros((steps, max(1, self.n_ref)))
        if self.n_ref:
            for j in range(steps):
                q, dq, ddq = sim.reference.evaluate(start + (k0 + j) * h - start)
                ref[j, :] = [*q, *dq, *ddq]
        ref = np.ascontiguousarray(ref)
        rows = np.empty((steps, 1 + self.n_ref + self.n_rec))
        stage, call, status = self.fail
        done = _library().pcvg_run_steps(
            self.stages, len(self.names), int(sim.order == "jacobi"), start, h, k0, steps,
            ref.ctypes.data_as(POINTER(c_double)), self.n_ref, self.pool, self.snap, self.n_pool, self.rec, self.n_rec,
            rows.ctypes.data_as(POINTER(c_double)), ctypes.byref(stage), ctypes.byref(call), ctypes.byref(status))
        out[:done] = rows[:done]
        for name in self.names:
            b = self.base[name]
            n = len(sim._read_vrs[name]) + len(sim._read_bools[name])
            sim._values[name] = self.pool[b:b + n]
            sim._snap[name] = self.snap[b:b + n]
        if done < steps:
            inst = sim._stages[stage.value][0]
            return done, (inst, _CALLS.get(call.value, "?"), status.value)
        return done, None
