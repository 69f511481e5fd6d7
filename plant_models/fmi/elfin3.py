"""FMI 2.0 co-simulation wrapper (pythonfmu) of the six-joint Elfin3 arm.

Inputs: ``tau[i]`` (commanded torque, clipped at ``effort_limit[i]``) and
``tau_ext[i]`` (external torque), held over a communication step.
Outputs at the end of each step: ``q[i]`` (as the encoders report it: the
angle at the encoder, plus the encoder noise, then quantised when
``quantise_encoder`` is 1, ``measurement_latency`` steps old), ``dq[i]`` (encoder
side and latency), the tool point ``x``, ``y``, ``z`` in the base frame and
``q_link[i]``, both from the true link positions.  The drive parameters
(:mod:`.drive_params`; an elastic joint's motor inertia is the reflected
``rotor_inertia``) are registered after the other variables.
"""
from __future__ import annotations

import math

from pythonfmu import Fmi2Causality, Fmi2Variability

from ..elfin3.arm import Elfin3Arm
from ..elfin3.params import N_JOINTS, Elfin3Params
from ..friction import JointFriction
from .base import PlantSlave
from .drive_params import drive_from, drive_parameters, drive_values
from .units import ELFIN3_UNITS

__all__ = ["Elfin3Slave", "DEFAULT_Q0"]

#: Scalar parameters: name, unit, description, validation rule (of Elfin3Params or of this slave).
_SCALARS = (("payload_mass", "kg", "point mass at the tool (before any payload step)", ">=0"),
            ("payload_step_time", "s", "time of the payload step (a negative value: no step)", ""),
            ("payload_mass_after", "kg", "payload after the step (used when payload_step_time >= 0)", ">=0"),
            ("gravity", "m/s2", "gravitational acceleration along -z of the base", ""),
            ("quantise_encoder", "1", "1: q is rounded to the encoder resolution; 0: exact", "0|1"),
            ("max_substep", "s", "largest RK4 substep inside a communication step", ">0"))
#: Per-joint parameters: name, unit, description template ({i}: joint), rule.
_PER_JOINT = (("q0", "rad", "initial joint position, joint {i}", ""),
              ("dq0", "rad/s", "initial joint velocity, joint {i}", ""),
              ("effort_limit", "N.m", "torque limit of joint {i}: the commanded torque is clipped at "
                                      "+-effort_limit", ">0"),
              ("rotor_inertia", "kg.m2", "motor rotor inertia of joint {i} (motor side; reflected through "
                                         "the gear)", ">=0"),
              ("friction_stiction", "N.m", "break-away (stiction) excess torque s of the friction of joint {i}",
               ">=0"),
              ("friction_stribeck_fast", "s/rad",
               "fast Stribeck rate a of the friction of joint {i} (>= the slow rate b when the stiction s > 0)", ">=0"),
              ("friction_stribeck_slow", "s/rad", "slow Stribeck rate b of the friction of joint {i}", ">=0"),
              ("friction_coulomb", "N.m", "Coulomb torque c of the friction of joint {i}", ">=0"),
              ("friction_coulomb_rate", "s/rad", "Coulomb smoothing rate k of the friction of joint {i}", ">=0"),
              ("friction_viscous", "N.m.s/rad", "viscous coefficient d of the friction of joint {i}", ">=0"))
#: name -> (unit, description, rule) of every parameter.
_PARAMETERS = {**{n: (u, d, r) for n, u, d, r in _SCALARS},
               **{f"{n}[{i}]": (u, d.format(i=i), r) for n, u, d, r in _PER_JOINT for i in range(1, N_JOINTS + 1)}}
_DRIVE_PARAMETERS = drive_parameters(N_JOINTS, motor_inertia=False)
#: Start pose of the FMU: the arm's Cartesian-test pose (upper arm 15 deg forward, forearm level, tool down).
DEFAULT_Q0 = (0.0, -math.pi / 12, 5 * math.pi / 12, 0.0, math.pi / 2, 0.0)


