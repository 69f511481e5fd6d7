"""pythonfmu adapter: a controller of :mod:`pcvg_fmu.core.controllers` as an FMI 2.0 co-simulation slave.

The slave only translates: it keeps FMI variables in flat lists, builds the
validated parameter set at the end of initialisation, and at every tick of
``sample_period`` hands the sampled inputs to the core and copies the core's
signals to the outputs.

Sampling contract (DESIGN.md): ticks are at t0 + k Ts.  ``doStep(t, h)``
runs every tick in [t, t + h) with the inputs set before the call, so with a
controller-then-plant master the torque read after ``doStep(t, h)`` is the one
sampled at t and held until the next tick (zero-delay sample and hold).  Any
communication step works; the result does not depend on it as long as ticks
fall on communication points (h a divisor or a multiple of Ts).

Errors: a bad parameter fails ``exitInitializationMode`` with a logged
message naming the parameter and the rule (pythonfmu turns the exception into
fmi2Fatal; it has no other way to fail that call, and the instance must then
not be called again); a non-finite input fails ``doStep`` (return False:
fmi2Discard/fmi2Error, not fatal) with a message naming the input, and the
outputs keep their last finite values.
"""
from __future__ import annotations

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.default_experiment import DefaultExperiment

from ...core.controllers.registry import (INPUTS, PARAMETER_BOUNDS, default_params, get_kind, make_controller,
                                         params_from_flat)
from ...core.params import ParameterError, flat_params
from ..compat import CheckedAccess, StepContract, fail_initialisation, register

__all__ = ["ControllerSlave"]

#: Start values baked in at build time (Elfin3 gains, ``pcvg build --friction FILE``), at the bundle's top.
START_VALUES_FILE = "start_values.json"


def _build_start_values(resources: str | None, known: dict) -> dict:
    """Start values from ``start_values.json`` at the top of this FMU's bundled package, if the build wrote one.

    The file is looked up in this instance's own ``resources`` folder, not
    beside this module: a host may reuse the imported module after the folder
    it first came from is gone (fmpy removes it after each run).
    """
    import json
    import os

    if not resources:
        return {}
    path = os.path.join(resources, __name__.split(".")[0], START_VALUES_FILE)
    if not os.path.isfile(path):
        return {}
    with open(path, encoding="utf-8") as fh:
        values = json.load(fh)
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ValueError(f"{START_VALUES_FILE}: unknown parameters {', '.join(unknown)}")
    return {k: float(v) for k, v in values.items()}


#: Largest |input| accepted (rad, rad/s, rad/s2): beyond these a value is a mistake, not an arm.
INPUT_LIMITS = {"q": 1e3, "q_ref": 1e3, "dq_ref": 1e4, "ddq_ref": 1e6}

#: Most controller samples one doStep may run (a bound on the time one call takes).
MAX_TICKS_PER_STEP = 10_000

#: A tick is "at" a time when it lies within this fraction of Ts of it.
TICK_TOLERANCE = 1e-6


