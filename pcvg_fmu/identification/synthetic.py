"""A synthetic constant-velocity identification log from a known friction parameter set
(noisy, encoder-quantised, gravity-loaded), for tests and demonstrations."""
from __future__ import annotations

import math
from typing import Callable, Optional

import numpy as np

from ..core.friction import FrictionModel
from .segmentation import eval_gravity

#: Defaults of :func:`synthetic_friction_log`.
SYNTH_INERTIA = 0.1  # kg m^2, multiplies ddq
SYNTH_ACCELERATION = 2.0  # rad/s^2 on the ramps between runs
SYNTH_HOLD_TIME = 2.0  # s at each constant velocity ...
SYNTH_MAX_SPAN = 1.0  # rad ... unless the run would travel further than this
SYNTH_DWELL_TIME = 0.2  # s at rest between runs


def synthetic_friction_log(gamma, velocities, gravity: Optional[Callable] = None, dt: float = 1e-3,
                           quantisation: Optional[float] = None, torque_noise_std: float = 0.0, seed: int = 0,
                           *, inertia: float = SYNTH_INERTIA, acceleration: float = SYNTH_ACCELERATION,
                           hold_time: float = SYNTH_HOLD_TIME, max_span: float = SYNTH_MAX_SPAN,
                           dwell_time: float = SYNTH_DWELL_TIME, q_start: float = 0.0,
                           directions: str = "both") -> dict:
    """A constant-velocity identification log of one joint with known friction.

    For each speed v in ``velocities``: rest, ramp (``acceleration``) to +v, hold for
    ``min(hold_time, max_span / v)``, ramp to rest, then the same at -v, which retraces
    the positions of the +v run (so gravity pairing applies).  The torque is

        tau = G(q) + Ff(dq) + inertia * ddq + noise,

    with Ff of eq. (10), G = ``gravity`` (vectorised callable, or none) and white
    Gaussian noise of ``torque_noise_std``.  The returned positions are rounded to
    multiples of ``quantisation`` (rad; an encoder of N counts through a gear of ratio
    r resolves 2 pi / (N r)).

    Parameters
    ----------
    gamma : sequence of 6 floats or FrictionModel (one joint)
    velocities : sequence of float
        Speeds (rad/s, > 0).
    directions : {"both", "positive", "negative"}
        Which directions are run.

    Returns
    -------
    dict
        ``t``, ``q``, ``tau`` arrays (write them with :func:`save_joint_log`).
    """
    g = FrictionModel(gamma.gamma if isinstance(gamma, FrictionModel) else gamma)
    if g.n_joints != 1:
        raise ValueError(f"synthetic_friction_log: one joint's parameters expected, got {g.n_joints}")
    speeds = np.asarray(velocities, dtype=float).ravel()
    if speeds.size == 0 or np.any(~np.isfinite(speeds)) or np.any(speeds <= 0):
        raise ValueError(f"velocities must be finite and > 0, got {velocities!r}")
    signs = {"both": (1.0, -1.0), "positive": (1.0,), "negative": (-1.0,)}.get(directions)
    if signs is None:
        raise ValueError(f"directions = {directions!r}: expected 'both', 'positive' or 'negative'")
    if not dt > 0:
        raise ValueError(f"dt = {dt}: must be > 0")

    def steps(duration):
        return max(1, int(math.ceil(duration / dt - 1e-9)))

    pieces = [(steps(dwell_time), 0.0, 0.0)]  # (samples, v_start, v_end), v linear over a piece
    for v in speeds:
        hold = steps(min(hold_time, max_span / v))
        ramp = steps(v / acceleration)
        for s in signs:
            pieces += [(ramp, 0.0, s * v), (hold, s * v, s * v), (ramp, s * v, 0.0), (steps(dwell_time), 0.0, 0.0)]
    vel, acc = [], []
    for n, v0, v1 in pieces:
        k = np.arange(n)
        vel.append(v0 + (v1 - v0) * k / n)
        acc.append(np.full(n, (v1 - v0) / (n * dt)))
    vel.append([0.0])
    acc.append([0.0])
    dq, ddq = np.concatenate(vel), np.concatenate(acc)
    t = np.arange(dq.size) * dt
    q = q_start + np.concatenate(([0.0], np.cumsum(0.5 * (dq[1:] + dq[:-1]) * dt)))  # exact: dq piecewise linear
    tau = g(dq[:, None])[:, 0] + inertia * ddq
    if gravity is not None:
        tau = tau + eval_gravity(gravity, q)
    if torque_noise_std > 0:
        tau = tau + np.random.default_rng(seed).normal(0.0, torque_noise_std, tau.size)
    if quantisation is not None:
        if not quantisation > 0:
            raise ValueError(f"quantisation = {quantisation}: must be > 0 (rad) or None")
        q = np.round(q / quantisation) * quantisation
    return {"t": t, "q": q, "tau": tau}
