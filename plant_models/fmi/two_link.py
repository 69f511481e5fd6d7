"""FMI 2.0 co-simulation wrapper (pythonfmu) of the two-link arm.

Inputs: ``tau[i]`` (commanded torque, saturated inside the plant) and
``tau_ext[i]`` (extra external torque), both held over a communication step.
Outputs: ``q[i]``, ``dq[i]`` at the end of the step (as measured: with the drive
parameters, the encoder noise, latency and side apply), ``ddq[i]``, the true
link acceleration at the current time with the current inputs (direct
feedthrough from ``tau``: read it after setting ``tau``), and ``q_link[i]``, the
true link position.  The drive parameters (:mod:`.drive_params`) are registered
after the other variables.
"""
from __future__ import annotations

from pythonfmu import Fmi2Causality, Fmi2Variability

from ..friction import JointFriction
from ..two_link import TwoLinkArm, TwoLinkParams
from .base import PlantSlave, ordinal
from .drive_params import drive_from, drive_parameters, drive_values
from .units import TWO_LINK_UNITS

__all__ = ["TwoLinkSlave"]

#: Scalar parameters: name, unit, description, validation rule of TwoLinkParams.
_SCALARS = (("m1", "kg", "mass of link 1", ">0"),
            ("m2", "kg", "mass of link 2 before the payload step", ">0"),
            ("l1", "m", "length of link 1", ">0"),
            ("l2", "m", "length of link 2", ">0"),
            ("lc1", "m", "distance from joint 1 to the centre of mass of link 1", ">0"),
            ("lc2", "m", "distance from joint 2 to the centre of mass of link 2", ">0"),
            ("I1", "kg.m2", "inertia of link 1 about its centre of mass", ">0"),
            ("I2", "kg.m2", "inertia of link 2 about its centre of mass", ">0"),
            ("gravity", "m/s2", "gravitational acceleration, downwards in the plane of the arm", ""),
            ("payload_step_time", "s", "time at which m2 steps to m2_after_step (inf: no step)", ">=0"),
            ("m2_after_step", "kg", "mass of link 2 after the payload step", ">0"),
            ("max_substep", "s", "largest RK4 substep inside a communication step", ">0"))
#: Friction parameters of each joint (the fields of JointFriction, all >= 0): name, unit, what.
_FRICTION = (("friction_stiction", "N.m", "break-away (stiction) excess torque s"),
             ("friction_stribeck_fast", "s/rad", "fast Stribeck rate a"),
             ("friction_stribeck_slow", "s/rad", "slow Stribeck rate b"),
             ("friction_coulomb", "N.m", "Coulomb torque c"),
             ("friction_coulomb_rate", "s/rad", "Coulomb smoothing rate k"),
             ("friction_viscous", "N.m.s/rad", "viscous coefficient d"))
#: Per-joint parameters besides friction: name, unit, description template ({i}: joint), rule.
_PER_JOINT = (("torque_limit", "N.m", "torque limit of joint {i}: the commanded torque is saturated at "
                                      "+-torque_limit (inf: no limit)", ">0"),
              ("q0", "rad", "initial joint position, joint {i}", ""),
              ("dq0", "rad/s", "initial joint velocity, joint {i}", ""))
#: Disturbance terms, per joint i and term k: name, unit, description template, rule.
_DISTURBANCE = (("disturbance_amplitude", "N.m", "amplitude of the {k} sinusoidal disturbance on joint {i}", ""),
                ("disturbance_frequency", "rad/s",
                 "angular frequency of the {k} sinusoidal disturbance on joint {i}", ""))


def _parameter_table():
    """name -> (unit, description, rule) of every parameter."""
    table = {n: (u, d, r) for n, u, d, r in _SCALARS}
    for i in (1, 2):
        for name, unit, what in _FRICTION:
            table[f"{name}[{i}]"] = (unit, f"{what} of the friction of joint {i}", ">=0")
        for name, unit, template, rule in _PER_JOINT:
            table[f"{name}[{i}]"] = (unit, template.format(i=i), rule)
        for k in (1, 2):
            for name, unit, template, rule in _DISTURBANCE:
                table[f"{name}[{i},{k}]"] = (unit, template.format(i=i, k=ordinal(k)), rule)
    return table


_PARAMETERS = _parameter_table()
_DRIVE_PARAMETERS = drive_parameters(2)


def _q_init_deps(i):
    """What the measured q[i] depends on at initialisation besides q0[i] (the deflected motor angle, the noise)."""
    return [f"q0[{3 - i}]", "gravity", f"gear_stiffness[{i}]", "encoder_side", f"encoder_noise[{i}]", "noise_seed",
            "measurement_latency"]


