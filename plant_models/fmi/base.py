"""What the plant FMUs of this package share: variable registration and the step/state plumbing.

A concrete slave sets ``UNITS`` (unit name -> base-unit exponents),
``self.p`` (parameters), ``self.u`` (inputs, name -> list) and ``self.y``
(outputs, name -> list), registers its variables with :meth:`PlantSlave._add`
(or :meth:`PlantSlave._add_parameter`), and implements ``_make_arm()`` (build
the model from ``self.p``; raise ValueError on a bad value) and ``_publish()``
(copy the model's state to ``self.y``).  The model object must offer
``step(tau, dt, tau_ext)``, ``get_state()`` and ``set_state(data)``.

Bounds.  A parameter's validation rule, as the parameter classes enforce it,
is one of :data:`RULES`.  FMI's ``min`` and ``max`` are inclusive, so a strict
rule "> 0" is recorded as ``min = 0`` and stated in the variable's
description ("must be > 0"); the model still refuses 0 at initialisation.
"""
from __future__ import annotations

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

__all__ = ["PlantSlave", "RULES", "ordinal"]

#: Objects handed to pythonfmu's binary when an initialisation failed: its error path releases the
#: instance, its class and its log queue twice (once in the handler, once on destruction).
_KEEP_AFTER_FAILURE: list = []


#: rule -> (min, max, text appended to the description).  "": finite, no bound.
RULES = {"": (None, None, ""),
         ">0": (0.0, None, "; must be > 0"),
         ">=0": (0.0, None, ""),
         "0|1": (0.0, 1.0, "; must be 0 or 1")}


def ordinal(k: int) -> str:
    """``1st``, ``2nd``, ``3rd``, ``4th``, ... ``11th``, ``12th``, ``21st``."""
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


class PlantSlave(Fmi2Slave):
    """Base of the plant FMUs (see the module docstring)."""

    #: Units the slave may use (unit name -> base-unit exponents); set by each plant.
    UNITS: dict = {}

    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fmu_meta = {}
        self.arm = None
        self.t0 = 0.0

    def _add(self, name, causality, variability, unit, description, getter, setter=None, start=None,
             deps=None, init_deps=None, min=None, max=None):
        """Register a Real and record its unit, output and initial dependencies and bounds for the build.

        Raises ValueError for a unit missing from ``UNITS`` or an empty description.
        """
        if unit not in self.UNITS:
            raise ValueError(f"{type(self).__name__}: variable {name}: unit {unit!r} is not in UNITS")
        if not isinstance(description, str) or not description.strip():
            raise ValueError(f"{type(self).__name__}: variable {name} has no description")
        kw = dict(causality=causality, variability=variability, description=description, getter=getter, setter=setter)
        if start is not None:
            kw["start"] = start
        self.register_variable(Real(name, **kw), nested=False)
        self.fmu_meta[name] = dict(unit=unit, deps=deps, init_deps=init_deps, min=min, max=max)

    def _add_parameter(self, key, unit, description, rule):
        """Register the fixed parameter ``self.p[key]`` with the bounds of its validation ``rule``."""
        try:
            low, high, note = RULES[rule]
        except KeyError:
            raise ValueError(f"{type(self).__name__}: parameter {key}: unknown rule {rule!r}") from None
        self._add(key, Fmi2Causality.parameter, Fmi2Variability.fixed, unit, description + note,
                  getter=(lambda k=key: self.p[k]), setter=self._param_setter(key), start=self.p[key],
                  min=low, max=high)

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
