"""The mass matrix at a pose from torque pulses: the estimation (pure numerics, no FMU).

At rest at a pose q0, a torque pulse of amplitude a on joint j for a short time T changes the joint
velocities by

    dq(T) ~= M(q0)^-1 (a e_j - G(q0) - F) T           (Coriolis terms vanish at rest, q barely moves)

so the slope of dq(T) over the amplitude is column j of M^-1, times T.  The slope is fitted through three
amplitudes of one sign: the gravity G and the Coulomb part of the friction F, which are the same for
every amplitude of that sign once the joint moves, fall into the intercept.  The slopes of the positive
and of the negative pulses are averaged; their difference is reported as a consistency figure.  M is the
inverse of the symmetrised M^-1, and b0_i = 1 / M_ii is the decentralised input gain that the
controllers' b0 stands for.
"""
from __future__ import annotations

import numpy as np

__all__ = ["inertia_from_pulses"]


def inertia_from_pulses(amplitudes, responses, duration: float) -> dict:
    """M at the pose from pulse responses.

    Parameters
    ----------
    amplitudes : array (n, k)
        Pulse amplitudes (N m) on joint j, k of them, both signs (at least two of each sign).
    responses : array (n, k, n)
        ``responses[j, m]`` = joint velocities (rad/s) at the end of pulse m on joint j.
    duration : float
        Pulse length T (s).

    Returns
    -------
    dict with ``M`` (n x n), ``M_diag``, ``Minv`` (the symmetrised estimate), ``b0`` (1 / M_ii) and
    ``sign_mismatch`` (per joint: the relative difference of the column of M^-1 fitted on positive and on
    negative pulses).
    """
    a = np.asarray(amplitudes, dtype=float)
    y = np.asarray(responses, dtype=float)
    n = a.shape[0]
    if a.ndim != 2 or y.shape != (n, a.shape[1], n):
        raise ValueError(f"amplitudes {a.shape} and responses {y.shape} do not match (n, k) and (n, k, n)")
    if not duration > 0:
        raise ValueError(f"duration = {duration}: must be > 0")
    minv = np.empty((n, n))
    mismatch = np.empty(n)
    for j in range(n):
        cols = []
        for sign in (1.0, -1.0):
            pick = np.sign(a[j]) == sign
            if pick.sum() < 2:
                raise ValueError(f"joint {j + 1}: at least two pulses of each sign are needed")
            x = a[j, pick]
            design = np.column_stack([x, np.ones_like(x)])
            coef, *_ = np.linalg.lstsq(design, y[j, pick], rcond=None)
            cols.append(coef[0] / duration)
        minv[:, j] = 0.5 * (cols[0] + cols[1])
        mismatch[j] = np.linalg.norm(cols[0] - cols[1]) / max(np.linalg.norm(minv[:, j]), 1e-300)
    minv = 0.5 * (minv + minv.T)
    m = np.linalg.inv(minv)
    diag = np.diag(m).copy()
    if np.any(diag <= 0):
        raise ValueError("the estimated mass matrix has a non-positive diagonal: the pulses did not move the "
                         "arm as a rigid body would (too small against friction, or too long)")
    return {"M": m, "M_diag": diag, "Minv": minv, "b0": 1.0 / diag, "sign_mismatch": mismatch}
