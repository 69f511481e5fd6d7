"""Validated, frozen parameter sets of the controllers and observers.

Every per-joint field accepts a scalar (the same value on every joint) or a
sequence of length ``n_joints``; it is stored as a tuple of floats.  A rule
that fails raises :class:`ParameterError` (a ``ValueError``) whose message
names the parameter, the joint and the rule, e.g.::

    ParameterError: mu_inf[2] = 0.6: must be < mu0[2] = 0.51
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields
from typing import Sequence, Union

from .friction import FrictionModel

__all__ = ["ParameterError", "PPCParams", "ADRCParams", "PIDParams", "ObserverParams",
           "paper_ppc_params", "paper_adrc_params", "paper_pid_params", "paper_friction_model",
           "PAPER_TRUE_FRICTION", "PAPER_SAMPLE_PERIOD", "flat_params", "Range", "PARAMETER_RANGES",
           "OBSERVER_STARTS", "MAX_LOOP_DELAY", "PPCASParams", "paper_ppc_as_params", "AUX_RATE",
           "START_MARGIN", "START_PEAK", "PPC_SCALARS"]

PerJoint = Union[float, Sequence[float]]

#: The control period of the paper's simulation and experiments (1 kHz).
PAPER_SAMPLE_PERIOD = 1e-3
#: True friction of the two-link case, eq. (10) form: 0.5 (tanh 1000v - tanh 60v) + 2.5 tanh 1000v + 3v.
PAPER_TRUE_FRICTION = (0.5, 1000.0, 60.0, 2.5, 1000.0, 3.0)
#: The controller's nominal model is 0.8 times the true friction (Section 4).
PAPER_NOMINAL_FRICTION_SCALE = 0.8


class ParameterError(ValueError):
    """A parameter breaks a rule of the paper or of physics."""


def _per_joint(name: str, value, n: int, allow_inf: bool = False) -> tuple[float, ...]:
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        values = (float(value),) * n
    else:
        try:
            if isinstance(value, (str, bytes)):
                raise TypeError
            values = tuple(float(v) for v in value)
        except (TypeError, ValueError):
            raise ParameterError(f"{name}: expected a number or {n} numbers, got {value!r}") from None
        if len(values) != n:
            raise ParameterError(f"{name}: expected {n} values (one per joint), got {len(values)}")
    for i, v in enumerate(values):
        if math.isnan(v) or (math.isinf(v) and not (allow_inf and v > 0)):
            raise ParameterError(f"{name}[{i + 1}] = {v}: must be finite")
    return values


def _require(name: str, values, rule: str, ok) -> None:
    for i, v in enumerate(values):
        if not ok(v):
            raise ParameterError(f"{name}[{i + 1}] = {v}: {rule}")


def _positive(name, values):
    _require(name, values, "must be > 0", lambda v: v > 0)


def _nonnegative(name, values):
    _require(name, values, "must be >= 0", lambda v: v >= 0)


def _nonzero(name, values):
    _require(name, values, "must be nonzero (it divides the control law)", lambda v: v != 0)


#: How an observer starts (the ``observer_start`` parameter): x1_hat(0) = 0 (the paper's) or = q(0).
OBSERVER_STARTS = {"zero": 0.0, "measured": 1.0}

#: The largest ``loop_delay`` (communication steps by which the torque reaches the drive late) a law
#: compensates; the native FMUs hold that many torques per joint.
MAX_LOOP_DELAY = 8

#: The start-up shift of the PPC-VGFESO family (``start_mode = 1``): a joint whose first error lies outside this
#: share of the start funnel's half-width about its centre gets a start offset (the paper's Section 4 start,
#: e(0) = 0.5 = 89 % of the half-width 0.561, does not).
START_MARGIN = 0.95
#: The quintic start-up s(x) = 1 - 10 x^3 + 15 x^4 - 6 x^5: its peak |s''| on [0, 1] is 10 / sqrt(3).
START_PEAK = 5.773502691896258
#: The scalar (not per-joint) parameters of the PPC-VGFESO family after ``sample_period``, in flat order.
PPC_SCALARS = ("observer_start", "loop_delay", "zr_weight", "start_mode", "start_torque_share", "start_time_min")

#: Per-joint fields for which +inf is meaningful ("no limit").
_MAY_BE_INFINITE = ("torque_limit",)


@dataclass(frozen=True)
class Range:
    """A parameter's physical range: ``lo < v`` (or ``<=``) and ``v <= hi``; the rule as the error says it."""

    lo: float
    hi: float
    lo_open: bool = True

    def ok(self, v: float) -> bool:
        return (v > self.lo if self.lo_open else v >= self.lo) and v <= self.hi

    @property
    def rule(self) -> str:
        low = f"must be {'>' if self.lo_open else '>='} {self.lo:g}"
        return low if math.isinf(self.hi) else f"{low} and <= {self.hi:g}"


