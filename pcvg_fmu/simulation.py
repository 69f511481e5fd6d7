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

from .core.friction import FrictionModel
from .progress import null_progress

__all__ = ["ClosedLoopResult", "run_closed_loop", "lumped_uncertainty", "write_csv", "with_columns",
           "with_lumped_uncertainty", "with_replayed_observer"]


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
    from .io import atomic_open

    with atomic_open(path) as fh:
        fh.write(",".join(f'"{n}"' if "[" in n else n for n in data.dtype.names) + "\n")
        table = np.column_stack([data[n].astype(float) for n in data.dtype.names])
        np.savetxt(fh, table, delimiter=",", fmt="%.17g")


def run_closed_loop(controller, plant, reference, duration: float, *, progress=None,
                    label: str | None = None) -> ClosedLoopResult:
    """Simulate ``duration`` seconds at the controller's sample period.

    Parameters
    ----------
    controller : pcvg_fmu.core.controllers.Controller
    plant : object with ``q``, ``dq``, ``step(tau, dt)`` and optionally ``acceleration_now(tau)``
    reference : pcvg_fmu.references.trajectories.Reference
    duration : float
        Samples at t = 0, Ts, ..., duration - Ts: each row is one full sample
        (controller step, then the plant over [t, t + Ts]), as in the FMU
        co-simulation, whose rows are its communication points before the stop time.
    progress : callable(total, label) -> context manager with ``update(done)``, optional
    """
    n = controller.n_joints
    ts = controller.params.sample_period
    steps = int(round(duration / ts))
    if steps < 1:
        raise ValueError(f"duration = {duration}: must be at least one sample period ({ts})")
    has_acc = hasattr(plant, "acceleration_now")
    sig_names = [s for s in controller.SIGNALS]
    names = ["time"]
    for base in ["q", "dq", "q_ref", "dq_ref", "ddq_ref"] + sig_names + (["ddq"] if has_acc else []):
        names += [f"{base}[{j + 1}]" for j in range(n)]
    rows = np.empty((steps, len(names)))
    progress = progress or null_progress
    with progress(steps, label or f"{controller.name}: {duration:g} s closed loop") as bar:
        for k in range(steps):
            t = k * ts
            q = plant.q
            dq = plant.dq
            q_ref, dq_ref, ddq_ref = reference.evaluate(t)
            row = [t, *q, *dq, *q_ref, *dq_ref, *ddq_ref]
            tau = controller.step(t, q, q_ref, dq_ref, ddq_ref)
            for sname in sig_names:
                row += controller.signals[sname]
            if has_acc:
                row += plant.acceleration_now(tau)
            rows[k] = row
            plant.step(tau, ts)
            if not k % 100:
                bar.update(k)
    data = _structured(rows, names)
    return ClosedLoopResult(data, controller.name, n, ts, {"duration": duration})


def with_columns(result: ClosedLoopResult, columns: dict) -> ClosedLoopResult:
    """A copy of ``result`` with extra columns (name -> array of length T)."""
    from numpy.lib import recfunctions as rfn

    names = [c for c in columns if c not in result.names()]
    data = rfn.append_fields(result.data, names, [np.asarray(columns[c], dtype=float) for c in names],
                             usemask=False) if names else result.data
    return ClosedLoopResult(data, result.controller, result.n_joints, result.sample_period, dict(result.meta))


def with_lumped_uncertainty(result: ClosedLoopResult, b0, friction: FrictionModel | None) -> ClosedLoopResult:
    """Add ``f[i]``, the true lumped uncertainty (3), from the recorded ddq, dq and tau."""
    f = lumped_uncertainty(result.column("ddq"), result.column("dq"), result.column("tau"), b0, friction)
    return with_columns(result, {f"f[{j + 1}]": f[:, j] for j in range(result.n_joints)})


def with_replayed_observer(result: ClosedLoopResult, name: str, observer) -> ClosedLoopResult:
    """Feed ``observer`` the run's measured q and applied tau, sample by sample; add its estimates.

    The columns ``<name>_x1_hat[i]`` etc. hold the estimate at each sample
    before its update, as the controllers' own ``x*_hat`` signals do.
    """
    t, q, tau = result.data["time"], result.column("q"), result.column("tau")
    est = np.empty((t.size, 3, result.n_joints))
    observer.reset()
    for k in range(t.size):
        est[k] = (observer.x1, observer.x2, observer.x3)
        observer.update(float(t[k]), q[k].tolist(), tau[k].tolist())
    cols = {}
    for s, base in enumerate(("x1_hat", "x2_hat", "x3_hat")):
        for j in range(result.n_joints):
            cols[f"{name}_{base}[{j + 1}]"] = est[:, s, j]
    return with_columns(result, cols)


def _structured(rows: np.ndarray, names) -> np.ndarray:
    dtype = np.dtype([(name, float) for name in names])
    out = np.empty(rows.shape[0], dtype=dtype)
    for j, name in enumerate(names):
        out[name] = rows[:, j]
    return out
