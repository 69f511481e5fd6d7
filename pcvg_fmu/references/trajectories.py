"""Joint-space reference trajectories.

A reference is any object with ``n_joints`` and ``evaluate(t)`` returning the
triple ``(q_ref, dq_ref, ddq_ref)`` as lists of floats of length n (plain
floats: it is called once per control tick).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, Sequence

__all__ = ["Reference", "PaperTwoLinkReference", "CosineReference", "HoldReference", "ExpressionReference",
           "TableReference", "compile_expression", "ShiftedReference", "DelayedReference"]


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


# ------------------------------------------------------------ user-given references
_ALLOWED_NAMES = {name: getattr(math, name) for name in (
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp", "log", "log10",
    "sqrt", "pi", "e", "fabs", "floor", "ceil", "copysign", "hypot", "radians", "degrees", "inf", "nan")}
_ALLOWED_NAMES.update(abs=abs, min=min, max=max)
#: Step of the central differences that give dq_ref and ddq_ref of an expression without them.
EXPRESSION_DIFF_STEP = 1e-4


def compile_expression(text: str):
    """Compile ``text`` (a function of ``t`` with math functions) into a callable ``f(t)``.

    Only arithmetic, numbers, ``t`` and the functions of :mod:`math` listed in
    ``_ALLOWED_NAMES`` are accepted: anything else is a ValueError.
    """
    import ast

    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"reference expression {text!r}: {exc.msg}") from None
    allowed_nodes = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Call, ast.Name, ast.Load, ast.Constant,
                     ast.operator, ast.unaryop, ast.IfExp, ast.Compare, ast.cmpop)
    for node in ast.walk(tree):
        if not isinstance(node, allowed_nodes):
            raise ValueError(f"reference expression {text!r}: {type(node).__name__} is not allowed")
        if isinstance(node, ast.Name) and node.id != "t" and node.id not in _ALLOWED_NAMES:
            raise ValueError(f"reference expression {text!r}: unknown name {node.id!r} (use t and math functions)")
        if isinstance(node, ast.Constant) and not isinstance(node.value, (int, float)):
            raise ValueError(f"reference expression {text!r}: only numbers are allowed as constants")
    code = compile(tree, "<reference>", "eval")

    def f(t: float) -> float:
        try:
            return float(eval(code, {"__builtins__": {}}, {**_ALLOWED_NAMES, "t": t}))
        except (ArithmeticError, ValueError, TypeError) as exc:
            raise ValueError(f"reference expression {text!r} at t = {t:g} s: {exc}") from None

    f(0.0)
    return f


class ExpressionReference:
    """q_ref[i](t) given as text, e.g. ``"(1 - exp(-0.05*t)) * sin(pi*t)"``.

    ``dq`` and ``ddq`` may be given as expressions too; otherwise they are
    central differences of ``q`` with step ``EXPRESSION_DIFF_STEP`` (errors of
    order 1e-9 and 1e-5 of the signal's third and fourth derivatives).
    """

    def __init__(self, q: Sequence[str], dq: Sequence[str] | None = None, ddq: Sequence[str] | None = None):
        self.n_joints = len(q)
        self._q = [compile_expression(s) for s in q]
        self._dq = [compile_expression(s) for s in dq] if dq else None
        self._ddq = [compile_expression(s) for s in ddq] if ddq else None
        for name, given in (("dq", dq), ("ddq", ddq)):
            if given and len(given) != self.n_joints:
                raise ValueError(f"reference: {len(given)} {name} expressions for {self.n_joints} joints")

    def evaluate(self, t):
        h = EXPRESSION_DIFF_STEP
        q = [f(t) for f in self._q]
        if self._dq:
            dq = [f(t) for f in self._dq]
        else:
            dq = [(f(t + h) - f(t - h)) / (2 * h) for f in self._q]
        if self._ddq:
            ddq = [f(t) for f in self._ddq]
        else:
            ddq = [(f(t + h) - 2 * qi + f(t - h)) / (h * h) for f, qi in zip(self._q, q)]
        return q, dq, ddq


class TableReference:
    """A reference from samples: columns ``time``/``t`` and ``q_ref[i]`` (optionally ``dq_ref[i]``, ``ddq_ref[i]``).

    Between samples q_ref follows a cubic spline (scipy); missing derivatives are
    the spline's.
    """

    def __init__(self, t, q, dq=None, ddq=None):
        import numpy as np
        from scipy.interpolate import CubicSpline

        t = np.asarray(t, dtype=float)
        q = np.atleast_2d(np.asarray(q, dtype=float).T).T
        if t.ndim != 1 or t.size < 4 or not np.all(np.diff(t) > 0):
            raise ValueError("reference table: time must be strictly increasing with at least 4 samples")
        if not np.all(np.isfinite(q)):
            raise ValueError("reference table: q_ref has non-finite values")
        self.n_joints = q.shape[1]
        self._spline = CubicSpline(t, q, axis=0)
        self._dq = CubicSpline(t, dq, axis=0) if dq is not None else self._spline.derivative(1)
        self._ddq = CubicSpline(t, ddq, axis=0) if ddq is not None else (
            self._dq.derivative(1) if dq is not None else self._spline.derivative(2))
        self.t_end = float(t[-1])

    @classmethod
    def from_csv(cls, path) -> "TableReference":
        import numpy as np

        data = np.genfromtxt(path, delimiter=",", names=True, deletechars="", dtype=float)
        names = data.dtype.names or ()
        tcol = "time" if "time" in names else ("t" if "t" in names else None)
        qcols = sorted((c for c in names if c.startswith("q_ref[")), key=lambda c: int(c[6:-1]))
        if tcol is None or not qcols:
            raise ValueError(f"{path}: expected columns 'time' (or 't') and 'q_ref[1]', ...; found {', '.join(names)}")
        n = len(qcols)
        get = (lambda base: np.column_stack([data[f"{base}[{i}]"] for i in range(1, n + 1)])
               if all(f"{base}[{i}]" in names for i in range(1, n + 1)) else None)
        return cls(data[tcol], get("q_ref"), get("dq_ref"), get("ddq_ref"))

    def evaluate(self, t):
        return (self._spline(t).tolist(), self._dq(t).tolist(), self._ddq(t).tolist())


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
