"""Six-joint Elfin3 experiments of the paper's Section 5 (Cases 1-5) and one fixed set of gains.

This module is data plus a pure-Python closed loop: the cases
(:class:`ElfinCase`, :data:`ELFIN_CASES`, :func:`elfin_case`), the gains of
the three controllers for the simulated Elfin3 (:func:`elfin_controller_params`),
the closed loop (:func:`run_case_python`), the scoring (:func:`score_case`)
and the search that chose the gains (:func:`tune_on_case1`).

The cases
---------
Home pose ``HOME_POSE`` = the Cartesian start pose
(:data:`pcvg_fmu.references.cartesian.DEFAULT_START_POSE`: q2 = -15 deg, q3 = 75 deg,
q5 = 90 deg), where gravity loads joints 2 and 3 (10.1 and -7.1 N m at rest,
13.9 and -10.2 N m with 1 kg at the tool).

* Case 1: ``q_ref = HOME + 0.0873 (1 - cos(pi t))`` on joints 2 and 3, ``HOME``
  on the others; the arm starts at rest at ``q(0) = HOME + 0.0175`` on joints
  2 and 3 (``e(0) = +0.0175`` rad there, 0 elsewhere); no load; 6 s.
* Case 2: as Case 1 with ``2 pi`` and 1 kg at the tool; 6 s.
* Cases 3-5: the 100 mm square of
  :meth:`pcvg_fmu.references.cartesian.CartesianSquareReference.case` from ``HOME``
  (Case 5 with 1 kg).  The arm starts at rest on the path, is held at the start
  pose for ``CARTESIAN_LEAD_IN`` = 1 s (on the robot the drives hold the arm
  before a motion starts; here that lets the observers, whose gain ramps up
  over 0.3 s, and the PID integrators take up gravity first), traces the
  square and rests ``CARTESIAN_SETTLE`` = 0.5 s.  Me / Ae are taken over the
  square and the rest (``ElfinCase.score_window``).

Joint coordinates: the controllers see ``q - HOME_POSE`` (encoders zeroed at
home), so their references start at zero, as the paper's
``q_d = 0.0873 (1 - cos w t)`` does, and their observers, which start at
zero, start next to the arm.  Fed absolute angles, the observers would start
up to 1.31 rad from the arm and every drive would saturate at start-up.
Results are returned in absolute angles.  An FMU set-up must do the same:
subtract ``ElfinCase.joint_offset`` from the plant's ``q`` before the
controller and feed it ``ElfinCase.controller_reference()``.

The plant is :class:`plant_models.six_dof.Elfin3Arm` with its default
("not_from_vendor") drive figures, RK4 substeps of at most 0.5 ms, and
encoder quantisation on (19 bits on the motor, gear 101:
4.7e-7 rad at the joint; with the fixed gains, switching it off changes no
figure below by more than 3 %).

Fixed parts of every controller
-------------------------------
* b0 = 1 / M_ii at ``HOME_POSE`` without payload (:data:`ELFIN_B0`):
  M_ii = 0.506, 0.739, 0.366, 0.0644, 0.0583, 0.0513 kg m^2 (0.153 / 0.051 kg
  m^2 of it is the rotor inertia reflected through the gear).  Both ESO-based
  controllers use the same b0; the PID's gains are scaled by J_i = 1 / b0_i.
  (With 1/M_ii the eigenvalues of M^-1 diag(1/b0) over the cases' poses lie
  in 0.47-1.97: the decentralised design treats the 2-3 coupling as part of
  the lumped disturbance.)
* Funnel of the paper's Table 3 (:data:`ELFIN_FUNNEL`): mu0 = 0.025,
  mu_inf = 0.005 rad, l = 10 1/s, rho1 = rho2 = 1, on every joint; e(0) =
  0.0175 < 0.025 in Cases 1-2, 0 in Cases 3-5.  The same funnel scores every
  controller.
* Friction model of the PPC-VGFESO: 0.8 x the plant's true friction,
  g1..g6 = (s, a, b, c, k, d) of ``plant_models.six_dof.default_true_friction``
  (e.g. joint 2: 0.4, 150, 10, 2.0, 150, 1.6).  ADRC and PID have none.
* Observer ramp (14), PPC-VGFESO and ADRC alike, as the paper does "for
  safety": omega0 = 0, tL = 0.3 s (Table 3).
* Torque limits: the plant's effort limits, 200, 200, 200, 104, 34, 34 N m.

The gains and how they were found
---------------------------------
``tune_on_case1()`` (coordinate search, about 2 CPU minutes in one process)
tuned each controller on Case 1's trajectory and nothing else:

* objective: RMS of the tracking error of joints 2 and 3 over [1, 4] s of a
  4 s run of Case 1 (the project's RMS window starts at 1 s; the start-up is
  judged by the constraints);
* admissible: no torque saturation on any joint over the whole run (start-up
  included) and no oscillation (RMS of the sample-to-sample torque change
  <= 1e-3 of the limit after 0.5 s: a sound loop has ~2e-4, an unstable one
  0.1-1.5), both without load and, as a robustness check, with the Elfin3's
  rated 3 kg payload on the same trajectory;
* search: from a seed, each gain in turn over its grid (the others held), the
  best admissible candidate replaces the incumbent if it is at least 1 %
  better; passes until one changes nothing.  Grids (``TUNING_SPACES``):

  - PPC-VGFESO: k1 in {2.5e-3, 5e-3, 1e-2, 2e-2, 3e-2, 4e-2}, k2 in
    {25, 50, 100, 150, 200, 300, 400}, omegaT in {200, 300, 400, 500, 600, 800},
    R in {2e3, 2e4, 2e5};
  - ADRC (kp = wc^2, kv = 2 zeta wc): wc in {50, 75, 100, 150, 200, 250, 300},
    zeta in {0.7, 1, 1.4}, omegaT in {200, ..., 800} as above;
  - PID (kp = 3 J w^2, kd = 3 J w kd_factor, ki = J w^3 ki_factor: a triple
    pole at -w for factors 1): w in {30, 40, 50, 60, 70, 80}, kd_factor in
    {0.25, 0.5, 1, 2, 3}, ki_factor in {0.25, 0.5, 1, 2, 4}.

Result (the constants :data:`PPC_GAINS`, :data:`ADRC_GAINS`, :data:`PID_GAINS`):

* PPC-VGFESO (:data:`PPC_GAINS`): k1 = 0.01, k2 = 200, omegaT = 500 rad/s,
  R = 2e4 on every joint (+ the fixed parts above).  Linearised at mu_inf
  (z r ~ e / mu_inf^2 = 4e4 e) the error loop is
  s^2 + (k1 / mu_inf^2 + k2) s + (1 + k1 k2) / mu_inf^2 = s^2 + 600 s + 1.2e5:
  poles at -300 +- 173i rad/s.
* ADRC (:data:`ADRC_GAINS`): wc = 150 rad/s, zeta = 1, i.e. kp = 22500,
  kv = 300 on every joint; omegaT = 600 rad/s.
* PID (:data:`PID_GAINS`): w = 70 rad/s, kd_factor = 0.5, ki_factor = 1:
  kp = 7432, 10857, 5381, 947, 858, 754 N m/rad; ki = 1.734e5, 2.533e5,
  1.255e5, 2.21e4, 2.00e4, 1.76e4 N m/(rad s); kd = 53.1, 77.5, 38.4, 6.77,
  6.13, 5.38 N m s/rad (joints 1-6).

Case 1 objective (RMS e of joints 2-3 over [1, 4] s): PPC-VGFESO 1.52e-6 rad,
ADRC 1.88e-5 rad, PID 9.77e-5 rad (34, 29 and 23 runs; 49, 41 and 30 s).
What bounds each: the PPC-VGFESO by torque chatter from the quantised encoder
(k1 = 0.02 at k2 = 100: roughness 2.3e-3; k2 = 300: 2.9e-3 and saturated)
and by instability (omegaT = 600; k1 = 0.02 at k2 = 200); the ADRC by chatter
(wc = 300 at omegaT = 400) and instability (wc = 200 at omegaT = 600;
omegaT = 800); the PID by the start-up torque (w = 80 saturates joint 2 on
the 1 deg initial error; the chosen gains use 194 of 200 N m there), by
chatter (kd_factor = 3) and by instability (ki_factor = 4).  Without the
quantised encoder the PPC-VGFESO search would end at k1 = 0.02, k2 = 100,
omegaT = 400.  Each chosen gain lies inside its grid.

Measured on this plant (pure Python at 1 kHz: :func:`run_cases_python`, then
:func:`score_case`).  Joints 2 and 3: max |e| over 0.5-3 s and RMS e over 1-10 s (rad), share
of samples inside the funnel; max |tau| over joints 2-3 (N m); Me / Ae (mm):

====  ==========  =================  =================  ===========  =====  ================
case  controller  joint 2 max, RMS   joint 3 max, RMS   inside 2/3   |tau|  Me / Ae (mm)
====  ==========  =================  =================  ===========  =====  ================
1     PPC-VGFESO  9.0e-6, 1.2e-6     1.4e-5, 1.8e-6     100 / 100 %  171
1     ADRC        1.0e-4, 1.5e-5     1.5e-4, 2.2e-5     99.0 / 97.9  36
1     PID         4.2e-4, 7.5e-5     6.1e-4, 1.2e-4     100 / 100    194
2     PPC-VGFESO  1.8e-5, 3.1e-6     2.6e-5, 4.0e-6     100 / 100 %  171
2     ADRC        1.5e-4, 3.1e-5     2.1e-4, 4.3e-5     98.8 / 97.7  57
2     PID         5.4e-4, 1.3e-4     7.4e-4, 1.8e-4     100 / 100    194
3     PPC-VGFESO  3.3e-6, 1.2e-6     5.1e-6, 1.4e-6     100 / 100    16     0.0018 / 0.00046
3     ADRC        4.8e-5, 1.1e-5     7.1e-5, 1.6e-5     98.6 / 98.4  31     0.0285 / 0.0046
3     PID         2.2e-4, 5.1e-5     3.4e-4, 7.4e-5     100 / 100    14     0.156 / 0.0203
4     PPC-VGFESO  5.1e-6, 1.9e-6     6.0e-6, 2.2e-6     100 / 100    16     0.0024 / 0.00072
4     ADRC        5.6e-5, 1.7e-5     8.8e-5, 2.3e-5     98.3 / 98.1  31     0.0376 / 0.0069
4     PID         2.6e-4, 6.7e-5     3.8e-4, 9.0e-5     100 / 100    15     0.162 / 0.0291
5     PPC-VGFESO  5.1e-6, 1.9e-6     6.3e-6, 2.2e-6     100 / 100    21     0.0029 / 0.00076
5     ADRC        5.7e-5, 1.8e-5     9.2e-5, 2.3e-5     97.9 / 97.7  48     0.0405 / 0.0070
5     PID         2.6e-4, 7.0e-5     3.9e-4, 9.2e-5     100 / 100    19     0.174 / 0.0368
====  ==========  =================  =================  ===========  =====  ================

* The PPC-VGFESO stays inside its funnel on 100 % of the samples of every
  joint in every case and never saturates (its largest torque, 171 N m on
  joint 2, is the start-up of Cases 1-2 removing the 1 deg initial error).
  The ADRC leaves the funnel only during start-up: while its observer gain
  ramps up (tL = 0.3 s) nothing holds the arm against gravity, which sags by
  up to 0.044 rad; after that it stays inside.  The PID stays inside.
* Cartesian ordering PPC-VGFESO < ADRC < PID holds for Me and Ae in Cases
  3, 4 and 5.  PPC-VGFESO / PID: Me 0.011, 0.015, 0.016 (paper 0.39, 0.50,
  0.59); Ae 0.023, 0.025, 0.021 (paper 0.31, 0.29, 0.31).  The ranking is
  the paper's; the ratios and the absolute errors are not: the simulated arm
  has no sensor noise beyond quantisation, no joint compliance, torque
  ripple or delay, and the PPC-VGFESO's friction model has exactly the
  shape of the true friction, so all three controllers track far better
  than on the robot (Me 8-10x smaller than Table 4 for the PID, 36-38x
  for the ADRC, 290-350x for the PPC-VGFESO), and the model-based one
  gains the most.
* The joint maxima of Cases 3-5 (not in the table: 5-9e-3 rad PPC-VGFESO,
  2-4e-2 rad ADRC, 0.8-1.8e-3 rad PID) are start-up sag during the lead-in,
  outside the Me / Ae window.
* Without encoder quantisation the fixed gains give the same figures within
  3 %.
* Cost: about 2 s of CPU per controller and case (6 s of simulated time),
  32 s for all fifteen runs.
"""
from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Callable, Sequence

