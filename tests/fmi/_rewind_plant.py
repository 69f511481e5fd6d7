"""A one-joint plant FMU for the rewind tests (issue 19): J ddq = sat(tau), built with pythonfmu into a folder.

Flavours (``flavour`` of :func:`build_plant`):

``"no-state"``       declares canGetAndSetFMUstate="false"; pythonfmu's binary still answers get/setFMUstate
                     with its default state (the variables' values), which does not hold the integrator's.
``"false-state"``    declares canGetAndSetFMUstate="true" with pythonfmu's default state: it does not restore.
``"good"``           declares it and restores its full state.
``"saturating"``     restores its state, but its drive saturates: tau_out = s tanh(tau / s), s = 6 N m (pulses
                     of 4, 8, 12 N m: a response far from linear in the amplitude).

Each build gets a unique module and class name (two FMUs bundling one module name in one process run
one copy).
"""
from __future__ import annotations

import importlib
import sys
import uuid
from pathlib import Path

INERTIA = 0.8

_SOURCE = '''
import math
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class {cls}(Fmi2Slave):
    author = "pcvg-fmu tests"
    description = "one-joint test plant, J = {J} kg m^2 ({flavour})"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._tau = 0.0
        self._q0 = 0.0
        self._dq0 = 0.0
        self._limit = 20.0
        self._x = [0.0, 0.0]          # the integrator's state: not a variable
        par = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        self.register_variable(Real("tau[1]", causality=Fmi2Causality.input, start=0.0,
                                    getter=lambda: self._tau, setter=self._set_tau))
        self.register_variable(Real("q[1]", causality=Fmi2Causality.output, getter=lambda: self._x[0]))
        self.register_variable(Real("dq[1]", causality=Fmi2Causality.output, getter=lambda: self._x[1]))
        self.register_variable(Real("q0[1]", start=0.0, getter=lambda: self._q0, setter=self._set_q0, **par))
        self.register_variable(Real("dq0[1]", start=0.0, getter=lambda: self._dq0, setter=self._set_dq0, **par))
        self.register_variable(Real("effort_limit[1]", start=20.0, getter=lambda: self._limit,
                                    setter=self._set_limit, **par))

    def _set_tau(self, v):
        self._tau = float(v)

    def _set_q0(self, v):
        self._q0 = float(v)

    def _set_dq0(self, v):
        self._dq0 = float(v)

    def _set_limit(self, v):
        self._limit = float(v)

    def exit_initialization_mode(self):
        self._x = [self._q0, self._dq0]

    def do_step(self, current_time, step_size):
        tau = self._tau
        if {saturation} > 0:
            tau = {saturation} * math.tanh(tau / {saturation})
        n = 10
        h = step_size / n
        for _ in range(n):
            self._x[1] += h * tau / {J}
            self._x[0] += h * self._x[1]
        return True
{state}
'''

_FULL_STATE = '''
    def _get_fmu_state(self):
        return {"x": list(self._x), "tau": self._tau, "q0": self._q0, "dq0": self._dq0, "limit": self._limit}

    def _set_fmu_state(self, state):
        self._x = [float(v) for v in state["x"]]
        self._tau, self._q0, self._dq0, self._limit = state["tau"], state["q0"], state["dq0"], state["limit"]
'''

FLAVOURS = {"no-state": (False, False, 0.0), "false-state": (True, False, 0.0), "good": (True, True, 0.0),
            "saturating": (True, True, 6.0)}


def build_plant(folder, flavour: str) -> Path:
    """Build the test plant of ``flavour`` into ``folder``; returns the FMU's path."""
    from pythonfmu.builder import FmuBuilder

    declares, restores, saturation = FLAVOURS[flavour]
    cls = f"RewindPlant{flavour.title().replace('-', '')}{uuid.uuid4().hex[:8]}"
    folder = Path(folder)
    src = folder / f"src_{cls}"
    src.mkdir(parents=True)
    script = src / f"{cls.lower()}_module.py"
    script.write_text(_SOURCE.format(cls=cls, J=INERTIA, flavour=flavour, saturation=saturation,
                                     state=_FULL_STATE if restores else ""), encoding="utf-8")
    before = set(sys.modules)
    sys.path.insert(0, str(src))
    try:
        importlib.invalidate_caches()
        fmu = FmuBuilder.build_FMU(script, dest=folder, canGetAndSetFMUstate=declares,
                                   canSerializeFMUstate=False, needsExecutionTool=True)
    finally:
        sys.path.remove(str(src))
        for name in set(sys.modules) - before:
            del sys.modules[name]
    return Path(fmu)
