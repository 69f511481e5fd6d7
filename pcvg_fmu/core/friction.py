"""Continuously differentiable friction model, eq. (10) of Chen et al. (2024).

    Ff(v) = g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v

g1 and the Stribeck pair (g2, g3) shape the break-away hump, g4 tanh(g5 v) is the
smoothed Coulomb term and g6 v the viscous term.  The model is odd in v and
globally Lipschitz; its steepest slope is at v = 0 (for g2 >= g3):

    c = Ff'(0) = g1 (g2 - g3) + g4 g5 + g6,

the constant ``c`` that Theorem 1 of the paper needs.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from os import PathLike
from typing import Sequence

import numpy as np

__all__ = ["FrictionModel", "friction_value", "PARAMETER_NAMES"]

PARAMETER_NAMES = ("g1", "g2", "g3", "g4", "g5", "g6")


def friction_value(v, g1, g2, g3, g4, g5, g6, tanh=np.tanh):
    """Evaluate eq. (10) at velocity ``v`` (scalar or array).

    ``tanh`` may be ``math.tanh`` for scalar hot paths (about 10x faster than
    ``np.tanh`` on a Python float).
    """
    return g1 * (tanh(g2 * v) - tanh(g3 * v)) + g4 * tanh(g5 * v) + g6 * v


def _sech2(x):
    c = np.cosh(np.clip(x, -350.0, 350.0))
    return 1.0 / (c * c)


@dataclass(frozen=True, eq=False)
class FrictionModel:
    """Eq. (10) for n joints.

    Parameters
    ----------
    gamma : array_like, shape (n, 6) or (6,)
        Rows ``[g1, g2, g3, g4, g5, g6]``, one per joint.  All entries must be
        finite and non-negative (the paper asks for positive values; zero is
        accepted so that a term, or the whole model, can be switched off).

    Examples
    --------
    >>> F = FrictionModel([[0.5, 1000, 60, 2.5, 1000, 3.0]])
    >>> float(F(np.array([1.0]))[0])   # 0.5 (1 - tanh 60) + 2.5 + 3
    5.5
    """

    gamma: np.ndarray

    def __post_init__(self):
        g = np.array(self.gamma, dtype=float)
        if g.ndim == 1:
            g = g.reshape(1, -1)
        if g.ndim != 2 or g.shape[1] != 6:
            raise ValueError(
                f"friction gamma: expected shape (n, 6) with columns {PARAMETER_NAMES}, got {np.shape(self.gamma)}"
            )
        if not np.all(np.isfinite(g)):
            raise ValueError("friction gamma: every parameter must be finite")
        if np.any(g < 0):
            i, j = np.argwhere(g < 0)[0]
            raise ValueError(
                f"friction {PARAMETER_NAMES[j]} of joint {i + 1} = {g[i, j]}: friction parameters must be >= 0"
            )
        g.setflags(write=False)
        object.__setattr__(self, "gamma", g)

    def __eq__(self, other):
        return isinstance(other, FrictionModel) and np.array_equal(self.gamma, other.gamma)

    def __hash__(self):
        return hash(self.gamma.tobytes())

    # ------------------------------------------------------------------ basics
    @property
    def n_joints(self) -> int:
        return self.gamma.shape[0]

    def __call__(self, v):
        """Friction torque for joint velocities ``v`` of shape (n,) (or (..., n))."""
        g = self.gamma.T
        return friction_value(np.asarray(v, dtype=float), *g)

    def derivative(self, v):
        """dFf/dv for joint velocities ``v`` of shape (n,) (or (..., n))."""
        v = np.asarray(v, dtype=float)
        g1, g2, g3, g4, g5, g6 = self.gamma.T
        return g1 * (g2 * _sech2(g2 * v) - g3 * _sech2(g3 * v)) + g4 * g5 * _sech2(g5 * v) + g6

    def lipschitz_constant(self) -> np.ndarray:
        """Per-joint global Lipschitz constant c of eq. (20).

        Ff'(0) = g1 (g2 - g3) + g4 g5 + g6 is the maximum slope when g2 >= g3.
        When g3 > g2 the Stribeck term dips at the origin and the maximum of
        |Ff'| is found numerically on a dense grid.
        """
        g1, g2, g3, g4, g5, g6 = self.gamma.T
        c = g1 * (g2 - g3) + g4 * g5 + g6
        for i in np.flatnonzero(g3 > g2):
            span = 20.0 / max(min(g2[i], g3[i], g5[i]) or 1.0, 1e-9)
            v = np.linspace(-span, span, 200001)
            row = FrictionModel(self.gamma[i])
            c[i] = np.max(np.abs(row.derivative(v[:, None])))
        return c

    def scaled(self, factor: float) -> "FrictionModel":
        """The model times ``factor`` (amplitudes g1, g4, g6 scaled; shapes kept)."""
        if not math.isfinite(factor) or factor < 0:
            raise ValueError(f"friction scale factor = {factor}: must be finite and >= 0")
        g = self.gamma.copy()
        g[:, [0, 3, 5]] *= factor
        return FrictionModel(g)

    def rows(self) -> list[tuple[float, ...]]:
        """Per-joint parameter tuples (plain floats, for scalar hot paths)."""
        return [tuple(float(x) for x in row) for row in self.gamma]

    # --------------------------------------------------------------- file I/O
    @classmethod
    def repeat(cls, gamma: Sequence[float], n_joints: int) -> "FrictionModel":
        """The same six parameters on every one of ``n_joints`` joints."""
        return cls(np.tile(np.asarray(gamma, dtype=float), (n_joints, 1)))

    def to_dict(self) -> dict:
        return {"model": "chen2024_eq10", "parameters": list(PARAMETER_NAMES),
                "joints": [dict(zip(PARAMETER_NAMES, row)) for row in self.rows()]}

    @classmethod
    def from_dict(cls, data: dict) -> "FrictionModel":
        try:
            joints = data["joints"]
            rows = [[float(j[name]) for name in PARAMETER_NAMES] for j in joints]
        except (KeyError, TypeError) as exc:
            raise ValueError(
                f"friction parameters: expected {{'joints': [{{'g1': .., ..., 'g6': ..}}, ...]}} ({exc!r})"
            ) from None
        return cls(rows)

    @classmethod
    def load(cls, path: str | PathLike) -> "FrictionModel":
        with open(path, encoding="utf-8") as fh:
            return cls.from_dict(json.load(fh))

    def save(self, path: str | PathLike) -> None:
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(self.to_dict(), fh, indent=2)
            fh.write("\n")