import numpy as np

from ...references.cartesian import DEFAULT_START_POSE, CartesianSquareReference, cartesian_errors
from ...core.controllers import KIND_ORDER, make_controller
from ...core.friction import FrictionModel
from ...references.kinematics import forward_kinematics
from ...analysis.metrics import Funnel, joint_metrics
from ...core.params import ADRCParams, PAPER_SAMPLE_PERIOD, PIDParams, PPCParams
from ...simulation import ClosedLoopResult, run_closed_loop, with_columns
from ...references.trajectories import CosineReference

__all__ = [
    "N_JOINTS", "HOME_POSE", "CONTROLLER_ORDER", "ELFIN_FUNNEL", "ELFIN_B0", "PAPER_TABLE4_MM",
    "PPC_GAINS", "ADRC_GAINS", "PID_GAINS", "TUNING_SPACES",
    "ElfinCase", "ELFIN_CASES", "elfin_case", "ShiftedReference", "DelayedReference",
    "elfin_controller_params", "ppc_params_from_gains", "adrc_params_from_gains", "pid_params_from_gains",
    "plant_inertia_b0", "nominal_friction_model", "plant_torque_limits",
    "run_case_python", "run_cases_python", "score_case", "evaluate_on_case1", "tune_on_case1", "SearchSpace",
]

