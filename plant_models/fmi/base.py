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

from .limits import LIMITS, check_parameters

__all__ = ["PlantSlave", "RULES", "ordinal"]

#: Objects handed to pythonfmu's binary when a call failed: its error path releases the instance, its
#: class and its log queue twice (once in the handler, once on destruction).
_KEEP_AFTER_FAILURE: list = []

#: What pythonfmu 0.7's binary calls on an instance; an exception escaping any of them, whatever raised
#: it, gets one extra reference kept (see _keep), so every one is wrapped.
_CALLED_BY_THE_BINARY = ("setup_experiment", "enter_initialization_mode", "exit_initialization_mode", "do_step",
                         "terminate", "get_real", "set_real", "get_integer", "set_integer", "get_boolean",
                         "set_boolean", "get_string", "set_string", "_get_fmu_state", "_set_fmu_state")


def _keep(slave, exc) -> None:
    """One extra reference to the instance, its class and its log queue per exception that escapes."""
    if not getattr(exc, "_plant_kept", False):
        exc._plant_kept = True
        _KEEP_AFTER_FAILURE.append((slave, type(slave), getattr(slave, "log_queue", None)))


def _wrapped(method):
    if getattr(method, "_plant_wrapped", False):
        return method

    def call(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except BaseException as exc:
            _keep(self, exc)
            raise

    call.__name__, call.__doc__, call._plant_wrapped = method.__name__, method.__doc__, True
    return call


#: Largest communication step a plant FMU accepts (s), and the allowed distance between doStep's
#: currentCommunicationPoint and the FMU's own time (s).
MAX_STEP = 1.0
TIME_TOLERANCE = 1e-8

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

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        for name in _CALLED_BY_THE_BINARY:
            if name in cls.__dict__:
                setattr(cls, name, _wrapped(cls.__dict__[name]))

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fmu_meta = {}
        self.arm = None
        self.t0 = 0.0
        self.time = 0.0                 # the FMU's own time: where the next doStep must start
        self.terminated = False
        self._input_vrs = self._real_vrs = None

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
        """Register the fixed parameter ``self.p[key]`` with the bounds of its validation ``rule``.

        Where the validation table (:mod:`.limits`) has the parameter, its
        physical range gives min and max (and the rule said in the description).
        """
        try:
            low, high, note = RULES[rule]
        except KeyError:
            raise ValueError(f"{type(self).__name__}: parameter {key}: unknown rule {rule!r}") from None
        limit = LIMITS.get(key.partition("[")[0])
        if limit is not None and limit.bounds != (None, None):
            low, high = limit.bounds
            note = f"; {limit.rule}"
        self._add(key, Fmi2Causality.parameter, Fmi2Variability.fixed, unit, description + note,
                  getter=(lambda k=key: self.p[k]), setter=self._param_setter(key), start=self.p[key],
                  min=low, max=high)

    def _param_setter(self, key):
        return lambda v: self.p.__setitem__(key, float(v))

    @staticmethod
    def _item_setter(store, i):
        return lambda v: store.__setitem__(i, float(v))

    # ------------------------------------------------------------ checked get/set
    def _check_references(self, vrs, kind, writing):
        """Refuse unknown value references, the wrong type, writes to outputs, and fixed parameters after init.

        pythonfmu can only fail these calls by an exception (fmi2Fatal); its
        binary then releases the instance, its class and its log queue twice,
        so one extra reference to each is kept.
        """
        for vr in vrs:
            var = self.vars.get(vr)
            problem = None
            if var is None:
                problem = ValueError(f"valueReference {vr} is not a variable of this FMU")
            elif type(var).__name__ != kind:
                problem = TypeError(f"{var.name} (valueReference {vr}) is not a {kind}")
            elif writing:
                causality = getattr(var.causality, "name", str(var.causality))
                if causality not in ("input", "parameter"):
                    problem = ValueError(f"{var.name} (valueReference {vr}) is an {causality}: only inputs and "
                                         "parameters can be set")
                elif causality == "parameter" and self.arm is not None:
                    problem = ValueError(f"{var.name} (valueReference {vr}) is a fixed parameter: set it before "
                                         "exitInitializationMode")
            if problem is not None:
                self.log(str(problem), Fmi2Status.error)
                _keep(self, problem)
                raise problem

    def set_real(self, vrs, values):
        if self._input_vrs is None:
            self._input_vrs = frozenset(v.value_reference for v in self.vars.values()
                                        if getattr(v.causality, "name", "") == "input")
        if not self._input_vrs.issuperset(vrs):
            self._check_references(vrs, "Real", True)
        super().set_real(vrs, values)

    def get_real(self, vrs):
        if self._real_vrs is None:
            self._real_vrs = frozenset(v.value_reference for v in self.vars.values() if type(v).__name__ == "Real")
        if not self._real_vrs.issuperset(vrs):
            self._check_references(vrs, "Real", False)
        return super().get_real(vrs)

    # ------------------------------------------------------------------ FMI
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.t0 = float(start_time or 0.0)
        self.time = self.t0

    def terminate(self):
        self.terminated = True

    def exit_initialization_mode(self):
        try:
            check_parameters(self.p)
            self.arm = self._make_arm()
        except ValueError as exc:
            # pythonfmu ignores this call's return value: raising is the only non-OK status (fmi2Fatal).
            # One extra reference each balances the double release on that path.
            self.log(f"invalid parameter: {exc}", Fmi2Status.error)
            _keep(self, exc)
            raise
        self._publish()
        return True

    def _refusal(self, t, h):
        """Why doStep(t, h) breaks the contract (time, step, state), or None."""
        if self.terminated:
            return "doStep after fmi2Terminate"
        if not (math.isfinite(t) and math.isfinite(h)):
            return f"doStep(t = {t}, h = {h}): time and step must be finite"
        if not 0.0 < h <= MAX_STEP:
            return f"doStep(h = {h:g} s): the step must be > 0 and <= {MAX_STEP:g} s"
        if abs(t - self.time) > TIME_TOLERANCE * max(1.0, abs(self.time)):
            return (f"doStep(t = {t:.12g} s): the FMU is at t = {self.time:.12g} s; a step must start where the "
                    "last one ended (roll back with setFMUstate)")
        return None

    def do_step(self, current_time, step_size):
        if self.arm is None:
            self.log("doStep before a successful initialisation", Fmi2Status.error)
            return False
        refusal = self._refusal(current_time, step_size)
        if refusal is not None:
            self.log(refusal, Fmi2Status.error)
            return False
        for name, values in self.u.items():
            for i, v in enumerate(values):
                if not math.isfinite(v):
                    self.log(f"input {name}[{i + 1}] = {v} at t = {current_time:g} s must be finite", Fmi2Status.error)
                    return False
        saved = self.arm.get_state()
        try:
            self.arm.step(self.u["tau"], step_size, self.u["tau_ext"])
        except (ArithmeticError, ValueError) as exc:
            self.arm.set_state(saved)
            self.log(f"at t = {current_time:g} s: {exc}", Fmi2Status.error)
            return False
        previous = {k: list(v) for k, v in self.y.items()}
        self._publish()
        bad = next((f"{k}[{i + 1}] = {v}" for k, vs in self.y.items() for i, v in enumerate(vs)
                    if not math.isfinite(v)), None)
        if bad is not None:
            self.arm.set_state(saved)
            for k, v in previous.items():
                self.y[k][:] = v
            self.log(f"output {bad} at t = {current_time:g} s is not finite: the step is refused and the outputs "
                     "keep their last finite values", Fmi2Status.error)
            return False
        self.time = current_time + step_size
        return True

    def _get_fmu_state(self):
        return {"p": dict(self.p), "u": {k: list(v) for k, v in self.u.items()},
                "y": {k: list(v) for k, v in self.y.items()},
                "arm": self.arm.get_state() if self.arm is not None else None, "t0": self.t0,
                "time": self.time, "terminated": self.terminated}

    def _set_fmu_state(self, state):
        self.p.update(state["p"])
        for store, saved in ((self.u, state["u"]), (self.y, state["y"])):
            for k, v in saved.items():
                store[k][:] = [float(x) for x in v]
        self.t0 = float(state["t0"])
        self.time, self.terminated = float(state["time"]), bool(state["terminated"])
        if state["arm"] is not None:
            if self.arm is None:
                self.arm = self._make_arm()
            self.arm.set_state(state["arm"])

    def _make_arm(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def _publish(self):  # pragma: no cover - abstract
        raise NotImplementedError


for _name in _CALLED_BY_THE_BINARY:      # PlantSlave's own, and those it inherits from Fmi2Slave
    setattr(PlantSlave, _name, _wrapped(PlantSlave.__dict__.get(_name) or getattr(Fmi2Slave, _name)))
del _name
