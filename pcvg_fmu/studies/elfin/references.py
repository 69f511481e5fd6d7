"""Reference wrappers of the Elfin3 cases: a constant joint offset (the controllers' frame) and a delayed start."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ShiftedReference", "DelayedReference"]


@dataclass(frozen=True)
class ShiftedReference:
    """A reference minus a constant joint offset: ``(q_ref - offset, dq_ref, ddq_ref)``.

    Parameters
    ----------
    reference : Reference
        Any object with ``n_joints`` and ``evaluate(t)``.
    offset : tuple of float
        Subtracted from the positions (rad).
    """

    reference: object
    offset: tuple

    @property
    def n_joints(self) -> int:
        return self.reference.n_joints

    def evaluate(self, t):
        q, dq, ddq = self.reference.evaluate(t)
        return [a - b for a, b in zip(q, self.offset)], list(dq), list(ddq)


@dataclass(frozen=True)
class DelayedReference:
    """A reference started ``delay`` seconds late; before that it rests at its t = 0 position.

    Parameters
    ----------
    reference : Reference
    delay : float
        Delay (s), >= 0.
    """

    reference: object
    delay: float

    @property
    def n_joints(self) -> int:
        return self.reference.n_joints

    def evaluate(self, t):
        if t < self.delay:
            q, _, _ = self.reference.evaluate(0.0)
            n = len(q)
            return list(q), [0.0] * n, [0.0] * n
        return self.reference.evaluate(t - self.delay)