#: Number of joints of the Elfin3.
N_JOINTS = 6
#: Controllers in the order of the paper's tables.
CONTROLLER_ORDER = KIND_ORDER

# ----------------------------------------------------------------- the cases
#: Home pose of every case (rad, absolute): the Cartesian start pose.
HOME_POSE = tuple(float(x) for x in DEFAULT_START_POSE)
#: Joints (0-based) that move in Cases 1-2: the paper's joints 2 and 3.
JOINT_CASE_JOINTS = (1, 2)
#: Amplitude A of q_d = A (1 - cos(w t)) in Cases 1-2 (rad, 5 deg).
JOINT_CASE_AMPLITUDE = 0.0873
#: Start of the moving joints above the reference in Cases 1-2 (rad, 1 deg).
JOINT_CASE_START_OFFSET = 0.0175
#: Angular frequency w of Cases 1 and 2 (rad/s).
JOINT_CASE_OMEGA = {1: math.pi, 2: 2.0 * math.pi}
#: Length of the joint-space runs (s): three periods of Case 1, six of Case 2.
JOINT_CASE_DURATION = 6.0
#: Payload of Cases 2 and 5 (kg), a point mass at the tool point.
CASE_PAYLOAD_KG = 1.0
#: Hold at the start pose before the square (s).
CARTESIAN_LEAD_IN = 1.0
#: Rest after the square (s).
CARTESIAN_SETTLE = 0.5
#: Largest plant integration substep (s): two RK4 substeps per 1 ms control period.
PLANT_MAX_SUBSTEP = 5.0e-4
#: The encoders are quantised (the plant's 19-bit-per-motor-turn resolution).
PLANT_QUANTISE_ENCODER = True
#: Decimals of the case durations (ms resolution, the control period).
DURATION_DECIMALS = 3

_CASE_TITLES = {
    1: "joints 2-3: 0.0873 (1 - cos(pi t)), no load",
    2: "joints 2-3: 0.0873 (1 - cos(2 pi t)), 1 kg load",
    3: "square 100 mm: 300 mm/s, 600 mm/s^2, 4000 mm/s^3, no load",
    4: "square 100 mm: 600 mm/s, 1200 mm/s^2, 8000 mm/s^3, no load",
    5: "square 100 mm: 600 mm/s, 1200 mm/s^2, 8000 mm/s^3, 1 kg load",
}
_CASE_PAYLOADS = {1: 0.0, 2: CASE_PAYLOAD_KG, 3: 0.0, 4: 0.0, 5: CASE_PAYLOAD_KG}

#: The paper's Table 4: {case: {controller: (Me, Ae)}} in mm.
PAPER_TABLE4_MM = {
    3: {"pid": (1.3109, 0.5777), "adrc": (1.0259, 0.4698), "ppc_vgfeso": (0.5168, 0.1797)},
    4: {"pid": (1.6132, 0.8421), "adrc": (1.4208, 0.7202), "ppc_vgfeso": (0.7996, 0.2472)},
    5: {"pid": (1.6893, 0.8678), "adrc": (1.5230, 0.7481), "ppc_vgfeso": (0.9948, 0.2725)},
}

#: Prescribed performance (4)-(5) of every joint, the paper's Table 3.
ELFIN_FUNNEL = {"mu0": 0.025, "mu_inf": 0.005, "l": 10.0, "rho1": 1.0, "rho2": 1.0}


# ----------------------------------------------------------------- references
@dataclass(frozen=True)
class ShiftedReference:
    """A reference minus a constant joint offset: ``(q_ref - offset, dq_ref, ddq_ref)``.

    Parameters
    ----------
    reference : Reference
        Any object with ``n_joints`` and ``evaluate(t)``.
    offset : tuple of float
        Subtracted from the positions (rad).
    """

    reference: object
    offset: tuple

    @property
    def n_joints(self) -> int:
        return self.reference.n_joints

    def evaluate(self, t):
        q, dq, ddq = self.reference.evaluate(t)
        return [a - b for a, b in zip(q, self.offset)], list(dq), list(ddq)


