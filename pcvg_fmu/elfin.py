"""Six-joint Elfin3 experiments of Section 5 (Cases 1-5) and one fixed set of gains.

DRAFT -- docstring completed after tuning.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Callable, Sequence

import numpy as np

from .cartesian import DEFAULT_START_POSE, CartesianSquareReference, cartesian_errors
from .controllers import make_controller
from .friction import FrictionModel
from .kinematics import forward_kinematics
from .metrics import Funnel, joint_metrics
from .params import ADRCParams, PAPER_SAMPLE_PERIOD, PIDParams, PPCParams
from .simulation import ClosedLoopResult, run_closed_loop, with_columns
from .trajectories import CosineReference

__all__ = [
    "N_JOINTS", "HOME_POSE", "ElfinCase", "ELFIN_CASES", "elfin_case", "elfin_controller_params",
    "run_case_python", "run_cases_python", "score_case", "tune_on_case1", "evaluate_on_case1",
    "plant_inertia_b0", "nominal_friction_model", "ShiftedReference", "DelayedReference",
    "CONTROLLER_ORDER", "PAPER_TABLE4_MM", "ELFIN_FUNNEL",
]

#: Number of joints of the Elfin3.
N_JOINTS = 6
#: Controllers in the order of the paper's tables.
CONTROLLER_ORDER = ("ppc_vgfeso", "adrc", "pid")

# ----------------------------------------------------------------- the cases
#: Home pose of every case (rad): the Cartesian start pose, shoulder leaned 15 deg
#: forward and elbow bent 75 deg, so that gravity loads joints 2 and 3 (about
#: 10 N m and -7 N m at rest without payload).
HOME_POSE = tuple(float(x) for x in DEFAULT_START_POSE)
#: Joints (0-based) that move in the joint-space Cases 1-2: the paper's joints 2 and 3.
JOINT_CASE_JOINTS = (1, 2)
#: Amplitude A of q_d = A (1 - cos(w t)) in Cases 1-2 (rad, 5 deg).
JOINT_CASE_AMPLITUDE = 0.0873
#: Initial offset of the moving joints from the reference in Cases 1-2 (rad, 1 deg).
JOINT_CASE_START_OFFSET = 0.0175
#: Angular frequency w of Cases 1 and 2 (rad/s).
JOINT_CASE_OMEGA = {1: math.pi, 2: 2.0 * math.pi}
#: Length of the joint-space runs (s): three periods of Case 1, six of Case 2.
JOINT_CASE_DURATION = 6.0
#: Payload of Cases 2 and 5 (kg), a point mass at the tool point.
CASE_PAYLOAD_KG = 1.0
#: Hold at the start pose before the square (s): the arm is held, the observers and
#: integrators have converged, before the tool starts to move (as on the robot).
CARTESIAN_LEAD_IN = 1.0
#: Rest after the square before the run ends (s).
CARTESIAN_SETTLE = 0.5
#: Largest plant integration substep (s): two RK4 substeps per 1 ms control period.
PLANT_MAX_SUBSTEP = 5.0e-4

#: The paper's Table 4: {case: {controller: (Me, Ae)}} in mm.
PAPER_TABLE4_MM = {
    3: {"pid": (1.3109, 0.5777), "adrc": (1.0259, 0.4698), "ppc_vgfeso": (0.5168, 0.1797)},
    4: {"pid": (1.6132, 0.8421), "adrc": (1.4208, 0.7202), "ppc_vgfeso": (0.7996, 0.2472)},
    5: {"pid": (1.6893, 0.8678), "adrc": (1.5230, 0.7481), "ppc_vgfeso": (0.9948, 0.2725)},
}

# ----------------------------------------------------------------- the funnel
#: Prescribed performance (4)-(5) of every joint, the paper's Table 3: mu0, mu_inf, l, rho1, rho2.
ELFIN_FUNNEL = {"mu0": 0.025, "mu_inf": 0.005, "l": 10.0, "rho1": 1.0, "rho2": 1.0}


# ----------------------------------------------------------------- references
@dataclass(frozen=True)
class ShiftedReference:
    """``reference`` minus a constant joint offset: q_ref - offset, dq_ref, ddq_ref.

    The controllers of the Elfin3 cases work in joint coordinates relative to
    :data:`HOME_POSE` (see :class:`ElfinCase`); this turns a reference in the
    plant's joint angles into one in those coordinates.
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
    """``reference`` started ``delay`` seconds late; before that it rests at its t = 0 value."""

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
    """The square of Case ``number`` from :data:`HOME_POSE` (built once: it solves the IK table)."""
    return CartesianSquareReference.case(number, start_pose=HOME_POSE)


