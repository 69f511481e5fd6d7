"""The tests' one fmpy host: one FMU instance through plain fmpy (FMU2Slave / FMU3Slave), FMI 2 or 3.

Tests that need a loop use the master (:mod:`pcvg_fmu.fmi.master`); the conformance suite drives the binaries
through ctypes.  Everything else that holds a single instance holds an :class:`FmuHost`:

* its log: ``messages`` (status, text), ``last()``, ``log``.  FMI 2 messages come through the process's one
  logger (:mod:`pcvg_fmu.fmi.callbacks`: fmpy routes every FMI 2 message through one process-wide proxy, so a
  second logger of our own would miss them); FMI 3 ones through the instance's own callback;
* values by name: FMI 2 ScalarVariable names (``"q[1]"``); FMI 3 an array's name (``"q"``: all its values)
  or one element of it (``"q[1]"``, ``"M[2,3]"``), read and written through the whole array;
* calls that return the FMI status instead of raising (:meth:`status`, :meth:`try_step`), and the raw
  ``slave`` (fmpy's FMU2Slave / FMU3Slave) for everything else.
"""
from __future__ import annotations

import math
import shutil
import tempfile

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

__all__ = ["FmuHost", "status", "OK", "WARNING", "DISCARD", "ERROR", "FATAL"]

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4


def status(call, *args, **kwargs) -> int:
    """The FMI status of ``call(*args)`` (fmpy raises above warning)."""
    try:
        call(*args, **kwargs)
    except FMICallException as exc:
        return exc.status
    return OK


