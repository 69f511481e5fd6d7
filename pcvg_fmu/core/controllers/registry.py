"""One record per controller kind: everything the slaves, the build, the docs, the plots and the studies read.

A new controller is one module with its law (a :class:`~.base.Controller`
subclass and a frozen parameter dataclass) plus one :class:`ControllerKind`
entry in :data:`KINDS`.  Nothing else in the package lists the controllers.

Variable metadata is data here, not code in an adapter: :data:`PARAMETERS`
gives the unit and description of every parameter name (without the joint
index) that any parameter class can have, and each kind's ``outputs`` give
its FMU outputs.  A parameter without an entry is an error at FMU
construction, never a silent default.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Callable

from ..friction import FrictionModel
from ..params import (PARAMETER_RANGES, PPC_SCALARS, ADRCParams, ParameterError, PIDParams, PPCASParams, PPCParams, paper_adrc_params,
                      paper_pid_params, paper_ppc_as_params, paper_ppc_params)
from .adrc import ADRC
from .base import Controller
from .pid import PID
from .ppc_vgfeso import PPCVGFESO, PPCVGFESOAS

__all__ = ["Signal", "ControllerKind", "KINDS", "KIND_ORDER", "BUILD_ORDER", "PARAMETERS", "INPUTS", "PARAMETER_BOUNDS", "get_kind",
           "make_controller", "default_params", "params_from_flat", "parameter_info"]


@dataclass(frozen=True)
class Signal:
    """One per-joint variable of a controller FMU.

    ``depends_on`` names the inputs whose value at a communication point the
    output depends on *at that same point* (FMI's ``dependencies``): the
    controllers compute their outputs only in doStep, so none do.
    ``boolean`` outputs are FMI Booleans (the core signal is 0.0 / 1.0).
    """

    name: str
    unit: str
    description: str
    boolean: bool = False
    depends_on: tuple[str, ...] = ()


#: Inputs of every controller FMU.
INPUTS = (Signal("q", "rad", "measured joint position"),
          Signal("q_ref", "rad", "reference joint position"),
          Signal("dq_ref", "rad/s", "reference joint velocity"),
          Signal("ddq_ref", "rad/s2", "reference joint acceleration"))

#: Unit and description of every parameter name (FMI name without the joint index).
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
    "sample_period": ("s", "controller sample period Ts (inputs sampled and tau held every Ts)"),
    "observer_start": ("1", "observer start: 1 = x1_hat(0) = q(0), the measured position (any angles); "
                            "0 = x1_hat(0) = 0, the paper's start"),
    "loop_delay": ("1", "loop delay d in controller samples (sample_period) by which tau reaches the drive late (a "
                        "parallel, Jacobi master stepping at the sample period: 1); the law acts on its prediction d "
                        "samples ahead; 0 = the paper's law"),
    "zr_weight": ("1", "weight gamma of the -z r cross term of (26) (Lyapunov function z^2/2 + eps^2/(2 gamma)); "
                       "1 = the paper's"),
    "start_mode": ("1", "start: 1 = a joint whose first error lies outside 95 % of the funnel's half-width about its "
                        "centre gets a start offset sigma0 = e(t0) - centre that fades by a quintic over the start-up "
                        "time T (the stated funnel is shifted by sigma(t)); 0 = the paper's start (no shift whatever "
                        "e(0))"),
    "start_torque_share": ("1", "share of torque_limit (through b0) that the start offset's peak acceleration "
                                "5.7735 |sigma0| / T^2 may take: sets the start-up time T"),
    "start_time_min": ("s", "shortest start-up time T of the start offset (T = max(start_time_min, "
                            "max_i sqrt(5.7735 |sigma0_i| / (start_torque_share b0_i torque_limit_i))))"),
    "aux_c1": ("1/s", "rate c1 of the anti-saturation auxiliary system: chi1' = -c1 chi1 + chi2"),
    "aux_c2": ("1/s", "rate c2 of the anti-saturation auxiliary system: chi2' = -c2 chi2 + b0 (tau - u)"),
    "friction_g1": ("N.m", "friction model g1: Stribeck amplitude (eq. 10)"),
    "friction_g2": ("s/rad", "friction model g2: fast Stribeck rate (eq. 10)"),
    "friction_g3": ("s/rad", "friction model g3: slow Stribeck rate (eq. 10)"),
    "friction_g4": ("N.m", "friction model g4: Coulomb amplitude (eq. 10)"),
    "friction_g5": ("s/rad", "friction model g5: Coulomb rate (eq. 10)"),
    "friction_g6": ("N.m.s/rad", "friction model g6: viscous coefficient (eq. 10)"),
}

#: (min, max) of each parameter for the model description, from the one validation table
#: (:data:`pcvg_fmu.core.params.PARAMETER_RANGES`).  FMI's min and max are inclusive: an open end
#: ("> 0") appears as min 0, and the strict part is checked at initialisation.
PARAMETER_BOUNDS = {name: (r.lo, None if math.isinf(r.hi) else r.hi) for name, r in PARAMETER_RANGES.items()}

_EQ_PPC = """Per joint, sampled every sample_period (zero-order hold), e = q - q_ref:
  mu(t) = (mu0 - mu_inf) exp(-l t) + mu_inf                                  (5)
  -rho1 mu < e < rho2 mu ;  z = 0.5 ln((lam + rho1)/(rho2 - lam)), lam = e/mu  (4), (8)
  r = (1/(2 mu)) [1/(lam + rho1) - 1/(lam - rho2)]                          (9)
  alpha1 = -k1 z r + dq_ref + e mu'/mu                                       (21)
  alpha1' estimated by Han's discrete tracking differentiator, bound R      (25)
  tau = sat( (-x3h + alpha1'_hat - gamma z r - k2 (x2h - alpha1)) / b0 + Ff(x2h) )  (26)
  gamma = zr_weight (1: the paper's (26))
  VGFESO, omega(t) = omega0 + (omegaT - omega0)(t/tL)^3 (t <= tL):           (14)
    x1h' = x2h + 3 omega (q - x1h)
    x2h' = x3h + 3 omega^2 (q - x1h) - b0 Ff(x2h) + b0 tau
    x3h' = omega^3 (q - x1h)                                                (15)
  Ff(v) = g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v               (10)
With loop_delay = d >= 1 (tau reaches the drive d samples late, e.g. 1 in a parallel/Jacobi master):
  the VGFESO advances with q and the torque applied now (computed d samples ago), then runs open loop
  over the d - 1 torques still in flight, giving x_hat(t + j Ts), j = 1..d;
  the law acts at t_p = t + d Ts on q_p = q + Ts sum_j x2h(t + j Ts), on x2h, x3h at t_p, on
  q_ref + d Ts dq_ref + (d Ts)^2 ddq_ref/2 and dq_ref + d Ts ddq_ref, and on mu(t_p);
  k1 -> k1/(1 + d) in (21) and gamma -> gamma/(1 + d) in (26) (the funnel's stiffness, ~c^2/mu^2 with
  c = 1/rho1 + 1/rho2, is the loop's bandwidth: each sample of delay divides it).
  d = 0: none of this; the law above exactly.
Start far from the reference (start_mode = 1, the default; 0 = the paper's start): at the law's first sample t0
(t0 + d Ts under loop_delay), per joint, with e0 = e(t0), centre e_c = mu(t0)(rho2 - rho1)/2, half-width
w = mu(t0)(rho1 + rho2)/2: sigma0 = e0 - e_c if |e0 - e_c| >= 0.95 w, else 0;
  T = max(start_time_min, max_i sqrt(5.7735 |sigma0_i| / (start_torque_share b0_i torque_limit_i)))
  sigma(t) = sigma0 s((t - t0)/T), s(x) = 1 - 10 x^3 + 15 x^4 - 6 x^5 on [0, 1), 0 after
  the law acts on e_m = e - sigma (z, r of e_m/mu), alpha1 gets + sigma', alpha1'_hat gets + sigma''
  (fed forward: the TD differentiates alpha1 without sigma'); outputs e_lower, e_upper, inside are the stated
  funnel -rho1 mu + sigma < e < rho2 mu + sigma; start_offset = sigma.  A joint without an offset, and every
  joint from t0 + T on, runs the law above exactly."""

_EQ_PPC_AS = """PPC-VGFESO (below) with an anti-saturation auxiliary system per joint (after Chen, Ge & Ren,
Automatica 47(3), 2011), driven by the torque the drive could not give, Delta tau = tau - u:
  chi1' = -c1 chi1 + chi2,   chi2' = -c2 chi2 + b0 Delta tau      (forward Euler at sample_period; chi(0) = 0)
  e_m = e - chi1 ;  z, r = (8), (9) of e_m / mu
  alpha1 = -k1 z r + dq_ref - c1 chi1 + e_m mu'/mu                                  (21')
  tau = sat( (-x3h + alpha1'_hat - c2 chi2 - gamma z r - k2 (x2h - alpha1 - chi2)) / b0 + Ff(x2h) )   (26')
In the nominal joint eps = x2h - alpha1 - chi2 then obeys eps' = -gamma z r - k2 eps whatever the saturation:
e_m stays inside the paper's funnel, so e stays inside the relaxed funnel
  -rho1 mu + chi1 < e < rho2 mu + chi1        (outputs e_lower_relaxed, e_upper_relaxed; relaxation = chi1)
When nothing saturates chi stays 0 and the law is PPC-VGFESO exactly.  s seconds after saturation ends
(c1 = c2 = c) chi1 = exp(-c s) (chi1 + s chi2), both taken when it ended: the error is back in the paper's
funnel (output inside) once |chi1| is below the room e_m leaves in it.  loop_delay and zr_weight act as in PPC-VGFESO:
""" + _EQ_PPC

_EQ_ADRC = """Per joint, sampled every sample_period (zero-order hold):
  u = [kp (q_ref - x1h) + kv (dq_ref - x2h) + ddq_ref - x3h] / b0, tau = sat(u)   (34)
  LESO (15) without friction model, bandwidth omega(t) of (14) (constant when tL = 0)
With loop_delay = d >= 1: the LESO advances with q and the torque applied now, then open loop over the
  d - 1 torques in flight; (34) acts on x_hat(t + d Ts) and the reference predicted d Ts ahead."""

_EQ_PID = """Per joint, sampled every sample_period (zero-order hold), e = q - q_ref:
  u = -(kp e + ki sum(e) Ts + kd de),  de = backward difference of e (optionally low-passed), tau = sat(u)
With loop_delay = d >= 1: kp acts on the error predicted d samples ahead, e + d Ts de."""

_SUMMARY = ("Joint controller of Chen et al., Symmetry 2024, 16(4), 423, as an FMI 2.0 co-simulation FMU (pcvg-fmu). "
            "Inputs: measured q and the reference q_ref, dq_ref, ddq_ref; output: the saturated torque tau.")


@dataclass(frozen=True)
class ControllerKind:
    """Everything about one controller kind.

    Attributes
    ----------
    key : str
        Short name (``"ppc_vgfeso"``) used on the command line, in results and in files.
    title : str
        Human name (``"PPC-VGFESO"``): FMU titles, tables and plot legends.
    fmu_id : str
        CamelCase stem of the FMU's model identifier (``Pcvg<fmu_id><n>``).
    controller, params : type
        The law (a :class:`Controller`) and its frozen parameter dataclass.
    paper_defaults : callable
        ``() -> params``: the paper's Section 4 values (two joints).
    outputs : tuple of Signal
        The FMU outputs, per joint, named as the core's signals.
    parameter_overrides : dict
        Parameter name -> (unit, description) where this kind's parameter of
        a shared name means something else (the PID's ``kp``).
    equations : str
        Plain-text equations for the FMU's documentation.
    color : str
        Matplotlib colour of its curves.
    parent : str or None
        The kind whose law this one extends and equals when its extension is idle (PPC-VGFESO-AS:
        ``"ppc_vgfeso"``): its tuned gains and friction start values serve this kind too.
    """

    key: str
    title: str
    fmu_id: str
    controller: type
    params: type
    paper_defaults: Callable[[], object]
    outputs: tuple[Signal, ...]
    equations: str
    color: str
    parameter_overrides: dict = field(default_factory=dict)
    summary: str = _SUMMARY
    parent: str | None = None

    @property
    def label(self) -> str:
        """Plot legend label."""
        return self.title

    def model_identifier(self, n_joints: int) -> str:
        return f"Pcvg{self.fmu_id}{n_joints}"

    def parameter_info(self, name: str) -> tuple[str, str]:
        """(unit, description) of parameter ``name`` (without its joint index); KeyError names it."""
        base = name.partition("[")[0]
        if base in self.parameter_overrides:
            return self.parameter_overrides[base]
        try:
            return PARAMETERS[base]
        except KeyError:
            raise KeyError(f"{self.key}: parameter {base!r} has no unit and description in the registry "
                           "(pcvg_fmu.core.controllers.registry.PARAMETERS)") from None


#: Outputs the PPC-VGFESO family shares.
_VGFESO_OUTPUTS = (Signal("x1_hat", "rad", "VGFESO estimate of the joint position"),
                   Signal("x2_hat", "rad/s", "VGFESO estimate of the joint velocity"),
                   Signal("x3_hat", "rad/s2", "VGFESO estimate of the lumped uncertainty f (eq. 3)"))
_OMEGA_OUTPUT = Signal("omega", "rad/s", "current observer bandwidth omega(t) (eq. 14)")
_SATURATED_OUTPUT = Signal("saturated", "", "true if the torque command was clipped at torque_limit", boolean=True)
_START_OUTPUT = Signal("start_offset", "rad", "start offset sigma(t) by which the stated funnel is shifted "
                                              "(0 unless the first error lay outside the funnel; docs/equations.md 5b)")

KINDS: dict[str, ControllerKind] = {k.key: k for k in (
    ControllerKind(
        key="ppc_vgfeso", title="PPC-VGFESO", fmu_id="PpcVgfeso", controller=PPCVGFESO, params=PPCParams,
        paper_defaults=paper_ppc_params, equations=_EQ_PPC, color="tab:red",
        outputs=(Signal("tau", "N.m", "joint torque command, saturated (eq. 26)"), *_VGFESO_OUTPUTS,
                 Signal("e_upper", "rad", "upper stated bound rho2 mu(t) + sigma(t) (eqs. 4-5 shifted by the start "
                                          "offset)"),
                 Signal("e_lower", "rad", "lower stated bound -rho1 mu(t) + sigma(t) (eqs. 4-5 shifted by the start "
                                          "offset)"),
                 Signal("z", "1", "transformed error (eq. 8 of e - sigma)"), _OMEGA_OUTPUT,
                 Signal("inside", "", "true if the error is inside the stated bounds", boolean=True),
                 _SATURATED_OUTPUT, _START_OUTPUT)),
    ControllerKind(
        key="ppc_vgfeso_as", title="PPC-VGFESO-AS", fmu_id="PpcVgfesoAs", controller=PPCVGFESOAS, params=PPCASParams,
        paper_defaults=paper_ppc_as_params, equations=_EQ_PPC_AS, color="tab:purple", parent="ppc_vgfeso",
        outputs=(Signal("tau", "N.m", "joint torque command, saturated (eq. 26')"), *_VGFESO_OUTPUTS,
                 Signal("e_upper", "rad", "upper stated bound rho2 mu(t) + sigma(t) of the paper's funnel (eqs. 4-5, "
                                          "shifted by the start offset)"),
                 Signal("e_lower", "rad", "lower stated bound -rho1 mu(t) + sigma(t) of the paper's funnel (eqs. "
                                          "4-5, shifted by the start offset)"),
                 Signal("e_upper_relaxed", "rad", "upper bound of the relaxed funnel, rho2 mu(t) + sigma(t) + chi1"),
                 Signal("e_lower_relaxed", "rad", "lower bound of the relaxed funnel, -rho1 mu(t) + sigma(t) + chi1"),
                 Signal("relaxation", "rad", "the funnel's shift chi1 by the anti-saturation auxiliary system"),
                 Signal("z", "1", "transformed modified error (eq. 8 of e - sigma - chi1)"), _OMEGA_OUTPUT,
                 Signal("inside", "", "true if the error is inside the stated bounds", boolean=True),
                 Signal("inside_relaxed", "", "true if the error is inside the relaxed bounds", boolean=True),
                 _SATURATED_OUTPUT, _START_OUTPUT)),
    ControllerKind(
        key="adrc", title="ADRC", fmu_id="Adrc", controller=ADRC, params=ADRCParams,
        paper_defaults=paper_adrc_params, equations=_EQ_ADRC, color="tab:blue",
        parameter_overrides={"kp": ("1/s2", "ADRC position gain kp (eq. 34)"),
                             "kv": ("1/s", "ADRC velocity gain kv (eq. 34)")},
        outputs=(Signal("tau", "N.m", "joint torque command, saturated (eq. 34)"),
                 Signal("x1_hat", "rad", "LESO estimate of the joint position"),
                 Signal("x2_hat", "rad/s", "LESO estimate of the joint velocity"),
                 Signal("x3_hat", "rad/s2", "LESO estimate of the lumped uncertainty"),
                 Signal("omega", "rad/s", "current observer bandwidth"),
                 _SATURATED_OUTPUT)),
    ControllerKind(
        key="pid", title="PID", fmu_id="Pid", controller=PID, params=PIDParams,
        paper_defaults=paper_pid_params, equations=_EQ_PID, color="tab:green",
        parameter_overrides={"kp": ("N.m/rad", "PID proportional gain"),
                             "ki": ("N.m/(rad.s)", "PID integral gain"),
                             "kd": ("N.m.s/rad", "PID derivative gain"),
                             "derivative_filter": ("s", "PID derivative low-pass time constant (0: none)")},
        outputs=(Signal("tau", "N.m", "joint torque command, saturated"),
                 _SATURATED_OUTPUT)),
)}

#: The order in which the paper's studies, tables and figures list the controllers: the paper's three.
KIND_ORDER = ("ppc_vgfeso", "adrc", "pid")
#: Every kind, in the order the build makes their FMUs.
BUILD_ORDER = tuple(KINDS)


def get_kind(key: str) -> ControllerKind:
    """The record of controller ``key``; ValueError lists the known ones."""
    try:
        return KINDS[key]
    except KeyError:
        raise ValueError(f"unknown controller {key!r}: choose from {sorted(KINDS)}") from None


def family(key: str) -> str:
    """The kind whose law ``key`` extends (its ``parent``), or ``key`` itself: PPC-VGFESO-AS -> PPC-VGFESO.  What
    holds for a family (a funnel to keep, a friction model, the searched gains) holds for its members."""
    return get_kind(key).parent or key


def make_controller(key: str, params) -> Controller:
    """Controller by its short name (``ppc_vgfeso``, ``ppc_vgfeso_as``, ``adrc``, ``pid``)."""
    return get_kind(key).controller(params)


def parameter_info(key: str, name: str) -> tuple[str, str]:
    """(unit, description) of parameter ``name`` of controller ``key``."""
    return get_kind(key).parameter_info(name)


def default_params(key: str, n_joints: int = 2):
    """Default parameters of a controller for ``n_joints`` joints.

    For two joints: the paper's Section 4 case.  For any other count, the
    paper's values are repeated per joint, joint 1's values on joint 1 and joint
    2's on the others (a start, not a tuning: see the Elfin3 study).
    """
    base = get_kind(key).paper_defaults()
    if n_joints == 2:
        return base
    kw = {}
    for f in fields(base):
        value = getattr(base, f.name)
        if f.name == "n_joints":
            kw[f.name] = n_joints
        elif isinstance(value, tuple):
            kw[f.name] = (value[0],) + (value[1],) * (n_joints - 1) if n_joints > 1 else (value[0],)
        elif isinstance(value, FrictionModel):
            kw[f.name] = FrictionModel.repeat(value.gamma[0], n_joints)
        else:
            kw[f.name] = value
    return type(base)(**kw)


def _flat_key(key: str) -> tuple[str, int | None]:
    """``"k2[1]"`` -> ("k2", 0); ``"sample_period"`` -> ("sample_period", None); anything else: ParameterError."""
    name, bracket, index = key.partition("[")
    if not bracket:
        return name, None
    if not index.endswith("]") or not index[:-1].isdigit():
        raise ParameterError(f"bad parameter index in {key!r}: expected name[joint], joint 1, 2, ...")
    return name, int(index[:-1]) - 1


_FRICTION_NAMES = tuple(f"friction_g{k}" for k in range(1, 7))


def params_from_flat(key: str, n_joints: int, values: dict):
    """A parameter set from FMI-style flat values: ``{"k2[1]": 40.0, "friction_g1[2]": ..., "sample_period": ...}``.

    Missing entries take their defaults; a name the controller does not
    have (``friction_gX2[1]``, ``k3[1]``, ``k2`` without an index) raises
    :class:`ParameterError` naming it.
    """
    base = default_params(key, n_joints)
    cls = type(base)
    kw = {f.name: getattr(base, f.name) for f in fields(base)}
    per_joint = {name: list(kw[name]) for name in cls._per_joint_fields}
    gamma = kw["friction"].gamma.copy() if kw.get("friction") is not None else None
    for flat, value in values.items():
        name, i = _flat_key(flat)
        if i is None:
            if name == "sample_period" or (name in PPC_SCALARS and name in kw):
                kw[name] = float(value)
                continue
            raise ParameterError(f"unknown parameter {flat!r} for {key}")
        if not 0 <= i < n_joints:
            raise ParameterError(f"{flat}: joint index out of range 1..{n_joints}")
        if name in per_joint:
            per_joint[name][i] = float(value)
        elif gamma is not None and name in _FRICTION_NAMES:
            gamma[i, _FRICTION_NAMES.index(name)] = float(value)
        else:
            raise ParameterError(f"unknown parameter {flat!r} for {key}")
    kw.update({k: tuple(v) for k, v in per_joint.items()})
    if gamma is not None:
        for k, fname in enumerate(_FRICTION_NAMES):       # named here: FrictionModel's own ValueError names no joint
            rng = PARAMETER_RANGES[fname]
            for i in range(n_joints):
                if not rng.ok(float(gamma[i, k])):
                    raise ParameterError(f"{fname}[{i + 1}] = {float(gamma[i, k])}: {rng.rule}")
        kw["friction"] = FrictionModel(gamma)
    return cls(**kw)
