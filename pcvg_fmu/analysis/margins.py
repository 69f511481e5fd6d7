"""Stability margins of a controller's discrete loop: the delay margin and the gain margin, per joint.

The loop is linearised where the paper's analysis puts it, at the funnel's end: t large (mu = mu_inf,
mu' = 0, the observer at its final bandwidth omegaT), tracking a reference that moves at the joint velocity
``v0`` (default :data:`OPERATING_VELOCITY`) with e = 0, the observer at its steady state (x1h = q, x2h = v0,
x3h = 0), the tracking differentiator at rest on alpha1 = v0 and the torques in flight equal to the steady
torque.  Each law is linearised as it is coded (:mod:`pcvg_fmu.core.controllers`): its ``step`` is
differentiated numerically with respect to its state and its input q (central differences), so the model
is exactly the law of the FMU, ``loop_delay`` prediction included.

The joint is the controller's own nominal model, a double integrator with input gain K b0 and the
controller's friction model at v0:  q'' = K b0 (tau - Ff(q')), K = 1 nominally (the inertia estimate is
right); gravity, coupling and disturbances are constants there and drop out.  At v0 = 0.5 rad/s the
friction's slope is its viscous part: the stiff slope at v = 0 is left out, where plant and model friction
would have to cancel exactly.  The torque reaches the joint tau_d seconds late, zero-order held:
over each sample, the torque of d + 1 samples ago for the first phi Ts, then that of d samples ago,
tau_d = (d + phi) Ts.  The closed loop (law, joint, delay line) is one linear discrete map; it is stable
when its spectral radius is below 1.

The tracking differentiator (PPC-VGFESO) is linear only for tiny signals: fhan's linear region is
|r1 - alpha1 + Ts r2| <= R Ts^2 (2e-3 for the paper's R = 2000), and alpha1 = -k1 z r moves by ~k1 c^2/mu^2 e
= 330 e (rad/s per rad) at the funnel's end, so an error of 1e-5 rad already saturates it: it then follows
alpha1 at its rate bound R and its output alpha1'_hat is a fraction of the true derivative.  (Simulated
from e = 1e-4 rad at the funnel's end, the paper's loop with one sample of delay diverges, while from 1e-5
it recovers.)  The law is therefore linearised with its TD output scaled by a describing-function gain
g in :data:`TD_GAINS` (1: linear, 0: saturated), and the margins are the worst over g.  ADRC and PID have
no TD.

Delay margin
    the smallest tau_d at which the loop is unstable (K = 1), in seconds and samples; a parallel (Jacobi)
    master delays the torque by one communication step.
Gain margin
    the range of K (at the delay the law is told, ``loop_delay`` samples) over which the loop is stable:
    ``gain_margin_up`` = K_max (> 1), ``gain_margin_down`` = K_min (< 1); a b0 too large by a factor F is
    K = 1/F.

:func:`pcvg_fmu.studies.margin_check.check_against_simulation` compares the delay margin with the delay at which the paper's case (our
pure-Python loop, the plant getting the torque tau_d late) first leaves its funnel.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..core.controllers.registry import family  # PPC-VGFESO-AS is linearised as PPC-VGFESO: nothing saturates there

__all__ = ["OPERATING_VELOCITY", "JointMargins", "linearise", "closed_loop", "margins", "delay_margin",
           "gain_margins", "format_margins", "parallel_master_warning", "TD_GAINS", "study_margins"]

#: Joint velocity of the operating point (rad/s): the paper's reference moves at up to ~1.2 rad/s.
OPERATING_VELOCITY = 0.5
#: The frozen time of the funnel's end (s): exp(-l t) = 0 for any l of the parameter ranges.
T_END = 1e6
#: Central-difference step on states and inputs.
EPS = 1e-7
#: Largest delay searched (in samples), its grid (per sample) and the gain range searched.
MAX_DELAY_SAMPLES = 40
DELAY_GRID = 8
GAIN_RANGE = (1e-3, 1e3)
#: Describing-function gains of the tracking differentiator's output (PPC-VGFESO): the margins are the worst.
TD_GAINS = (0.0, 0.5, 1.0)


@dataclass
class JointMargins:
    joint: int
    delay_margin_s: float
    delay_margin_samples: float
    gain_margin_up: float
    gain_margin_down: float
    spectral_radius: float            # of the loop as designed (delay = loop_delay samples, K = 1, worst g)
    small_signal_delay_margin_s: float = math.nan     # with the TD linear (g = 1)

    def to_dict(self) -> dict:
        def num(v):
            return None if v is None or not math.isfinite(v) else float(v)

        return {"joint": self.joint, "delay_margin_ms": num(self.delay_margin_s * 1e3),
                "small_signal_delay_margin_ms": num(self.small_signal_delay_margin_s * 1e3),
                "delay_margin_samples": num(self.delay_margin_samples), "gain_margin_up": num(self.gain_margin_up),
                "gain_margin_down": num(self.gain_margin_down), "spectral_radius": float(self.spectral_radius)}


# ------------------------------------------------------------------------------------------ the law, linearised
def _paths(state: dict, kind: str):
    """(key path, length) of the dynamic state entries of a controller's get_state()."""
    out = []
    kind = family(kind)
    if kind == "ppc_vgfeso":
        out += [(("observer", k), None) for k in ("x1", "x2", "x3")] + [(("td", k), None) for k in ("r1", "r2")]
    elif kind == "adrc":
        out += [(("observer", k), None) for k in ("x1", "x2", "x3")]
    else:
        out += [((k,), None) for k in ("e_prev", "integral", "de_prev")]
    out += [(("pending", j), None) for j in range(len(state.get("pending", [])))]
    return [p for p, _ in out]


