"""Variable-gain extended state observer with friction model (VGFESO), eqs. (14)-(15).

Per joint, with measured position y = x1 and the applied (saturated) torque u:

    x1h' = x2h + 3 w (y - x1h)
    x2h' = x3h + 3 w^2 (y - x1h) - b0 Ff(x2h) + b0 u
    x3h' = w^3 (y - x1h)

with the bandwidth w(t) = w0 + (wT - w0) (t / tL)^3 for t <= tL, wT after (14).
``x3h`` estimates the lumped uncertainty f of eq. (3).

Discretisation at the sample period Ts: forward Euler, except that the
friction term is linearised about x2h (linearly implicit Euler).  The nominal
friction of the paper's case has slope b0 Ff'(0) ~ 2400 1/s, so b0 Ff'(0) Ts
= 2.4 > 2 and plain forward Euler would oscillate at every velocity reversal;
the implicit treatment is stable for any slope and equals forward Euler where
the slope is small.
"""
from __future__ import annotations

import math

from .params import ObserverParams

__all__ = ["bandwidth", "friction_and_slope", "eso_kernel", "ExtendedStateObserver", "leso_params"]


def bandwidth(t: float, w0: float, wT: float, tL: float) -> float:
    """Observer bandwidth omega(t) of eq. (14)."""
    if t >= tL:
        return wT
    s = t / tL
    return w0 + (wT - w0) * s * s * s


def friction_and_slope(v: float, g) -> tuple[float, float]:
    """Ff(v) of eq. (10) and dFf/dv at ``v``; ``g`` is a 6-tuple or None (no model)."""
    if g is None:
        return 0.0, 0.0
    g1, g2, g3, g4, g5, g6 = g
    t2, t3, t5 = math.tanh(g2 * v), math.tanh(g3 * v), math.tanh(g5 * v)
    return (g1 * (t2 - t3) + g4 * t5 + g6 * v,
            g1 * (g2 * (1.0 - t2 * t2) - g3 * (1.0 - t3 * t3)) + g4 * g5 * (1.0 - t5 * t5) + g6)


def eso_kernel(x1, x2, x3, y, u, w, b0, fr, dfr, ts):
    """One sample of (15) for one joint; ``fr, dfr`` = Ff(x2h), Ff'(x2h)."""
    e = y - x1
    stiff = b0 * dfr
    gain = ts / (1.0 + ts * stiff) if stiff > 0.0 else ts
    return (x1 + ts * (x2 + 3.0 * w * e),
            x2 + gain * (x3 + 3.0 * w * w * e - b0 * fr + b0 * u),
            x3 + ts * (w * w * w * e))


class ExtendedStateObserver:
    """VGFESO (15) for n joints; LESO when the gain is constant and there is no friction model.

    Examples
    --------
    >>> from pcvg_fmu.core.params import ObserverParams
    >>> obs = ExtendedStateObserver(ObserverParams(n_joints=1, b0=1.0, omegaT=50.0))
    >>> for k in range(3000):            # a unit-mass joint at rest under f = -2
    ...     obs.update(k * 1e-3, [0.0], [2.0])
    >>> round(obs.x3[0], 3)
    -2.0
    """

    def __init__(self, params: ObserverParams):
        self.params = params
        #: Per joint, the friction model's (g1..g6) row, or None without a friction model.
        self.friction_rows = params.friction.rows() if params.friction is not None else [None] * params.n_joints
        self.reset()

    def reset(self):
        n = self.params.n_joints
        self.x1, self.x2, self.x3 = [0.0] * n, [0.0] * n, [0.0] * n
        #: False until the first sample; with ``observer_start = 1`` that sample sets x1_hat = q.
        self.started = False
        self.omega = [bandwidth(0.0, w0, wT, tL) for w0, wT, tL in
                      zip(self.params.omega0, self.params.omegaT, self.params.tL)]

    def start(self, y) -> None:
        """The first sample: x1_hat = y if ``observer_start`` is 1 (measured), else left at 0 (the paper's)."""
        if self.params.observer_start:
            self.x1 = [float(v) for v in y]
        self.started = True

    def update(self, t: float, y, u) -> None:
        """Advance one sample from time ``t`` with measurement ``y`` and applied torque ``u``."""
        p = self.params
        ts = p.sample_period
        if not self.started:
            self.start(y)
        for i in range(p.n_joints):
            w = bandwidth(t, p.omega0[i], p.omegaT[i], p.tL[i])
            fr, dfr = friction_and_slope(self.x2[i], self.friction_rows[i])
            self.omega[i] = w
            self.x1[i], self.x2[i], self.x3[i] = eso_kernel(
                self.x1[i], self.x2[i], self.x3[i], y[i], u[i], w, p.b0[i], fr, dfr, ts)

    def get_state(self) -> dict:
        return {"x1": list(self.x1), "x2": list(self.x2), "x3": list(self.x3), "omega": list(self.omega),
                "started": self.started}

    def set_state(self, state: dict) -> None:
        for k in ("x1", "x2", "x3", "omega"):
            setattr(self, k, [float(v) for v in state[k]])
        self.started = bool(state.get("started", True))


def leso_params(n_joints: int, b0, omega, sample_period: float) -> ObserverParams:
    """Constant-gain linear ESO (no friction model): the ADRC baseline's observer."""
    return ObserverParams(n_joints=n_joints, b0=b0, omegaT=omega, omega0=omega, tL=0.0,
                          friction=None, sample_period=sample_period)
