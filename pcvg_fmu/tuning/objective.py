"""What ``pcvg tune`` minimises, and when a parameter set is admissible.

A candidate (the controller's flat FMI parameters) is run on the plant FMU in several *scenarios*: the
nominal one, then with the controller's b0 off by each factor of :data:`B0_FACTORS` (the inertia
estimate wrong by x0.7 and x1.4), then with each payload the user gave.  Every run starts at t = 0 from
the plant's start state; the controller sees the plant's absolute angles (``observer_start = 1``).

Objective (nominal run)
    t_s, the funnel's settling time: mu(t_s) - mu_inf = :data:`SETTLE_FRACTION` (mu0 - mu_inf), that is
    t_s = ln(1/0.05)/l (the slowest joint's).  Per moving joint (a joint whose reference moves by more
    than :data:`MOVING_SPAN` rad), the RMS of e = q - q_ref over [t_s, T]; the objective is the largest
    of them (rad): the worst moving joint counts.  The report also gives max |e| over [t_s, T].

Admissible (every scenario)
    * the run completes (no FMU error, finite q and tau);
    * funnel held (PPC-VGFESO only; :attr:`Criteria.require_funnel`): -rho1 mu(t) < e(t) < rho2 mu(t) at
      every sample of every joint, from t = 0;
    * no torque saturation: |tau_i| < torque_limit_i at every sample (the limits are the plant's);
    * no chatter: after the settling time, the total variation of each joint's torque per second,
      sum |tau(k+1) - tau(k)| / (T - t_s) over [t_s, T], is at most :data:`CHATTER_BOUND` x torque_limit_i
      (the run's max |tau_i| where there is no limit).  The start-up transient before t_s is judged by
      the funnel and saturation checks instead: removing the paper case's 0.5 rad initial error alone
      takes 1.1-3.4 torque limits of variation on joint 2 in the first second.  Measured on the paper's
      two-link case (4 s runs, no friction model, b0 = 1/M_ii x 1, 0.7 or 1.4): sound loops use
      0.11-0.49 limit/s (the Section 4 gains: 0.15 and 0.13 on joints 1 and 2; omegaT = 400 with b0 x 1.4:
      0.49); chattering or oscillating ones 28-740 (omegaT = 1000: 740; k1 = 0.1: 73; omegaT = 400 with
      b0 x 0.7: 126; k2 = 1000 with b0 x 0.7: 39 and 28).
      One limit per second is a torque swinging over its whole range once a second, far more than a
      smooth tracking torque uses and far less than any chatter.

Score (what the optimiser sees)
    An admissible candidate scores its objective.  An inadmissible one scores
    ``PENALTY x (scenarios not passed) + v / (1 + v)`` where v >= 0 is the failing run's violation: the
    funnel's excess max(|e|/bound) - 1 plus the share of samples outside it, the share of saturated
    samples, the chatter excess (TV / bound - 1, summed over the joints), the share of the run not completed.  Any admissible
    candidate beats any inadmissible one, and among inadmissible ones those that pass more scenarios,
    then those that miss by less, rank better.  In the search a run stops early once it is inadmissible
    (it left the funnel, saturated, or used up its chatter budget), and the scenarios after a failing
    one are not run.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.performance import performance_function
from .executor import LoopSpec, run_loop
from .space import SearchSpace
from ..core.controllers.registry import family

__all__ = ["CHATTER_BOUND", "B0_FACTORS", "SETTLE_FRACTION", "MOVING_SPAN", "PENALTY", "Funnel", "Criteria",
           "Scenario", "Problem", "RunResult", "Evaluation", "scale_b0", "run_metrics", "follow_observer_ramp"]

#: Bound on each joint's torque total variation per second after the settling time, in torque limits per second.
CHATTER_BOUND = 1.0
#: The b0 errors every candidate must survive (the controller's b0 times these).
B0_FACTORS = (0.7, 1.4)
#: mu(t_s) - mu_inf = SETTLE_FRACTION (mu0 - mu_inf) defines the funnel's settling time t_s.
SETTLE_FRACTION = 0.05
#: A joint "moves" when its reference spans more than this over the run (rad).
MOVING_SPAN = 1e-3
#: Score step per scenario not passed (larger than any admissible objective, rad).
PENALTY = 1e3
#: |tau| >= limit (1 - this) counts as saturated.
SATURATION_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Funnel:
    """The user's prescribed performance, per joint: -rho1 mu(t) < e < rho2 mu(t), mu of eq. (5)."""

    mu0: tuple
    mu_inf: tuple
    l: tuple
    rho1: tuple
    rho2: tuple

    @classmethod
    def from_flat(cls, flat: dict, n: int) -> "Funnel":
        return cls(*(tuple(float(flat[f"{name}[{i}]"]) for i in range(1, n + 1))
                     for name in ("mu0", "mu_inf", "l", "rho1", "rho2")))

    def flat(self) -> dict:
        return {f"{name}[{i + 1}]": v for name in ("mu0", "mu_inf", "l", "rho1", "rho2")
                for i, v in enumerate(getattr(self, name))}

    def with_mu_inf(self, mu_inf: float) -> "Funnel":
        return Funnel(self.mu0, (float(mu_inf),) * len(self.mu0), self.l, self.rho1, self.rho2)

    @property
    def settling_time(self) -> float:
        """t_s = ln(1/SETTLE_FRACTION) / l, the slowest joint's (s)."""
        return max(math.log(1.0 / SETTLE_FRACTION) / l for l in self.l)

    def bounds(self, t):
        """(lower, upper) of shape (T, n)."""
        mu, _ = performance_function(np.asarray(t, dtype=float)[:, None], np.array(self.mu0), np.array(self.mu_inf),
                                     np.array(self.l))
        return -np.array(self.rho1) * mu, np.array(self.rho2) * mu

    def to_dict(self) -> dict:
        return {name: list(getattr(self, name)) for name in ("mu0", "mu_inf", "l", "rho1", "rho2")}