@dataclass(frozen=True)
class DelayedReference:
    """A reference started ``delay`` seconds late; before that it rests at its t = 0 position.

    Parameters
    ----------
    reference : Reference
    delay : float
        Delay (s), >= 0.
    """

    reference: object
    delay: float

    @property
    def n_joints(self) -> int:
        return self.reference.n_joints

    def evaluate(self, t):
        if t < self.delay:
            q, _, _ = self.reference.evaluate(0.0)
            n = len(q)
            return list(q), [0.0] * n, [0.0] * n
        return self.reference.evaluate(t - self.delay)


@lru_cache(maxsize=None)
def _square(number: int) -> CartesianSquareReference:
    """The square of Case ``number`` from :data:`HOME_POSE`, built once (it solves an IK table)."""
    return CartesianSquareReference.case(number, start_pose=HOME_POSE)


# ----------------------------------------------------------------- the case record
@dataclass(frozen=True)
class ElfinCase:
    """One experiment of the paper's Section 5 on the simulated Elfin3.

    Build them with :func:`elfin_case`; ``dataclasses.replace`` makes variants
    (e.g. another payload).

    Attributes
    ----------
    number : int
        The paper's case number, 1-5.
    title : str
    payload_mass : float
        Point mass at the tool (kg).
    duration : float
        Run length (s).
    q0 : tuple of 6 float
        Initial joint angles of the plant (rad, absolute); the arm starts at rest.
    cartesian : bool
        True for the square (Cases 3-5).
    omega : float or None
        Angular frequency of the joint-space reference (Cases 1-2, rad/s).
    lead_in : float
        Hold at the start pose before the square (s, Cases 3-5).
    joint_offset : tuple of 6 float
        Zero of the controllers' joint coordinates (rad, absolute): they see
        ``q - joint_offset``.
    sample_period : float
        Control period (s).
    max_substep : float
        Largest plant integration substep (s).
    quantise_encoder : bool
        The plant reports quantised joint angles.
    """

    number: int
    title: str
    payload_mass: float
    duration: float
    q0: tuple
    cartesian: bool
    omega: float | None = None
    lead_in: float = 0.0
    joint_offset: tuple = HOME_POSE
    sample_period: float = PAPER_SAMPLE_PERIOD
    max_substep: float = PLANT_MAX_SUBSTEP
    quantise_encoder: bool = PLANT_QUANTISE_ENCODER

    # ------------------------------------------------------------ references
    def square(self) -> CartesianSquareReference:
        """The Cartesian square (Cases 3-5 only)."""
        if not self.cartesian:
            raise ValueError(f"case {self.number} is a joint-space case: it has no square")
        return _square(self.number)

    def reference(self):
        """The joint reference in the plant's absolute angles (``Reference`` protocol).

        Cases 1-2: ``HOME_i + 0.0873 (1 - cos(omega t))`` on joints 2 and 3 and
        ``HOME_i`` on the others.  Cases 3-5: the square's joint path, at rest
        at the start pose until ``lead_in``.
        """
        if self.cartesian:
            return DelayedReference(self.square(), self.lead_in)
        amplitude = tuple(JOINT_CASE_AMPLITUDE if j in JOINT_CASE_JOINTS else 0.0 for j in range(N_JOINTS))
        return CosineReference(start=HOME_POSE, amplitude=amplitude, omega=self.omega)

    def controller_reference(self):
        """The reference the controllers are fed: :meth:`reference` minus ``joint_offset``."""
        return ShiftedReference(self.reference(), tuple(self.joint_offset))

    def desired_point(self, t: float) -> list:
        """Desired tool point p_d(t) (m, base frame), Cases 3-5 only."""
        return self.square().cartesian(max(float(t) - self.lead_in, 0.0))

    def desired_points(self, t) -> np.ndarray:
        """Desired tool points at the times ``t`` (shape (T,)): array (T, 3) in m."""
        return np.array([self.desired_point(x) for x in np.asarray(t, dtype=float)]).reshape(-1, 3)

    @property
    def score_window(self) -> tuple:
        """(start, end) of the Cartesian metrics (s): the square and the rest after it."""
        return (self.lead_in, self.duration)

    # ------------------------------------------------------------ the plant
    def plant_overrides(self) -> dict:
        """Keyword overrides of ``plant_models.six_dof.Elfin3Params.from_json`` for this case."""
        return {"payload_mass": float(self.payload_mass), "max_substep": float(self.max_substep),
                "quantise_encoder": bool(self.quantise_encoder)}

    def plant_params(self) -> dict:
        """Start values of the Elfin3 plant FMU by FMI name: payload, substep, quantisation, q0[i], dq0[i]."""
        out = {"payload_mass": float(self.payload_mass), "max_substep": float(self.max_substep),
               "quantise_encoder": 1.0 if self.quantise_encoder else 0.0}
        for i, q in enumerate(self.q0):
            out[f"q0[{i + 1}]"] = float(q)
            out[f"dq0[{i + 1}]"] = 0.0
        return out

    def make_plant(self):
        """A fresh ``Elfin3Arm`` at ``q0``, at rest, with this case's payload."""
        from plant_models.six_dof import Elfin3Arm, Elfin3Params

        return Elfin3Arm(Elfin3Params.from_json(**self.plant_overrides()), q0=self.q0)

    # ------------------------------------------------------------ scoring
    @property
    def funnel_params(self) -> dict:
        """The funnel that scores every controller: per-joint tuples of mu0, mu_inf, l, rho1, rho2."""
        return {k: (float(v),) * N_JOINTS for k, v in ELFIN_FUNNEL.items()}

    def funnel(self) -> Funnel:
        """:class:`pcvg_fmu.analysis.metrics.Funnel` of :attr:`funnel_params`."""
        return Funnel(**self.funnel_params)

    def to_dict(self) -> dict:
        """Plain-data description (for a results folder)."""
        return {"number": self.number, "title": self.title, "payload_mass": self.payload_mass,
                "duration": self.duration, "q0": list(self.q0), "cartesian": self.cartesian,
                "omega": self.omega, "lead_in": self.lead_in, "joint_offset": list(self.joint_offset),
                "sample_period": self.sample_period, "plant_params": self.plant_params(),
                "funnel": {k: list(v) for k, v in self.funnel_params.items()},
                "score_window": list(self.score_window) if self.cartesian else None}


