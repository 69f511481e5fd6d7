"""Differential Evolution fit of eq. (10) to a friction-velocity map (Section 5.2).

:class:`ParameterBounds` (the search box, :data:`DEFAULT_BOUNDS`), :func:`fit_friction`
(seeded: the same seed and map give bit-identical parameters) and its frozen outcome
:class:`FitResult`.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..core.friction import PARAMETER_NAMES, FrictionModel, friction_value
from .logs import MIN_SPEEDS, check_map, frozen_array

#: Differential Evolution settings (scipy.optimize.differential_evolution).
DE_POPSIZE = 20
DE_MAXITER = 600
DE_TOL = 1e-7
DE_STRATEGY = "best1bin"


@dataclass(frozen=True)
class ParameterBounds:
    """Search box of DE for g1..g6 of eq. (10).

    Parameters
    ----------
    lower, upper : sequence of 6 floats
        Bounds in the order g1..g6.  The rates g2, g3, g5 are searched on a log10 scale,
        so their lower bounds must be > 0.
    relative : bool
        If True the amplitude bounds are multiples of the data scale: g1 and g4 of
        max|F|, g6 of max|F| / max|v| (so one default serves joints of any size).
        :meth:`resolve` turns them into absolute bounds for a given map.
    """

    lower: tuple
    upper: tuple
    relative: bool = False

    def __post_init__(self):
        lo = tuple(float(x) for x in self.lower)
        hi = tuple(float(x) for x in self.upper)
        if len(lo) != 6 or len(hi) != 6:
            raise ValueError(f"bounds: expected 6 lower and 6 upper values for {PARAMETER_NAMES}")
        for name, a, b in zip(PARAMETER_NAMES, lo, hi):
            if not (math.isfinite(a) and math.isfinite(b)) or a < 0 or not a < b:
                raise ValueError(f"bounds of {name} = ({a}, {b}): need finite 0 <= lower < upper")
        for i in _RATE_INDEX:
            if lo[i] <= 0:
                raise ValueError(f"bounds of {PARAMETER_NAMES[i]}: a tanh rate's lower bound must be > 0 "
                                 f"(rates are searched on a log scale), got {lo[i]}")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)

    @classmethod
    def coerce(cls, bounds) -> "ParameterBounds":
        """Accept a ParameterBounds or a sequence of 6 absolute (lower, upper) pairs."""
        if isinstance(bounds, cls):
            return bounds
        pairs = [tuple(p) for p in bounds]
        if len(pairs) != 6 or any(len(p) != 2 for p in pairs):
            raise ValueError(f"bounds: expected 6 (lower, upper) pairs for {PARAMETER_NAMES}")
        return cls([p[0] for p in pairs], [p[1] for p in pairs])

    def resolve(self, friction_scale: float, velocity_scale: float) -> "ParameterBounds":
        """Absolute bounds for a map with max|F| = friction_scale, max|v| = velocity_scale."""
        if not self.relative:
            return self
        factor = np.ones(6)
        factor[list(_AMPLITUDE_INDEX)] = friction_scale
        factor[_VISCOUS_INDEX] = friction_scale / velocity_scale
        return ParameterBounds(tuple(np.multiply(self.lower, factor)), tuple(np.multiply(self.upper, factor)))

    def pairs(self) -> list:
        return [[a, b] for a, b in zip(self.lower, self.upper)]


_AMPLITUDE_INDEX = (0, 3)  # g1, g4
_VISCOUS_INDEX = 5  # g6
_RATE_INDEX = (1, 2, 4)  # g2, g3, g5

#: Default DE box (relative amplitudes, see :class:`ParameterBounds`):
#: g1, g4 in [0, 2] max|F|;  g2, g3, g5 in [0.1, 1e4] 1/(rad/s);  g6 in [0, 2] max|F|/max|v|.
#: Rates far above 1 / min|v| are not identifiable (every tanh is saturated at every
#: map point); the fitted curve is then still right over the tested speeds.
DEFAULT_BOUNDS = ParameterBounds(
    lower=(0.0, 0.1, 0.1, 0.0, 0.1, 0.0),
    upper=(2.0, 1e4, 1e4, 2.0, 1e4, 2.0),
    relative=True,
)


@dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`fit_friction`.

    Attributes
    ----------
    model : FrictionModel
        Eq. (10) with the fitted g1..g6 (one joint).
    rms : float
        Root-mean-square residual over the map points (N m).
    r2 : float
        Coefficient of determination over the map points.
    velocity, friction : ndarray
        The map that was fitted.
    n_segments : int
        Steady segments the map came from (map points for a prepared map).
    method : str
        Gravity handling of the map ("pairing", "model", "none" or "map").
    seed : int
        Seed of DE; the same seed and data give bit-identical parameters.
    bounds : ParameterBounds
        The absolute search box used.
    gravity : str or None
        Name of the gravity callable subtracted, if any.
    nfev, nit : int
        DE function evaluations and generations; ``message`` its final message.
    """

    model: FrictionModel
    rms: float
    r2: float
    velocity: np.ndarray
    friction: np.ndarray
    n_segments: int
    method: str
    seed: int
    bounds: ParameterBounds
    gravity: Optional[str] = None
    nfev: int = 0
    nit: int = 0
    message: str = ""
    joint: Optional[int] = None
    extra: dict = field(default_factory=dict)

    @property
    def gamma(self) -> np.ndarray:
        """The six fitted parameters g1..g6."""
        return self.model.gamma[0]

    @property
    def velocity_range(self) -> tuple:
        """(min, max) of |v| over the map points with v != 0."""
        s = np.abs(self.velocity[self.velocity != 0])
        return float(s.min()), float(s.max())

    @property
    def peak_friction(self) -> float:
        return float(np.max(np.abs(self.friction)))

    def predict(self, v) -> np.ndarray:
        """Fitted eq. (10) at velocities ``v`` (any shape)."""
        return friction_value(np.asarray(v, dtype=float), *self.gamma)

    def fit_dict(self) -> dict:
        """The "fit" section of the parameter JSON."""
        d = {
            "rms": self.rms,
            "rms_percent_of_peak": 100.0 * self.rms / self.peak_friction,
            "r2": self.r2,
            "seed": self.seed,
            "method": self.method,
            "gravity": self.gravity,
            "n_segments": self.n_segments,
            "n_points": int(self.velocity.size),
            "velocity_range": list(self.velocity_range),
            "bounds": dict(zip(PARAMETER_NAMES, self.bounds.pairs())),
            "optimizer": {"name": "scipy.optimize.differential_evolution", "strategy": DE_STRATEGY,
                          "nfev": self.nfev, "nit": self.nit, "message": self.message},
            "map": {"velocity": self.velocity.tolist(), "friction": self.friction.tolist()},
        }
        if self.joint is not None:
            d["joint"] = self.joint
        d.update(self.extra)
        return d

    def to_dict(self) -> dict:
        """FrictionModel.to_dict() plus the "fit" section."""
        d = self.model.to_dict()
        d["fit"] = self.fit_dict()
        return d


