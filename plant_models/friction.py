"""The plant's own joint friction: a smooth Stribeck-Coulomb-viscous law.

    F(v) = s (tanh(a v) - tanh(b v)) + c tanh(k v) + d v

with s the extra break-away (stiction) torque, a > b the sharp and slow
Stribeck rates, c the Coulomb torque, k its smoothing rate and d the viscous
coefficient.  This is the "true" friction of a simulated arm; a controller
carries its own (possibly wrong) model of it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["JointFriction", "NO_FRICTION", "friction_torque"]


def friction_torque(v, s, a, b, c, k, d, tanh=math.tanh):
    """F(v) for the six parameters in the order of :class:`JointFriction` (plain floats)."""
    return s * (tanh(a * v) - tanh(b * v)) + c * tanh(k * v) + d * v


@dataclass(frozen=True)
class JointFriction:
    """Parameters of one joint's friction law (all >= 0, finite)."""

    stiction: float = 0.0
    stribeck_fast: float = 0.0
    stribeck_slow: float = 0.0
    coulomb: float = 0.0
    coulomb_rate: float = 0.0
    viscous: float = 0.0

    def __post_init__(self):
        for name in ("stiction", "stribeck_fast", "stribeck_slow", "coulomb", "coulomb_rate", "viscous"):
            value = float(getattr(self, name))
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"joint friction {name} = {value}: must be finite and >= 0")
            object.__setattr__(self, name, value)

    def torque(self, v: float) -> float:
        """Friction torque opposing velocity ``v`` (N m)."""
        return friction_torque(v, *self.as_tuple())

    def as_tuple(self) -> tuple[float, float, float, float, float, float]:
        return (self.stiction, self.stribeck_fast, self.stribeck_slow,
                self.coulomb, self.coulomb_rate, self.viscous)


NO_FRICTION = JointFriction()
