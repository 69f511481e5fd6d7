"""The joint references of the paper's Elfin3 experiments (Section 5, Cases 1-5), in the arm's absolute angles.

Cases 1-2: q_d,i = HOME_i + A (1 - cos(w t)) on joints 2 and 3 (A = 0.0873 rad, w = pi or 2 pi), HOME_i on the
others.  Cases 3-5: the joint path of the Cartesian square of the case (:class:`CartesianSquareReference`), at
rest at the start pose for a lead-in of 1 s.  The study (:mod:`pcvg_fmu.studies.elfin.cases`) builds its cases
on these; ``pcvg tune --reference elfin-case-N`` and the reference FMU use them too.
"""
from __future__ import annotations

import math
from functools import lru_cache

from .cartesian import DEFAULT_START_POSE, CartesianSquareReference
from .trajectories import CosineReference, DelayedReference

__all__ = ["N_JOINTS", "HOME_POSE", "JOINT_CASE_JOINTS", "JOINT_CASE_AMPLITUDE", "JOINT_CASE_OMEGA",
           "CARTESIAN_CASES", "CARTESIAN_LEAD_IN", "square", "joint_cosine", "case_reference"]

#: Number of joints of the Elfin3.
N_JOINTS = 6
#: Home pose of every case (rad, absolute): the Cartesian start pose.
HOME_POSE = tuple(float(x) for x in DEFAULT_START_POSE)
#: Joints (0-based) that move in Cases 1-2: the paper's joints 2 and 3.
JOINT_CASE_JOINTS = (1, 2)
#: Amplitude A of q_d = A (1 - cos(w t)) in Cases 1-2 (rad, 5 deg).
JOINT_CASE_AMPLITUDE = 0.0873
#: Angular frequency w of Cases 1 and 2 (rad/s).
JOINT_CASE_OMEGA = {1: math.pi, 2: 2.0 * math.pi}
#: The Cartesian cases (the square).
CARTESIAN_CASES = (3, 4, 5)
#: Hold at the start pose before the square (s).
CARTESIAN_LEAD_IN = 1.0


@lru_cache(maxsize=None)
def square(number: int) -> CartesianSquareReference:
    """The square of Case ``number`` (3-5) from :data:`HOME_POSE`, built once (it solves an IK table)."""
    return CartesianSquareReference.case(number, start_pose=HOME_POSE)


def joint_cosine(omega: float) -> CosineReference:
    """The joint reference of Cases 1-2 at angular frequency ``omega`` (rad/s)."""
    amplitude = tuple(JOINT_CASE_AMPLITUDE if j in JOINT_CASE_JOINTS else 0.0 for j in range(N_JOINTS))
    return CosineReference(start=HOME_POSE, amplitude=amplitude, omega=omega)


def case_reference(number: int, lead_in: float = CARTESIAN_LEAD_IN):
    """The joint reference of the paper's Case ``number`` (1-5); ValueError for another number."""
    if number in JOINT_CASE_OMEGA:
        return joint_cosine(JOINT_CASE_OMEGA[number])
    if number in CARTESIAN_CASES:
        return DelayedReference(square(number), lead_in)
    raise ValueError(f"case number = {number!r}: the Elfin3 cases are 1-5")
