"""The six-joint Elfin3 experiments of the paper's Section 5 (Cases 1-5): the case table.

This module is data: the cases (:class:`ElfinCase`, :data:`ELFIN_CASES`,
:func:`elfin_case`), their home pose, the funnel that scores them and the
paper's Table 4.  The gains of the three controllers are in
:mod:`pcvg_fmu.studies.elfin.gains`, the pure-Python closed loop in
:mod:`pcvg_fmu.studies.elfin.loop`, the scoring in
:mod:`pcvg_fmu.studies.elfin.scoring` and the pcvg tune runs that chose the gains in
:mod:`pcvg_fmu.studies.elfin.retune`.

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

Joint coordinates: the controllers see the plant's absolute angles, as any
master feeds them, and their observers start from the measured position
(``observer_start = 1`` in the gains): x1_hat(0) = q(0), so they start on the
arm, not up to 1.31 rad away (which, from x1_hat(0) = 0, would saturate every
drive at start-up).  ``ElfinCase.joint_offset`` (zero by default) still shifts
the controllers' frame (they see ``q - joint_offset`` and
``ElfinCase.controller_reference()``): with the home pose and
``observer_start = 0`` it is the former set-up, with the same results to
rounding.  Results are returned in absolute angles.

The plant is :class:`plant_models.elfin3.Elfin3Arm` with its default
("not_from_vendor") drive figures, RK4 substeps of at most 0.5 ms, and
encoder quantisation on (19 bits on the motor, gear 101:
4.7e-7 rad at the joint; with the fixed gains, switching it off changes no
figure of :mod:`pcvg_fmu.studies.elfin.gains` by more than 3 %).
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ...references.cartesian import CartesianSquareReference
from ...core.controllers import KIND_ORDER
from ...analysis.metrics import Funnel
from ...core.params import PAPER_SAMPLE_PERIOD
from ...references.elfin import (CARTESIAN_LEAD_IN, HOME_POSE, JOINT_CASE_AMPLITUDE, JOINT_CASE_JOINTS,  # noqa: F401
                                 JOINT_CASE_OMEGA, N_JOINTS, joint_cosine, square)
from ...references.trajectories import DelayedReference, ShiftedReference

__all__ = [
    "N_JOINTS", "HOME_POSE", "CONTROLLER_ORDER", "ELFIN_FUNNEL", "PAPER_TABLE4_MM",
    "ElfinCase", "ELFIN_CASES", "elfin_case",
]

#: Controllers in the order of the paper's tables.
CONTROLLER_ORDER = KIND_ORDER

# ----------------------------------------------------------------- the cases
#: Start of the moving joints above the reference in Cases 1-2 (rad, 1 deg).
JOINT_CASE_START_OFFSET = 0.0175
#: Length of the joint-space runs (s): three periods of Case 1, six of Case 2.
JOINT_CASE_DURATION = 6.0
#: Payload of Cases 2 and 5 (kg), a point mass at the tool point.
CASE_PAYLOAD_KG = 1.0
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


def _square(number: int) -> CartesianSquareReference:
    """The square of Case ``number`` from :data:`HOME_POSE` (:func:`pcvg_fmu.references.elfin.square`)."""
    return square(number)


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
        ``q - joint_offset``; zero by default (absolute angles).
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
    joint_offset: tuple = (0.0,) * N_JOINTS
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
        return joint_cosine(self.omega)

    def controller_reference(self):
        """The reference the controllers are fed: :meth:`reference` minus ``joint_offset``."""
        return ShiftedReference(self.reference(), tuple(self.joint_offset))

    def desired_point(self, t: float) -> list:
        """Desired tool point p_d(t) (m, base frame), Cases 3-5 only."""
        return self.square().cartesian(max(float(t) - self.lead_in, 0.0))

    def desired_points(self, t) -> np.ndarray:
        """Desired tool points at the times ``t`` (shape (T,)): array (T, 3) in m."""
        t = np.maximum(np.asarray(t, dtype=float).reshape(-1) - self.lead_in, 0.0)
        return np.asarray(self.square()._cartesian_arrays(t)[0], dtype=float).reshape(-1, 3)

    @property
    def score_window(self) -> tuple:
        """(start, end) of the Cartesian metrics (s): the square and the rest after it."""
        return (self.lead_in, self.duration)

    # ------------------------------------------------------------ the plant
    def plant_overrides(self) -> dict:
        """Keyword overrides of ``plant_models.elfin3.Elfin3Params.from_json`` for this case."""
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
        from plant_models.elfin3 import Elfin3Arm, Elfin3Params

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