def _joint_case(number: int) -> ElfinCase:
    q0 = tuple(h + (JOINT_CASE_START_OFFSET if j in JOINT_CASE_JOINTS else 0.0) for j, h in enumerate(HOME_POSE))
    return ElfinCase(number=number, title=_CASE_TITLES[number], payload_mass=_CASE_PAYLOADS[number],
                     duration=JOINT_CASE_DURATION, q0=q0, cartesian=False, omega=JOINT_CASE_OMEGA[number])


def _cartesian_case(number: int) -> ElfinCase:
    duration = round(CARTESIAN_LEAD_IN + _square(number).duration + CARTESIAN_SETTLE, DURATION_DECIMALS)
    return ElfinCase(number=number, title=_CASE_TITLES[number], payload_mass=_CASE_PAYLOADS[number],
                     duration=duration, q0=HOME_POSE, cartesian=True, lead_in=CARTESIAN_LEAD_IN)


@lru_cache(maxsize=None)
def elfin_case(number: int) -> ElfinCase:
    """The paper's Case ``number`` (1-5) on the simulated Elfin3.

    Raises
    ------
    ValueError
        ``number`` is not 1-5.
    """
    if number not in _CASE_TITLES:
        raise ValueError(f"case number = {number!r}: the Elfin3 cases are {sorted(_CASE_TITLES)}")
    return _joint_case(number) if number in JOINT_CASE_OMEGA else _cartesian_case(number)


class _CaseTable(Mapping):
    """Read-only ``{number: ElfinCase}``; a Cartesian case is built on first access (IK table)."""

    def __getitem__(self, number):
        if number not in _CASE_TITLES:
            raise KeyError(number)
        return elfin_case(number)

    def __iter__(self):
        return iter(sorted(_CASE_TITLES))

    def __len__(self):
        return len(_CASE_TITLES)

    def __repr__(self):
        return f"ELFIN_CASES({', '.join(f'{n}: {t!r}' for n, t in sorted(_CASE_TITLES.items()))})"


#: The five cases, ``ELFIN_CASES[n]`` for n = 1..5.
ELFIN_CASES = _CaseTable()


# ----------------------------------------------------------------- plant-derived constants
def plant_inertia_b0(payload_mass: float = 0.0, pose: Sequence[float] = HOME_POSE) -> tuple:
    """1 / M_ii of the plant at ``pose`` (reflected rotor inertia included), per joint (1/(kg m^2))."""
    from plant_models.six_dof import Elfin3Arm, Elfin3Params

    arm = Elfin3Arm(Elfin3Params.from_json(payload_mass=payload_mass), q0=pose)
    m = arm.mass_matrix(arm.q)
    return tuple(1.0 / m[i][i] for i in range(N_JOINTS))


#: The controller's friction model is this fraction of the true friction (as in Section 4).
NOMINAL_FRICTION_SCALE = 0.8


def nominal_friction_model(scale: float = NOMINAL_FRICTION_SCALE) -> FrictionModel:
    """The PPC-VGFESO's friction model (10): ``scale`` x the plant's true friction.

    The plant's law ``s (tanh(a v) - tanh(b v)) + c tanh(k v) + d v`` is eq. (10)
    with g1..g6 = (s, a, b, c, k, d); the amplitudes g1, g4, g6 are scaled.
    """
    from plant_models.six_dof import Elfin3Params

    return FrictionModel([f.as_tuple() for f in Elfin3Params.from_json().friction]).scaled(scale)


def plant_torque_limits() -> tuple:
    """The plant's effort limits (N m), the controllers' torque limits."""
    from plant_models.six_dof import Elfin3Params

    return tuple(Elfin3Params.from_json().effort_limit)


# ----------------------------------------------------------------- parameter builders
#: Observer ramp (14) of both ESO-based controllers, the paper's Table 3.
OBSERVER_OMEGA0 = 0.0
OBSERVER_RAMP_TIME = 0.3
#: b0 = 1 / M_ii at HOME_POSE without payload (1/(kg m^2)), 4 significant digits
#: of :func:`plant_inertia_b0`.
ELFIN_B0 = (1.978, 1.354, 2.732, 15.52, 17.14, 19.51)


def ppc_params_from_gains(k1, k2, omegaT, R, sample_period: float = PAPER_SAMPLE_PERIOD) -> PPCParams:
    """PPC-VGFESO for the Elfin3: the gains given, the fixed parts (funnel, b0, friction, ramp, limits) filled in."""
    return PPCParams(n_joints=N_JOINTS, **ELFIN_FUNNEL, k1=k1, k2=k2, omegaT=omegaT, b0=ELFIN_B0, R=R,
                     omega0=OBSERVER_OMEGA0, tL=OBSERVER_RAMP_TIME, friction=nominal_friction_model(),
                     torque_limit=plant_torque_limits(), sample_period=sample_period)


def adrc_params_from_gains(wc, zeta, omegaT, sample_period: float = PAPER_SAMPLE_PERIOD) -> ADRCParams:
    """ADRC with kp = wc^2, kv = 2 zeta wc (bandwidth parametrisation), the PPC's b0 and observer ramp."""
    wc = np.broadcast_to(np.asarray(wc, dtype=float), (N_JOINTS,))
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), (N_JOINTS,))
    return ADRCParams(n_joints=N_JOINTS, kp=tuple((wc * wc).tolist()), kv=tuple((2.0 * zeta * wc).tolist()),
                      b0=ELFIN_B0, omegaT=omegaT, omega0=OBSERVER_OMEGA0, tL=OBSERVER_RAMP_TIME,
                      torque_limit=plant_torque_limits(), sample_period=sample_period)


def pid_params_from_gains(w, kd_factor=1.0, ki_factor=1.0, sample_period: float = PAPER_SAMPLE_PERIOD) -> PIDParams:
    """PID scaled by each joint's inertia J_i = 1 / b0_i.

    kp = 3 J w^2, kd = 3 J w kd_factor, ki = J w^3 ki_factor; with both factors
    1 the nominal loop ``J s^3 + kd s^2 + kp s + ki`` has a triple pole at -w.
    """
    inertia = 1.0 / np.asarray(ELFIN_B0)
    return PIDParams(n_joints=N_JOINTS, kp=tuple((3.0 * inertia * w * w).tolist()),
                     ki=tuple((inertia * w ** 3 * ki_factor).tolist()),
                     kd=tuple((3.0 * inertia * w * kd_factor).tolist()), torque_limit=plant_torque_limits(),
                     sample_period=sample_period)


