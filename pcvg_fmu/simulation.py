"""Pure-Python closed loop: a discrete controller at 1/Ts with zero-order hold on a plant.

This is the reference that the FMU co-simulation is checked against, so its
order of operations is the FMU contract's: at each sample t_k = k Ts the
controller reads q(t_k) and the reference at t_k and computes tau_k; the plant
then integrates [t_k, t_k + Ts] holding tau_k.

A plant is any object with ``q`` (list), ``step(tau, dt)`` and optionally
``acceleration_now(tau)`` (to score observers against the true lumped
uncertainty f of eq. (3)).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .friction import FrictionModel
from .observer import friction_and_slope
from .progress import null_progress

__all__ = ["ClosedLoopResult", "run_closed_loop", "lumped_uncertainty", "write_csv"]


def lumped_uncertainty(ddq, dq, tau, b0, friction: FrictionModel | None):
    """True f of eq. (3) from the true state: f = ddq + b0 (Ff(dq) - tau)."""
    ddq, dq, tau, b0 = (np.asarray(a, dtype=float) for a in (ddq, dq, tau, b0))
    ff = friction(dq) if friction is not None else 0.0
    return ddq + b0 * (ff - tau)


@dataclass
class ClosedLoopResult:
    """Time series of a closed-loop run: a numpy structured array ``data`` (time + named columns)."""

    data: np.ndarray
    controller: str
    n_joints: int
    sample_period: float
    meta: dict = field(default_factory=dict)

    def column(self, name: str, joint: int | None = None) -> np.ndarray:
        """``column("q", 1)`` is ``data["q[1]"]``; ``column("q")`` stacks all joints as (T, n)."""
        if joint is not None:
            return self.data[f"{name}[{joint}]"]
        return np.column_stack([self.data[f"{name}[{j + 1}]"] for j in range(self.n_joints)])

    def names(self) -> tuple[str, ...]:
        return self.data.dtype.names

    def to_csv(self, path) -> None:
        write_csv(self.data, path)


def write_csv(data: np.ndarray, path) -> None:
    """Write a structured array as CSV with a header row (the layout fmpy writes results in)."""
    import os
    import tempfile

    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".partial")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(",".join(f'"{n}"' if "[" in n else n for n in data.dtype.names) + "\n")
            table = np.column_stack([data[n].astype(float) for n in data.dtype.names])
            np.savetxt(fh, table, delimiter=",", fmt="%.17g")
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def run_closed_loop(controller, plant, reference, duration: float, *, extra_observers=(),
                    b0=None, nominal_friction: FrictionModel | None = None, progress=None,
                    label: str | None = None) -> ClosedLoopResult:
    """Simulate ``duration`` seconds at the controller's sample period.

    Parameters
    ----------
    controller : pcvg_fmu.controllers.Controller
    plant : object with ``q``, ``dq``, ``step(tau, dt)`` and optionally ``acceleration_now(tau)``
    reference : pcvg_fmu.trajectories.Reference
    duration : float
        Samples at t = 0, Ts, ..., up to and including ``duration``.
    extra_observers : sequence of (name, ExtendedStateObserver)
        Observers fed the same measurement and applied torque as the
        controller (e.g. a constant-gain LESO beside the VGFESO); their
        estimates are recorded as ``<name>_x1_hat[i]`` etc.
    b0, nominal_friction :
        Define the lumped uncertainty ``f[i]`` (eq. 3) recorded from the true
        state; default: the controller's own b0 and friction model.
    progress : callable(total, label) -> context manager with ``update(done)``, optional
    """
    n = controller.n_joints
    ts = controller.params.sample_period
    steps = int(round(duration / ts))
    if steps < 1:
        raise ValueError(f"duration = {duration}: must be at least one sample period ({ts})")
    b0 = list(b0 if b0 is not None else getattr(controller.params, "b0", [1.0] * n))
    if nominal_friction is None:
        nominal_friction = getattr(controller.params, "friction", None)
    has_acc = hasattr(plant, "acceleration_now")
    sig_names = [s for s in controller.SIGNALS]
    names = ["time"]
    for base in ["q", "dq", "q_ref", "dq_ref", "ddq_ref"] + sig_names + (["ddq", "f"] if has_acc else []):
        names += [f"{base}[{j + 1}]" for j in range(n)]
    for oname, _ in extra_observers:
        for base in ("x1_hat", "x2_hat", "x3_hat"):
            names += [f"{oname}_{base}[{j + 1}]" for j in range(n)]
    rows = np.empty((steps + 1, len(names)))
    gf = nominal_friction.rows() if nominal_friction is not None else None
    progress = progress or null_progress
    with progress(steps, label or f"{controller.name}: {duration:g} s closed loop") as bar:
        for k in range(steps + 1):
            t = k * ts
            q = plant.q
            dq = plant.dq
            q_ref, dq_ref, ddq_ref = reference.evaluate(t)
            row = [t, *q, *dq, *q_ref, *dq_ref, *ddq_ref]
            extra_rows = []
            for _, obs in extra_observers:
                extra_rows += [*obs.x1, *obs.x2, *obs.x3]
            tau = controller.step(t, q, q_ref, dq_ref, ddq_ref)
            for sname in sig_names:
                row += controller.signals[sname]
            if has_acc:
                ddq = plant.acceleration_now(tau)
                ff = [friction_and_slope(v, g)[0] for v, g in zip(dq, gf)] if gf else [0.0] * n
                row += ddq
                row += [a + b * (c - u) for a, b, c, u in zip(ddq, b0, ff, tau)]
            for _, obs in extra_observers:
                obs.update(t, q, tau)
            rows[k] = row + extra_rows
            if k < steps:
                plant.step(tau, ts)
            if not k % 100:
                bar.update(k)
    data = _structured(rows, names)
    return ClosedLoopResult(data, controller.name, n, ts, {"duration": duration})


def _structured(rows: np.ndarray, names) -> np.ndarray:
    dtype = np.dtype([(name, float) for name in names])
    out = np.empty(rows.shape[0], dtype=dtype)
    for j, name in enumerate(names):
        out[name] = rows[:, j]
    return out
