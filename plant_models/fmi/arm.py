"""The arm plant contract as FMU variables, for any serial arm (:class:`plant_models.arms.ArmDescription`).

Inputs: ``tau[i]`` (commanded torque, clipped at ``effort_limit[i]``) and ``tau_ext[i]`` (external torque),
held over a communication step.  Outputs at the end of each step: ``q[i]`` (as the encoders report it: the
angle at the encoder, plus the encoder noise, then quantised when ``quantise_encoder`` is 1,
``measurement_latency`` steps old), ``dq[i]`` (encoder side and latency), the tool point ``x``, ``y``, ``z``
in the base frame and ``q_link[i]``, both from the true link positions.  The drive parameters
(:mod:`.drive_params`; an elastic joint's motor inertia is the reflected ``rotor_inertia``) are registered
after the other variables.  Every per-joint variable's description names the joint as the arm's source
does.

:class:`ArmSlave` declares the variables; a subclass gives the arm (``ARM``) and, where a Python model of
the arm exists (the Elfin3: :class:`plant_models.fmi.elfin3.Elfin3Slave`), ``_make_arm``.  The native
plant FMUs (``plant_models.native``, one rigid-body engine for every arm) read the same variables.
"""
from __future__ import annotations

from pythonfmu import Fmi2Causality, Fmi2Variability

from ..arms.description import ArmDescription
from ..drive import DriveParams, stribeck_defaults
from .base import PlantSlave
from .drive_params import drive_parameters, drive_values
from .units import ARM_UNITS, PRISMATIC_UNIT

__all__ = ["ArmSlave", "SCALAR_PARAMETERS", "PER_JOINT_PARAMETERS", "FRICTION_NAMES", "arm_slave_class"]

#: Scalar parameters: name, unit, description, validation rule.
SCALAR_PARAMETERS = (("payload_mass", "kg", "point mass at the tool (before any payload step)", ">=0"),
                     ("payload_step_time", "s", "time of the payload step (a negative value: no step)", ""),
                     ("payload_mass_after", "kg", "payload after the step (used when payload_step_time >= 0)",
                      ">=0"),
                     ("gravity", "m/s2", "gravitational acceleration along -z of the base", ""),
                     ("quantise_encoder", "1", "1: q is rounded to the encoder resolution; 0: exact", "0|1"),
                     ("max_substep", "s", "largest RK4 substep inside a communication step", ">0"))
#: Per-joint parameters: name, unit, description template ({i}: the joint), rule.
PER_JOINT_PARAMETERS = (
    ("q0", "rad", "initial joint position, {i}", ""),
    ("dq0", "rad/s", "initial joint velocity, {i}", ""),
    ("effort_limit", "N.m", "torque limit of {i}: the commanded torque is clipped at +-effort_limit", ">0"),
    ("rotor_inertia", "kg.m2", "motor rotor inertia of {i} (motor side; reflected through the gear)", ">=0"),
    ("friction_stiction", "N.m", "break-away (stiction) excess torque s of the friction of {i}", ">=0"),
    ("friction_stribeck_fast", "s/rad",
     "fast Stribeck rate a of the friction of {i} (>= the slow rate b when the stiction s > 0)", ">=0"),
    ("friction_stribeck_slow", "s/rad", "slow Stribeck rate b of the friction of {i}", ">=0"),
    ("friction_coulomb", "N.m", "Coulomb torque c of the friction of {i}", ">=0"),
    ("friction_coulomb_rate", "s/rad", "Coulomb smoothing rate k of the friction of {i}", ">=0"),
    ("friction_viscous", "N.m.s/rad", "viscous coefficient d of the friction of {i}", ">=0"))
FRICTION_NAMES = tuple(n for n, _, _, _ in PER_JOINT_PARAMETERS[4:])