#: The chosen gains (found by :func:`tune_on_case1`; see the module docstring).
PPC_GAINS = {"k1": 0.01, "k2": 200.0, "omegaT": 500.0, "R": 2e4}
ADRC_GAINS = {"wc": 150.0, "zeta": 1.0, "omegaT": 600.0}
PID_GAINS = {"w": 70.0, "kd_factor": 0.5, "ki_factor": 1.0}


def elfin_controller_params(sample_period: float = PAPER_SAMPLE_PERIOD) -> dict:
    """The fixed gains of every Elfin3 case: ``{"ppc_vgfeso": PPCParams, "adrc": ADRCParams, "pid": PIDParams}``.

    Parameters
    ----------
    sample_period : float
        Control period (s).

    Returns
    -------
    dict
        Six-joint parameter sets (see the module docstring for the values and
        how they were chosen).  ``pcvg_fmu.core.params.flat_params`` turns each into
        FMU start values.
    """
    return {"ppc_vgfeso": ppc_params_from_gains(**PPC_GAINS, sample_period=sample_period),
            "adrc": adrc_params_from_gains(**ADRC_GAINS, sample_period=sample_period),
            "pid": pid_params_from_gains(**PID_GAINS, sample_period=sample_period)}


# ----------------------------------------------------------------- closed loop
class _ControllerFrame:
    """The plant as a controller sees it: measured joint angles minus ``offset``.

    ``run_closed_loop`` reads ``q`` once per sample; each read also logs the
    arm's true angles (``true_q``) for the tool point.
    """

    def __init__(self, arm, offset):
        self.arm = arm
        self.offset = tuple(offset)
        self.true_q = []

    @property
    def q(self):
        self.true_q.append(self.arm.q)
        return [a - b for a, b in zip(self.arm.measured_q(), self.offset)]

    @property
    def dq(self):
        return self.arm.dq

    def step(self, tau, dt):
        self.arm.step(tau, dt)


#: Result columns holding joint positions (returned in absolute angles).
_POSITION_COLUMNS = ("q", "q_ref", "x1_hat")


def run_case_python(case: ElfinCase, controller_name: str, params=None, progress=None,
                    duration: float | None = None) -> ClosedLoopResult:
    """Pure-Python closed loop of one controller on the Elfin3 plant of ``case``.

    Parameters
    ----------
    case : ElfinCase
    controller_name : str
        ``"ppc_vgfeso"``, ``"adrc"`` or ``"pid"``.
    params : PPCParams, ADRCParams or PIDParams, optional
        Default: :func:`elfin_controller_params` at the case's sample period.
    progress : callable, optional
        Progress-bar factory of :func:`pcvg_fmu.simulation.run_closed_loop`.
    duration : float, optional
        Run length (s), default ``case.duration``.

    Returns
    -------
    ClosedLoopResult
        The columns of :func:`pcvg_fmu.simulation.run_closed_loop`, with
        ``q`` (as measured), ``q_ref`` and ``x1_hat`` in absolute angles; for
        Cartesian cases also the tool point ``x, y, z`` (forward kinematics of
        the true angles) and the desired point ``x_d, y_d, z_d`` (m).
        ``meta`` holds the case number, payload and the controllers' joint offset.
    """
    if params is None:
        params = elfin_controller_params(case.sample_period)[controller_name]
    controller = make_controller(controller_name, params)
    plant = _ControllerFrame(case.make_plant(), case.joint_offset)
    duration = case.duration if duration is None else float(duration)
    res = run_closed_loop(controller, plant, case.controller_reference(), duration, progress=progress,
                          label=f"elfin case {case.number} {controller_name}")
    data = res.data.copy()
    for base in _POSITION_COLUMNS:
        if f"{base}[1]" in data.dtype.names:
            for j, off in enumerate(case.joint_offset):
                data[f"{base}[{j + 1}]"] += off
    meta = dict(res.meta, engine="python", case=case.number, payload_mass=case.payload_mass,
                joint_offset=list(case.joint_offset))
    res = ClosedLoopResult(data, res.controller, res.n_joints, res.sample_period, meta)
    if case.cartesian:
        p = forward_kinematics(np.asarray(plant.true_q))
        p_d = case.desired_points(res.data["time"])
        res = with_columns(res, {"x": p[:, 0], "y": p[:, 1], "z": p[:, 2],
                                 "x_d": p_d[:, 0], "y_d": p_d[:, 1], "z_d": p_d[:, 2]})
    return res


def run_cases_python(numbers=(1, 2, 3, 4, 5), controllers=CONTROLLER_ORDER, params=None, progress=None) -> dict:
    """``{case number: {controller: ClosedLoopResult}}`` with the fixed gains (or ``params``)."""
    params = params or elfin_controller_params()
    return {n: {name: run_case_python(elfin_case(n), name, params[name], progress) for name in controllers}
            for n in numbers}


# ----------------------------------------------------------------- scoring
#: Sample times are k Ts in floats; windows are closed and widened by this (s).
TIME_TOLERANCE = 1e-9


def _window_mask(t, window):
    lo, hi = window
    return (t >= lo - TIME_TOLERANCE) & (t <= hi + TIME_TOLERANCE)