@dataclass(frozen=True)
class Criteria:
    """Admissibility settings (module docstring)."""

    require_funnel: bool = True
    chatter_bound: float = CHATTER_BOUND
    b0_factors: tuple = B0_FACTORS
    payloads: tuple = ()
    payload_parameter: str = "payload_mass"

    def to_dict(self) -> dict:
        return {"funnel_held": self.require_funnel, "chatter_bound_torque_limits_per_s": self.chatter_bound,
                "b0_factors": list(self.b0_factors), "payloads_kg": list(self.payloads),
                "payload_parameter": self.payload_parameter if self.payloads else None,
                "no_saturation": True, "settle_fraction": SETTLE_FRACTION}


@dataclass(frozen=True)
class Scenario:
    """One run of a candidate: a label, the factor on the controller's b0, plant start values on top."""

    label: str
    b0_factor: float = 1.0
    plant_values: tuple = ()


def scale_b0(kind: str, flat: dict, factor: float) -> dict:
    """``flat`` with the controller's inertia estimate off by ``factor``.

    PPC-VGFESO and ADRC: every ``b0[i]`` times ``factor``.  PID (no b0; its gains are J = 1/b0 times the
    normalised ones): ``kp``, ``ki``, ``kd`` divided by ``factor``.
    """
    if factor == 1.0:
        return dict(flat)
    out = dict(flat)
    names = ("b0",) if kind != "pid" else ("kp", "ki", "kd")
    for key, v in flat.items():
        if key.partition("[")[0] in names:
            out[key] = v * factor if kind != "pid" else v / factor
    return out


@dataclass
class RunResult:
    """One scenario's run: the checks, the violation, the objective and per-joint figures."""

    label: str
    ok: bool
    violation: float
    objective: float
    checks: dict
    joints: list
    stopped_at: float | None = None
    error: str | None = None
    reset_mode: str | None = None

    def to_dict(self) -> dict:
        return {"label": self.label, "admissible": self.ok, "objective_rad": _num(self.objective),
                "violation": _num(self.violation), "checks": self.checks, "stopped_at": self.stopped_at,
                "error": self.error, "joints": self.joints}


def _num(v):
    return None if v is None or not math.isfinite(v) else float(v)


@dataclass
class Evaluation:
    """A candidate's score, whether it is admissible, and its runs (the scenarios that were run)."""

    score: float
    admissible: bool
    runs: list = field(default_factory=list)
    error: str | None = None

    @property
    def objective(self) -> float:
        return self.runs[0].objective if self.runs else math.inf

    def to_dict(self) -> dict:
        return {"score": _num(self.score), "admissible": self.admissible, "objective_rad": _num(self.objective),
                "error": self.error, "runs": [r.to_dict() for r in self.runs]}


def _scales(tau, limit):
    lim = np.asarray(limit, dtype=float)
    peak = np.max(np.abs(tau), axis=0) if len(tau) else np.zeros_like(lim)
    return np.where(np.isfinite(lim), lim, np.maximum(peak, 1e-12))