@dataclass(frozen=True)
class ElfinCase:
    """One experiment of the paper's Section 5 on the simulated Elfin3.

    Joint coordinates.  The plant's joint angles are absolute (zero = arm
    upright).  The controllers see ``q - joint_offset`` with ``joint_offset =
    HOME_POSE``: the encoders are zeroed at the home pose, so the joint-space
    references start at zero as the paper's ``q_d = 0.0873 (1 - cos w t)``
    does, and the observers, which start at zero, start next to the arm.
    (In absolute angles the observers would start up to 1.3 rad away and their
    start-up would saturate every drive.)  Results are reported in absolute
    angles.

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
        Angular frequency of the joint-space reference (Cases 1-2).
    lead_in : float
        Cartesian cases: hold at the start pose before the square starts (s).
    joint_offset : tuple of 6 float
        Zero of the controllers' joint coordinates (rad, absolute).
    sample_period : float
        Control period (s).
    max_substep : float
        Largest plant integration substep (s).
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

    # ------------------------------------------------------------ references
    def square(self) -> CartesianSquareReference:
        """The Cartesian square (Cases 3-5 only)."""
        if not self.cartesian:
            raise ValueError(f"case {self.number} is a joint-space case: it has no square")
        return _square(self.number)

    def reference(self):
        """The joint reference in the plant's absolute joint angles (``Reference`` protocol).

        Cases 1-2: ``q_ref_i = HOME_i + A (1 - cos(omega t))`` on joints 2 and 3,
        ``HOME_i`` on the others.  Cases 3-5: the square's joint path, started
        after ``lead_in`` seconds at the start pose.
        """
        if self.cartesian:
            return DelayedReference(self.square(), self.lead_in)
        amplitude = [JOINT_CASE_AMPLITUDE if j in JOINT_CASE_JOINTS else 0.0 for j in range(N_JOINTS)]
        return CosineReference(start=HOME_POSE, amplitude=tuple(amplitude), omega=self.omega)

    def controller_reference(self):
        """The reference in the controllers' coordinates: :meth:`reference` minus ``joint_offset``."""
        return ShiftedReference(self.reference(), tuple(self.joint_offset))

    def desired_point(self, t: float) -> list:
        """Desired tool point p_d(t) (m), Cases 3-5 only."""
        return self.square().cartesian(max(float(t) - self.lead_in, 0.0))

    def desired_points(self, t) -> np.ndarray:
        """Desired tool points for times ``t`` (shape (T,)), array (T, 3) in m."""
        return np.array([self.desired_point(x) for x in np.asarray(t, dtype=float)]).reshape(-1, 3)

    @property
    def score_window(self) -> tuple:
        """(start, end) of the Cartesian scoring (s): from the start of the square to the end of the run."""
        return (self.lead_in, self.duration)

    # ------------------------------------------------------------ the plant
    def plant_overrides(self) -> dict:
        """Keyword overrides of ``Elfin3Params.from_json`` for this case."""
        return {"payload_mass": float(self.payload_mass), "max_substep": float(self.max_substep)}

    def plant_params(self) -> dict:
        """Start values of the Elfin3 plant FMU (FMI names): payload, substep, q0[i], dq0[i]."""
        out = self.plant_overrides()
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
        """Funnel (4)-(5) that scores every controller alike: per-joint tuples of mu0, mu_inf, l, rho1, rho2."""
        return {k: (float(v),) * N_JOINTS for k, v in ELFIN_FUNNEL.items()}

    def funnel(self) -> Funnel:
        """:class:`pcvg_fmu.metrics.Funnel` of :attr:`funnel_params`."""
        return Funnel(**self.funnel_params)


def _joint_case(number: int, payload: float, title: str) -> ElfinCase:
    q0 = tuple(h + (JOINT_CASE_START_OFFSET if j in JOINT_CASE_JOINTS else 0.0) for j, h in enumerate(HOME_POSE))
    return ElfinCase(number=number, title=title, payload_mass=payload, duration=JOINT_CASE_DURATION, q0=q0,
                     cartesian=False, omega=JOINT_CASE_OMEGA[number])


