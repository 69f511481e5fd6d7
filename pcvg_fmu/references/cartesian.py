"""Cartesian references of Section 5 (Cases 3-5): S-curve sides of a square.

The paper's Cartesian tests drive the Elfin3 tool point around a 100 mm square
in a horizontal plane at constant height; each side is a jerk-limited
(S-curve) point-to-point move, and the joint targets come from inverse
kinematics.  This module holds

* :class:`SCurveProfile` -- the seven-phase constant-jerk profile s(t),
* :class:`CartesianSquareReference` -- the square, as a joint-space reference
  (the ``Reference`` protocol of :mod:`pcvg_fmu.references.trajectories`),
* :func:`cartesian_errors` -- the paper's end-point error metric Me / Ae.

Note on the paper's limits: a 100 mm side is too short to reach the nominal
cruise speed of either case (reaching v_max needs L >= v^2/a + v a/j, that is
195 mm for Case 3 and 390 mm for Cases 4-5).  Both profiles reach a_max and
peak at about 204 mm/s (Case 3) and 268 mm/s (Cases 4-5).
"""
from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from typing import NamedTuple, Sequence

import numpy as np

from .kinematics import ARM_JOINTS, KinematicChain, elfin3_chain

__all__ = [
    "SCurveProfile",
    "CartesianSquareReference",
    "CartesianErrors",
    "cartesian_errors",
    "PAPER_CASE_LIMITS",
    "DEFAULT_START_POSE",
    "SQUARE_SIDE_M",
]

# ----------------------------------------------------------------- constants
#: Paper's Section 5 Cartesian cases: (v_max m/s, a_max m/s^2, j_max m/s^3).
#: Case 5 repeats Case 4's limits with a 1 kg payload (a property of the plant).
PAPER_CASE_LIMITS = {
    3: (0.3, 0.6, 4.0),
    4: (0.6, 1.2, 8.0),
    5: (0.6, 1.2, 8.0),
}
#: Side of the paper's square (m).
SQUARE_SIDE_M = 0.1

#: Default start pose (rad): shoulder leaned 15 deg forward, elbow bent 75 deg,
#: wrist pitched 90 deg so the tool points straight down (15 + 75 + 90 = 180).
#: Tool point (0.3928, 0, 0.2929) m.  On the default square (first side towards
#: the base, counter-clockwise seen from above: x in [0.293, 0.393] m, y in
#: [-0.1, 0] m) the 3x3 arm Jacobian keeps its smallest singular value above
#: 0.18 m and its condition number below 2.9, and the joints move by less than
#: 25 deg, far from every joint limit.
DEFAULT_START_POSE = (
    0.0,
    -math.pi / 12.0,
    5.0 * math.pi / 12.0,
    0.0,
    math.pi / 2.0,
    0.0,
)
#: Default heading of the first side (rad, about +z from +x): towards the base.
DEFAULT_HEADING_RAD = math.pi
#: Default joint-table step (s): at most 1 ms between nodes.
DEFAULT_GRID_STEP_S = 1e-3

#: Tool-point residual the precomputed inverse kinematics must reach (m).
GRID_IK_TOLERANCE_M = 1e-12
#: Newton iterations on the whole joint table (it converges in 2-3).
GRID_IK_MAX_ITERATIONS = 20
#: Nodes between two warm-started solves that seed the table's Newton iterations.
SEED_STRIDE = 25
#: Smallest singular value of the arm Jacobian accepted along the path (m):
#: below it the square passes too close to a singularity.
MIN_SINGULAR_VALUE_M = 0.02
#: Number of joints that move: three, so that J_a is square and the joint path
#: is the unique smooth solution (dq = J_a^-1 p' is then exactly its derivative).
N_TASK_COORDINATES = 3

_HALF = 0.5
_SIXTH = 1.0 / 6.0


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} = {value}: must be finite and > 0")
    return value