# --------------------------------------------------------------------------- fit
def _de_seed_kwarg(seed) -> dict:
    """scipy >= 1.15 takes ``rng``; older versions ``seed`` (both reproducible)."""
    import inspect

    from scipy.optimize import differential_evolution

    if "rng" in inspect.signature(differential_evolution).parameters:
        return {"rng": np.random.default_rng(seed)}
    return {"seed": seed}


def _box_least_squares(A, f, upper):
    """min ||A x - f||^2 subject to 0 <= x <= upper, for a stack of problems at once.

    ``A`` (S, N, 3), ``f`` (S, N), ``upper`` (3,).  A convex problem with three unknowns: its solution is the
    least-squares solution of the unknowns that are free in one of the 27 patterns (each unknown free, at
    0 or at its upper bound) that is feasible, and the best feasible pattern is it (every feasible
    pattern's solution is a feasible point; the optimum's own pattern is feasible).
    """
    S = A.shape[0]
    best_cost = np.full(S, np.inf)
    best_x = np.zeros((S, 3))
    gram = np.einsum("snk,snl->skl", A, A)
    ridge = 1e-12 * (np.trace(gram, axis1=1, axis2=2) + 1e-300)
    for pattern in itertools.product((0, 1, 2), repeat=3):        # 0 free, 1 at 0, 2 at upper
        fixed = np.array([0.0 if p != 2 else upper[k] for k, p in enumerate(pattern)])
        free = [k for k, p in enumerate(pattern) if p == 0]
        x = np.broadcast_to(fixed, (S, 3)).copy()
        rhs_f = f - A @ fixed
        if free:
            Af = A[:, :, free]
            G = gram[:, free][:, :, free] + ridge[:, None, None] * np.eye(len(free))
            b = np.einsum("snk,sn->sk", Af, rhs_f)
            x[:, free] = np.linalg.solve(G, b[:, :, None])[:, :, 0]
        ok = np.all((x >= -1e-12) & (x <= upper + 1e-12 * np.maximum(upper, 1.0)), axis=1)
        r = np.einsum("snk,sk->sn", A, x) - f
        cost = np.where(ok, np.mean(r * r, axis=1), np.inf)
        better = cost < best_cost
        best_cost[better] = cost[better]
        best_x[better] = np.clip(x[better], 0.0, upper)
    return best_x, best_cost


