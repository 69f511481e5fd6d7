"""pythonfmu adapter: a controller of :mod:`pcvg_fmu.controllers` as an FMI 2.0 co-simulation slave.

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

from .controllers import CONTROLLERS, make_controller
from .fmu_common import fail_initialisation, register_real
from .params import ParameterError, default_params, flat_params, params_from_flat

__all__ = ["ControllerSlave", "UNITS", "OUTPUTS", "INPUTS"]

#: Inputs of every controller: (name, unit, description).
INPUTS = (("q", "rad", "measured joint position"),
          ("q_ref", "rad", "reference joint position"),
          ("dq_ref", "rad/s", "reference joint velocity"),
          ("ddq_ref", "rad/s2", "reference joint acceleration"))

#: Outputs per controller: (signal name in the core, unit, description, inputs it depends on).
OUTPUTS = {
    "ppc_vgfeso": (("tau", "N.m", "joint torque command, saturated (eq. 26)", ("q", "q_ref", "dq_ref")),
                   ("x1_hat", "rad", "VGFESO estimate of the joint position", ("q",)),
                   ("x2_hat", "rad/s", "VGFESO estimate of the joint velocity", ("q",)),
                   ("x3_hat", "rad/s2", "VGFESO estimate of the lumped uncertainty f (eq. 3)", ("q",)),
                   ("e_upper", "rad", "upper prescribed bound rho2 mu(t) (eqs. 4-5)", ()),
                   ("e_lower", "rad", "lower prescribed bound -rho1 mu(t) (eqs. 4-5)", ()),
                   ("z", "1", "transformed error (eq. 8)", ("q", "q_ref")),
                   ("omega", "rad/s", "current observer bandwidth omega(t) (eq. 14)", ()),
                   ("inside", "1", "1 if the error is inside the prescribed bounds, else 0", ("q", "q_ref"))),
    "adrc": (("tau", "N.m", "joint torque command, saturated (eq. 34)", ("q", "q_ref", "dq_ref", "ddq_ref")),
             ("x1_hat", "rad", "LESO estimate of the joint position", ("q",)),
             ("x2_hat", "rad/s", "LESO estimate of the joint velocity", ("q",)),
             ("x3_hat", "rad/s2", "LESO estimate of the lumped uncertainty", ("q",)),
             ("omega", "rad/s", "current observer bandwidth", ())),
    "pid": (("tau", "N.m", "joint torque command, saturated", ("q", "q_ref")),),
}

#: Units and descriptions of the parameters (FMI names without the joint index).
PARAMETERS = {
    "mu0": ("rad", "initial value mu0 of the performance function (eq. 5)"),
    "mu_inf": ("rad", "final value mu_inf of the performance function (eq. 5)"),
    "l": ("1/s", "decay rate l of the performance function (eq. 5)"),
    "rho1": ("1", "lower funnel factor rho1 (eq. 4)"),
    "rho2": ("1", "upper funnel factor rho2 (eq. 4)"),
    "k1": ("rad2/s", "virtual-control gain k1 (eq. 21)"),
    "k2": ("1/s", "control gain k2 (eq. 26)"),
    "omegaT": ("rad/s", "final observer bandwidth omegaT (eq. 14)"),
    "omega0": ("rad/s", "initial observer bandwidth omega0 (eq. 14)"),
    "tL": ("s", "time tL at which the bandwidth reaches omegaT (eq. 14)"),
    "b0": ("rad/(N.m.s2)", "input gain b0 (eq. 2)"),
    "R": ("rad/s3", "tracking-differentiator acceleration bound R (eq. 25)"),
    "torque_limit": ("N.m", "actuator torque limit |tau| <= torque_limit"),
    "kp": ("1/s2", "ADRC position gain kp (eq. 34)"),
    "kv": ("1/s", "ADRC velocity gain kv (eq. 34)"),
    "ki": ("N.m/(rad.s)", "PID integral gain"),
    "kd": ("N.m.s/rad", "PID derivative gain"),
    "derivative_filter": ("s", "PID derivative low-pass time constant (0: none)"),
    "friction_g1": ("N.m", "friction model g1: Stribeck amplitude (eq. 10)"),
    "friction_g2": ("s/rad", "friction model g2: fast Stribeck rate (eq. 10)"),
    "friction_g3": ("s/rad", "friction model g3: slow Stribeck rate (eq. 10)"),
    "friction_g4": ("N.m", "friction model g4: Coulomb amplitude (eq. 10)"),
    "friction_g5": ("s/rad", "friction model g5: Coulomb rate (eq. 10)"),
    "friction_g6": ("N.m.s/rad", "friction model g6: viscous coefficient (eq. 10)"),
}
PID_KP = ("N.m/rad", "PID proportional gain")

#: Every unit a controller FMU uses, with its SI base-unit exponents (kg, m, s, rad).
UNITS = {"rad": dict(rad=1), "rad/s": dict(rad=1, s=-1), "rad/s2": dict(rad=1, s=-2), "rad/s3": dict(rad=1, s=-3),
         "N.m": dict(kg=1, m=2, s=-2), "1": {}, "1/s": dict(s=-1), "1/s2": dict(s=-2), "s": dict(s=1),
         "rad2/s": dict(rad=2, s=-1), "s/rad": dict(s=1, rad=-1), "N.m.s/rad": dict(kg=1, m=2, s=-1, rad=-1),
         "N.m/rad": dict(kg=1, m=2, s=-2, rad=-1), "N.m/(rad.s)": dict(kg=1, m=2, s=-3, rad=-1),
         "rad/(N.m.s2)": dict(kg=-1, m=-2, rad=1)}

#: Start values baked in at build time (``pcvg build --friction FILE``), beside this module in the FMU.
START_VALUES_FILE = "start_values.json"


def _build_start_values(known: dict) -> dict:
    """Start values from ``start_values.json`` next to this module, if the build wrote one."""
    import json
    import os

    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), START_VALUES_FILE)
    if not os.path.isfile(path):
        return {}
    with open(path, encoding="utf-8") as fh:
        values = json.load(fh)
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ValueError(f"{START_VALUES_FILE}: unknown parameters {', '.join(unknown)}")
    return {k: float(v) for k, v in values.items()}


#: A tick is "at" a time when it lies within this fraction of Ts of it.
TICK_TOLERANCE = 1e-6


class ControllerSlave(Fmi2Slave):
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
        kind, n = self.KIND, self.N_JOINTS
        if kind not in CONTROLLERS:
            raise ValueError(f"KIND = {kind!r}: not one of {sorted(CONTROLLERS)}")
        self.description = (f"{ {'ppc_vgfeso': 'PPC-VGFESO', 'adrc': 'ADRC', 'pid': 'PID'}[kind]} "
                            f"joint controller for {n} joints (Chen et al., Symmetry 2024, 16, 423)")
        self.fmu_meta = {}
        self._par = flat_params(default_params(kind, n))
        self._par.update(_build_start_values(self._par))
        self._in = {name: [0.0] * n for name, _, _ in INPUTS}
        self._outputs = OUTPUTS[kind]
        self._out = {name: [0.0] * n for name, *_ in self._outputs}
        self.core = None
        self._next_tick = 0
        self._t0 = 0.0
        self._param_error = None

        for key, value in self._par.items():
            base = key.partition("[")[0]
            unit, desc = PID_KP if (kind == "pid" and base == "kp") else PARAMETERS.get(base, ("s", "controller sample period"))
            joint = f" of joint {key.partition('[')[2].rstrip(']')}" if "[" in key else ""
            self._register(key, Fmi2Causality.parameter, Fmi2Variability.fixed, unit, desc + joint,
                           getter=self._par_getter(key), setter=self._par_setter(key), start=value)
        for name, unit, desc in INPUTS:
            for i in range(n):
                self._register(f"{name}[{i + 1}]", Fmi2Causality.input, Fmi2Variability.continuous, unit,
                               f"{desc}, joint {i + 1}", getter=self._list_getter(self._in[name], i),
                               setter=self._input_setter(self._in[name], i), start=0.0)
        for name, unit, desc, deps in self._outputs:
            for i in range(n):
                init_deps = [f"{p}[{i + 1}]" for p in ("mu0", "rho1", "rho2")] if name in ("e_upper", "e_lower") else None
                self._register(f"{name}[{i + 1}]", Fmi2Causality.output, Fmi2Variability.continuous, unit,
                               f"{desc}, joint {i + 1}", getter=self._list_getter(self._out[name], i),
                               deps=[f"{d}[{i + 1}]" for d in deps], init_deps=init_deps)

    # ------------------------------------------------------------ registration
    def _register(self, name, *args, **kwargs):
        register_real(self, name, *args, **kwargs)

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
    def _input_setter(store, i):
        def set_(value):
            store[i] = float(value)
        return set_

    # ----------------------------------------------------------- FMI interface
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t0 = float(start_time or 0.0)

    def exit_initialization_mode(self):
        try:
            params = params_from_flat(self.KIND, self.N_JOINTS, self._par)
        except ParameterError as exc:
            self._param_error = str(exc)
            fail_initialisation(self, exc)
        self.core = make_controller(self.KIND, params)
        self._next_tick = 0
        if "e_upper" in self._out:
            for i in range(self.N_JOINTS):
                self._out["e_upper"][i] = params.rho2[i] * params.mu0[i]
                self._out["e_lower"][i] = -params.rho1[i] * params.mu0[i]
        return True

    def do_step(self, current_time, step_size):
        core = self.core
        if core is None:
            self.log("doStep before a successful initialisation" + (
                f" (invalid parameter: {self._param_error})" if self._param_error else ""), Fmi2Status.error)
            return False
        for name, values in self._in.items():
            for i, v in enumerate(values):
                if not math.isfinite(v):
                    self.log(f"input {name}[{i + 1}] = {v} at t = {current_time:g} s: inputs must be finite; "
                             "outputs keep their last values", Fmi2Status.error)
                    return False
        ts = core.params.sample_period
        end = current_time + step_size - self._t0 - TICK_TOLERANCE * ts
        inp = self._in
        stepped = False
        while self._next_tick * ts < end:
            core.step(self._next_tick * ts, inp["q"], inp["q_ref"], inp["dq_ref"], inp["ddq_ref"])
            self._next_tick += 1
            stepped = True
        if stepped:
            sig = core.signals
            for name, values in self._out.items():
                values[:] = sig[name]
        return True

    # -------------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        return {"par": dict(self._par), "in": {k: list(v) for k, v in self._in.items()},
                "out": {k: list(v) for k, v in self._out.items()}, "next_tick": self._next_tick, "t0": self._t0,
                "core": self.core.get_state() if self.core is not None else None}

    def _set_fmu_state(self, state):
        self._par.update(state["par"])
        for store, saved in ((self._in, state["in"]), (self._out, state["out"])):
            for k, v in saved.items():
                store[k][:] = [float(x) for x in v]
        self._next_tick = int(state["next_tick"])
        self._t0 = float(state["t0"])
        if state["core"] is not None:
            if self.core is None:
                self.core = make_controller(self.KIND, params_from_flat(self.KIND, self.N_JOINTS, self._par))
            self.core.set_state(state["core"])
