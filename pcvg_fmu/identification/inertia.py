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

The pulses are also a linearity check.  Between two consecutive amplitudes of one sign the intercept
cancels, so each such step gives its own estimate of column j of M^-1 (four of them with +-1, 2, 3 x):
``pulse_spread[j]`` is the largest distance of one of their diagonal entries (M^-1)_jj, the joint's own
response that b0 rests on, from the final one, relative to it (the off-diagonal entries are small
differences of the other joints' motion and carry their friction's non-linearity: on our Elfin3 they
differ by up to 7 % between steps while the diagonal agrees within 0.3 %).  A
rigid body's response is linear in the amplitude, so on a sound experiment the four agree; a plant that
is not returned to rest between pulses (they pile up), a saturating drive or a stiction-bound joint makes
them disagree.  ``step_inertia[j]`` lists the apparent inertias 1 / (M^-1)_jj of the four steps.
"""
from __future__ import annotations

import numpy as np

__all__ = ["inertia_from_pulses", "PULSE_SPREAD_TOLERANCE"]

#: Largest ``pulse_spread`` (relative) at which the pulses are taken to agree and b0 is trusted.  A rigid
#: body's response is linear in the amplitude; what the short pulses add on a sound plant (the pose and the
#: Coriolis terms moving a little during the pulse, friction changing with the speed) stays below 1 %.
#: Measured 2026-12-19 (2 ms pulses of 20 % of the effort limit, the start pose and random poses in
#: +-1.5 rad): TwoLinkArm and its _fmi2 twin at most 0.13 %, Elfin3Arm and its _fmi2 twin at most 0.70 %
#: (joint 5), 7x inside.  A plant whose pulses pile up (not returned to rest between them: the steps are
#: 2 and 3 x the true response, 2.5 x fitted) gives 20 %, a drive saturating at 1.5 x the base pulse 51 %:
#: 4x and 10x outside.  (The _fmi3 twins cannot run in our FMI 2 master.)
PULSE_SPREAD_TOLERANCE = 0.05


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
    negative pulses), ``pulse_spread`` (per joint: the largest relative distance of a step's (M^-1)_jj
    from the final one, see the module docstring), ``step_inertia`` (per joint: 1 / (M^-1)_jj of each step,
    positive steps first, in order of amplitude) and ``step_labels`` (per joint: the steps, e.g. "+1>+2").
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
    spread = np.empty(n)
    step_inertia, step_labels = [], []
    for j in range(n):
        cols, steps, labels = [], [], []
        for sign in (1.0, -1.0):
            pick = np.sign(a[j]) == sign
            if pick.sum() < 2:
                raise ValueError(f"joint {j + 1}: at least two pulses of each sign are needed")
            x = a[j, pick]
            design = np.column_stack([x, np.ones_like(x)])
            coef, *_ = np.linalg.lstsq(design, y[j, pick], rcond=None)
            cols.append(coef[0] / duration)
            order = np.argsort(np.abs(x))
            xs, ys = x[order], y[j, pick][order]
            base = np.min(np.abs(xs))
            for k in range(len(xs) - 1):
                steps.append((ys[k + 1] - ys[k]) / ((xs[k + 1] - xs[k]) * duration))
                labels.append(f"{xs[k] / base:+.3g}>{xs[k + 1] / base:+.3g}")
        minv[:, j] = 0.5 * (cols[0] + cols[1])
        scale = max(np.linalg.norm(minv[:, j]), 1e-300)
        mismatch[j] = np.linalg.norm(cols[0] - cols[1]) / scale
        spread[j] = max(abs(c[j] - minv[j, j]) for c in steps) / max(abs(minv[j, j]), 1e-300)
        step_inertia.append([1.0 / c[j] if c[j] != 0 else float("inf") for c in steps])
        step_labels.append(labels)
    minv = 0.5 * (minv + minv.T)
    m = np.linalg.inv(minv)
    diag = np.diag(m).copy()
    if np.any(diag <= 0):
        raise ValueError("the estimated mass matrix has a non-positive diagonal: the pulses did not move the "
                         "arm as a rigid body would (too small against friction, or too long)")
    return {"M": m, "M_diag": diag, "Minv": minv, "b0": 1.0 / diag, "sign_mismatch": mismatch,
            "pulse_spread": spread, "step_inertia": step_inertia, "step_labels": step_labels}