def _get(state, path):
    for k in path:
        state = state[k]
    return state


def _vector(state, paths):
    return np.concatenate([np.asarray(_get(state, p), dtype=float) for p in paths])


def _set_vector(state, paths, x, n):
    for k, p in enumerate(paths):
        _get(state, p[:-1])[p[-1]] = [float(v) for v in x[k * n:(k + 1) * n]]


def _operating_state(ctrl, kind, n, v0, tau0):
    """The controller's state at the operating point (see the module docstring), started."""
    st = ctrl.get_state()
    kind = family(kind)
    if kind in ("ppc_vgfeso", "adrc"):
        st["observer"].update(x1=[0.0] * n, x2=[v0] * n, x3=[0.0] * n, started=True)
        st["observer"]["omega"] = [float(w) for w in ctrl.params.omegaT]
    if kind == "ppc_vgfeso":
        st["td"].update(r1=[v0] * n, r2=[0.0] * n, started=True)
    if kind == "pid":
        st.update(started=True, e_prev=[0.0] * n, de_prev=[0.0] * n)
    st["pending"] = [list(tau0) for _ in st.get("pending", [])]
    return st


def _steady_torque(params, kind, n, v0):
    """The torque that holds the joint at v0 against the controller's friction model (0 without one)."""
    fr = getattr(params, "friction", None)
    if fr is None:
        return [0.0] * n
    from ..core.observer import friction_and_slope

    return [friction_and_slope(v0, row)[0] for row in fr.rows()]


class _ScaledTD:
    """A tracking differentiator whose output is ``gain`` times the real one's (its state is the real one's)."""

    def __init__(self, td, gain: float):
        self.td, self.gain = td, gain

    def update(self, v):
        return [self.gain * x for x in self.td.update(v)]

    def __getattr__(self, name):
        return getattr(self.td, name)


