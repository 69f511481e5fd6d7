"""What the plant FMUs of this package share: variable registration and the step/state plumbing.

A concrete slave sets ``self.p`` (parameters), ``self.u`` (inputs, name ->
list) and ``self.y`` (outputs, name -> list), registers its variables with
:meth:`PlantSlave._add`, and implements ``_make_arm()`` (build the model from
``self.p``; raise ValueError on a bad value) and ``_publish()`` (copy the
model's state to ``self.y``).  The model object must offer ``step(tau, dt,
tau_ext)``, ``get_state()`` and ``set_state(data)``.
"""
from __future__ import annotations

import math

from pythonfmu import Fmi2Slave, Real
from pythonfmu.enums import Fmi2Status

__all__ = ["PlantSlave"]

#: Objects handed to pythonfmu's binary when an initialisation failed: its error path releases the
#: instance, its class and its log queue twice (once in the handler, once on destruction).
_KEEP_AFTER_FAILURE: list = []


class PlantSlave(Fmi2Slave):
    """Base of the plant FMUs (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fmu_meta = {}
        self.arm = None
        self.t0 = 0.0

    def _add(self, name, causality, variability, unit, description, getter, setter=None, start=None,
             deps=None, init_deps=None):
        """Register a Real and record ``(unit, output dependencies, initial dependencies)`` for the build."""
        kw = dict(causality=causality, variability=variability, description=description, getter=getter, setter=setter)
        if start is not None:
            kw["start"] = start
        self.register_variable(Real(name, **kw), nested=False)
        self.fmu_meta[name] = dict(unit=unit, deps=deps, init_deps=init_deps, min=None, max=None)

    def _param_setter(self, key):
        return lambda v: self.p.__setitem__(key, float(v))

    @staticmethod
    def _item_setter(store, i):
        return lambda v: store.__setitem__(i, float(v))

    # ------------------------------------------------------------------ FMI
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.t0 = float(start_time or 0.0)

    def exit_initialization_mode(self):
        try:
            self.arm = self._make_arm()
        except ValueError as exc:
            # pythonfmu ignores this call's return value: raising is the only non-OK status (fmi2Fatal).
            # One extra reference each balances the double release on that path.
            self.log(f"invalid parameter: {exc}", Fmi2Status.error)
            _KEEP_AFTER_FAILURE.append((self, type(self), self.log_queue))
            raise
        self._publish()
        return True

    def do_step(self, current_time, step_size):
        if self.arm is None:
            self.log("doStep before a successful initialisation", Fmi2Status.error)
            return False
        for name, values in self.u.items():
            for i, v in enumerate(values):
                if not math.isfinite(v):
                    self.log(f"input {name}[{i + 1}] = {v} at t = {current_time:g} s must be finite", Fmi2Status.error)
                    return False
        try:
            self.arm.step(self.u["tau"], step_size, self.u["tau_ext"])
        except (ValueError, FloatingPointError) as exc:
            self.log(f"at t = {current_time:g} s: {exc}", Fmi2Status.error)
            return False
        self._publish()
        return True

    def _get_fmu_state(self):
        return {"p": dict(self.p), "u": {k: list(v) for k, v in self.u.items()},
                "y": {k: list(v) for k, v in self.y.items()},
                "arm": self.arm.get_state() if self.arm is not None else None, "t0": self.t0}

    def _set_fmu_state(self, state):
        self.p.update(state["p"])
        for store, saved in ((self.u, state["u"]), (self.y, state["y"])):
            for k, v in saved.items():
                store[k][:] = [float(x) for x in v]
        self.t0 = float(state["t0"])
        if state["arm"] is not None:
            if self.arm is None:
                self.arm = self._make_arm()
            self.arm.set_state(state["arm"])

    def _make_arm(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def _publish(self):  # pragma: no cover - abstract
        raise NotImplementedError