def _cartesian_case(number: int, payload: float, title: str) -> ElfinCase:
    duration = CARTESIAN_LEAD_IN + _square(number).duration + CARTESIAN_SETTLE
    return ElfinCase(number=number, title=title, payload_mass=payload, duration=round(duration, 3), q0=HOME_POSE,
                     cartesian=True, lead_in=CARTESIAN_LEAD_IN)


_CASE_TITLES = {
    1: "joints 2-3: 0.0873 (1 - cos(pi t)), no load",
    2: "joints 2-3: 0.0873 (1 - cos(2 pi t)), 1 kg load",
    3: "square 100 mm: 300 mm/s, 600 mm/s^2, 4000 mm/s^3, no load",
    4: "square 100 mm: 600 mm/s, 1200 mm/s^2, 8000 mm/s^3, no load",
    5: "square 100 mm: 600 mm/s, 1200 mm/s^2, 8000 mm/s^3, 1 kg load",
}
_CASE_PAYLOADS = {1: 0.0, 2: CASE_PAYLOAD_KG, 3: 0.0, 4: 0.0, 5: CASE_PAYLOAD_KG}


@lru_cache(maxsize=None)
def elfin_case(number: int) -> ElfinCase:
    """The paper's Case ``number`` (1-5) on the simulated Elfin3."""
    if number not in _CASE_TITLES:
        raise ValueError(f"case number = {number!r}: the Elfin3 cases are {sorted(_CASE_TITLES)}")
    build = _joint_case if number in JOINT_CASE_OMEGA else _cartesian_case
    return build(number, _CASE_PAYLOADS[number], _CASE_TITLES[number])


class _Cases(dict):
    """``ELFIN_CASES[n]``: the cases, built on first access (the squares solve IK tables)."""

    def __missing__(self, number):
        case = elfin_case(number)
        self[number] = case
        return case

    def __iter__(self):
        return iter(sorted(_CASE_TITLES))

    def __len__(self):
        return len(_CASE_TITLES)

    def keys(self):
        return sorted(_CASE_TITLES)

    def values(self):
        return [self[n] for n in self.keys()]

    def items(self):
        return [(n, self[n]) for n in self.keys()]


ELFIN_CASES = _Cases()


# ----------------------------------------------------------------- plant-derived constants
def plant_inertia_b0(payload_mass: float = 0.0, pose: Sequence[float] = HOME_POSE) -> tuple:
    """1 / M_ii of the plant at ``pose`` (rotor inertia through the gear included), per joint."""
    from plant_models.six_dof import Elfin3Arm, Elfin3Params

    arm = Elfin3Arm(Elfin3Params.from_json(payload_mass=payload_mass), q0=pose)
    m = arm.mass_matrix(arm.q)
    return tuple(1.0 / m[i][i] for i in range(N_JOINTS))


NOMINAL_FRICTION_SCALE = 0.8


def nominal_friction_model(scale: float = NOMINAL_FRICTION_SCALE) -> FrictionModel:
    """The controllers' friction model (10): ``scale`` x the plant's true friction, g1..g6 = (s, a, b, c, k, d)."""
    from plant_models.six_dof import Elfin3Params

    rows = [f.as_tuple() for f in Elfin3Params.from_json().friction]
    return FrictionModel(rows).scaled(scale)


def plant_torque_limits() -> tuple:
    """The plant's effort limits (N m)."""
    from plant_models.six_dof import Elfin3Params

    return tuple(Elfin3Params.from_json().effort_limit)


# ----------------------------------------------------------------- closed loop
class _ControllerFrame:
    """The plant seen by a controller: joint angles minus the case's ``joint_offset``."""

    def __init__(self, arm, offset):
        self.arm = arm
        self.offset = tuple(offset)

    @property
    def q(self):
        return [a - b for a, b in zip(self.arm.q, self.offset)]

    @property
    def dq(self):
        return self.arm.dq

    def step(self, tau, dt):
        self.arm.step(tau, dt)


#: Result columns that hold joint positions (shifted back to absolute angles).
_POSITION_COLUMNS = ("q", "q_ref", "x1_hat")