def linearise(kind: str, params, v0: float = OPERATING_VELOCITY, td_gain: float = 1.0):
    """``(A, B, C, D, paths)``: x+ = A x + B dq, u = C x + D dq about the operating point, all joints.

    x stacks the dynamic state entries (``paths``, each n values); dq is the deviation of the measured q.
    For PID (which holds no velocity) the reference moves at v0 all the same.  ``td_gain``: the TD's output
    times this (PPC-VGFESO; module docstring).
    """
    from ..core.controllers import make_controller

    n = params.n_joints
    ctrl = make_controller(kind, params)
    if family(kind) == "ppc_vgfeso" and td_gain != 1.0:
        ctrl.td = _ScaledTD(ctrl.td, td_gain)
    tau0 = _steady_torque(params, kind, n, v0)
    base = _operating_state(ctrl, kind, n, v0, tau0)
    paths = _paths(base, kind)
    x0 = _vector(base, paths)
    zeros = [0.0] * n

    def step(x, dq):
        st = _copy(base)
        _set_vector(st, paths, x, n)
        ctrl.set_state(st)
        u = ctrl.step(T_END, list(dq), zeros, [v0] * n, zeros)
        return _vector(ctrl.get_state(), paths), np.asarray(u, dtype=float)

    m = len(x0)
    A, C = np.zeros((m, m)), np.zeros((n, m))
    B, D = np.zeros((m, n)), np.zeros((n, n))
    for k in range(m):
        dx = np.zeros(m)
        dx[k] = EPS
        (xp, up), (xm, um) = step(x0 + dx, zeros), step(x0 - dx, zeros)
        A[:, k], C[:, k] = (xp - xm) / (2 * EPS), (up - um) / (2 * EPS)
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = EPS
        (xp, up), (xm, um) = step(x0, dq), step(x0, -dq)
        B[:, j], D[:, j] = (xp - xm) / (2 * EPS), (up - um) / (2 * EPS)
    return A, B, C, D, paths


def _copy(state):
    if isinstance(state, dict):
        return {k: _copy(v) for k, v in state.items()}
    if isinstance(state, list):
        return [_copy(v) for v in state]
    return state


def _joint_blocks(A, B, C, D, n, j):
    idx = np.arange(j, A.shape[0], n)
    return A[np.ix_(idx, idx)], B[idx, j], C[j, idx], D[j, j]


# ------------------------------------------------------------------------------------------ the loop
@lru_cache(maxsize=1 << 15)
def _plant_segments(kb: float, slope: float, h: float, phi: float):
    """Phi, Gamma_late (the older torque, over the first phi h), Gamma_now (the rest): exact ZOH integration of
    q'' = kb (u - slope q') over one sample.  Cached (read-only arrays): the delay and gain scans of the
    linearisations at several TD gains, and of several joints with the same nominal joint, ask for the same
    segments."""
    from scipy.linalg import expm

    a = np.array([[0.0, 1.0], [0.0, -kb * slope]])
    b = np.array([0.0, kb])

    def seg(tau):
        aug = np.zeros((3, 3))
        aug[:2, :2], aug[:2, 2] = a * tau, b * tau
        e = expm(aug)
        return e[:2, :2], e[:2, 2]

    phi_a, g_a = seg(phi * h)
    phi_b, g_b = seg((1.0 - phi) * h)
    out = phi_b @ phi_a, phi_b @ g_a, g_b
    for a in out:
        a.flags.writeable = False
    return out


def closed_loop(blocks, h: float, delay_s: float, kb: float, slope: float) -> np.ndarray:
    """The closed-loop matrix of one joint: law (blocks), joint (gain kb, friction slope), delay delay_s."""
    Ac, Bc, Cc, Dc = blocks
    steps = delay_s / h
    d = int(math.floor(steps + 1e-12))
    phi = steps - d
    Phi, G_late, G_now = _plant_segments(kb, slope, h, phi)
    m = Ac.shape[0]
    L = d + 1                                   # the delay line: u(k-1) ... u(k-d-1)
    N = m + 2 + L
    M = np.zeros((N, N))
    iq = m                                      # plant position error (the measured q deviation)
    # u(k) = Cc xc + Dc q
    u_row = np.zeros(N)
    u_row[:m] = Cc
    u_row[iq] += Dc
    M[:m, :m] = Ac
    M[:m, iq] += Bc
    M[m:m + 2, m:m + 2] = Phi
    # u(k-d-1) is the delay line's last entry; u(k-d) is u(k) when d = 0, else the line's entry d-1
    M[m:m + 2, m + 2 + d] += G_late
    if d == 0:
        M[m:m + 2, :] += np.outer(G_now, u_row)
    else:
        M[m:m + 2, m + 2 + d - 1] += G_now
    M[m + 2, :] = u_row                          # w+ = [u(k), w(0), ..., w(L-2)]
    for k in range(1, L):
        M[m + 2 + k, m + 2 + k - 1] = 1.0
    return M