def run_metrics(run, funnel: Funnel, torque_limit, moving, t_settle: float, chatter_bound: float,
                require_funnel: bool, label: str = "run") -> RunResult:
    """The checks, violation, objective and per-joint figures of one :class:`~.executor.LoopRun`."""
    t, tau = run.t, run.tau
    e = run.q - run.q_ref
    steps = int(round(run.duration / (t[1] - t[0]))) if len(t) > 1 else 1
    completed = min(1.0, len(t) / steps) if steps else 0.0
    finite = bool(np.all(np.isfinite(e)) and np.all(np.isfinite(tau)))
    limit = np.asarray(torque_limit, dtype=float)
    n = len(limit)
    if len(t) == 0 or not finite:
        checks = {"completed": False, "finite": finite, "funnel_held": False, "no_saturation": False,
                  "no_chatter": False}
        return RunResult(label, False, math.inf, math.inf, checks, [], run.stopped_at, run.error,
                         getattr(run, "reset_mode", None))
    lower, upper = funnel.bounds(t)
    ratio = np.where(e >= 0.0, e / upper, e / lower)
    outside = ratio >= 1.0
    saturated = np.abs(tau) >= np.where(np.isfinite(limit), limit * (1.0 - SATURATION_TOLERANCE), np.inf)
    after = t >= t_settle - 1e-9
    tv = np.sum(np.abs(np.diff(tau[after], axis=0)), axis=0) / max(run.duration - t_settle, 1e-12)
    chatter = tv / (chatter_bound * _scales(tau, limit))
    joints = []
    for j in range(n):
        ej = e[after, j]
        joints.append({
            "moving": j in moving,
            "rms_error_after_settling": _num(float(np.sqrt(np.mean(ej ** 2)))) if ej.size else None,
            "max_abs_error_after_settling": _num(float(np.max(np.abs(ej)))) if ej.size else None,
            "max_abs_error": float(np.max(np.abs(e[:, j]))),
            "fraction_inside_funnel": float(np.mean(~outside[:, j])),
            "max_error_over_bound": float(np.max(ratio[:, j])),
            "max_abs_torque": float(np.max(np.abs(tau[:, j]))),
            "torque_limit": _num(float(limit[j])),
            "fraction_saturated": float(np.mean(saturated[:, j])),
            "torque_variation_per_s_after_settling": float(tv[j]),
            "chatter_ratio": float(chatter[j])})
    rms = [joints[j]["rms_error_after_settling"] for j in moving]
    objective = max((r for r in rms if r is not None), default=math.inf) if all(r is not None for r in rms) \
        else math.inf
    complete = run.error is None and run.stopped_at is None and completed >= 1.0
    funnel_ok = not outside.any()
    checks = {"completed": complete, "finite": True, "funnel_held": bool(funnel_ok),
              "no_saturation": not bool(saturated.any()), "no_chatter": bool(np.all(chatter <= 1.0))}
    violation = (1.0 - completed) + float(np.mean(saturated)) + float(np.sum(np.maximum(chatter - 1.0, 0.0)))
    if require_funnel:
        violation += max(0.0, float(np.max(ratio)) - 1.0) + float(np.mean(outside))
    if run.error is not None:
        violation = math.inf
    ok = complete and checks["no_saturation"] and checks["no_chatter"] and (funnel_ok or not require_funnel)
    return RunResult(label, bool(ok), violation if not ok else 0.0, objective, checks, joints, run.stopped_at,
                     run.error, getattr(run, "reset_mode", None))


class _Monitor:
    """Stops a search run once it cannot be admissible: out of the funnel, saturated, chatter budget used up."""

    def __init__(self, funnel, limit, duration, t_settle, chatter_bound, require_funnel):
        self.funnel, self.require_funnel, self.t_settle = funnel, require_funnel, t_settle
        self.limit = np.asarray(limit, dtype=float)
        self.budget = chatter_bound * self.limit * (duration - t_settle)      # inf where there is no limit
        self.tv = np.zeros_like(self.limit)
        self.last = None

    def __call__(self, t, q, q_ref, tau) -> bool:
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(tau))):
            return True
        if np.any(np.abs(tau) >= self.limit * (1.0 - SATURATION_TOLERANCE)):
            return True
        if self.require_funnel:
            lower, upper = self.funnel.bounds(t)
            e = q - q_ref
            if np.any((e <= lower) | (e >= upper)):
                return True
        after = tau[t >= self.t_settle - 1e-9]
        if len(after):
            seq = after if self.last is None else np.vstack([self.last, after])
            self.tv += np.sum(np.abs(np.diff(seq, axis=0)), axis=0)
            self.last = after[-1:]
        return bool(np.any(self.tv > self.budget))


#: Python references built in this process from their text (a worker builds each once).
_REFERENCES: dict = {}


def _reference(spec, n):
    if not isinstance(spec, str):
        return spec
    key = (spec, n)
    if key not in _REFERENCES:
        from ..references.text import make_reference

        _REFERENCES[key] = make_reference(spec, n)
    return _REFERENCES[key]


