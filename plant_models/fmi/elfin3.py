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

from ..arms.elfin3 import elfin3_description
from ..elfin3.arm import Elfin3Arm
from ..elfin3.params import N_JOINTS, Elfin3Params
from ..friction import JointFriction
from .arm import FRICTION_NAMES, ArmSlave
from .drive_params import drive_from
from .units import ELFIN3_UNITS

__all__ = ["Elfin3Slave", "DEFAULT_Q0"]

#: Start pose of the FMU: the arm's Cartesian-test pose (upper arm 15 deg forward, forearm level, tool down).
DEFAULT_Q0 = (0.0, -math.pi / 12, 5 * math.pi / 12, 0.0, math.pi / 2, 0.0)


class Elfin3Slave(ArmSlave):
    """The Elfin3 arm as a co-simulation FMU: the arm contract (:class:`.arm.ArmSlave`) over the Python model
    :class:`plant_models.elfin3.Elfin3Arm`."""

    description = ("Six-joint Han's Robot Elfin3 arm: rigid-body dynamics from the vendor's URDF figures, rotor "
                   "inertia through the gear, Stribeck friction, payload at the tool, encoder quantisation")
    ARM = elfin3_description()
    DEFAULT_Q0 = DEFAULT_Q0
    UNITS = ELFIN3_UNITS

    def _params(self) -> Elfin3Params:
        p = self.p
        flag = p["quantise_encoder"]
        if flag not in (0.0, 1.0):
            raise ValueError(f"quantise_encoder = {flag}: must be 0 or 1")
        step = p["payload_step_time"] if p["payload_step_time"] >= 0 else None
        friction = [JointFriction(*(p[f"{n}[{i + 1}]"] for n in FRICTION_NAMES)) for i in range(N_JOINTS)]
        return Elfin3Params.from_json(payload_mass=p["payload_mass"], payload_step_time=step,
                                      payload_mass_after=p["payload_mass_after"] if step is not None else None,
                                      gravity=p["gravity"], quantise_encoder=flag == 1.0,
                                      max_substep=p["max_substep"], effort_limit=self._joint("effort_limit"),
                                      rotor_inertia=self._joint("rotor_inertia"), friction=friction,
                                      drive=drive_from(p, N_JOINTS, motor_inertia=False))

    def _make_arm(self):
        return Elfin3Arm(self._params(), q0=self._joint("q0"), dq0=self._joint("dq0"), t0=self.t0)