def _radius(M) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def _friction_slope(params, j, v0):
    fr = getattr(params, "friction", None)
    if fr is None:
        return 0.0
    from ..core.observer import friction_and_slope

    return friction_and_slope(v0, fr.rows()[j])[1]


def delay_margin(blocks, h, kb, slope) -> float:
    """The smallest delay (s) at which the loop is unstable (0: unstable with none; inf: none found)."""
    if _radius(closed_loop(blocks, h, 0.0, kb, slope)) >= 1.0:
        return 0.0
    grid = np.arange(1, DELAY_GRID * MAX_DELAY_SAMPLES + 1) * (h / DELAY_GRID)
    prev = 0.0
    for tau in grid:
        if _radius(closed_loop(blocks, h, tau, kb, slope)) >= 1.0:
            lo, hi = prev, tau
            for _ in range(30):
                mid = 0.5 * (lo + hi)
                if _radius(closed_loop(blocks, h, mid, kb, slope)) >= 1.0:
                    hi = mid
                else:
                    lo = mid
            return hi
        prev = tau
    return math.inf


def gain_margins(blocks, h, delay_s, kb, slope) -> tuple[float, float]:
    """(K_max, K_min): the loop is stable for K_min < K < K_max (inf / 0 where no bound was found)."""
    def stable(k):
        return _radius(closed_loop(blocks, h, delay_s, k * kb, slope)) < 1.0

    if not stable(1.0):
        return 0.0, math.inf
    out = []
    for direction in (+1, -1):
        grid = np.exp(np.linspace(0.0, direction * math.log(GAIN_RANGE[1]), 48))[1:]
        prev, found = 1.0, None
        for k in grid:
            if not stable(k):
                lo, hi = prev, k
                for _ in range(40):
                    mid = math.sqrt(lo * hi)
                    lo, hi = (lo, mid) if not stable(mid) else (mid, hi)
                found = hi
                break
            prev = k
        out.append(found if found is not None else (math.inf if direction > 0 else 0.0))
    return out[0], out[1]


def margins(kind: str, params, v0: float = OPERATING_VELOCITY, plant_b0=None) -> list[JointMargins]:
    """Per joint, the delay margin and the gain margin of ``params``' discrete loop (module docstring).

    ``plant_b0``: the joints' 1/M_ii (default: the controller's b0; required for PID, which has none).
    """
    n, h = params.n_joints, params.sample_period
    if plant_b0 is None:
        if not hasattr(params, "b0"):
            raise ValueError("the PID has no b0: give the joints' 1/M_ii as plant_b0")
        plant_b0 = params.b0
    plant_b0 = [float(b) for b in plant_b0]
    if len(plant_b0) != n:
        raise ValueError(f"plant_b0: {len(plant_b0)} values for {n} joints")
    gains = TD_GAINS if family(kind) == "ppc_vgfeso" else (1.0,)
    models = {g: linearise(kind, params, v0, g) for g in gains}
    d_law = int(getattr(params, "loop_delay", 0)) * h
    out = []
    for j in range(n):
        kb, slope = plant_b0[j], _friction_slope(params, j, v0)
        dms, ups, downs, rhos = {}, [], [], []
        for g, (A, B, C, D, _) in models.items():
            blocks = _joint_blocks(A, B, C, D, n, j)
            dms[g] = delay_margin(blocks, h, kb, slope)
            up, down = gain_margins(blocks, h, d_law, kb, slope)
            ups.append(up)
            downs.append(down)
            rhos.append(_radius(closed_loop(blocks, h, d_law, kb, slope)))
        dm = min(dms.values())
        out.append(JointMargins(j + 1, dm, dm / h, min(ups), max(downs), max(rhos), dms[1.0]))
    return out