def fit_friction(velocity, friction, bounds=DEFAULT_BOUNDS, seed: int = 0, *,
                 popsize: int = DE_POPSIZE, maxiter: int = DE_MAXITER, tol: float = DE_TOL,
                 method: str = "map", n_segments: Optional[int] = None, gravity: Optional[str] = None,
                 joint: Optional[int] = None, min_speeds: int = MIN_SPEEDS) -> FitResult:
    """Fit g1..g6 of eq. (10) to a friction-velocity map by Differential Evolution.

    Minimises the mean squared residual sum_k (Ff(v_k) - F_k)^2 / N.  Eq. (10) is linear in its
    amplitudes g1, g4, g6 for given rates g2, g3, g5, so the search is separable: Differential
    Evolution (``scipy.optimize.differential_evolution``, strategy ``DE_STRATEGY``, Latin-hypercube start,
    one worker, seeded: the same seed and map give bit-identical parameters) searches the three rates on a
    log10 scale, and each candidate's amplitudes are the exact box-bounded least-squares solution
    (:func:`_box_least_squares`).  A six-dimensional DE over rates and amplitudes together is ill-posed
    here: the hump g1 (tanh(g2 v) - tanh(g3 v)) trades its height against the gap between g2 and g3, and a
    rate is only determined up to "saturated at every map point", so the population spreads along
    valleys and can settle on a curve that misses the map by per cent (the curve, not the rates, is what
    the data fix).  The model keeps g3 <= g2 (a Stribeck hump, not a dip): g3 is searched as a fraction
    of the way from its lower bound to min(g2, its upper bound), on a log scale.

    Parameters
    ----------
    velocity, friction : array_like, shape (N,)
        The map (rad/s, N m); at least ``min_speeds`` distinct speeds.
    bounds : ParameterBounds or sequence of 6 (lower, upper) pairs
        Search box; default ``DEFAULT_BOUNDS`` (relative amplitudes).  Pairs are absolute.
    seed : int
        Seed of DE.
    popsize, maxiter, tol : int, int, float
        DE population multiplier, generation limit and relative convergence tolerance.
    method, n_segments, gravity, joint : optional
        Provenance recorded in the result (see :class:`FitResult`).

    Returns
    -------
    FitResult
    """
    from scipy.optimize import differential_evolution

    v = np.asarray(velocity, dtype=float)
    f = np.asarray(friction, dtype=float)
    check_map(v, f, min_speeds)
    f_scale = float(np.max(np.abs(f)))
    v_scale = float(np.max(np.abs(v)))
    box = ParameterBounds.coerce(bounds).resolve(f_scale, v_scale)
    lo, hi = np.array(box.lower), np.array(box.upper)
    amp = list(_AMPLITUDE_INDEX) + [_VISCOUS_INDEX]                 # g1, g4, g6
    amp_lo, amp_hi = lo[amp] / f_scale, hi[amp] / f_scale            # normalised: the map is divided by f_scale
    log_lo, log_hi = np.zeros(6), np.zeros(6)
    log_lo[list(_RATE_INDEX)], log_hi[list(_RATE_INDEX)] = np.log10(lo[list(_RATE_INDEX)]), np.log10(hi[list(_RATE_INDEX)])
    fn = f / f_scale

    def rates(x):
        """Search vector(s) (3,) or (3, S) -> g2, g3, g5 of the same shape."""
        x = np.atleast_2d(np.asarray(x, dtype=float).T).T
        g2 = 10.0 ** x[0]
        top = np.log10(np.clip(g2, lo[2], hi[2]))
        g3 = np.where(g2 > lo[2], 10.0 ** (log_lo[2] + x[1] * (top - log_lo[2])), g2)
        return g2, g3, 10.0 ** x[2]

    def solve(x):
        """(amplitudes (S, 3) normalised by f_scale, cost (S,)) of the search vectors x (3, S)."""
        g2, g3, g5 = rates(x)
        A = np.stack((np.tanh(g2[:, None] * v) - np.tanh(g3[:, None] * v), np.tanh(g5[:, None] * v),
                      np.broadcast_to(v, (g2.size, v.size))), axis=-1)          # (S, N, 3)
        y, cost = _box_least_squares(A, fn[None, :] - A @ amp_lo, amp_hi - amp_lo)  # y = amplitude - lower
        return y + amp_lo, cost

    def objective(x):
        x = np.asarray(x)
        single = x.ndim == 1
        _, cost = solve(x.reshape(3, -1))
        return float(cost[0]) if single else cost

    search = [(log_lo[1], log_hi[1]), (0.0, 1.0), (log_lo[4], log_hi[4])]
    res = differential_evolution(
        objective, search, strategy=DE_STRATEGY, popsize=popsize, maxiter=maxiter, tol=tol,
        polish=True, workers=1, vectorized=True, updating="deferred", init="latinhypercube",
        **_de_seed_kwarg(seed),
    )
    x = np.asarray(res.x, dtype=float).reshape(3, 1)
    a, _ = solve(x)
    g2, g3, g5 = (float(np.asarray(r).ravel()[0]) for r in rates(x))
    gamma = np.array([a[0, 0] * f_scale, g2, g3, a[0, 1] * f_scale, g5, a[0, 2] * f_scale])
    model = FrictionModel(gamma)
    resid = friction_value(v, *gamma) - f
    rms = float(np.sqrt(np.mean(resid ** 2)))
    ss_tot = float(np.sum((f - f.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else float("nan")
    return FitResult(
        model=model, rms=rms, r2=r2, velocity=frozen_array(v), friction=frozen_array(f),
        n_segments=int(v.size if n_segments is None else n_segments), method=method, seed=int(seed),
        bounds=box, gravity=gravity, nfev=int(res.nfev), nit=int(res.nit), message=str(res.message),
        joint=joint,
    )