class ArmSlave(PlantSlave):
    """A serial arm as a co-simulation FMU: the variables of the arm contract for ``ARM``."""

    author = "plant_models"
    license = "MIT"
    version = "0.1.0"
    UNITS = ARM_UNITS
    #: the arm (set by a subclass)
    ARM: ArmDescription = None
    #: the start pose (default: the description's q0)
    DEFAULT_Q0: tuple = None
    #: "joint {i}" -> the label in descriptions; the source's joint name is added in parentheses
    NAME_JOINTS = True

    def _unit(self, i: int, unit: str) -> str:
        """The unit of joint ``i``'s variable: a prismatic joint's lengths and forces instead of angles and torques."""
        return PRISMATIC_UNIT.get(unit, unit) if self.ARM.joint_types[i - 1] == "prismatic" else unit

    def _label(self, i: int) -> str:
        name = self.ARM.joint_names[i - 1]
        return f"joint {i} ({name})" if self.NAME_JOINTS and name != f"joint{i}" else f"joint {i}"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        arm = self.ARM
        n = self.n = arm.n
        q0 = tuple(self.DEFAULT_Q0) if self.DEFAULT_Q0 is not None else arm.q0
        self.p = {"payload_mass": arm.payload_mass, "payload_step_time": -1.0, "payload_mass_after": 0.0,
                  "gravity": arm.gravity, "quantise_encoder": 0.0, "max_substep": arm.max_substep}
        per_joint = {"q0": q0, "dq0": (0.0,) * n, "effort_limit": arm.effort_limit, "rotor_inertia": arm.rotor_inertia}
        for k, name in enumerate(FRICTION_NAMES):
            per_joint[name] = tuple(f[k] for f in arm.friction)
        table = {n_: (u, d, r) for n_, u, d, r in SCALAR_PARAMETERS}
        for name, unit, desc, rule in PER_JOINT_PARAMETERS:
            for i in range(n):
                self.p[f"{name}[{i + 1}]"] = float(per_joint[name][i])
                table[f"{name}[{i + 1}]"] = (self._unit(i + 1, unit), desc.format(i=self._label(i + 1)), rule)
        drive_table = drive_parameters(n, motor_inertia=False)
        self.u = {"tau": [0.0] * n, "tau_ext": [0.0] * n}
        self.y = {"q": list(q0), "dq": [0.0] * n, "tool": [0.0, 0.0, 0.0], "q_link": list(q0)}
        if set(table) & set(drive_table):
            raise ValueError(f"parameters named twice: {sorted(set(table) & set(drive_table))}")
        for key in self.p:
            self._add_parameter(key, *table[key])
        for name, desc in (("tau", "commanded joint torque (clipped at effort_limit)"),
                           ("tau_ext", "external disturbance torque")):
            for i in range(n):
                self._add(f"{name}[{i + 1}]", Fmi2Causality.input, Fmi2Variability.continuous, self._unit(i + 1, "N.m"),
                          f"{desc}, {self._label(i + 1)}", getter=(lambda s=self.u[name], i=i: s[i]),
                          setter=self._item_setter(self.u[name], i), start=0.0)
        for name, unit, desc in (("q", "rad", "measured joint position (quantised if quantise_encoder = 1)"),
                                 ("dq", "rad/s", "joint velocity")):
            for i in range(n):
                init = ([f"q0[{i + 1}]", "quantise_encoder"] + [f"q0[{j + 1}]" for j in range(n) if j != i]
                        + ["gravity", "payload_mass", f"gear_stiffness[{i + 1}]", "encoder_side",
                           f"encoder_noise[{i + 1}]", "noise_seed", "measurement_latency"]
                        if name == "q" else [f"dq0[{i + 1}]", "measurement_latency"])
                self._add(f"{name}[{i + 1}]", Fmi2Causality.output, Fmi2Variability.continuous,
                          self._unit(i + 1, unit), f"{desc}, {self._label(i + 1)}",
                          getter=(lambda s=self.y[name], i=i: s[i]), deps=[],
                          init_deps=init)
        for k, axis in enumerate("xyz"):
            self._add(axis, Fmi2Causality.output, Fmi2Variability.continuous, "m",
                      f"tool point {axis} in the base frame", getter=(lambda k=k: self.y["tool"][k]), deps=[],
                      init_deps=[f"q0[{i + 1}]" for i in range(n)])
        for i in range(n):
            self._add(f"q_link[{i + 1}]", Fmi2Causality.output, Fmi2Variability.continuous, self._unit(i + 1, "rad"),
                      f"true link position (no encoder noise, quantisation, latency or motor side), "
                      f"{self._label(i + 1)}", getter=(lambda i=i: self.y["q_link"][i]), deps=[],
                      init_deps=[f"q0[{i + 1}]"])
        drive = DriveParams(n, **stribeck_defaults(arm.friction))
        for key, value in drive_values(drive, motor_inertia=False).items():
            self.p[key] = value
            unit, desc, rule = drive_table[key]
            index = key.partition("[")[2].rstrip("]")
            self._add_parameter(key, self._unit(int(index), unit) if index.isdigit() else unit, desc, rule)

    def _joint(self, name):
        return [self.p[f"{name}[{i + 1}]"] for i in range(self.n)]

    def _make_arm(self):
        raise ValueError(f"{type(self).__name__}: the arm {self.ARM.name} ({self.ARM.source}) has no Python model: "
                         "build its native FMU (plant_models.native)")

    def _publish(self):
        self.y["q"][:] = self.arm.measured_q()
        self.y["dq"][:] = self.arm.measured_dq()
        self.y["tool"][:] = self.arm.tool_position()
        self.y["q_link"][:] = self.arm.q


def arm_slave_class(arm: ArmDescription) -> type:
    """The :class:`ArmSlave` of ``arm`` (its variables; no Python dynamics)."""
    description = (f"{arm.name}: a {arm.n}-joint serial arm from {arm.source}: rigid-body dynamics (the one "
                   "engine of plant_models.native), rotor inertia through the gear, friction, payload at the tool")
    return type(f"{arm.name}Slave", (ArmSlave,), {"ARM": arm, "description": description})