# ----------------------------------------------------------------- S-curve
@dataclass(frozen=True)
class SCurveProfile:
    """Jerk-limited seven-phase point-to-point profile over a distance L.

    The path coordinate s(t) goes from 0 to L, starting and ending at rest
    (s' = s'' = 0), with |s'| <= v_max, |s''| <= a_max, |s'''| <= j_max.  The
    jerk is piecewise constant, +j, 0, -j, 0, -j, 0, +j over seven phases of
    durations T_j, T_a, T_j, T_v, T_j, T_a, T_j, so s is a piecewise cubic:

    * long move (L >= 2 d_v, d_v the distance to reach v_max): v_max is held
      during a cruise T_v = (L - 2 d_v) / v_max;
    * medium move (v_max not reached, L >= 2 a^3/j^2): a_max is reached; the
      peak speed solves v^2/a + v a/j = L, T_a = v/a - a/j, T_v = 0;
    * short move: neither; T_j = (L / (2 j))^(1/3), T_a = T_v = 0.

    The deceleration half mirrors the acceleration half, s(T - t) = L - s(t),
    so the move ends at exactly L and at rest.

    Parameters
    ----------
    distance : float
        Move length L (> 0).
    v_max, a_max, j_max : float
        Speed, acceleration and jerk limits (> 0).

    Examples
    --------
    >>> p = SCurveProfile(0.1, 0.3, 0.6, 4.0)        # one side of Case 3
    >>> p.reaches_velocity_limit, p.reaches_acceleration_limit
    (False, True)
    >>> [round(float(x), 12) for x in p.evaluate(p.duration)]
    [0.1, 0.0, 0.0, 0.0]
    """

    distance: float
    v_max: float
    a_max: float
    j_max: float
    jerk_time: float = field(init=False)
    constant_acceleration_time: float = field(init=False)
    cruise_time: float = field(init=False)
    peak_velocity: float = field(init=False)
    peak_acceleration: float = field(init=False)
    _starts: tuple = field(init=False, repr=False, compare=False)
    _states: tuple = field(init=False, repr=False, compare=False)
    _jerks: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        L = _check_positive("distance (L)", self.distance)
        v = _check_positive("v_max", self.v_max)
        a = _check_positive("a_max", self.a_max)
        j = _check_positive("j_max", self.j_max)
        # Profile that reaches v_max (jerk-limited if a_max cannot be reached first).
        if v * j >= a * a:
            tj, ta = a / j, v / a - a / j
        else:
            tj, ta = math.sqrt(v / j), 0.0
        half_distance = _HALF * v * (2.0 * tj + ta)
        if 2.0 * half_distance <= L:
            tv = (L - 2.0 * half_distance) / v
        elif L >= 2.0 * a**3 / j**2:
            tj = a / j
            b = a * a / j
            peak = _HALF * (-b + math.sqrt(b * b + 4.0 * a * L))
            ta, tv = max(peak / a - tj, 0.0), 0.0
        else:
            tj, ta, tv = (L / (2.0 * j)) ** (1.0 / 3.0), 0.0, 0.0
        ap = j * tj
        # Acceleration half: jerk +j, 0, -j, then half the cruise.
        starts, states, jerks = [0.0], [], (j, 0.0, -j, 0.0)
        s0 = v0 = a0 = 0.0
        for duration, jerk in zip((tj, ta, tj), jerks):
            states.append((s0, v0, a0))
            s0, v0, a0 = (
                s0 + v0 * duration + _HALF * a0 * duration**2 + _SIXTH * jerk * duration**3,
                v0 + a0 * duration + _HALF * jerk * duration**2,
                a0 + jerk * duration,
            )
            starts.append(starts[-1] + duration)
        states.append((s0, v0, 0.0))
        for name, value in (
            ("jerk_time", tj),
            ("constant_acceleration_time", ta),
            ("cruise_time", tv),
            ("peak_velocity", v0),
            ("peak_acceleration", ap),
            ("_starts", tuple(starts)),
            ("_states", tuple(states)),
            ("_jerks", jerks),
        ):
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------- figures
    @property
    def duration(self) -> float:
        """Total move time T = 4 T_j + 2 T_a + T_v (s)."""
        return 4.0 * self.jerk_time + 2.0 * self.constant_acceleration_time + self.cruise_time

    @property
    def phase_durations(self) -> tuple:
        """The seven phase durations (T_j, T_a, T_j, T_v, T_j, T_a, T_j) (s)."""
        tj, ta, tv = self.jerk_time, self.constant_acceleration_time, self.cruise_time
        return (tj, ta, tj, tv, tj, ta, tj)

    @property
    def phase_boundaries(self) -> tuple:
        """The eight phase boundary times, from 0 to T (s)."""
        return tuple(np.concatenate(([0.0], np.cumsum(self.phase_durations))).tolist())

    @property
    def reaches_velocity_limit(self) -> bool:
        return self.cruise_time > 0.0 or math.isclose(self.peak_velocity, self.v_max)

    @property
    def reaches_acceleration_limit(self) -> bool:
        return self.constant_acceleration_time > 0.0 or math.isclose(self.peak_acceleration, self.a_max)

    # ----------------------------------------------------------- evaluation
    def _half(self, t: np.ndarray):
        """(s, s', s'', s''') on the acceleration half, for 0 <= t <= T/2."""
        idx = np.clip(np.searchsorted(self._starts, t, side="right") - 1, 0, len(self._jerks) - 1)
        start = np.asarray(self._starts)[idx]
        s0, v0, a0 = np.asarray(self._states).T[:, idx]
        jerk = np.asarray(self._jerks)[idx]
        tau = t - start
        s = s0 + tau * (v0 + tau * (_HALF * a0 + _SIXTH * jerk * tau))
        ds = v0 + tau * (a0 + _HALF * jerk * tau)
        dds = a0 + jerk * tau
        return s, ds, dds, jerk

    def evaluate(self, t):
        """Path coordinate and its derivatives at time(s) ``t``.

        Parameters
        ----------
        t : float or array_like
            Time since the start of the move (s).  Before 0 the profile rests
            at 0, after T at L.

        Returns
        -------
        s, ds, dds, ddds : float or numpy.ndarray
            s(t) (m), s'(t) (m/s), s''(t) (m/s^2) and the jerk s'''(t) (m/s^3),
            floats for a scalar ``t``.  At the phase boundaries, where the jerk
            jumps, ``ddds`` is the value of the phase that starts there.
        """
        scalar = np.ndim(t) == 0
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        total = self.duration
        late = t > _HALF * total
        s, ds, dds, ddds = self._half(np.where(late, total - t, t))
        s = np.where(late, self.distance - s, s)
        dds = np.where(late, -dds, dds) + 0.0  # no -0.0 at rest
        # At rest before the start and after the end: no jerk.
        ddds = np.where((t <= 0.0) | (t >= total), 0.0, ddds)
        if scalar:
            return float(s), float(ds), float(dds), float(ddds)
        return s, ds, dds, ddds


