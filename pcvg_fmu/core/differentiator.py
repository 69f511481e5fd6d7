"""Tracking differentiator (25) in Han's discrete time-optimal form.

The paper's continuous TD, r1' = r2, r2' = -R sgn(r1 - v + r2 |r2| / (2R)),
is bang-bang: integrated at the 1 kHz control rate it chatters around the true
derivative.  Its discrete counterpart replaces sgn(.) by Han's time-optimal
synthesis function fhan(x1, x2, R, h0), which reaches the target in a finite
number of steps without overshoot on the sampling grid:

    r1(k+1) = r1(k) + Ts r2(k)
    r2(k+1) = r2(k) + Ts fhan(r1(k) - v(k), r2(k), R, h0)

with h0 = Ts by default (larger h0 filters more).  ``r1`` tracks v and ``r2``
its derivative.
"""
from __future__ import annotations

import math

__all__ = ["fhan", "TrackingDifferentiator"]


def fhan(x1: float, x2: float, R: float, h: float) -> float:
    """Han's discrete time-optimal control synthesis function (plain floats)."""
    d = R * h
    d0 = h * d
    y = x1 + h * x2
    ay = abs(y)
    if ay > d0:
        a = x2 + 0.5 * (math.sqrt(d * d + 8.0 * R * ay) - d) * (1.0 if y > 0 else -1.0)
    else:
        a = x2 + y / h
    if abs(a) > d:
        return -R if a > 0 else R
    return -R * a / d


class TrackingDifferentiator:
    """n independent discrete tracking differentiators (25).

    Parameters
    ----------
    R : sequence of float
        Acceleration bound of each channel (the paper's R).
    sample_period : float
    h0 : sequence of float or None
        Filter horizon of fhan; ``None`` means the sample period.
    init_on_first : bool
        Start ``r1`` at the first input instead of zero so that the TD does not
        see the initial value of its input as a step.

    Examples
    --------
    >>> td = TrackingDifferentiator([50.0], 1e-3)
    >>> for k in range(2000):
    ...     _ = td.update([0.5 * (k * 1e-3) ** 2])     # v = t^2 / 2, dv/dt = t
    >>> abs(td.r2[0] - 2.0) < 0.01
    True
    """

    def __init__(self, R, sample_period: float, h0=None, init_on_first: bool = True):
        self.R = tuple(float(x) for x in R)
        self.sample_period = float(sample_period)
        self.h0 = tuple(float(x) for x in h0) if h0 is not None else (self.sample_period,) * len(self.R)
        self.init_on_first = init_on_first
        self.reset()

    def reset(self):
        n = len(self.R)
        self.r1 = [0.0] * n
        self.r2 = [0.0] * n
        self.started = False

    def update(self, v):
        """Feed one sample ``v`` (n floats); returns the derivative estimates r2."""
        if not self.started:
            if self.init_on_first:
                self.r1 = [float(x) for x in v]
            self.started = True
        ts = self.sample_period
        for i, (vi, R, h0) in enumerate(zip(v, self.R, self.h0)):
            r1, r2 = self.r1[i], self.r2[i]
            self.r1[i] = r1 + ts * r2
            self.r2[i] = r2 + ts * fhan(r1 - vi, r2, R, h0)
        return self.r2

    def get_state(self) -> dict:
        return {"r1": list(self.r1), "r2": list(self.r2), "started": self.started}

    def set_state(self, state: dict) -> None:
        self.r1 = [float(x) for x in state["r1"]]
        self.r2 = [float(x) for x in state["r2"]]
        self.started = bool(state["started"])