def run_case_python(case: ElfinCase, controller_name: str, params=None, progress=None,
                    duration: float | None = None) -> ClosedLoopResult:
    """Pure-Python closed loop of ``controller_name`` on the Elfin3 plant of ``case``.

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
        Columns of :func:`run_closed_loop` with the positions ``q``, ``q_ref``
        and ``x1_hat`` in absolute joint angles; for Cartesian cases also the
        tool point ``x, y, z`` (forward kinematics of q) and the desired point
        ``x_d, y_d, z_d`` (m).  ``meta`` holds the case number, the payload and
        the joint offset the controller worked in.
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
    meta = dict(res.meta, case=case.number, payload_mass=case.payload_mass,
                joint_offset=list(case.joint_offset), engine="python")
    res = ClosedLoopResult(data, res.controller, res.n_joints, res.sample_period, meta)
    if case.cartesian:
        p = forward_kinematics(res.column("q"))
        p_d = case.desired_points(res.data["time"])
        res = with_columns(res, {"x": p[:, 0], "y": p[:, 1], "z": p[:, 2],
                                 "x_d": p_d[:, 0], "y_d": p_d[:, 1], "z_d": p_d[:, 2]})
    return res


def run_cases_python(numbers=(1, 2, 3, 4, 5), controllers=CONTROLLER_ORDER, params=None, progress=None) -> dict:
    """``{case number: {controller: ClosedLoopResult}}`` for the given cases and controllers."""
    params = params or elfin_controller_params()
    return {n: {name: run_case_python(elfin_case(n), name, params[name], progress) for name in controllers}
            for n in numbers}


# ----------------------------------------------------------------- scoring
def _window_mask(t, window):
    lo, hi = window
    tol = 1e-9
    return (t >= lo - tol) & (t <= hi + tol)


def score_case(results_by_controller: dict, case: ElfinCase) -> dict:
    """Metrics of one case: per-joint funnel metrics and, for Cases 3-5, the paper's Me / Ae.

    Parameters
    ----------
    results_by_controller : dict
        Controller name -> ClosedLoopResult (from :func:`run_case_python`, or
        any result with columns ``time``, ``q[i]``, ``q_ref[i]``, ``tau[i]`` and,
        for Cartesian cases, ``x, y, z, x_d, y_d, z_d``).
    case : ElfinCase

    Returns
    -------
    dict
        ``{"case", "title", "payload_mass", "funnel", "controllers": {name:
        {"joints": [joint_metrics per joint], "Me_mm", "Ae_mm"}}}``; for
        Cartesian cases also ``"score_window"`` and, when PPC-VGFESO and PID are
        both present, ``"ratios_ppc_vgfeso_over_pid": {"Me", "Ae"}`` next to
        ``"paper_ratios_ppc_vgfeso_over_pid"`` from Table 4.  Every controller
        is judged against the same funnel and the plant's torque limits.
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
        out["ratios_ppc_vgfeso_over_pid"] = {
            "Me": ctrl["ppc_vgfeso"]["Me_mm"] / ctrl["pid"]["Me_mm"],
            "Ae": ctrl["ppc_vgfeso"]["Ae_mm"] / ctrl["pid"]["Ae_mm"]}
        paper = PAPER_TABLE4_MM[case.number]
        out["paper_ratios_ppc_vgfeso_over_pid"] = {
            "Me": paper["ppc_vgfeso"][0] / paper["pid"][0], "Ae": paper["ppc_vgfeso"][1] / paper["pid"][1]}
    return out


# ----------------------------------------------------------------- parameter builders
#: Observer ramp (14) of both ESO-based controllers, the paper's Table 3: omega0 = 0, tL = 0.3 s.
OBSERVER_OMEGA0 = 0.0
OBSERVER_RAMP_TIME = 0.3
#: b0 = 1 / M_ii of the plant at HOME_POSE without payload (1/(kg m^2)), 4 significant digits.
ELFIN_B0 = (1.978, 1.354, 2.732, 15.52, 17.14, 19.51)


def ppc_params_from_gains(k1, k2, omegaT, R, sample_period: float = PAPER_SAMPLE_PERIOD) -> PPCParams:
    """PPC-VGFESO for the Elfin3 with the fixed parts (funnel, b0, friction model, ramp, limits) filled in."""
    return PPCParams(n_joints=N_JOINTS, **ELFIN_FUNNEL, k1=k1, k2=k2, omegaT=omegaT, b0=ELFIN_B0, R=R,
                     omega0=OBSERVER_OMEGA0, tL=OBSERVER_RAMP_TIME, friction=nominal_friction_model(),
                     torque_limit=plant_torque_limits(), sample_period=sample_period)