# ---------------------------------------------------------- square reference
@dataclass(frozen=True)
class CartesianSquareReference:
    """A square of S-curve sides traced by the Elfin3 tool point (Cases 3-5).

    The square lies in the horizontal plane through the start pose's tool
    point, which is its first corner.  Its first side points along ``heading``
    (angle about +z from +x), the next turns by +90 deg (``counter_clockwise``,
    seen from above) or -90 deg.  Every side is the same :class:`SCurveProfile`
    of length ``side``, so the tool stops on each corner (p' = p'' = 0 there);
    it may rest ``dwell`` seconds on each of the three corners between sides.

    Redundancy (6 joints, 3 coordinates): only the three ``active_joints``
    (default: joints 1, 2, 3) move; the others stay at ``start_pose``.  With
    the wrist held the arm is a 3R chain whose 3x3 Jacobian J_a is regular
    along the square, so the joint path is unique, smooth and deterministic:

        p(q_ref) = p_d,   dq_ref = J_a^-1 p_d',   ddq_ref = J_a^-1 (p_d'' - J' q_ref').

    (J_a^-1 is the J^+ of a square full-rank block.)  The tool's orientation
    is not controlled: it tilts with joints 2 and 3 (by 1.6 deg at most on the
    default square, where the changes of q2 and q3 nearly cancel).

    The joint path is solved at construction on a table of nodes at most
    ``grid_step`` apart, aligned with every S-curve phase boundary (where the
    Cartesian jerk jumps), by Newton iterations to 1e-12 m.  ``evaluate(t)``
    interpolates the table with a quintic Hermite polynomial matching q, q'
    and q'' at both nodes, so the reference is twice continuously
    differentiable and (q, q', q'') are mutually consistent.  Between the
    nodes the path is smooth, so the interpolation error is that of a
    sixth-order method: ~1e-15 rad for a 1 ms table (see the tests).

    Parameters
    ----------
    v_max, a_max, j_max : float
        S-curve limits of each side (m/s, m/s^2, m/s^3); default Case 3.
    side : float
        Side length (m), default 0.1.
    start_pose : sequence of 6 float
        Joint angles (rad) at the start corner; default :data:`DEFAULT_START_POSE`.
    heading : float
        Direction of the first side (rad about +z from +x); default pi.
    counter_clockwise : bool
        Turn left (True) or right at each corner, seen from above.
    dwell : float
        Rest at each of the three intermediate corners (s), >= 0.
    grid_step : float
        Largest step of the joint table (s), > 0.
    active_joints : sequence of 3 int
        0-based indices of the joints that move.
    chain : KinematicChain, optional
        Robot kinematics; default the package's Elfin3 data.

    Raises
    ------
    ValueError
        On a bad parameter (the message names it), or when the square leaves
        the workspace, passes near a singularity or violates a joint position
        or speed limit.

    Examples
    --------
    >>> ref = CartesianSquareReference.case(3)
    >>> ref.n_joints, round(ref.duration, 4)
    (6, 3.9206)
    >>> q, dq, ddq = ref.evaluate(0.5)
    """

    v_max: float = PAPER_CASE_LIMITS[3][0]
    a_max: float = PAPER_CASE_LIMITS[3][1]
    j_max: float = PAPER_CASE_LIMITS[3][2]
    side: float = SQUARE_SIDE_M
    start_pose: Sequence[float] = DEFAULT_START_POSE
    heading: float = DEFAULT_HEADING_RAD
    counter_clockwise: bool = True
    dwell: float = 0.0
    grid_step: float = DEFAULT_GRID_STEP_S
    active_joints: Sequence[int] = ARM_JOINTS
    chain: KinematicChain | None = field(default=None, repr=False, compare=False)
    profile: SCurveProfile = field(init=False, repr=False)
    corners: tuple = field(init=False, repr=False)
    _table: dict = field(init=False, repr=False, compare=False)

    # -------------------------------------------------------- construction
    @classmethod
    def case(cls, number: int, **options) -> "CartesianSquareReference":
        """The square with the S-curve limits of the paper's Case 3, 4 or 5.

        Case 5 has Case 4's limits (its 1 kg payload belongs to the plant).
        ``options`` are passed on (``dwell``, ``start_pose``, ...).
        """
        if number not in PAPER_CASE_LIMITS:
            raise ValueError(f"case number = {number!r}: the Cartesian cases are {sorted(PAPER_CASE_LIMITS)}")
        v, a, j = PAPER_CASE_LIMITS[number]
        return cls(v_max=v, a_max=a, j_max=j, **options)

    def __post_init__(self):
        chain = self.chain if self.chain is not None else elfin3_chain()
        object.__setattr__(self, "chain", chain)
        profile = SCurveProfile(self.side, self.v_max, self.a_max, self.j_max)
        q0 = np.array(self.start_pose, dtype=float)
        if q0.shape != (chain.n_joints,) or not np.all(np.isfinite(q0)):
            raise ValueError(
                f"start_pose: expected {chain.n_joints} finite joint angles, got {list(self.start_pose)}"
            )
        for name in ("heading", "dwell"):
            if not math.isfinite(float(getattr(self, name))):
                raise ValueError(f"{name} = {getattr(self, name)}: must be finite")
        if self.dwell < 0.0:
            raise ValueError(f"dwell = {self.dwell}: must be >= 0")
        _check_positive("grid_step", self.grid_step)
        active = chain._check_active(self.active_joints)
        if len(active) != N_TASK_COORDINATES:
            raise ValueError(
                f"active_joints = {list(self.active_joints)}: exactly {N_TASK_COORDINATES} joints must move "
                "(one per tool-point coordinate)"
            )
        if np.any(np.abs(q0) > chain.position_limits_rad):
            raise ValueError(f"start_pose = {q0.tolist()}: outside the joint position limits")
        object.__setattr__(self, "start_pose", tuple(q0.tolist()))
        object.__setattr__(self, "active_joints", tuple(active))
        object.__setattr__(self, "profile", profile)
        turn = 1.0 if self.counter_clockwise else -1.0
        first = np.array([math.cos(self.heading), math.sin(self.heading), 0.0])
        second = np.array([-turn * first[1], turn * first[0], 0.0])
        p0 = chain.forward_kinematics(q0)
        offsets = (0.0 * first, first, first + second, second, 0.0 * first)
        corners = tuple(tuple((p0 + self.side * o).tolist()) for o in offsets)
        object.__setattr__(self, "corners", corners)
        directions = np.array([first, second, -first, -second])
        object.__setattr__(self, "_table", {"directions": directions, "p0": p0})
        self._table.update(self._solve_table(chain, q0, active))

    @property
    def n_joints(self) -> int:
        return self.chain.n_joints

    @property
    def side_duration(self) -> float:
        """Duration of one side (s)."""
        return self.profile.duration

    @property
    def corner_times(self) -> tuple:
        """Times at which the tool leaves corner k (k = 0..3) and reaches corner k+1."""
        period = self.profile.duration + self.dwell
        return tuple((k * period, k * period + self.profile.duration) for k in range(4))

    @property
    def duration(self) -> float:
        """Four sides and three dwells (s); after it the reference rests at the start pose."""
        return 4.0 * self.profile.duration + 3.0 * self.dwell

    # ------------------------------------------------------------ Cartesian
    def _cartesian_arrays(self, t):
        """p_d, p_d', p_d'' for times t of shape (N,), shapes (N, 3)."""
        t = np.asarray(t, dtype=float)
        period = self.profile.duration + self.dwell
        k = np.clip(np.floor(np.clip(t, 0.0, None) / period), 0, 3).astype(int)
        s, ds, dds, _ = self.profile.evaluate(t - k * period)
        base = np.asarray(self.corners)[k]
        d = self._table["directions"][k]
        return base + s[..., None] * d, ds[..., None] * d, dds[..., None] * d

    def cartesian_state(self, t: float):
        """Desired tool point, velocity and acceleration at time ``t`` (three lists of 3 floats)."""
        p, dp, ddp = self._cartesian_arrays(np.array([float(t)]))
        return p[0].tolist(), dp[0].tolist(), ddp[0].tolist()

    def cartesian(self, t: float) -> list:
        """Desired tool point p_d(t) (m), 3 floats."""
        return self.cartesian_state(t)[0]

    # ---------------------------------------------------------------- joints
    def _nodes(self) -> np.ndarray:
        """Table times: at most ``grid_step`` apart, on every phase boundary."""
        bounds = np.asarray(self.profile.phase_boundaries)
        period = self.profile.duration + self.dwell
        pieces = []
        for k in range(4):
            for a, b in zip(bounds[:-1], bounds[1:]):
                if b > a:
                    n = max(1, math.ceil((b - a) / self.grid_step))
                    pieces.append(k * period + np.linspace(a, b, n + 1)[:-1])
            if k < 3 and self.dwell > 0.0:
                pieces.append(np.array([k * period + self.profile.duration]))
        pieces.append(np.array([self.duration]))
        return np.concatenate(pieces)

    @staticmethod
    def _check_regular(chain: KinematicChain, q: np.ndarray, active: list, times) -> np.ndarray:
        """Smallest singular values of the arm Jacobian at joint rows ``q``; raise near a singularity."""
        ja = chain.position_jacobian(q)[..., active]
        sigma_min = np.linalg.svd(ja, compute_uv=False)[:, -1]
        if np.min(sigma_min) < MIN_SINGULAR_VALUE_M:
            i = int(np.argmin(sigma_min))
            raise ValueError(
                f"square passes near a singularity at t = {times[i]:.4f} s (smallest singular value of the "
                f"arm Jacobian {sigma_min[i]:.3g} m < {MIN_SINGULAR_VALUE_M} m); choose another start_pose"
            )
        return sigma_min

    def _solve_table(self, chain: KinematicChain, q0: np.ndarray, active: list) -> dict:
        self._check_regular(chain, q0[None, :], active, [0.0])
        nodes = self._nodes()
        p, dp, ddp = self._cartesian_arrays(nodes)
        n = len(nodes)
        # Seed: warm-started solves every SEED_STRIDE nodes, interpolated.
        seed_idx = np.unique(np.append(np.arange(0, n, SEED_STRIDE), n - 1))
        seeds, guess = [], q0
        for i in seed_idx:
            result = chain.inverse_kinematics(p[i], guess, active)
            if not result.converged:
                raise ValueError(
                    f"square unreachable: no joint solution for the tool point {p[i].tolist()} at "
                    f"t = {nodes[i]:.4f} s (residual {result.residual_m:.3g} m); choose another start_pose"
                )
            guess = result.q
            seeds.append(guess)
        seeds = np.array(seeds)
        q = np.empty((n, chain.n_joints))
        for j in range(chain.n_joints):
            q[:, j] = np.interp(np.arange(n), seed_idx, seeds[:, j])
        # Newton on the whole table at once.
        for _ in range(GRID_IK_MAX_ITERATIONS):
            err = p - chain.forward_kinematics(q)
            if np.max(np.linalg.norm(err, axis=1)) <= GRID_IK_TOLERANCE_M:
                break
            ja = chain.position_jacobian(q)[:, :, active]
            q[:, active] += np.linalg.solve(ja, err[..., None])[..., 0]
        residual = np.linalg.norm(p - chain.forward_kinematics(q), axis=1)
        if np.max(residual) > GRID_IK_TOLERANCE_M:
            raise ValueError(f"square: inverse kinematics did not converge (residual {np.max(residual):.3g} m)")
        sigma_min = self._check_regular(chain, q, active, nodes)
        ja = chain.position_jacobian(q)[:, :, active]
        dq = np.zeros_like(q)
        dq[:, active] = np.linalg.solve(ja, dp[..., None])[..., 0]
        ddq = np.zeros_like(q)
        bias = chain.jacobian_dot_qdot(q, dq)
        ddq[:, active] = np.linalg.solve(ja, (ddp - bias)[..., None])[..., 0]
        self._check_limits(chain, nodes, q, dq)
        return {
            "nodes": nodes,
            "q": q,
            "dq": dq,
            "ddq": ddq,
            "min_singular_value": float(np.min(sigma_min)),
            "node_list": nodes.tolist(),
            "coefficients": self._hermite_coefficients(nodes, q[:, active], dq[:, active], ddq[:, active]),
            "start": (list(self.start_pose), [0.0] * chain.n_joints, [0.0] * chain.n_joints),
            "end": (q[-1].tolist(), [0.0] * chain.n_joints, [0.0] * chain.n_joints),
        }

    @staticmethod
    def _check_limits(chain: KinematicChain, nodes, q, dq) -> None:
        over = np.abs(q) > chain.position_limits_rad
        if np.any(over):
            i, j = np.argwhere(over)[0]
            raise ValueError(
                f"square: joint {j + 1} reaches {q[i, j]:.4f} rad at t = {nodes[i]:.4f} s, beyond its position "
                f"limit {chain.position_limits_rad[j]} rad; choose another start_pose"
            )
        fast = np.abs(dq) > chain.velocity_limits_rad_s
        if np.any(fast):
            i, j = np.argwhere(fast)[0]
            raise ValueError(
                f"square: joint {j + 1} needs {dq[i, j]:.4f} rad/s at t = {nodes[i]:.4f} s, beyond its speed "
                f"limit {chain.velocity_limits_rad_s[j]} rad/s; lower v_max or move the square"
            )

    @staticmethod
    def _hermite_coefficients(nodes, q, dq, ddq) -> list:
        """Per interval, per active joint: the quintic through (q, q', q'') at both ends.

        In the normalised time u = (t - t_k)/h the polynomial is sum b_m u^m with
        b0 = q_k, b1 = h q'_k, b2 = h^2 q''_k / 2 and (b3, b4, b5) solving the
        end conditions at u = 1; returned as coefficients of powers of
        (t - t_k) together with those of its first and second derivatives.
        """
        h = np.diff(nodes)[:, None]
        q0, q1, v0, v1, a0, a1 = q[:-1], q[1:], dq[:-1], dq[1:], ddq[:-1], ddq[1:]
        b0, b1, b2 = q0, h * v0, _HALF * h * h * a0
        rhs = np.stack([q1 - b0 - b1 - b2, h * v1 - b1 - 2.0 * b2, h * h * a1 - 2.0 * b2], axis=-1)
        ends = np.array([[1.0, 1.0, 1.0], [3.0, 4.0, 5.0], [6.0, 12.0, 20.0]])
        b3, b4, b5 = np.moveaxis(np.linalg.solve(ends, rhs[..., None])[..., 0], -1, 0)
        c = [b / h**m for m, b in enumerate((b0, b1, b2, b3, b4, b5))]
        rows = np.stack(
            [c[0], c[1], c[2], c[3], c[4], c[5],  # q
             2.0 * c[2], 3.0 * c[3], 4.0 * c[4], 5.0 * c[5],  # q' (minus c1, shared)
             6.0 * c[3], 12.0 * c[4], 20.0 * c[5]],  # q'' (minus 2 c2, shared)
            axis=-1,
        )
        return [tuple(tuple(joint) for joint in interval) for interval in rows.tolist()]

    def evaluate(self, t: float):
        """Joint reference (q_ref, dq_ref, ddq_ref) at time ``t`` (three lists of 6 floats).

        Before 0 and after :attr:`duration` the reference rests (zero velocity
        and acceleration) at the start pose.
        """
        t = float(t)  # a numpy scalar would make every operation below ~4x slower
        table = self._table
        nodes = table["node_list"]
        k = bisect_right(nodes, t) - 1
        if k < 0:
            q, dq, ddq = table["start"]
            return list(q), list(dq), list(ddq)
        if k >= len(nodes) - 1:
            q, dq, ddq = table["end"]
            return list(q), list(dq), list(ddq)
        x = t - nodes[k]
        q = list(self.start_pose)
        dq = [0.0] * len(q)
        ddq = [0.0] * len(q)
        for j, (c0, c1, c2, c3, c4, c5, d2, d3, d4, d5, e3, e4, e5) in zip(
            self.active_joints, table["coefficients"][k]
        ):
            q[j] = c0 + x * (c1 + x * (c2 + x * (c3 + x * (c4 + x * c5))))
            dq[j] = c1 + x * (d2 + x * (d3 + x * (d4 + x * d5)))
            ddq[j] = d2 + x * (e3 + x * (e4 + x * e5))
        return q, dq, ddq

    # ------------------------------------------------------------ diagnostics
    @property
    def min_singular_value(self) -> float:
        """Smallest singular value of the arm Jacobian over the joint table (m)."""
        return self._table["min_singular_value"]

    def joint_table(self):
        """The precomputed nodes and (q, q', q'') there: arrays (N,), (N, 6), (N, 6), (N, 6)."""
        table = self._table
        return table["nodes"].copy(), table["q"].copy(), table["dq"].copy(), table["ddq"].copy()