def score_case(results_by_controller: dict, case: ElfinCase) -> dict:
    """Metrics of one case: per-joint funnel metrics and, for Cases 3-5, the paper's Me / Ae.

    Parameters
    ----------
    results_by_controller : dict
        Controller name -> ClosedLoopResult (from :func:`run_case_python`, or
        any result with ``time``, ``q[i]``, ``q_ref[i]``, ``tau[i]`` and, for
        Cartesian cases, ``x, y, z, x_d, y_d, z_d``).
    case : ElfinCase

    Returns
    -------
    dict
        ``{"case", "title", "payload_mass", "funnel", "controllers": {name:
        {"joints": [pcvg_fmu.analysis.metrics.joint_metrics per joint], "Me_mm",
        "Ae_mm"}}}``.  Cartesian cases add ``"score_window"`` and, when
        PPC-VGFESO and PID are both present, ``"ratios_ppc_vgfeso_over_pid"``
        and ``"paper_ratios_ppc_vgfeso_over_pid"`` (``{"Me", "Ae"}``, the latter
        from Table 4).  Every controller is judged with the same funnel and the
        plant's torque limits.
    """
    funnel = case.funnel()
    limits = plant_torque_limits()
    out = {"case": case.number, "title": case.title, "payload_mass": case.payload_mass,
           "funnel": {k: list(v) for k, v in case.funnel_params.items()}, "controllers": {}}
    if case.cartesian:
        out["score_window"] = list(case.score_window)
    for name, res in results_by_controller.items():
        t = res.data["time"]
        e = res.column("q") - res.column("q_ref")
        x3 = res.column("x3_hat") if "x3_hat[1]" in res.names() else None
        entry = {"joints": joint_metrics(t, e, res.column("tau"), limits, funnel, x3)}
        if case.cartesian:
            w = _window_mask(t, case.score_window)
            p = np.column_stack([res.data[c][w] for c in ("x", "y", "z")])
            p_d = np.column_stack([res.data[c][w] for c in ("x_d", "y_d", "z_d")])
            err = cartesian_errors(p, p_d)
            entry["Me_mm"], entry["Ae_mm"] = err.max_mm, err.mean_mm
        out["controllers"][name] = entry
    ctrl = out["controllers"]
    if case.cartesian and "ppc_vgfeso" in ctrl and "pid" in ctrl:
        ppc, pid = ctrl["ppc_vgfeso"], ctrl["pid"]
        paper = PAPER_TABLE4_MM[case.number]
        out["ratios_ppc_vgfeso_over_pid"] = {"Me": ppc["Me_mm"] / pid["Me_mm"], "Ae": ppc["Ae_mm"] / pid["Ae_mm"]}
        out["paper_ratios_ppc_vgfeso_over_pid"] = {"Me": paper["ppc_vgfeso"][0] / paper["pid"][0],
                                                   "Ae": paper["ppc_vgfeso"][1] / paper["pid"][1]}
    return out


# ----------------------------------------------------------------- tuning on Case 1
#: RMS of the sample-to-sample torque change (after ``ROUGHNESS_START``, as a
#: fraction of the effort limit) above which a run counts as oscillating or
#: chattering.  A sound loop shows about 2e-4, an unstable one 0.1-1.5.
OSCILLATION_ROUGHNESS = 1e-3
#: Start of the tuning objective's window (s): the project's RMS window (1, 10) s.
TUNING_RMS_START = 1.0
#: Start-up excluded from the roughness (s).
ROUGHNESS_START = 0.5
#: A torque within this fraction of its limit counts as saturated.
SATURATION_TOL = 1e-12
#: Length of each tuning run on Case 1's trajectory (s): two periods of the reference.
TUNING_DURATION = 4.0
#: Payload of the robustness check (kg): the Elfin3's rated payload.  A
#: candidate must also be free of saturation and oscillation with it.
TUNING_ROBUSTNESS_PAYLOAD = 3.0
#: Relative improvement of the objective a candidate needs to replace the incumbent
#: (ties, e.g. of a gain that does not matter, keep the incumbent).
TUNING_MIN_IMPROVEMENT = 0.01
#: Passes of the coordinate search (it stops earlier when a pass changes nothing).
TUNING_MAX_PASSES = 3


def evaluate_on_case1(name: str, params, duration: float | None = None, payload_mass: float = 0.0) -> dict:
    """Score a candidate parameter set on Case 1's trajectory: the tuning objective and constraints.

    Parameters
    ----------
    name : str
        Controller name.
    params : PPCParams, ADRCParams or PIDParams
    duration : float, optional
        Run length (s), default Case 1's.
    payload_mass : float
        Payload at the tool (kg); Case 1 has none.

    Returns
    -------
    dict
        ``rms`` (RMS of e of joints 2-3 over [``TUNING_RMS_START``, end], rad),
        ``max_abs_error`` (rad, same window), ``max_torque_ratio`` (max |tau| /
        limit over all joints and the whole run), ``roughness`` (max over
        joints of RMS(delta tau) / limit after ``ROUGHNESS_START``),
        ``saturated``, ``oscillating`` and ``ok`` (neither).  A plant that
        diverges gives ``ok = False`` and infinite figures.
    """
    case = replace(elfin_case(1), payload_mass=payload_mass)
    try:
        res = run_case_python(case, name, params, duration=duration)
    except (FloatingPointError, ValueError) as exc:          # a diverged plant
        return {"rms": math.inf, "max_abs_error": math.inf, "max_torque_ratio": math.inf,
                "roughness": math.inf, "saturated": True, "oscillating": True, "ok": False, "error": str(exc)}
    t = res.data["time"]
    e = (res.column("q") - res.column("q_ref"))[:, list(JOINT_CASE_JOINTS)]
    tau = res.column("tau") / np.asarray(plant_torque_limits())
    late = t >= ROUGHNESS_START
    rough = float(np.max(np.sqrt(np.mean(np.diff(tau[late], axis=0) ** 2, axis=0))))
    ratio = float(np.max(np.abs(tau)))
    saturated = ratio >= 1.0 - SATURATION_TOL
    oscillating = rough > OSCILLATION_ROUGHNESS or not np.all(np.isfinite(e))
    w = _window_mask(t, (TUNING_RMS_START, t[-1]))
    return {"rms": float(np.sqrt(np.mean(e[w] ** 2))), "max_abs_error": float(np.max(np.abs(e[w]))),
            "max_torque_ratio": ratio, "roughness": rough, "saturated": bool(saturated),
            "oscillating": bool(oscillating), "ok": bool(not saturated and not oscillating)}


@dataclass(frozen=True)
class SearchSpace:
    """The gains a controller's search may change: a builder, a starting point and a grid per gain.

    Attributes
    ----------
    builder : callable(**gains, sample_period=...) -> parameter set
    seed : dict
        Starting gains.
    grid : dict
        Gain name -> the values tried.
    """

    builder: Callable
    seed: dict
    grid: dict


