"""Joint-space reference trajectories.

A reference is any object with ``n_joints`` and ``evaluate(t)`` returning the
triple ``(q_ref, dq_ref, ddq_ref)`` as lists of floats of length n (plain
floats: it is called once per control tick).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, Sequence

__all__ = ["Reference", "PaperTwoLinkReference", "CosineReference", "HoldReference"]


class Reference(Protocol):
    n_joints: int

    def evaluate(self, t: float) -> tuple[list[float], list[float], list[float]]:
        ...


@dataclass(frozen=True)
class PaperTwoLinkReference:
    """q_d = (1 - exp(-a t)) sin(w t) on every joint (Section 4: a = 0.05, w = pi).

    Starts at zero position and zero velocity... of the exponential envelope:
    q_d(0) = 0 and dq_d(0) = 0 since the envelope and its first derivative
    product vanish there (dq_d(0) = a * 0 + 0 * w = 0).
    """

    n_joints: int = 2
    decay: float = 0.05
    omega: float = math.pi

    def evaluate(self, t):
        a, w = self.decay, self.omega
        ex = math.exp(-a * t)
        s, c = math.sin(w * t), math.cos(w * t)
        env, denv, ddenv = 1.0 - ex, a * ex, -a * a * ex
        q = env * s
        dq = denv * s + env * w * c
        ddq = ddenv * s + 2.0 * denv * w * c - env * w * w * s
        n = self.n_joints
        return [q] * n, [dq] * n, [ddq] * n


@dataclass(frozen=True)
class CosineReference:
    """q_d,i = start_i + A_i (1 - cos(w t)) on the joints in ``moving``; others hold.

    The paper's joint tests (Cases 1-2) use A = 0.0873 rad and w = pi or 2 pi.
    """

    start: Sequence[float]
    amplitude: Sequence[float]
    omega: float = math.pi

    @property
    def n_joints(self) -> int:
        return len(self.start)

    def evaluate(self, t):
        w = self.omega
        c, s = math.cos(w * t), math.sin(w * t)
        q = [q0 + a * (1.0 - c) for q0, a in zip(self.start, self.amplitude)]
        dq = [a * w * s for a in self.amplitude]
        ddq = [a * w * w * c for a in self.amplitude]
        return q, dq, ddq


@dataclass(frozen=True)
class HoldReference:
    """A constant set point."""

    position: Sequence[float]

    @property
    def n_joints(self) -> int:
        return len(self.position)

    def evaluate(self, t):
        n = len(self.position)
        return list(self.position), [0.0] * n, [0.0] * n