#: One validation table for every controller parameter (FMI name without the joint index): the core's
#: parameter classes, the Python FMUs (min/max in the model description, and the error at
#: exitInitializationMode) and the native FMUs all read it.  The bounds are physical: wide enough for
#: any arm, narrow enough that a value outside is a mistake (b0 = 1e300, sample_period = 1e300, ...).
PARAMETER_RANGES = {
    "sample_period": Range(1e-5, 0.1, lo_open=False),
    "torque_limit": Range(0.0, math.inf),
    "mu0": Range(0.0, 10.0), "mu_inf": Range(0.0, 10.0), "l": Range(0.0, 1e3),
    "rho1": Range(0.0, 10.0), "rho2": Range(0.0, 10.0),
    "k1": Range(0.0, 1e3), "k2": Range(0.0, 1e5), "R": Range(0.0, 1e9),
    "b0": Range(0.0, 1e6), "omegaT": Range(0.0, 1e5), "omega0": Range(0.0, 1e5, lo_open=False),
    "tL": Range(0.0, 1e3, lo_open=False),
    "kp": Range(0.0, 1e9, lo_open=False), "kv": Range(0.0, 1e5, lo_open=False),
    "ki": Range(0.0, 1e10, lo_open=False), "kd": Range(0.0, 1e7, lo_open=False),
    "derivative_filter": Range(0.0, 10.0, lo_open=False),
    "observer_start": Range(0.0, 1.0, lo_open=False),
    "loop_delay": Range(0.0, float(MAX_LOOP_DELAY), lo_open=False),
    "zr_weight": Range(0.0, 10.0),
    "aux_c1": Range(0.0, 1e4), "aux_c2": Range(0.0, 1e4),
    "start_mode": Range(0.0, 1.0, lo_open=False), "start_torque_share": Range(0.0, 1.0),
    "start_time_min": Range(0.0, 60.0),
    # friction model (10): amplitudes in N m, rates in s/rad, viscous in N m s/rad
    "friction_g1": Range(0.0, 1e4, lo_open=False), "friction_g2": Range(0.0, 1e5, lo_open=False),
    "friction_g3": Range(0.0, 1e5, lo_open=False), "friction_g4": Range(0.0, 1e4, lo_open=False),
    "friction_g5": Range(0.0, 1e5, lo_open=False), "friction_g6": Range(0.0, 1e4, lo_open=False),
}


def _in_range(name: str, values, key: str | None = None) -> None:
    rng = PARAMETER_RANGES[key or name]
    _require(name, values, rng.rule, rng.ok)