def adrc_params_from_gains(wc, zeta, omegaT, sample_period: float = PAPER_SAMPLE_PERIOD) -> ADRCParams:
    """ADRC with kp = wc^2, kv = 2 zeta wc (bandwidth parametrisation), b0 and the observer ramp of the PPC."""
    wc = np.broadcast_to(np.asarray(wc, dtype=float), (N_JOINTS,))
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), (N_JOINTS,))
    return ADRCParams(n_joints=N_JOINTS, kp=tuple(wc * wc), kv=tuple(2.0 * zeta * wc), b0=ELFIN_B0,
                      omegaT=omegaT, omega0=OBSERVER_OMEGA0, tL=OBSERVER_RAMP_TIME,
                      torque_limit=plant_torque_limits(), sample_period=sample_period)


def pid_params_from_gains(w, kd_factor=1.0, ki_factor=1.0, sample_period: float = PAPER_SAMPLE_PERIOD) -> PIDParams:
    """PID scaled by each joint's inertia J_i = 1 / b0_i: kp = 3 J w^2, kd = 3 J w kd_factor, ki = J w^3 ki_factor.

    With both factors 1 the nominal loop ``J s^3 + kd s^2 + kp s + ki`` has a
    triple pole at ``-w``.
    """
    inertia = 1.0 / np.asarray(ELFIN_B0)
    return PIDParams(n_joints=N_JOINTS, kp=tuple(3.0 * inertia * w * w), ki=tuple(inertia * w ** 3 * ki_factor),
                     kd=tuple(3.0 * inertia * w * kd_factor), torque_limit=plant_torque_limits(),
                     sample_period=sample_period)


# ----------------------------------------------------------------- tuning on Case 1
#: Sample-to-sample torque change (RMS over the run after the start-up, N m per
#: sample, relative to the effort limit) above which a run counts as oscillating.
OSCILLATION_ROUGHNESS = 1e-3
#: Start-up excluded from the roughness (s).
ROUGHNESS_START = 0.5


def evaluate_on_case1(name: str, params, duration: float | None = None, payload_mass: float = 0.0) -> dict:
    """Score a candidate on Case 1's trajectory (optionally with a payload): the tuning objective.

    Returns
    -------
    dict
        ``rms`` (RMS of e over joints 2-3 and the whole run, rad), ``max_abs_error``
        (rad), ``max_torque_ratio`` (max |tau| / limit over all joints),
        ``roughness`` (max over joints of RMS(delta tau) / limit after
        ``ROUGHNESS_START``), ``saturated``, ``oscillating`` and ``ok``.
    """
    case = replace(elfin_case(1), payload_mass=payload_mass)
    try:
        res = run_case_python(case, name, params, duration=duration)
    except (FloatingPointError, ValueError) as exc:          # a diverged plant
        return {"rms": math.inf, "max_abs_error": math.inf, "max_torque_ratio": math.inf,
                "roughness": math.inf, "saturated": True, "oscillating": True, "ok": False, "error": str(exc)}
    t = res.data["time"]
    e = (res.column("q") - res.column("q_ref"))[:, list(JOINT_CASE_JOINTS)]
    limits = np.asarray(plant_torque_limits())
    tau = res.column("tau") / limits
    late = t >= ROUGHNESS_START
    rough = float(np.max(np.sqrt(np.mean(np.diff(tau[late], axis=0) ** 2, axis=0))))
    ratio = float(np.max(np.abs(tau)))
    saturated = ratio >= 1.0 - 1e-12
    oscillating = rough > OSCILLATION_ROUGHNESS or not np.all(np.isfinite(e))
    return {"rms": float(np.sqrt(np.mean(e ** 2))), "max_abs_error": float(np.max(np.abs(e))),
            "max_torque_ratio": ratio, "roughness": rough, "saturated": bool(saturated),
            "oscillating": bool(oscillating), "ok": bool(not saturated and not oscillating)}


def elfin_controller_params(sample_period: float = PAPER_SAMPLE_PERIOD) -> dict:
    """PLACEHOLDER"""
    return {"ppc_vgfeso": ppc_params_from_gains(5e-3, 100, 500, 2e4, sample_period),
            "adrc": adrc_params_from_gains(80, 1, 500, sample_period),
            "pid": pid_params_from_gains(40, 1, 1, sample_period)}


def tune_on_case1():
    raise NotImplementedError