def _ms(v: float, h: float) -> str:
    if v == 0:
        return "unstable"
    return f"> {MAX_DELAY_SAMPLES * h * 1e3:g} ms" if math.isinf(v) else f"{v * 1e3:.3f} ms"


def format_margins(rows: list[JointMargins], h: float, title: str = "") -> str:
    """The per-joint table ``pcvg margin`` prints."""
    lines = [title] if title else []
    lines.append(f"{'joint':>5}  {'delay margin':>13}  {'(samples)':>9}  {'small-signal':>13}  "
                 f"{'gain margin K':>17}  {'rho at design':>13}")
    for r in rows:
        gm = f"{r.gain_margin_down:.3g} .. {r.gain_margin_up:.3g}"
        lines.append(f"{r.joint:>5}  {_ms(r.delay_margin_s, h):>13}  {r.delay_margin_samples:>9.2f}  "
                     f"{_ms(r.small_signal_delay_margin_s, h):>13}  {gm:>17}  {r.spectral_radius:>13.4f}")
    return "\n".join(lines)


def parallel_master_warning(rows: list[JointMargins], step: float, loop_delay: int = 0,
                            sample_period: float | None = None) -> str | None:
    """A warning when a parallel (Jacobi) master's one-step delay exceeds the delay margin, else None.

    The advice to set ``loop_delay = 1`` is given when the step is the controller's sample period (or
    ``sample_period`` is not given): ``loop_delay`` counts controller samples, and the law's prediction
    assumes each sample's torque reaches the drive, which holds when the master steps at the sample period.
    """
    worst = min(rows, key=lambda r: r.delay_margin_s)
    if worst.delay_margin_s > step:
        return None
    at_sample_rate = sample_period is None or abs(step - sample_period) <= 1e-9 * sample_period
    hint = "" if loop_delay or not at_sample_rate else (
        " Set the controller's loop_delay = 1 (the law then acts on its one-step prediction).")
    return (f"warning: the delay margin of joint {worst.joint} is {worst.delay_margin_s * 1e3:.3g} ms, below one "
            f"communication step ({step * 1e3:g} ms): in a parallel (Jacobi) master, which delays the torque by one "
            f"step, this loop is expected to lose its funnel.{hint}")


def study_margins(params_by_kind: dict, step: float | None = None) -> dict:
    """The report's margins section: per controller of a study, its per-joint margins and the verdict for a
    parallel master (PID's joints get the PPC-VGFESO set's b0, the study's inertia estimate)."""
    b0 = getattr(params_by_kind.get("ppc_vgfeso"), "b0", None)
    out = {"note": ("Linearised at the funnel's end (pcvg_fmu.analysis.margins; reproduce with pcvg margin): delay "
                    "margin = the smallest loop delay at which the loop is unstable (for PPC-VGFESO the worst over "
                    f"the tracking differentiator's describing-function gain in {list(TD_GAINS)}, and the "
                    "small-signal value with it linear); gain margin K = the range of the true input gain over b0 "
                    "that keeps it stable.")}
    for kind, params in params_by_kind.items():
        h = params.sample_period if step is None else step
        try:
            rows = margins(kind, params, plant_b0=b0 if kind == "pid" else None)
        except ValueError as exc:
            out[kind] = {"not computed": str(exc)}
            continue
        warn = parallel_master_warning(rows, h, int(getattr(params, "loop_delay", 0)), params.sample_period)
        entry = {f"joint {r.joint}": {k: v for k, v in r.to_dict().items() if k != "joint"} for r in rows}
        entry["parallel (Jacobi) master"] = warn or f"one step of delay ({h * 1e3:g} ms) is within the delay margin"
        out[kind] = entry
    return out