class _JointParams:
    """Shared post-init: normalise per-joint fields, check n_joints, sample_period, torque_limit."""

    _per_joint_fields: tuple[str, ...] = ()

    def _normalise(self):
        n = self.n_joints
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise ParameterError(f"n_joints = {n!r}: must be an integer >= 1")
        for name in self._per_joint_fields:
            object.__setattr__(self, name, _per_joint(name, getattr(self, name), n,
                                                      allow_inf=name in _MAY_BE_INFINITE))
        ts = self.sample_period
        if not (isinstance(ts, (int, float)) and not isinstance(ts, bool) and math.isfinite(ts)
                and PARAMETER_RANGES["sample_period"].ok(ts)):
            raise ParameterError(f"sample_period = {ts}: {PARAMETER_RANGES['sample_period'].rule} s")
        object.__setattr__(self, "sample_period", float(ts))
        if hasattr(self, "observer_start"):
            start = self.observer_start
            if isinstance(start, str):
                start = OBSERVER_STARTS.get(start, start)
            if start not in (0, 1) or isinstance(start, str):
                raise ParameterError(f"observer_start = {self.observer_start!r}: must be 0 ('zero': x1_hat(0) = 0, "
                                     "the paper's start) or 1 ('measured': x1_hat(0) = q(0))")
            object.__setattr__(self, "observer_start", float(start))
        if hasattr(self, "loop_delay"):
            d = self.loop_delay
            if isinstance(d, bool) or not isinstance(d, (int, float)) or not (math.isfinite(d) and d == int(d)) \
                    or not PARAMETER_RANGES["loop_delay"].ok(d):
                raise ParameterError(f"loop_delay = {d!r}: must be a whole number of communication steps, "
                                     f"0 to {MAX_LOOP_DELAY}")
            object.__setattr__(self, "loop_delay", float(d))
        if hasattr(self, "zr_weight"):
            g = self.zr_weight
            if isinstance(g, bool) or not isinstance(g, (int, float)) or not math.isfinite(g) \
                    or not PARAMETER_RANGES["zr_weight"].ok(g):
                raise ParameterError(f"zr_weight = {g!r}: {PARAMETER_RANGES['zr_weight'].rule} (1: the paper's (26))")
            object.__setattr__(self, "zr_weight", float(g))
        if hasattr(self, "start_mode"):
            m = self.start_mode
            if isinstance(m, bool) or m not in (0, 1):
                raise ParameterError(f"start_mode = {m!r}: must be 0 (the paper's start: no shift whatever e(0)) or 1 "
                                     "(a start outside the funnel shifts it smoothly)")
            object.__setattr__(self, "start_mode", float(m))
            for name in ("start_torque_share", "start_time_min"):
                v = getattr(self, name)
                rng = PARAMETER_RANGES[name]
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not rng.ok(v):
                    raise ParameterError(f"{name} = {v!r}: {rng.rule}")
                object.__setattr__(self, name, float(v))
        for name in self._per_joint_fields:
            if name in PARAMETER_RANGES:
                _in_range(name, getattr(self, name))

    def _check_friction(self):
        fr = self.friction
        if fr is None:
            return
        if not isinstance(fr, FrictionModel):
            fr = FrictionModel(fr)
        if fr.n_joints == 1 and self.n_joints > 1:
            fr = FrictionModel.repeat(fr.gamma[0], self.n_joints)
        if fr.n_joints != self.n_joints:
            raise ParameterError(f"friction: expected parameters for {self.n_joints} joints, got {fr.n_joints}")
        for k in range(6):
            name = f"friction_g{k + 1}"
            _in_range(name, [row[k] for row in fr.rows()])
        object.__setattr__(self, "friction", fr)

    def to_dict(self) -> dict:
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = v.to_dict() if isinstance(v, FrictionModel) else (list(v) if isinstance(v, tuple) else v)
        return out


@dataclass(frozen=True)
class ObserverParams(_JointParams):
    """Extended state observer, eqs. (14)-(15).

    omega(t) = omega0 + (omegaT - omega0) (t / tL)^3 for t <= tL, omegaT after (14).
    ``tL = 0`` or ``omega0 = omegaT`` gives the constant-gain observer; with
    ``friction=None`` it is the LESO of the ADRC baseline.
    """

    n_joints: int
    b0: PerJoint
    omegaT: PerJoint
    omega0: PerJoint = 0.0
    tL: PerJoint = 0.0
    friction: FrictionModel | None = None
    sample_period: float = PAPER_SAMPLE_PERIOD
    torque_limit: PerJoint = math.inf
    observer_start: float = 0.0

    _per_joint_fields = ("b0", "omegaT", "omega0", "tL", "torque_limit")

    def __post_init__(self):
        self._normalise()
        _nonzero("b0", self.b0)
        _nonnegative("omega0", self.omega0)
        _nonnegative("tL", self.tL)
        for i, (w0, wt) in enumerate(zip(self.omega0, self.omegaT)):
            if wt < w0:
                raise ParameterError(f"omegaT[{i + 1}] = {wt}: must be >= omega0[{i + 1}] = {w0}")
            if wt <= 0:
                raise ParameterError(f"omegaT[{i + 1}] = {wt}: must be > 0")
        self._check_friction()


#: Defaults of the start-up shift: the share of the torque limit its acceleration may take (through b0), and its
#: shortest duration (s).  0.8 s: the law needs its observer's estimates while the offset moves; with the paper's
#: ramp (omega0 = 0, tL = 0.5 s) T = 0.5 s leaves the far two-link start at the torque limit for 109 ms, 0.6 s for
#: 36 ms, 0.7 s and 0.8 s for none (with tL = 0.2 s the torque term, 0.34 s, is enough).
START_TORQUE_SHARE = 0.5
START_TIME_MIN = 0.8


