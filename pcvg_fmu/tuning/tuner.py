"""``pcvg tune``: b0, the friction model and the gains of a controller FMU for the user's plant FMU.

:func:`tune` does, in order:

1. reads the plant FMU (inputs ``tau[i]``, outputs ``q[i]``, ``dq[i]``; torque limits from its
   ``torque_limit[i]`` / ``effort_limit[i]``) and picks the controller FMU: the native FMI 2 twin
   (``<stem>_fmi2.fmu``), built into ``fmu_dir`` if missing, else the pythonfmu one;
2. b0 = 1/M_ii at the plant's start pose from torque pulses (unless the user gave every ``b0[i]``);
3. the friction model (PPC-VGFESO only): identified on the plant joint by joint (default), zero
   (``friction=None``), or a friction JSON;
4. searches the gains (:mod:`pcvg_fmu.tuning.space`) with scipy's ``differential_evolution`` on the
   executor's parallel map, seeded, the objective and admissibility of :mod:`pcvg_fmu.tuning.objective`,
   starting from the controller FMU's start values (or the user's);
5. runs the winner (and the start) in every scenario without early stop for the report; if no admissible
   set was found, bisects mu_inf (PPC-VGFESO) on the best candidates to report the narrowest funnel
   end width they hold.

The funnel (mu0, mu_inf, l, rho1, rho2) is the user's specification: it is never searched.  Budget:
``budget`` is the number of candidate evaluations (each is up to 1 + 2 + len(payloads) runs).
DE's population is ``popsize x D`` with D the search's dimension and
``popsize = max(1, ceil(sqrt(budget x D) / D))``, and ``maxiter = budget // (popsize x D) - 1``
generations follow the initial population (:func:`initial_population`: the start point, half of the
members a Latin hypercube within +-15 % of each coordinate's range around it, the rest one over the whole
box), so ``popsize x D x (maxiter + 1) <= budget`` evaluations (at least one population).  Deferred updating makes
the result depend only on the seed, not on the number of workers or the engine.
"""
from __future__ import annotations

import inspect
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io import InputError
from .executor import Executor, LoopSpec
from .objective import Criteria, Evaluation, Funnel, Problem, PENALTY, evaluate_point
from .plant import PlantInfo, identify_b0, identify_friction_model, inspect_plant
from ..references.text import make_reference, reference_duration
from .space import search_space
from ..core.controllers.registry import family

__all__ = ["tune", "prepare", "Setup", "TuneResult", "de_settings", "resolve_controller_fmu", "parse_funnel", "FUNNEL_NAMES",
           "BISECTION_STEPS", "BISECTION_CANDIDATES"]

FUNNEL_NAMES = ("mu0", "mu_inf", "l", "rho1", "rho2")
#: Steps of the bisection on mu_inf when no admissible set exists, and how many of the best candidates it tries.
BISECTION_STEPS = 5
BISECTION_CANDIDATES = 4
#: Share of DE's first population drawn near the start point, and the half-width of that box (share of each
#: coordinate's range); the rest covers the whole search box.
NEAR_FRACTION = 0.5
NEAR_WIDTH = 0.15
#: Default run length when the reference has none of its own (s).
DEFAULT_DURATION = 10.0


@dataclass
class TuneResult:
    """What :func:`tune` found: the controller's flat start values, the plant values used, the report."""

    controller: dict
    plant: dict
    report: dict
    admissible: bool
    evaluation: Evaluation | None = field(default=None, repr=False)
    problem: Problem | None = field(default=None, repr=False)

    def to_json(self) -> dict:
        """``{"controller": {...}, "plant": {...}, "report": {...}}``: the ``--start-values`` format plus the report."""
        out = {"controller": dict(self.controller)}
        if self.plant:
            out["plant"] = dict(self.plant)
        out["report"] = self.report
        return out

    def write(self, path) -> None:
        from ..io import write_json

        write_json(self.to_json(), path)