@dataclass(frozen=True)
class Problem:
    """One tuning problem: everything a worker needs to score a candidate (plain, picklable data).

    ``reference`` is a reference object (picklable) or its text (``"paper"``, an expression, a CSV
    path, ``"elfin-case-1"``: built in the worker).  ``base`` holds the controller's fixed flat values
    (funnel, b0, friction model, torque limits, observer start, ...); a candidate's gains go on top.
    """

    kind: str
    loop: LoopSpec
    reference: object
    duration: float
    base: tuple
    b0: tuple
    funnel: Funnel
    torque_limit: tuple
    space: SearchSpace
    criteria: Criteria
    moving: tuple
    plant_values: tuple = ()
    early_stop: bool = True

    @property
    def settling_time(self) -> float:
        return self.funnel.settling_time

    def scenarios(self) -> list[Scenario]:
        out = [Scenario("nominal")]
        out += [Scenario(f"b0 x {f:g}", b0_factor=f) for f in self.criteria.b0_factors]
        out += [Scenario(f"payload {m:g} kg", plant_values=((self.criteria.payload_parameter, float(m)),))
                for m in self.criteria.payloads]
        return out

    def flat(self, x) -> dict:
        """The full flat parameter set of search point ``x``.

        The ADRC's observer ramp is not searched (:mod:`.space`): its ``omega0[i]`` keeps the base value, lowered to
        the searched ``omegaT[i]`` where that is smaller (:func:`follow_observer_ramp`).
        """
        out = dict(self.base)
        out.update(self.space.to_flat(x, self.b0, self.funnel.mu_inf))
        if family(self.kind) == "ppc_vgfeso":
            out.update(self.funnel.flat())
        elif self.kind == "adrc":
            follow_observer_ramp(out)
        return out

    def with_funnel(self, funnel: Funnel) -> "Problem":
        from dataclasses import replace

        return replace(self, funnel=funnel)

    def evaluate(self, flat: dict, full: bool = False) -> Evaluation:
        """Score the flat parameter set ``flat`` (``full``: every scenario, no early stop)."""
        from ..core.controllers.registry import params_from_flat
        from ..core.params import ParameterError

        try:
            params_from_flat(self.kind, self.loop.n_joints, flat)
        except ParameterError as exc:
            return Evaluation(PENALTY * len(self.scenarios()) + 1.0, False, [], f"invalid parameters: {exc}")
        reference = _reference(self.reference, self.loop.n_joints)
        c = self.criteria
        scenarios = self.scenarios()
        runs, failed_at = [], None
        for k, sc in enumerate(scenarios):
            plant = dict(self.plant_values)
            plant.update(dict(sc.plant_values))
            monitor = None if full or not self.early_stop else _Monitor(
                self.funnel, self.torque_limit, self.duration, self.settling_time, c.chatter_bound, c.require_funnel)
            run = run_loop(self.loop, reference, scale_b0(self.kind, flat, sc.b0_factor), plant, self.duration,
                           monitor)
            res = run_metrics(run, self.funnel, self.torque_limit, self.moving, self.settling_time,
                              c.chatter_bound, c.require_funnel, sc.label)
            runs.append(res)
            if not res.ok and failed_at is None:
                failed_at = k
                if not full:
                    break
        if failed_at is None:
            return Evaluation(min(runs[0].objective, PENALTY / 2), True, runs)
        v = runs[failed_at].violation
        return Evaluation(PENALTY * (len(scenarios) - failed_at) + (1.0 if math.isinf(v) else v / (1.0 + v)),
                          False, runs)

    def __call__(self, x) -> float:
        """The search's objective: the score of point ``x``."""
        return self.evaluate(self.flat(x)).score


def follow_observer_ramp(flat: dict) -> dict:
    """``omega0[i] = min(omega0[i], omegaT[i])`` in ``flat`` (in place; returned), for a search that moves omegaT alone.

    The ramp (14) starts at omega0 and ends at omegaT, so omegaT >= omega0 is a rule of the observer; a fixed
    omega0 would make every omegaT below it an invalid set.  With the paper's constant-gain LESO (tL = 0, the
    Section 4 ADRC: omega0 = omegaT = 120) omega0 has no effect on the run, and without this every observer slower
    than 120 rad/s was out of the search (the ADRC under the Elfin3's real drive needs about 55 rad/s).
    """
    for key in [k for k in flat if k.startswith("omegaT[")]:
        low = "omega0" + key[len("omegaT"):]
        if low in flat and flat[low] > flat[key]:
            flat[low] = flat[key]
    return flat


def evaluate_point(problem: Problem, x, full: bool = True) -> Evaluation:
    """``problem.evaluate(problem.flat(x), full)`` (a module-level function, for executors)."""
    return problem.evaluate(problem.flat(x), full)


def evaluate_flat(args) -> Evaluation:
    """``(problem, flat, full) -> problem.evaluate(flat, full)`` (a module-level function, for executors)."""
    problem, flat, full = args
    return problem.evaluate(flat, full)