class FmuHost:
    """One instance of an FMU in fmpy, instantiated (not initialised).

    ``fmu``: the path of an .fmu (extracted into a temporary folder that :meth:`close` removes), or ``folder``
    and ``md``: an FMU already extracted and its model description.  ``token``: the GUID / instantiation token
    to hand over (default: the model description's).
    """

    def __init__(self, fmu=None, *, folder=None, md=None, name="instance", token=None, logging=True):
        from pcvg_fmu.fmi import callbacks

        if fmu is not None:
            md = read_model_description(str(fmu))
            folder = extract(str(fmu), unzipdir=tempfile.mkdtemp(prefix="pcvg_host_"))
            self._own_folder = folder
        else:
            self._own_folder = None
        self.md, self.folder = md, str(folder)
        self.fmi = 3 if md.fmiVersion.startswith("3") else 2
        self.var = {v.name: v for v in md.modelVariables}
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.size = {v.name: math.prod(int(d.start) for d in v.dimensions) if v.dimensions else 1
                     for v in md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.t = 0.0
        kw = dict(unzipDirectory=self.folder, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        if self.fmi == 2:
            from fmpy.fmi2 import FMU2Slave

            self._env = callbacks.register(self)
            self.callbacks = callbacks.structure(self._env)       # what a raw fmi2Instantiate may reuse
            self.slave = FMU2Slave(guid=token or md.guid, **kw)
            self.slave.instantiate(loggingOn=logging, callbacks=self.callbacks)
        else:
            from fmpy.fmi3 import FMU3Slave

            self._env = self.callbacks = None
            self.slave = FMU3Slave(guid=token or md.instantiationToken, **kw)
            self.slave.instantiate(loggingOn=logging, logMessage=self._log3)
        self.freed = False

    # -------------------------------------------------------------------------------------- the log
    def _log(self, instance_name, status, message) -> None:            # pcvg_fmu.fmi.callbacks' owner API
        self.messages.append((status, message.decode("utf-8", "replace") if message else ""))

    def _log3(self, env, status, category, message) -> None:
        self.messages.append((status, message.decode("utf-8", "replace") if message else ""))

    def last(self) -> str:
        """The last message's text ("" if none)."""
        return self.messages[-1][1] if self.messages else ""

    @property
    def log(self) -> str:
        return "\n".join(text for _, text in self.messages)

    # ------------------------------------------------------------------------------- life cycle
    status = staticmethod(status)

    def enter_init(self, start: float = 0.0) -> None:
        """setupExperiment + enterInitializationMode (FMI 2), enterInitializationMode (FMI 3), at ``start``."""
        if self.fmi == 2:
            self.slave.setupExperiment(startTime=start)
            self.slave.enterInitializationMode()
        else:
            self.slave.enterInitializationMode(startTime=start)
        self.t = start

    def init(self, params=None, start: float = 0.0):
        """Initialise with ``params`` ({name: value}) set in initialisation mode; raises if it is refused."""
        self.enter_init(start)
        self.set(params or {})
        self.slave.exitInitializationMode()
        return self

    def step(self, h: float = 1e-3) -> None:
        """doStep from the instance's time; raises if refused (the time then stays)."""
        self.slave.doStep(self.t, h)
        self.t += h

    def try_step(self, t: float, h: float) -> int:
        """doStep(t, h)'s status."""
        return status(self.slave.doStep, t, h)

    def record(self, signal, rows, outputs):
        """For k in ``rows``: set the inputs of row k of ``signal`` (a structured array with a ``time`` column
        and one column per input), step, read ``outputs``; the (len(rows), len(outputs)) array read."""
        inputs = [n for n in signal.dtype.names if n != "time"]
        record = np.empty((len(rows), len(outputs)))
        for j, k in enumerate(rows):
            self.set({n: float(signal[n][k]) for n in inputs})
            self.step()
            record[j] = self.get(outputs)
        return record

    def close(self, terminate: bool = True, free: bool = True) -> None:
        """terminate (``terminate``; a failed initialisation is freed, not terminated) and free (``free``; an
        instance that returned fmi2Fatal is not called again); remove the folder this host extracted."""
        if free and not self.freed:
            if terminate:
                status(self.slave.terminate)
            self.slave.freeInstance()
            self.freed = True
        if self._env is not None:                 # the callback structure: dropped, or kept if still in use
            from pcvg_fmu.fmi import callbacks

            callbacks.release(self._env, keep=not self.freed)
            self._env = None
        if self._own_folder is not None:
            shutil.rmtree(self._own_folder, ignore_errors=True)
            self._own_folder = None

    free = close

    # ----------------------------------------------------------------------------------- values
    def _element(self, name):
        """(array variable, flat position) of FMI 3 element name ``"q[2]"`` / ``"M[1,2]"``; (name, None) else."""
        if self.fmi == 2 or name in self.var:
            return name, None
        base, _, index = name.partition("[")
        idx = [int(k) - 1 for k in index.rstrip("]").split(",")]
        shape = [int(d.start) for d in self.var[base].dimensions]
        pos = 0
        for k, extent in zip(idx, shape):
            pos = pos * extent + k
        return base, pos

    def _read(self, base):
        var, count = self.var[base], self.size[base]
        if self.fmi == 2:
            got = self.slave.getBoolean([var.valueReference]) if var.type == "Boolean" else \
                self.slave.getReal([var.valueReference])
        elif var.type == "Boolean":
            got = self.slave.getBoolean([var.valueReference], nValues=count)
        else:
            got = self.slave.getFloat64([var.valueReference], nValues=count)
        return [float(x) for x in got]

    def get(self, names) -> list[float]:
        """The values of ``names`` (one name or several), flat and in order (an FMI 3 array: all its values)."""
        names = [names] if isinstance(names, str) else list(names)
        if self.fmi == 2 and all(self.var[n].type != "Boolean" for n in names):
            return list(self.slave.getReal([self.vr[n] for n in names]))
        out = []
        for name in names:
            base, pos = self._element(name)
            values = self._read(base)
            out += values if pos is None else [values[pos]]
        return out

    def joint(self, base) -> list[float]:
        """All values of the per-joint quantity ``base`` (FMI 2: ``base[1]``, ``base[2]``, ...; FMI 3: the
        array), or of a scalar."""
        if self.fmi == 3 or base in self.var:
            return self.get(base)
        names = []
        while f"{base}[{len(names) + 1}]" in self.var:
            names.append(f"{base}[{len(names) + 1}]")
        return self.get(names)

    def set_joint_inputs(self, q, q_ref, dq_ref, ddq_ref) -> None:
        """A controller's four per-joint inputs in one call."""
        values = [float(x) for x in (*q, *q_ref, *dq_ref, *ddq_ref)]
        bases = ("q", "q_ref", "dq_ref", "ddq_ref")
        if self.fmi == 2:
            self.slave.setReal([self.vr[f"{b}[{i}]"] for b in bases for i in range(1, len(q) + 1)], values)
        else:
            self.slave.setFloat64([self.vr[b] for b in bases], values)

    def set(self, values: dict) -> None:
        """Set {name: value}; an FMI 3 element is written through its whole array, an array name takes a list."""
        if not values:
            return
        if self.fmi == 2:
            self.slave.setReal([self.vr[k] for k in values], [float(v) for v in values.values()])
            return
        arrays: dict = {}
        for name, value in values.items():
            base, pos = self._element(name)
            if pos is None:
                arrays[base] = [float(v) for v in (value if hasattr(value, "__len__") else [value])]
            else:
                current = arrays.setdefault(base, self._read(base))
                current[pos] = float(value)
        self.slave.setFloat64([self.vr[b] for b in arrays], [v for vals in arrays.values() for v in vals])