def de_settings(budget: int, dimension: int) -> dict:
    """``popsize`` (DE's multiplier), ``maxiter`` and the evaluations they make, for ``budget`` evaluations."""
    if not isinstance(budget, int) or budget < 1:
        raise ValueError(f"--budget {budget!r}: must be an integer >= 1")
    d = max(1, int(dimension))
    popsize = max(1, math.ceil(math.sqrt(budget * d) / d))
    members = max(5, popsize * d)
    maxiter = max(0, budget // members - 1)
    return {"popsize": popsize, "maxiter": maxiter, "members": members, "evaluations": members * (maxiter + 1)}


def parse_funnel(values, n: int) -> Funnel:
    """A :class:`Funnel` from five numbers (mu0, mu_inf, l, rho1, rho2) on every joint; ValueError says the rule."""
    from ..core.params import PARAMETER_RANGES

    vals = [float(v) for v in values]
    if len(vals) != 5:
        raise InputError(f"--funnel: expected 5 numbers mu0,mu_inf,l,rho1,rho2, got {len(vals)}")
    for name, v in zip(FUNNEL_NAMES, vals):
        rng = PARAMETER_RANGES[name]
        if not math.isfinite(v) or not rng.ok(v):
            raise InputError(f"--funnel: {name} = {v:g}: {rng.rule}")
    if not vals[1] < vals[0]:
        raise InputError(f"--funnel: mu_inf = {vals[1]:g} must be < mu0 = {vals[0]:g} (eq. 5: mu0 > mu_inf > 0)")
    return Funnel(*((v,) * n for v in vals))


def _check_funnel(f: Funnel) -> None:
    for i in range(len(f.mu0)):
        parse_funnel([getattr(f, name)[i] for name in FUNNEL_NAMES], 1)


def resolve_controller_fmu(kind: str, n: int, controller_fmu=None, fmu_dir=None, log=None) -> Path:
    """The controller FMU to tune: ``controller_fmu`` (its native ``_fmi2`` twin if one lies beside it), else the
    native FMI 2 FMU of ``kind`` for ``n`` joints in ``fmu_dir`` (built if missing or stale), else the pythonfmu one."""
    from ..fmi.build import ensure_fmus, native_available
    from ..fmi.loops import DEFAULT_FMU_DIR, fmu_path
    from ..fmi.naming import NATIVE_SUFFIX

    if controller_fmu is not None:
        p = Path(controller_fmu)
        if not any(p.stem.endswith(s) for s in NATIVE_SUFFIX.values()):
            twin = p.with_name(p.stem + NATIVE_SUFFIX[2] + p.suffix)
            if twin.is_file():
                return twin
        return p
    fmu_dir = Path(fmu_dir or DEFAULT_FMU_DIR)
    native = native_available()
    ensure_fmus(fmu_dir, kinds=(kind,), joints=(n,), plants=(), native=native, log=log)
    return fmu_path(fmu_dir, kind, n, native)


def _controller_start_values(path, kind: str, n: int) -> dict:
    """The controller FMU's parameter start values; InputError if it is not a ``kind`` controller for n joints."""
    from fmpy import read_model_description

    from ..core.controllers.registry import params_from_flat
    from ..core.params import ParameterError
    from ..io import check_fmu_file

    check_fmu_file(path)
    md = read_model_description(str(path))
    if md.fmiVersion != "2.0":
        raise InputError(f"{path}: an FMI {md.fmiVersion} FMU; tuning runs FMI 2.0 controller FMUs")
    causality = {v.name: v.causality for v in md.modelVariables}
    need = {f"tau[{i}]": "output" for i in range(1, n + 1)}
    need.update({f"{b}[{i}]": "input" for b in ("q", "q_ref", "dq_ref", "ddq_ref") for i in range(1, n + 1)})
    bad = [k for k, c in need.items() if causality.get(k) != c]
    if bad:
        raise InputError(f"{path}: not a controller FMU for {n} joints (no {', '.join(bad[:3])})")
    values = {v.name: float(v.start) for v in md.modelVariables
              if v.causality == "parameter" and v.type == "Real" and v.start is not None}
    try:
        params_from_flat(kind, n, values)
    except ParameterError as exc:
        raise InputError(f"{path}: not a {kind} controller FMU ({exc})") from None
    return values


def _moving_joints(ref, n: int, duration: float) -> tuple:
    t = np.linspace(0.0, duration, 2001)
    q = np.array([ref.evaluate(float(x))[0] for x in t])
    span = q.max(axis=0) - q.min(axis=0)
    from .objective import MOVING_SPAN

    moving = tuple(int(j) for j in np.flatnonzero(span > MOVING_SPAN))
    return moving or tuple(range(n))


def _friction_values(kind, n, friction, plant: PlantInfo, plant_values, m_diag, executor, seed):
    """(flat friction values, report) for the PPC-VGFESO; nothing for the others."""
    from ..core.friction import PARAMETER_NAMES, FrictionModel

    if family(kind) != "ppc_vgfeso":
        return {}, {"source": f"none: {kind} has no friction model"}
    if isinstance(friction, str) and friction == "identify":
        rep = identify_friction_model(plant, plant_values, m_diag, executor, seed)
        rows = rep["gamma"]
    elif friction is None:
        rows, rep = [[0.0] * 6] * n, {"source": "none (--no-friction-model): friction compensation off"}
    elif isinstance(friction, FrictionModel):
        if friction.n_joints != n:
            raise InputError(f"friction model of {friction.n_joints} joint(s); the plant has {n}")
        rows, rep = friction.rows(), {"source": "given (Python)"}
    else:
        from ..fmi.build import friction_start_values
        from ..io import load_json_file

        paths = [friction] if isinstance(friction, (str, Path)) else list(friction)
        values = {}
        for path in paths:
            load_json_file(path, "friction parameters file")            # missing or malformed: InputError
            try:
                values.update(friction_start_values(path, n))
            except (ValueError, TypeError, KeyError, AttributeError) as exc:
                msg = " ".join(str(exc).split())
                raise InputError(msg if str(path) in msg else f"{path}: {msg}") from None
        rows = [[values.get(f"friction_{name}[{i}]", 0.0) for name in PARAMETER_NAMES] for i in range(1, n + 1)]
        rep = {"source": "file " + ", ".join(map(str, paths)) + " (joints not in a file: no friction model)"}
    values = {f"friction_{name}[{i + 1}]": float(v) for i, row in enumerate(rows) for name, v in zip(PARAMETER_NAMES, row)}
    rep["gamma"] = [list(map(float, r)) for r in rows]
    return values, rep


class _Tracker:
    """Counts evaluations and keeps the best admissible score for the progress bar and the log."""

    def __init__(self, bar, log, total, kind):
        self.bar, self.log, self.total, self.kind = bar, log, total, kind
        self.done, self.best, self.generation = 0, math.inf, 0

    def seen(self, _k, score) -> None:
        self.done += 1
        if score < PENALTY and score < self.best:
            self.best = score
        best = f"{self.best:.3g} rad" if math.isfinite(self.best) else "none admissible yet"
        self.bar.label = f"tune {self.kind}: best {best}"
        self.bar.update(self.done)

    def generation_done(self) -> None:
        self.generation += 1
        if self.log:
            best = f"{self.best:.4g} rad" if math.isfinite(self.best) else "none admissible yet"
            self.log(f"tune: population {self.generation}: {self.done}/{self.total} evaluations, best admissible {best}")


def _de(problem: Problem, x0, settings, seed, executor, tracker):
    from scipy.optimize import differential_evolution

    energy = {}

    def mapper(fn, items):
        # Longest first: trial k challenges member k, and a trial near an admissible member (low score) runs
        # its scenarios to the end while most others stop early.  Starting those first keeps the workers
        # busy until the population's last result (the order changes no result).
        items = list(items)
        order = sorted(range(len(items)), key=lambda k: energy.get(k, math.inf))
        done = executor.map(fn, [items[k] for k in order], on_result=tracker.seen)
        out = [None] * len(items)
        for k, value in zip(order, done):
            out[k] = value
            energy[k] = min(energy.get(k, math.inf), value)
        tracker.generation_done()
        return out

    kw = {"rng": seed} if "rng" in inspect.signature(differential_evolution).parameters else {"seed": seed}
    init = initial_population(problem.space.bounds, x0, settings["members"], seed)
    return differential_evolution(problem, problem.space.bounds, popsize=settings["popsize"],
                                  maxiter=settings["maxiter"], tol=0.0, atol=0.0, polish=False,
                                  init=init, updating="deferred", workers=mapper, **kw)


def initial_population(bounds, x0, members: int, seed: int, near: float = NEAR_FRACTION,
                       width: float = NEAR_WIDTH) -> np.ndarray:
    """DE's first population: the start point, ``near`` of the members in a box of +-``width`` of each
    coordinate's range around it, the rest over the whole box (both Latin hypercubes, seeded)."""
    from scipy.stats import qmc

    lo, hi = np.array(bounds, dtype=float).T
    x0 = np.clip(np.asarray(x0, dtype=float), lo, hi)
    d = len(lo)
    k_near = int(round(near * (members - 1)))
    k_far = members - 1 - k_near
    rng = np.random.default_rng(seed)
    pop = [x0[None, :]]
    if k_near:
        u = qmc.LatinHypercube(d=d, seed=rng).random(k_near)
        a, b = np.maximum(lo, x0 - width * (hi - lo)), np.minimum(hi, x0 + width * (hi - lo))
        pop.append(a + u * (b - a))
    if k_far:
        u = qmc.LatinHypercube(d=d, seed=rng).random(k_far)
        pop.append(lo + u * (hi - lo))
    return np.vstack(pop)


def _evaluate_args(args) -> Evaluation:
    problem, x, full = args
    return evaluate_point(problem, x, full)


def _bisect_mu_inf(problem: Problem, candidates, executor, log) -> dict:
    """The narrowest mu_inf in [the user's, 0.9 mu0] that one of ``candidates`` holds (with every other check)."""
    f = problem.funnel
    lo = max(f.mu_inf)
    hi = 0.9 * min(f.mu0)
    if not hi > lo:
        return {"narrowest_mu_inf": None, "note": "mu_inf is already within 10 % of mu0: nothing to widen"}

    def holds(mu):
        p = problem.with_funnel(f.with_mu_inf(mu))
        evals = executor.map(_evaluate_args, [(p, x, False) for x in candidates])
        ok = [k for k, e in enumerate(evals) if e.admissible]
        if log:
            log(f"tune: mu_inf = {mu:.4g}: {'held by candidate ' + str(ok[0] + 1) if ok else 'held by none'}")
        return ok

    tried = []
    ok = holds(hi)
    tried.append((hi, bool(ok)))
    if not ok:
        return {"narrowest_mu_inf": None, "tried": tried,
                "note": f"none of the {len(candidates)} best candidates holds even mu_inf = {hi:.4g} (0.9 mu0): "
                        "the failure is not the funnel's width alone"}
    best, best_x = hi, candidates[ok[0]]
    for _ in range(BISECTION_STEPS):
        mid = math.sqrt(lo * best)
        ok = holds(mid)
        tried.append((mid, bool(ok)))
        if ok:
            best, best_x = mid, candidates[ok[0]]
        else:
            lo = mid
    return {"narrowest_mu_inf": best, "tried": tried, "x": list(map(float, best_x)),
            "note": f"the narrowest funnel end width held by the {len(candidates)} best candidates "
                    f"(log bisection, {BISECTION_STEPS} steps; an upper bound on what the controller can hold)"}


@dataclass
class Setup:
    """A prepared tuning problem (:func:`prepare`): the problem, the search's start point and what was found."""

    problem: Problem
    x0: np.ndarray
    controller_fmu: Path
    b0: dict
    friction: dict
    plant_values: dict
    seconds: float
    reference_text: str | None


def prepare(kind: str, plant_fmu, reference="paper", *, executor: Executor, order: str = "gauss-seidel",
            payloads=(), payload_parameter: str = "payload_mass", seed: int = 0, funnel=None, friction="identify",
            duration: float | None = None, step_size: float | None = None, per_joint: bool = False,
            controller_fmu=None, fmu_dir=None, controller_values: dict | None = None,
            plant_values: dict | None = None, experiment_values: dict | None = None, log=None) -> Setup:
    """Steps 1-3 of :func:`tune` (plant, controller FMU, funnel, b0, friction): the :class:`Problem` to search.

    The arguments are :func:`tune`'s; ``executor`` runs the friction experiments.
    """
    from ..core.controllers.registry import get_kind

    t0 = time.perf_counter()
    kind = get_kind(kind).key
    if order not in ("gauss-seidel", "jacobi"):
        raise InputError(f"--order {order!r}: must be 'gauss-seidel' or 'jacobi'")
    say = log or (lambda msg: None)
    plant_values = {k: float(v) for k, v in (plant_values or {}).items()}
    plant = inspect_plant(plant_fmu, plant_values)
    exp_values = {**plant_values, **{k: float(v) for k, v in (experiment_values or {}).items()}}
    inspect_plant(plant_fmu, exp_values)
    n = plant.n_joints
    payloads = tuple(float(m) for m in payloads)
    for m in payloads:
        if not math.isfinite(m) or m < 0:
            raise InputError(f"--payload {m!r}: must be a finite mass >= 0 (kg)")
    if payloads and payload_parameter not in plant.parameters:
        raise InputError(f"{plant.path}: --payload needs the plant parameter {payload_parameter!r}; it has none "
                         "(name the plant's payload parameter with --payload-parameter)")
    ref_text = reference if isinstance(reference, str) else None
    ref = make_reference(reference, n, plant_fmu) if ref_text is not None else reference
    if getattr(ref, "n_joints", None) != n:
        raise InputError(f"reference: {getattr(ref, 'n_joints', None)} joints; the plant has {n}")

    cfmu = resolve_controller_fmu(kind, n, controller_fmu, fmu_dir, log=say)
    base = _controller_start_values(cfmu, kind, n)
    given = {k: float(v) for k, v in (controller_values or {}).items()}
    user_b0 = [given.pop(f"b0[{i}]") for i in range(1, n + 1) if f"b0[{i}]" in given] if kind == "pid" else None
    ts = float(given.get("sample_period", base.get("sample_period", 1e-3)))
    h = float(step_size) if step_size is not None else ts
    if not (math.isfinite(h) and h > 0):
        raise InputError(f"--step {step_size!r}: must be a finite number > 0")
    duration = float(duration if duration is not None else (reference_duration(ref) or DEFAULT_DURATION))
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(f"--duration {duration!r}: must be a finite number > 0")

    # the funnel: the user's, never searched
    if funnel is None:
        if family(kind) == "ppc_vgfeso":
            fun = Funnel.from_flat({**base, **given}, n)
        else:
            from ..core.controllers.registry import default_params
            from ..core.params import flat_params
            from ..fmi.build import default_start_values

            ppc = flat_params(default_params("ppc_vgfeso", n))
            ppc.update(default_start_values("ppc_vgfeso", n))
            fun = Funnel.from_flat(ppc, n)
    else:
        fun = funnel if isinstance(funnel, Funnel) else parse_funnel(funnel, n)
    _check_funnel(fun)
    t_s = fun.settling_time
    if duration <= t_s + 10 * h:
        raise InputError(f"--duration {duration:g} s: the funnel settles at t_s = {t_s:.3g} s (mu within 5 % of "
                         "mu_inf); the run must be longer to score the tracking after it")
    q0 = plant.start_pose(plant_values)
    if q0 is not None and family(kind) == "ppc_vgfeso":
        e0 = np.array(q0) - np.array(ref.evaluate(0.0)[0])
        lower, upper = fun.bounds(np.array([0.0]))
        bad = [i for i in range(n) if not lower[0, i] < e0[i] < upper[0, i]]
        if bad:
            i = bad[0]
            raise InputError(f"no admissible set exists: the error at t = 0 on joint {i + 1}, e = {e0[i]:.4g} rad, "
                             f"is outside the funnel (-{fun.rho1[i]:g} mu0, {fun.rho2[i]:g} mu0) = "
                             f"({lower[0, i]:.4g}, {upper[0, i]:.4g}) whatever the gains: widen mu0 or start the "
                             "plant on the reference")

    # b0: given, or from torque pulses at the start pose
    b0_given = user_b0 if kind == "pid" else [given.get(f"b0[{i}]") for i in range(1, n + 1)]
    if b0_given and len(b0_given) == n and all(b is not None for b in b0_given):
        b0 = [float(b) for b in b0_given]
        b0_rep = {"source": "given", "b0": b0}
        m_diag = [1.0 / b for b in b0]
    else:
        say(f"tune: identifying b0 = 1/M_ii of {plant.path} at its start pose (torque pulses)")
        b0_rep = identify_b0(plant, exp_values)
        b0 = b0_rep["b0"]
        m_diag = b0_rep["M_diag"]
    if family(kind) == "ppc_vgfeso" and isinstance(friction, str) and friction == "identify":
        say(f"tune: identifying the friction of {n} joints (constant-velocity runs + fit, {executor.description})")
    fric_values, fric_rep = _friction_values(kind, n, friction, plant, exp_values, m_diag, executor, seed)
    if experiment_values:
        b0_rep["experiment_plant_values"] = dict(experiment_values)

    fixed = dict(base)
    fixed.update(fric_values)
    if plant.limit_parameter is not None and "torque_limit[1]" in fixed:
        fixed.update({f"torque_limit[{i + 1}]": v for i, v in enumerate(plant.torque_limit)})
    fixed.update(given)
    if "observer_start" in fixed:
        fixed["observer_start"] = 1.0         # absolute angles straight from the plant
    if kind != "pid":
        fixed.update({f"b0[{i + 1}]": float(b) for i, b in enumerate(b0)})
    limit = tuple(float(fixed.get(f"torque_limit[{i}]", plant.torque_limit[i - 1])) for i in range(1, n + 1))

    space = search_space(kind, n, ts, per_joint)
    start_flat = dict(fixed)
    if family(kind) == "ppc_vgfeso":
        start_flat.update(fun.flat())
    x0 = space.from_flat(start_flat, b0, fun.mu_inf)
    loop = LoopSpec(str(cfmu), str(plant.path), n, h, order)
    problem = Problem(kind, loop, ref_text if ref_text is not None else ref, duration,
                      tuple(sorted(fixed.items())), tuple(float(b) for b in b0), fun, limit, space,
                      Criteria(require_funnel=family(kind) == "ppc_vgfeso", payloads=payloads,
                               payload_parameter=payload_parameter),
                      _moving_joints(ref, n, duration), tuple(sorted(plant_values.items())))
    return Setup(problem, x0, cfmu, b0_rep, fric_rep, plant_values, time.perf_counter() - t0, ref_text)


def tune(kind: str, plant_fmu, reference="paper", *, order: str = "gauss-seidel", payloads=(),
         payload_parameter: str = "payload_mass", budget: int = 200, workers: int | None = None, scheduler=None,
         executor: Executor | None = None, seed: int = 0, funnel=None, friction="identify",
         duration: float | None = None, step_size: float | None = None, per_joint: bool = False,
         controller_fmu=None, fmu_dir=None, controller_values: dict | None = None, plant_values: dict | None = None,
         experiment_values: dict | None = None, bisect: bool = True, progress=None, log=None) -> TuneResult:
    """Tune controller ``kind`` for ``plant_fmu`` (see the module docstring for what it does).

    Parameters
    ----------
    kind : {"ppc_vgfeso", "adrc", "pid"}
    plant_fmu : path
        FMI 2.0 co-simulation plant: inputs ``tau[i]``, outputs ``q[i]``, ``dq[i]``.
    reference : str or reference object
        ``"paper"``, ``"elfin-case-N"``, a CSV path, expressions of t (:mod:`pcvg_fmu.references.text`),
        or a picklable object with ``n_joints`` and ``evaluate(t)``.
    order : {"gauss-seidel", "jacobi"}
        Master order of every run (jacobi: one step of loop delay).
    payloads : sequence of float
        Each is one more scenario, with the plant parameter ``payload_parameter`` set to it.
    budget : int
        Candidate evaluations of the search.
    workers, scheduler, executor
        The local process pool's size (default all cores), a dask scheduler address, or an
        :class:`~pcvg_fmu.tuning.executor.Executor` to use (not closed here).
    seed : int
        Seed of the search (and of the friction fits).
    funnel : sequence of 5 floats or Funnel, optional
        mu0, mu_inf, l, rho1, rho2 (every joint); default: the controller FMU's start values (for ADRC and
        PID, which have no funnel, those of the PPC-VGFESO FMU for n joints).  Never changed.
    friction : "identify", None, path(s) or FrictionModel
        PPC-VGFESO's friction model: identified on the plant (default), none, or given: a FrictionModel of n
        joints, or ``pcvg identify-friction`` JSON files (one of n joints, or one-joint files that record
        their joint; a joint no file covers gets no friction model).
    duration, step_size : float, optional
        Run length (default: the reference's length, else 10 s) and communication step (default: the
        controller's sample period).
    per_joint : bool
        Search each joint's gains separately instead of one shared set (:mod:`pcvg_fmu.tuning.space`).
    controller_fmu, fmu_dir
        The controller FMU to tune (default: the native twin in ``fmu_dir``, default ``dist/fmus``).
    controller_values, plant_values : dict, optional
        Controller start values (fixed ones, and the start of the search; ``b0[i]`` given for every joint
        skips the inertia identification) and plant start values (the plant as the user runs it).
    experiment_values : dict, optional
        Plant start values on top of ``plant_values`` for the identification experiments only (b0 and
        friction), e.g. to switch a disturbance or a payload step off while they run.
    bisect : bool
        When no admissible set is found, bisect mu_inf (PPC-VGFESO) for the report.
    progress : callable, optional
        ``progress(total, label)`` -> a context manager with ``update(done)`` (:class:`pcvg_fmu.progress.ProgressBar`).
    log : callable(str), optional
        One line per step and per DE population.
    """
    import scipy.optimize  # noqa: F401  (imported before the search's clock starts: ~1 s of CPU)
    import scipy.stats.qmc  # noqa: F401

    from ..progress import null_progress

    wall0 = time.perf_counter()
    say = log or (lambda msg: None)
    progress = progress or null_progress
    own_executor = executor is None
    ex = executor or Executor(workers=workers, scheduler=scheduler)
    try:
        setup = prepare(kind, plant_fmu, reference, executor=ex, order=order, payloads=payloads,
                        payload_parameter=payload_parameter, seed=seed, funnel=funnel, friction=friction,
                        duration=duration, step_size=step_size, per_joint=per_joint, controller_fmu=controller_fmu,
                        fmu_dir=fmu_dir, controller_values=controller_values, plant_values=plant_values,
                        experiment_values=experiment_values, log=say)
        problem, x0, space, fun = setup.problem, setup.x0, setup.problem.space, setup.problem.funnel
        kind = problem.kind
        settings = de_settings(int(budget), space.dimension)
        say(f"tune: {kind} on {Path(problem.loop.plant_fmu).name} through {Path(setup.controller_fmu).name}, "
            f"{space.dimension} coordinates, DE population {settings['members']} x {settings['maxiter'] + 1} = "
            f"{settings['evaluations']} evaluations of {len(problem.scenarios())} runs of {problem.duration:g} s, "
            f"{ex.description}")

        t1 = time.perf_counter()
        total = settings["evaluations"]
        with progress(total, f"tune {kind}") as bar:
            tracker = _Tracker(bar, say, total, kind)
            res = _de(problem, x0, settings, seed, ex, tracker)
        search_s = time.perf_counter() - t1

        t2 = time.perf_counter()
        x_best = np.asarray(res.x, dtype=float)
        start_eval, best_eval = ex.map(_evaluate_args, [(problem, x0, True), (problem, x_best, True)])
        bisection = None
        if not best_eval.admissible and bisect and family(kind) == "ppc_vgfeso":
            order_ = np.argsort(res.population_energies)[:BISECTION_CANDIDATES]
            say(f"tune: no admissible set for mu_inf = {max(fun.mu_inf):g}; bisecting mu_inf on the "
                f"{len(order_)} best candidates")
            bisection = _bisect_mu_inf(problem, [res.population[k] for k in order_], ex, say)
        final_s = time.perf_counter() - t2
        executor_desc = ex.description
    finally:
        if own_executor:
            ex.close()

    flat = problem.flat(x_best)
    tuned = {k: float(v) for k, v in sorted(flat.items())}
    n = problem.loop.n_joints
    ref_text = setup.reference_text
    report = {
        "controller": kind, "controller_fmu": str(setup.controller_fmu), "plant_fmu": problem.loop.plant_fmu,
        "reference": ref_text if ref_text is not None else type(problem.reference).__name__, "order": order,
        "duration_s": problem.duration, "step_size_s": problem.loop.step_size,
        "sample_period_s": float(dict(problem.base).get("sample_period", problem.loop.step_size)), "n_joints": n,
        "moving_joints": [j + 1 for j in problem.moving], "settling_time_s": problem.settling_time,
        "funnel": fun.to_dict(), "torque_limit": [None if math.isinf(v) else v for v in problem.torque_limit],
        "b0": setup.b0, "friction": setup.friction,
        "objective": "max over the moving joints of RMS(q - q_ref) over [settling time, duration] (rad), nominal run",
        "criteria": problem.criteria.to_dict(),
        "scenarios": [s.label for s in problem.scenarios()],
        "search": {"optimiser": "scipy.optimize.differential_evolution (best1bin, deferred updating, no polish; "
                                f"first population: the start point, {NEAR_FRACTION:.0%} Latin hypercube within "
                                f"+-{NEAR_WIDTH:.0%} of each range around it, the rest over the whole box)",
                   "shared_gains": not per_joint, "coordinates": space.describe(), "start_point": list(map(float, x0)),
                   "best_point": list(map(float, x_best)), "seed": seed, "budget": int(budget),
                   "popsize": settings["popsize"], "population": settings["members"],
                   "maxiter": settings["maxiter"], "evaluations": int(res.nfev),
                   "runs_per_evaluation_at_most": len(problem.scenarios()), "message": str(res.message)},
        "admissible": bool(best_eval.admissible),
        "objective_rad": best_eval.objective if math.isfinite(best_eval.objective) else None,
        "winner": best_eval.to_dict(),
        "start": {"values": "the controller FMU's start values (and the user's), b0 and friction as above",
                  **start_eval.to_dict()},
        "improvement_over_start": (start_eval.score / best_eval.score
                                   if best_eval.admissible and start_eval.admissible and best_eval.score > 0 else None),
        "executor": executor_desc,
        "reset_between_runs": _reset_mode(best_eval),
        "wall_time_s": {"total": time.perf_counter() - wall0, "setup_b0_friction": setup.seconds, "search": search_s,
                        "final_evaluations": final_s, "per_evaluation": search_s / max(1, int(res.nfev))},
    }
    if bisection is not None:
        report["mu_inf_bisection"] = bisection
    if not best_eval.admissible:
        report["verdict"] = _verdict(best_eval, fun, bisection)
    return TuneResult(tuned, dict(setup.plant_values), report, bool(best_eval.admissible), best_eval, problem)


def _reset_mode(ev: Evaluation):
    modes = {getattr(r, "reset_mode", None) for r in ev.runs} - {None}
    return modes.pop() if len(modes) == 1 else (sorted(modes) or None)


def _verdict(ev: Evaluation, fun: Funnel, bisection) -> str:
    failing = next((r for r in ev.runs if not r.ok), None)
    why = ""
    if failing is not None:
        bad = [k for k, v in failing.checks.items() if not v]
        why = f" (best candidate fails '{failing.label}': {', '.join(bad) or 'violation'})"
    msg = f"no admissible set found for the funnel mu_inf = {max(fun.mu_inf):g}{why}"
    if bisection and bisection.get("narrowest_mu_inf") is not None:
        msg += f"; the narrowest mu_inf the best candidates hold is {bisection['narrowest_mu_inf']:.4g} rad"
    elif bisection:
        msg += f"; {bisection.get('note')}"
    return msg