#: The search spaces: a roughly log-spaced grid per gain; b0, the funnel, the
#: friction model, the observer ramp and the torque limits are fixed for every candidate.
TUNING_SPACES = {
    "ppc_vgfeso": SearchSpace(
        ppc_params_from_gains, {"k1": 5e-3, "k2": 100.0, "omegaT": 400.0, "R": 2e4},
        {"k1": (2.5e-3, 5e-3, 1e-2, 2e-2, 3e-2, 4e-2), "k2": (25.0, 50.0, 100.0, 150.0, 200.0, 300.0, 400.0),
         "omegaT": (200.0, 300.0, 400.0, 500.0, 600.0, 800.0), "R": (2e3, 2e4, 2e5)}),
    "adrc": SearchSpace(
        adrc_params_from_gains, {"wc": 100.0, "zeta": 1.0, "omegaT": 400.0},
        {"wc": (50.0, 75.0, 100.0, 150.0, 200.0, 250.0, 300.0), "zeta": (0.7, 1.0, 1.4),
         "omegaT": (200.0, 300.0, 400.0, 500.0, 600.0, 800.0)}),
    "pid": SearchSpace(
        pid_params_from_gains, {"w": 40.0, "kd_factor": 1.0, "ki_factor": 1.0},
        {"w": (30.0, 40.0, 50.0, 60.0, 70.0, 80.0), "kd_factor": (0.25, 0.5, 1.0, 2.0, 3.0),
         "ki_factor": (0.25, 0.5, 1.0, 2.0, 4.0)}),
}


class _Search:
    """Cached evaluations of one controller's candidates (nominal and robustness runs)."""

    def __init__(self, name: str, space: SearchSpace, duration: float, robustness_payload: float, log):
        self.name, self.space, self.duration = name, space, duration
        self.robustness_payload, self.log = robustness_payload, log
        self.nominal_runs: dict = {}
        self.robust_runs: dict = {}

    def nominal(self, gains: dict) -> dict:
        key = tuple(sorted(gains.items()))
        if key not in self.nominal_runs:
            r = evaluate_on_case1(self.name, self.space.builder(**gains), self.duration)
            self.nominal_runs[key] = r
            self.log(f"{self.name} {gains}: rms {r['rms']:.3e} rad, max|tau|/limit {r['max_torque_ratio']:.3f}, "
                     f"roughness {r['roughness']:.2e}{'' if r['ok'] else ' REJECTED'}")
        return self.nominal_runs[key]

    def robust(self, gains: dict) -> bool:
        if self.robustness_payload <= 0.0:
            return True
        key = tuple(sorted(gains.items()))
        if key not in self.robust_runs:
            r = evaluate_on_case1(self.name, self.space.builder(**gains), self.duration, self.robustness_payload)
            self.robust_runs[key] = r
            self.log(f"{self.name} {gains} with {self.robustness_payload:g} kg: {'ok' if r['ok'] else 'REJECTED'}")
        return self.robust_runs[key]["ok"]

    def run(self, max_passes: int) -> tuple:
        best = dict(self.space.seed)
        seed = self.nominal(best)
        best_score = seed["rms"] if seed["ok"] and self.robust(best) else math.inf
        for _ in range(max_passes):
            changed = False
            for gain, values in self.space.grid.items():
                trials = [dict(best, **{gain: v}) for v in values]
                ranked = sorted((self.nominal(g)["rms"], i) for i, g in enumerate(trials) if self.nominal(g)["ok"])
                for score, i in ranked:
                    if score >= best_score * (1.0 - TUNING_MIN_IMPROVEMENT):
                        break
                    if self.robust(trials[i]):
                        best, best_score, changed = trials[i], score, True
                        break
            if not changed:
                break
        return best, best_score


def tune_on_case1(controllers=CONTROLLER_ORDER, duration: float = TUNING_DURATION,
                  robustness_payload: float = TUNING_ROBUSTNESS_PAYLOAD, max_passes: int = TUNING_MAX_PASSES,
                  log: Callable[[str], None] | None = None) -> dict:
    """Coordinate search of each controller's gains on Case 1's trajectory (one process, ~2 CPU minutes).

    For each controller, starting from ``TUNING_SPACES[name].seed``, every
    gain in turn is set to each value of its grid (the others held); the
    admissible candidate with the lowest objective replaces the incumbent if
    it is at least ``TUNING_MIN_IMPROVEMENT`` better.  Passes repeat until one
    changes nothing (at most ``max_passes``).

    Objective: RMS of the tracking error of joints 2 and 3 over
    [``TUNING_RMS_START``, ``duration``] of Case 1 (no load).  Admissible
    (:func:`evaluate_on_case1`): no torque saturation on any joint over the
    whole run, start-up included, and no oscillation or chatter
    (:data:`OSCILLATION_ROUGHNESS`), both without load and -- checked before a
    candidate is accepted -- with ``robustness_payload``.

    Parameters
    ----------
    controllers : sequence of str
    duration : float
        Length of each run (s).
    robustness_payload : float
        Payload of the robustness check (kg); ``0`` skips it.
    max_passes : int
    log : callable(str), optional
        Receives one line per evaluation.

    Returns
    -------
    dict
        name -> ``{"gains": dict, "objective": float, "evaluation": dict,
        "robustness": dict or None, "evaluations": int, "seconds": float}``.
        The chosen constants :data:`PPC_GAINS`, :data:`ADRC_GAINS` and
        :data:`PID_GAINS` are what this returns with the defaults.
    """
    log = log or (lambda line: None)
    out = {}
    for name in controllers:
        start = time.perf_counter()
        search = _Search(name, TUNING_SPACES[name], duration, robustness_payload, log)
        best, score = search.run(max_passes)
        key = tuple(sorted(best.items()))
        out[name] = {"gains": best, "objective": score, "evaluation": search.nominal_runs[key],
                     "robustness": search.robust_runs.get(key),
                     "evaluations": len(search.nominal_runs) + len(search.robust_runs),
                     "seconds": time.perf_counter() - start}
    return out