class ControllerSlave(CheckedAccess, Fmi2Slave):
    """Base of the controller FMUs; a concrete FMU sets ``KIND`` and ``N_JOINTS``.

    ``fmu_meta`` maps each variable name to ``(unit, output dependencies,
    initial dependencies)`` for the build step that completes the model
    description (pythonfmu writes no units and no dependencies).
    """

    KIND = "ppc_vgfeso"
    N_JOINTS = 2
    author = "pcvg-fmu"
    license = "MIT"
    version = "0.1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        kind, n = get_kind(self.KIND), self.N_JOINTS
        self.description = f"{kind.title} joint controller for {n} joints (Chen et al., Symmetry 2024, 16, 423)"
        self.fmu_meta = {}
        self._par = flat_params(default_params(kind.key, n))
        self._par.update(_build_start_values(self.resources, self._par))
        self._in = {sig.name: [0.0] * n for sig in INPUTS}
        self._outputs = kind.outputs
        self._out = {sig.name: [0.0] * n for sig in self._outputs}
        self.core = None
        self._next_tick = 0
        self._t0 = 0.0
        self._param_error = None
        self.contract = StepContract()

        for key, value in self._par.items():
            unit, desc = kind.parameter_info(key)
            joint = f" of joint {key.partition('[')[2].rstrip(']')}" if "[" in key else ""
            self._register(key, Fmi2Causality.parameter, Fmi2Variability.fixed, unit, desc + joint,
                           getter=self._par_getter(key), setter=self._par_setter(key), start=value,
                           bounds=PARAMETER_BOUNDS.get(key.partition("[")[0], (None, None)))
        for sig in INPUTS:
            for i in range(n):
                self._register(f"{sig.name}[{i + 1}]", Fmi2Causality.input, Fmi2Variability.continuous, sig.unit,
                               f"{sig.description}, joint {i + 1}", getter=self._list_getter(self._in[sig.name], i),
                               setter=self._input_setter(self._in[sig.name], i), start=0.0)
        for sig in self._outputs:
            for i in range(n):
                init_deps = ([f"{p}[{i + 1}]" for p in ("mu0", "rho1", "rho2")]
                             if sig.name.startswith(("e_upper", "e_lower")) else None)
                getter = (self._flag_getter if sig.boolean else self._list_getter)(self._out[sig.name], i)
                self._register(f"{sig.name}[{i + 1}]", Fmi2Causality.output,
                               Fmi2Variability.discrete if sig.boolean else Fmi2Variability.continuous, sig.unit,
                               f"{sig.description}, joint {i + 1}", getter=getter,
                               deps=[f"{d}[{i + 1}]" for d in sig.depends_on], init_deps=init_deps,
                               boolean=sig.boolean)


    # ------------------------------------------------------------ registration
    def _register(self, name, *args, **kwargs):
        register(self, name, *args, **kwargs)

    def _par_getter(self, key):
        return lambda: self._par[key]

    def _par_setter(self, key):
        def set_(value):
            self._par[key] = float(value)
        return set_

    @staticmethod
    def _list_getter(store, i):
        return lambda: store[i]

    @staticmethod
    def _flag_getter(store, i):
        return lambda: store[i] != 0.0

    @staticmethod
    def _input_setter(store, i):
        def set_(value):
            store[i] = float(value)
        return set_

    @property
    def initialised(self) -> bool:
        return self.core is not None

    # ----------------------------------------------------------- FMI interface
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t0 = float(start_time or 0.0)
        self.contract.time = self._t0

    def exit_initialization_mode(self):
        try:
            params = params_from_flat(self.KIND, self.N_JOINTS, self._par)
        except ParameterError as exc:
            self._param_error = str(exc)
            fail_initialisation(self, exc)
        self.core = make_controller(self.KIND, params)
        self._next_tick = 0
        self.contract.time = self._t0
        if "e_upper" in self._out:
            for i in range(self.N_JOINTS):
                self._out["e_upper"][i] = params.rho2[i] * params.mu0[i]
                self._out["e_lower"][i] = -params.rho1[i] * params.mu0[i]
                if "e_upper_relaxed" in self._out:              # no relaxation before the first sample
                    self._out["e_upper_relaxed"][i] = self._out["e_upper"][i]
                    self._out["e_lower_relaxed"][i] = self._out["e_lower"][i]
        return True

    def do_step(self, current_time, step_size):
        core = self.core
        if core is None:
            self.log("doStep before a successful initialisation" + (
                f" (invalid parameter: {self._param_error})" if self._param_error else ""), Fmi2Status.error)
            return False
        refusal = self.contract.refusal(current_time, step_size)
        if refusal is not None:
            self.log(refusal, Fmi2Status.error)
            return False
        for name, values in self._in.items():
            limit = INPUT_LIMITS[name]
            for i, v in enumerate(values):
                if not (math.isfinite(v) and abs(v) <= limit):
                    self.log(f"input {name}[{i + 1}] = {v} at t = {current_time:g} s: inputs must be finite and "
                             f"|{name}| <= {limit:g}; outputs keep their last values", Fmi2Status.error)
                    return False
        ts = core.params.sample_period
        end = current_time + step_size - self._t0 - TICK_TOLERANCE * ts
        if end / ts - self._next_tick > MAX_TICKS_PER_STEP:
            self.log(f"doStep(h = {step_size:g} s) spans more than {MAX_TICKS_PER_STEP} samples of "
                     f"{ts:g} s: use a shorter communication step", Fmi2Status.error)
            return False
        inp = self._in
        stepped = False
        tick0 = self._next_tick
        saved = core.get_state() if tick0 * ts < end else None
        try:
            while self._next_tick * ts < end:
                core.step(self._next_tick * ts, inp["q"], inp["q_ref"], inp["dq_ref"], inp["ddq_ref"])
                self._next_tick += 1
                stepped = True
        except (ArithmeticError, ValueError) as exc:
            core.set_state(saved)
            self._next_tick = tick0
            self.log(f"the control law failed at t = {current_time:g} s: {exc}", Fmi2Status.error)
            return False
        if stepped:
            sig = core.signals
            bad = next((f"{name}[{i + 1}] = {v}" for name in self._out for i, v in enumerate(sig[name])
                        if not math.isfinite(v)), None)
            if bad is not None:
                core.set_state(saved)
                self._next_tick = tick0
                self.log(f"output {bad} at t = {current_time:g} s is not finite: the step is refused and the "
                         "outputs keep their last finite values", Fmi2Status.error)
                return False
            for name, values in self._out.items():
                values[:] = sig[name]
        self.contract.time = current_time + step_size
        return True

    # -------------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        return {"par": dict(self._par), "in": {k: list(v) for k, v in self._in.items()},
                "out": {k: list(v) for k, v in self._out.items()}, "next_tick": self._next_tick, "t0": self._t0,
                "time": self.contract.time, "terminated": self.contract.terminated,
                "core": self.core.get_state() if self.core is not None else None}

    def _set_fmu_state(self, state):
        self._par.update(state["par"])
        for store, saved in ((self._in, state["in"]), (self._out, state["out"])):
            for k, v in saved.items():
                store[k][:] = [float(x) for x in v]
        self._next_tick = int(state["next_tick"])
        self._t0 = float(state["t0"])
        self.contract.time = float(state["time"])
        self.contract.terminated = bool(state["terminated"])
        if state["core"] is not None:
            if self.core is None:
                self.core = make_controller(self.KIND, params_from_flat(self.KIND, self.N_JOINTS, self._par))
            self.core.set_state(state["core"])