@dataclass(frozen=True)
class PPCParams(_JointParams):
    """PPC-VGFESO: prescribed performance (4)-(5), backstepping (21), (26), VGFESO (15), TD (25).

    Defaults are none: see :func:`paper_ppc_params` for the paper's Section 4 case.
    """

    n_joints: int
    mu0: PerJoint
    mu_inf: PerJoint
    l: PerJoint
    rho1: PerJoint
    rho2: PerJoint
    k1: PerJoint
    k2: PerJoint
    omegaT: PerJoint
    b0: PerJoint
    R: PerJoint
    omega0: PerJoint = 0.0
    tL: PerJoint = 0.5
    friction: FrictionModel | None = None
    torque_limit: PerJoint = math.inf
    sample_period: float = PAPER_SAMPLE_PERIOD
    observer_start: float = 0.0
    loop_delay: float = 0.0
    zr_weight: float = 1.0
    start_mode: float = 1.0
    start_torque_share: float = START_TORQUE_SHARE
    start_time_min: float = START_TIME_MIN

    _per_joint_fields = ("mu0", "mu_inf", "l", "rho1", "rho2", "k1", "k2", "omegaT", "b0", "R",
                         "omega0", "tL", "torque_limit")

    def __post_init__(self):
        self._normalise()
        _positive("mu_inf", self.mu_inf)
        for i, (m0, mi) in enumerate(zip(self.mu0, self.mu_inf)):
            if not mi < m0:
                raise ParameterError(f"mu_inf[{i + 1}] = {mi}: must be < mu0[{i + 1}] = {m0} (eq. 5: mu0 > mu_inf > 0)")
        _positive("l", self.l)
        _positive("rho1", self.rho1)
        _positive("rho2", self.rho2)
        _positive("k1", self.k1)
        _nonnegative("k2", self.k2)
        _positive("R", self.R)
        self._check_friction()
        # the observer's rules (b0, omegaT >= omega0, tL >= 0) are checked by building it
        self.observer_params()

    def observer_params(self) -> ObserverParams:
        return ObserverParams(self.n_joints, self.b0, self.omegaT, self.omega0, self.tL,
                              self.friction, self.sample_period, self.torque_limit, self.observer_start)


#: Default rates c1 = c2 (1/s) of the anti-saturation auxiliary system of PPC-VGFESO-AS: once the drive no
#: longer saturates the relaxation is chi1(s) = exp(-c s) (chi1 + s chi2) (from chi2 = 0: 0.1 s: 0.7 %, 0.2 s:
#: 5e-5 of its value).
#: Faster is not better: on the two-link arm at 80 / 50 N m (``pcvg reproduce saturation``) c = 40..80 hold
#: the relaxed funnel and c = 90 or more do not (the auxiliary loop itself goes unstable while saturated).
AUX_RATE = 50.0


@dataclass(frozen=True)
class PPCASParams(PPCParams):
    """PPC-VGFESO-AS: PPC-VGFESO with the anti-saturation auxiliary system (see
    :class:`pcvg_fmu.core.controllers.ppc_vgfeso.PPCVGFESOAS`): ``aux_c1``, ``aux_c2`` (1/s, > 0) are its rates."""

    aux_c1: PerJoint = AUX_RATE
    aux_c2: PerJoint = AUX_RATE

    _per_joint_fields = PPCParams._per_joint_fields + ("aux_c1", "aux_c2")

    def __post_init__(self):
        super().__post_init__()         # aux_c1, aux_c2: their range (> 0, <= 1e4) is checked there


@dataclass(frozen=True)
class ADRCParams(_JointParams):
    """ADRC baseline (34) on a LESO: u = [kp (q_d - x1h) + kv (dq_d - x2h) + ddq_d - x3h] / b0.

    ``omega0``/``tL`` give the LESO the time-varying gain (14), as the paper's
    experiments do "for safety"; the Section 4 simulation uses a constant gain
    (``tL = 0``).
    """

    n_joints: int
    kp: PerJoint
    kv: PerJoint
    b0: PerJoint
    omegaT: PerJoint
    omega0: PerJoint = 0.0
    tL: PerJoint = 0.0
    torque_limit: PerJoint = math.inf
    sample_period: float = PAPER_SAMPLE_PERIOD
    observer_start: float = 0.0
    loop_delay: float = 0.0

    _per_joint_fields = ("kp", "kv", "b0", "omegaT", "omega0", "tL", "torque_limit")

    def __post_init__(self):
        self._normalise()
        _nonnegative("kp", self.kp)
        _nonnegative("kv", self.kv)
        self.observer_params()

    def observer_params(self) -> ObserverParams:
        return ObserverParams(self.n_joints, self.b0, self.omegaT, self.omega0, self.tL,
                              None, self.sample_period, self.torque_limit, self.observer_start)