# ------------------------------------------------------------------ metrics
class CartesianErrors(NamedTuple):
    """End-point errors of Section 5: e_i = |p_i - p_d,i|, Me = max e_i, Ae = mean e_i (mm)."""

    errors_mm: np.ndarray
    max_mm: float
    mean_mm: float


_MM_PER_M = 1000.0


def cartesian_errors(p, p_d) -> CartesianErrors:
    """The paper's end-point error metric (Section 5, Table 4).

    Parameters
    ----------
    p, p_d : array_like, shape (N, 3)
        Measured (from forward kinematics of the joint positions) and desired
        tool points, in metres, one row per communication cycle.

    Returns
    -------
    CartesianErrors
        ``errors_mm`` (N,), ``max_mm`` (Me) and ``mean_mm`` (Ae), in millimetres.

    Examples
    --------
    >>> cartesian_errors([[0, 0, 0], [0.003, 0.004, 0]], [[0, 0, 0], [0, 0, 0]]).max_mm
    5.0
    """
    p = np.asarray(p, dtype=float)
    p_d = np.asarray(p_d, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] == 0:
        raise ValueError(f"p: expected shape (N, 3) with N >= 1, got {p.shape}")
    if p_d.shape != p.shape:
        raise ValueError(f"p_d: expected the shape of p {p.shape}, got {p_d.shape}")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(p_d))):
        raise ValueError("p, p_d: every coordinate must be finite")
    e = np.linalg.norm(p - p_d, axis=1) * _MM_PER_M
    return CartesianErrors(e, float(np.max(e)), float(np.mean(e)))
