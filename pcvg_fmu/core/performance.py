"""Prescribed performance function (5) and error transformation (7)-(9).

    mu(t)  = (mu0 - mu_inf) exp(-l t) + mu_inf                          (5)
    -rho1 mu < e < rho2 mu                                              (4)
    S(z)   = (rho2 e^z - rho1 e^-z) / (e^z + e^-z),   e = mu S(z)       (7)
    z      = 0.5 ln((lam + rho1) / (rho2 - lam)),     lam = e / mu      (8)
    r      = (1 / (2 mu)) [1 / (lam + rho1) - 1 / (lam - rho2)] = dz/de (9)

Outside the funnel z is undefined.  :func:`error_transform` then clips
``lam`` to just inside (``FUNNEL_MARGIN`` of the funnel's width from its
edge), reports the sample as outside, and never returns NaN.

The array functions below serve analysis and plotting; the controllers use the
scalar kernel :func:`transform_scalar` (plain floats, no numpy per tick).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["FUNNEL_MARGIN", "performance_function", "error_transform", "inverse_transform",
           "transform_scalar"]

#: Distance from the funnel's edge, as a fraction of its width rho1 + rho2,
#: at which an outside error is clipped before the transform.
FUNNEL_MARGIN = 1e-3


def performance_function(t, mu0, mu_inf, l):
    """mu(t) of eq. (5) and its time derivative.

    Plain numpy broadcasting: pass ``t`` of shape (T, 1) and per-joint
    parameters of shape (n,) for a (T, n) table.

    Returns
    -------
    mu, dmu : ndarray
    """
    l = np.asarray(l, dtype=float)
    decay = (np.asarray(mu0, dtype=float) - mu_inf) * np.exp(-l * np.asarray(t, dtype=float))
    return decay + mu_inf, -l * decay


def error_transform(e, mu, rho1, rho2):
    """z (8) and r = dz/de (9) for errors ``e`` and bounds ``mu`` (arrays).

    Returns
    -------
    z, r : ndarray
    inside : ndarray of bool
        True where -rho1 mu < e < rho2 mu held; elsewhere ``lam`` was clipped.
    """
    e, mu = np.asarray(e, dtype=float), np.asarray(mu, dtype=float)
    rho1, rho2 = np.asarray(rho1, dtype=float), np.asarray(rho2, dtype=float)
    lam = e / mu
    margin = FUNNEL_MARGIN * (rho1 + rho2)
    inside = (lam > -rho1) & (lam < rho2)
    lam = np.where(inside, lam, np.clip(lam, -rho1 + margin, rho2 - margin))
    z = 0.5 * np.log((lam + rho1) / (rho2 - lam))
    r = (0.5 / mu) * (1.0 / (lam + rho1) - 1.0 / (lam - rho2))
    return z, r, inside


def inverse_transform(z, mu, rho1, rho2):
    """e = mu S(z), eq. (7): the exact inverse of (8)."""
    z = np.asarray(z, dtype=float)
    ez, emz = np.exp(z), np.exp(-z)
    return np.asarray(mu) * (rho2 * ez - rho1 * emz) / (ez + emz)


def transform_scalar(e, mu, rho1, rho2):
    """Scalar (8)-(9): returns ``(z, r, inside)`` for one joint (plain floats)."""
    lam = e / mu
    inside = -rho1 < lam < rho2
    if not inside:
        margin = FUNNEL_MARGIN * (rho1 + rho2)
        lam = min(max(lam, -rho1 + margin), rho2 - margin)
    a, b = lam + rho1, rho2 - lam
    return 0.5 * math.log(a / b), (0.5 / mu) * (1.0 / a + 1.0 / b), inside