@dataclass(frozen=True)
class PIDParams(_JointParams):
    """PID baseline: u = -(kp e + ki int e dt + kd de/dt), e = q - q_d.

    The derivative is the backward difference of the measured error, low-passed
    with time constant ``derivative_filter`` (0: unfiltered).
    """

    n_joints: int
    kp: PerJoint
    ki: PerJoint
    kd: PerJoint
    derivative_filter: PerJoint = 0.0
    torque_limit: PerJoint = math.inf
    sample_period: float = PAPER_SAMPLE_PERIOD
    loop_delay: float = 0.0

    _per_joint_fields = ("kp", "ki", "kd", "derivative_filter", "torque_limit")

    def __post_init__(self):
        self._normalise()
        for name in ("kp", "ki", "kd", "derivative_filter"):
            _nonnegative(name, getattr(self, name))


# ------------------------------------------------------------- the paper's case
def paper_friction_model(n_joints: int = 2) -> FrictionModel:
    """The controller's nominal friction model of Section 4: 0.8 x the true one."""
    return FrictionModel.repeat(PAPER_TRUE_FRICTION, n_joints).scaled(PAPER_NOMINAL_FRICTION_SCALE)


PAPER_TORQUE_LIMIT = (300.0, 200.0)


def paper_ppc_params(**overrides) -> PPCParams:
    """PPC-VGFESO gains of Section 4 (two-link arm)."""
    kw = dict(n_joints=2, mu0=0.51, mu_inf=0.005, l=4.0, rho1=1.1, rho2=1.1, k1=0.01, k2=40.0,
              omega0=0.0, omegaT=120.0, tL=0.5, R=2000.0, b0=(0.5, 1.0),
              friction=paper_friction_model(2), torque_limit=PAPER_TORQUE_LIMIT)
    kw.update(overrides)
    return PPCParams(**kw)


def paper_ppc_as_params(**overrides) -> PPCASParams:
    """The Section 4 gains of PPC-VGFESO with the auxiliary system at its default rates (:data:`AUX_RATE`)."""
    base = paper_ppc_params()
    kw = {f.name: getattr(base, f.name) for f in fields(base)}
    kw.update(overrides)
    return PPCASParams(**kw)


def paper_adrc_params(**overrides) -> ADRCParams:
    """ADRC gains of Section 4: constant-gain LESO with omega_o = 120."""
    kw = dict(n_joints=2, kp=(400.0, 324.0), kv=(30.0, 25.0), b0=(0.5, 1.0), omegaT=120.0,
              omega0=120.0, tL=0.0, torque_limit=PAPER_TORQUE_LIMIT)
    kw.update(overrides)
    return ADRCParams(**kw)


def paper_pid_params(**overrides) -> PIDParams:
    """PID gains of Section 4."""
    kw = dict(n_joints=2, kp=(5000.0, 2000.0), ki=(2000.0, 1000.0), kd=(400.0, 150.0),
              torque_limit=PAPER_TORQUE_LIMIT)
    kw.update(overrides)
    return PIDParams(**kw)


def flat_params(params) -> dict:
    """FMI-style names -> float values (the inverse of
    :func:`pcvg_fmu.core.controllers.params_from_flat`)."""
    out = {}
    for name in type(params)._per_joint_fields:
        for i, v in enumerate(getattr(params, name)):
            out[f"{name}[{i + 1}]"] = v
    fr = getattr(params, "friction", None)
    if fr is not None:
        for i, row in enumerate(fr.rows()):
            for k, v in enumerate(row):
                out[f"friction_g{k + 1}[{i + 1}]"] = v
    out["sample_period"] = params.sample_period
    for name in PPC_SCALARS:
        if hasattr(params, name):
            out[name] = getattr(params, name)
    return out

