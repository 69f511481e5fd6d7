"""Fixed-step integrators on plain Python floats.

The arm models here are small (4 to 12 states) and are stepped tens of
thousands of times per simulated second, so the states are tuples of floats:
numpy's per-call overhead would dominate at this size.

A derivative function has the signature ``f(t, x) -> sequence of floats``.
"""
from __future__ import annotations

import math

__all__ = ["rk4_step", "heun_step", "integrate", "METHODS", "substep_count"]


def rk4_step(f, t, x, h):
    """One classical fourth-order Runge-Kutta step of size ``h``."""
    k1 = f(t, x)
    k2 = f(t + 0.5 * h, [a + 0.5 * h * b for a, b in zip(x, k1)])
    k3 = f(t + 0.5 * h, [a + 0.5 * h * b for a, b in zip(x, k2)])
    k4 = f(t + h, [a + h * b for a, b in zip(x, k3)])
    s = h / 6.0
    return [a + s * (b + 2.0 * (c + d) + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)]


def heun_step(f, t, x, h):
    """One second-order Heun (explicit trapezoidal) step of size ``h``.

    Used as the independent second method when checking the RK4 results.
    """
    k1 = f(t, x)
    k2 = f(t + h, [a + h * b for a, b in zip(x, k1)])
    s = 0.5 * h
    return [a + s * (b + c) for a, b, c in zip(x, k1, k2)]


METHODS = {"rk4": rk4_step, "heun": heun_step}


def substep_count(dt: float, max_substep: float) -> int:
    """Number of equal substeps of at most ``max_substep`` that cover ``dt``.

    A relative slack of 1e-9 keeps 1e-3 / 5e-5 at 20 rather than 21.
    """
    return max(1, math.ceil(dt / max_substep * (1.0 - 1e-9)))


def integrate(f, t, x, dt, max_substep, method="rk4"):
    """Advance ``x`` from ``t`` to ``t + dt`` with equal substeps <= ``max_substep``.

    Returns the new state as a list of floats.
    """
    step = METHODS[method]
    n = substep_count(dt, max_substep)
    h = dt / n
    for i in range(n):
        x = step(f, t + i * h, x, h)
    return x