class TwoLinkSlave(PlantSlave):
    """The Section 4 two-link arm as a co-simulation FMU."""

    author = "plant_models"
    license = "MIT"
    version = "0.1.0"
    description = "Planar two-link arm in a vertical plane with Stribeck friction, disturbance and payload step"
    UNITS = TWO_LINK_UNITS

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        d = TwoLinkParams()
        self.p = {name: float(getattr(d, name)) for name, _, _, _ in _SCALARS}
        for i, fr in enumerate(d.friction):
            for (name, _, _), value in zip(_FRICTION, fr.as_tuple()):
                self.p[f"{name}[{i + 1}]"] = value
        for i, lim in enumerate(d.torque_limit):
            self.p[f"torque_limit[{i + 1}]"] = lim
        for i, joint in enumerate(d.disturbance):
            for k, (a, w) in enumerate(joint):
                self.p[f"disturbance_amplitude[{i + 1},{k + 1}]"] = a
                self.p[f"disturbance_frequency[{i + 1},{k + 1}]"] = w
        for i, v in enumerate((0.5, 0.5)):
            self.p[f"q0[{i + 1}]"] = v
            self.p[f"dq0[{i + 1}]"] = 0.0
        self.u = {"tau": [0.0, 0.0], "tau_ext": [0.0, 0.0]}
        self.y = {"q": [0.5, 0.5], "dq": [0.0, 0.0], "q_link": [0.5, 0.5]}
        if set(self.p) != set(_PARAMETERS):
            raise ValueError(f"parameters without a unit and description: {sorted(set(self.p) ^ set(_PARAMETERS))}")
        for key in self.p:
            self._add_parameter(key, *_PARAMETERS[key])
        drive = drive_values(d.drive)
        for name, desc in (("tau", "commanded joint torque (saturated at torque_limit)"),
                           ("tau_ext", "external disturbance torque")):
            for i in range(2):
                self._add(f"{name}[{i + 1}]", Fmi2Causality.input, Fmi2Variability.continuous, "N.m",
                          f"{desc}, joint {i + 1}", getter=(lambda s=self.u[name], i=i: s[i]),
                          setter=self._item_setter(self.u[name], i), start=0.0)
        for name, unit, desc in (("q", "rad", "joint position"), ("dq", "rad/s", "joint velocity")):
            for i in range(2):
                self._add(f"{name}[{i + 1}]", Fmi2Causality.output, Fmi2Variability.continuous, unit,
                          f"{desc}, joint {i + 1}", getter=(lambda s=self.y[name], i=i: s[i]), deps=[],
                          init_deps=[f"{'q0' if name == 'q' else 'dq0'}[{i + 1}]"]
                          + (_q_init_deps(i + 1) if name == "q" else ["measurement_latency"]))
        for i in range(2):
            self._add(f"ddq[{i + 1}]", Fmi2Causality.output, Fmi2Variability.continuous, "rad/s2",
                      f"joint acceleration at the current time with the current inputs, joint {i + 1}",
                      getter=(lambda i=i: self._acceleration()[i]),
                      deps=["tau[1]", "tau[2]", "tau_ext[1]", "tau_ext[2]"],
                      init_deps=["q0[1]", "q0[2]", "dq0[1]", "dq0[2]", "tau[1]", "tau[2]", "tau_ext[1]", "tau_ext[2]"])
        for i in range(2):
            self._add(f"q_link[{i + 1}]", Fmi2Causality.output, Fmi2Variability.continuous, "rad",
                      f"true link position (no encoder noise, latency or motor side), joint {i + 1}",
                      getter=(lambda i=i: self.y["q_link"][i]), deps=[], init_deps=[f"q0[{i + 1}]"])
        for key, value in drive.items():
            self.p[key] = value
            self._add_parameter(key, *_DRIVE_PARAMETERS[key])

    def _params(self) -> TwoLinkParams:
        p = self.p
        friction = tuple(JointFriction(*(p[f"{name}[{i}]"] for name, _, _ in _FRICTION)) for i in (1, 2))
        dist = tuple(tuple((p[f"disturbance_amplitude[{i},{k}]"], p[f"disturbance_frequency[{i},{k}]"])
                           for k in (1, 2)) for i in (1, 2))
        return TwoLinkParams(**{n: p[n] for n, _, _, _ in _SCALARS}, friction=friction,
                             torque_limit=(p["torque_limit[1]"], p["torque_limit[2]"]), disturbance=dist,
                             drive=drive_from(p, 2))

    def _acceleration(self):
        if self.arm is None:
            return [0.0, 0.0]
        return self.arm.acceleration_now(self.u["tau"], self.u["tau_ext"])

    def _make_arm(self):
        return TwoLinkArm(self._params(), q0=(self.p["q0[1]"], self.p["q0[2]"]),
                          dq0=(self.p["dq0[1]"], self.p["dq0[2]"]), t0=self.t0)

    def _publish(self):
        self.y["q"][:] = self.arm.measured_q()
        self.y["dq"][:] = self.arm.measured_dq()
        self.y["q_link"][:] = self.arm.x[:2]