class Elfin3Slave(PlantSlave):
    """The Elfin3 arm as a co-simulation FMU."""

    author = "plant_models"
    license = "MIT"
    version = "0.1.0"
    description = ("Six-joint Han's Robot Elfin3 arm: rigid-body dynamics from the vendor's URDF figures, rotor "
                   "inertia through the gear, Stribeck friction, payload at the tool, encoder quantisation")
    UNITS = ELFIN3_UNITS

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        d = Elfin3Params.from_json()
        self.p = {"payload_mass": d.payload_mass, "payload_step_time": -1.0, "payload_mass_after": 0.0,
                  "gravity": d.gravity, "quantise_encoder": 0.0, "max_substep": d.max_substep}
        per_joint = {"q0": DEFAULT_Q0, "dq0": (0.0,) * N_JOINTS, "effort_limit": d.effort_limit,
                     "rotor_inertia": d.rotor_inertia}
        for k, name in enumerate(n for n, _, _, _ in _PER_JOINT[4:]):
            per_joint[name] = tuple(f.as_tuple()[k] for f in d.friction)
        for name, _, _, _ in _PER_JOINT:
            for i in range(N_JOINTS):
                self.p[f"{name}[{i + 1}]"] = float(per_joint[name][i])
        self.u = {"tau": [0.0] * N_JOINTS, "tau_ext": [0.0] * N_JOINTS}
        self.y = {"q": list(DEFAULT_Q0), "dq": [0.0] * N_JOINTS, "tool": [0.0, 0.0, 0.0], "q_link": list(DEFAULT_Q0)}
        if set(self.p) != set(_PARAMETERS) or set(_PARAMETERS) & set(_DRIVE_PARAMETERS):
            raise ValueError(f"parameters without a unit and description: {sorted(set(self.p) ^ set(_PARAMETERS))}")
        for key in self.p:
            self._add_parameter(key, *_PARAMETERS[key])
        for name, desc in (("tau", "commanded joint torque (clipped at effort_limit)"),
                           ("tau_ext", "external disturbance torque")):
            for i in range(N_JOINTS):
                self._add(f"{name}[{i + 1}]", Fmi2Causality.input, Fmi2Variability.continuous, "N.m",
                          f"{desc}, joint {i + 1}", getter=(lambda s=self.u[name], i=i: s[i]),
                          setter=self._item_setter(self.u[name], i), start=0.0)
        for name, unit, desc in (("q", "rad", "measured joint position (quantised if quantise_encoder = 1)"),
                                 ("dq", "rad/s", "joint velocity")):
            for i in range(N_JOINTS):
                init = ([f"q0[{i + 1}]", "quantise_encoder"] + [f"q0[{j + 1}]" for j in range(N_JOINTS) if j != i]
                        + ["gravity", "payload_mass", f"gear_stiffness[{i + 1}]", "encoder_side",
                           f"encoder_noise[{i + 1}]", "noise_seed", "measurement_latency"]
                        if name == "q" else [f"dq0[{i + 1}]", "measurement_latency"])
                self._add(f"{name}[{i + 1}]", Fmi2Causality.output, Fmi2Variability.continuous, unit,
                          f"{desc}, joint {i + 1}", getter=(lambda s=self.y[name], i=i: s[i]), deps=[],
                          init_deps=init)
        for k, axis in enumerate("xyz"):
            self._add(axis, Fmi2Causality.output, Fmi2Variability.continuous, "m",
                      f"tool point {axis} in the base frame", getter=(lambda k=k: self.y["tool"][k]), deps=[],
                      init_deps=[f"q0[{i + 1}]" for i in range(N_JOINTS)])
        for i in range(N_JOINTS):
            self._add(f"q_link[{i + 1}]", Fmi2Causality.output, Fmi2Variability.continuous, "rad",
                      f"true link position (no encoder noise, quantisation, latency or motor side), joint {i + 1}",
                      getter=(lambda i=i: self.y["q_link"][i]), deps=[], init_deps=[f"q0[{i + 1}]"])
        for key, value in drive_values(d.drive, motor_inertia=False).items():
            self.p[key] = value
            self._add_parameter(key, *_DRIVE_PARAMETERS[key])

    def _joint(self, name):
        return [self.p[f"{name}[{i + 1}]"] for i in range(N_JOINTS)]

    def _params(self) -> Elfin3Params:
        p = self.p
        flag = p["quantise_encoder"]
        if flag not in (0.0, 1.0):
            raise ValueError(f"quantise_encoder = {flag}: must be 0 or 1")
        step = p["payload_step_time"] if p["payload_step_time"] >= 0 else None
        fr_names = [n for n, _, _, _ in _PER_JOINT[4:]]
        friction = [JointFriction(*(p[f"{n}[{i + 1}]"] for n in fr_names)) for i in range(N_JOINTS)]
        return Elfin3Params.from_json(payload_mass=p["payload_mass"], payload_step_time=step,
                                      payload_mass_after=p["payload_mass_after"] if step is not None else None,
                                      gravity=p["gravity"], quantise_encoder=flag == 1.0,
                                      max_substep=p["max_substep"], effort_limit=self._joint("effort_limit"),
                                      rotor_inertia=self._joint("rotor_inertia"), friction=friction,
                                      drive=drive_from(p, N_JOINTS, motor_inertia=False))

    def _make_arm(self):
        return Elfin3Arm(self._params(), q0=self._joint("q0"), dq0=self._joint("dq0"), t0=self.t0)

    def _publish(self):
        self.y["q"][:] = self.arm.measured_q()
        self.y["dq"][:] = self.arm.measured_dq()
        self.y["tool"][:] = self.arm.tool_position()
        self.y["q_link"][:] = self.arm.q
