"""`pcvg experiment friction`: constant-velocity runs on a plant FMU (the paper's Section 5.2 procedure).

The joint under test follows a position ramp (ramp the speed up to +v, hold it over a position span, ramp
down; then the same span back at -v, so that both directions cross the same angles) under a PID position
loop with velocity and acceleration feed-forward; the other joints hold their start positions under the
same kind of loop.  Tracking the ramp's *position* is what makes the runs usable under gravity and on a
real drive: the integral term settles on the steady torque F(v) + G(q) whatever the load, the mean speed
over a hold is the commanded one exactly (no drift, the same error both ways), and a pose-dependent load
(gravity, position-periodic torque ripple) is the same function of the angle in both directions, so that
:func:`~pcvg_fmu.identification.segmentation.friction_map` cancels it by pairing the two passes.

Gains: every joint's loop places the three closed-loop poles of a rigid joint of inertia ``M_ii`` at
``-bandwidth`` (``kp = 3 M w^2``, ``ki = M w^3``, ``kd = 3 M w``).  ``M_ii`` is measured on the plant by
torque pulses (:func:`~pcvg_fmu.identification.inertia_experiment.identify_inertia`) unless given: a
2 ms pulse sees the inertia that the loop sees at high frequency (on an elastic joint, the motor's), so
the same design is stable on a 0.05 kg m^2 wrist, a 0.7 kg m^2 shoulder and a joint behind a compliant
gear with a step of measurement latency.  One gain for every joint is not: the 200 N m s/rad derivative
gain that damps a shoulder makes a 0.05 kg m^2 wrist oscillate at half the sampling rate in a 1 kHz loop
(``kd h / M > 2``), and that oscillation shakes the tested joint through the mass matrix.

The log is the CSV that :func:`pcvg_fmu.identification.identify_friction` reads: columns ``t``, ``q``,
``tau`` (the tested joint) and ``v_ref`` (its commanded speed, from which the constant-velocity segments
are taken).  The plant is never rewound: each experiment is one continuous run on a fresh instance
(experiments that do return a plant to its start use :mod:`pcvg_fmu.fmi.rewind`).
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..fmi.master import Cosimulation

__all__ = ["FrictionExperiment", "run_friction_experiment", "velocity_profile", "loop_gains",
           "DEFAULT_BANDWIDTH"]

#: Closed-loop bandwidth of the experiment's position loops (rad/s): the triple pole of each rigid joint.
#: 80 rad/s rejects a torque ripple of two thirds of the Coulomb torque to a few per cent of the speed
#: at 0.03 rad/s and keeps ``kd h / M`` at 0.24 in a 1 kHz loop (stable with a step of latency).
DEFAULT_BANDWIDTH = 80.0


def _per_joint_or_none(value):
    if value is None or isinstance(value, (int, float)):
        return None if value is None else float(value)
    return tuple(float(x) for x in value)


@dataclass(frozen=True)
class FrictionExperiment:
    """Settings of the constant-velocity runs.

    Speeds in rad/s (positive; each is run in both directions), ``hold``
    seconds at constant speed (the span is ``v * hold``, at least
    ``min_span``), ``ramp`` seconds to reach the speed, ``dwell`` seconds at
    rest between runs.  The loops: ``bandwidth`` (rad/s) and the joints'
    inertias ``inertia`` (kg m^2, one per joint; ``None``: measured on the
    plant by torque pulses first) give every joint's PID gains
    (:func:`loop_gains`); ``kp``, ``ki``, ``kd`` (N m/rad, N m/(rad s),
    N m s/rad: one number for every joint, or one per joint) replace them
    where given.
    """

    velocities: tuple
    hold: float = 2.0
    ramp: float = 0.3
    dwell: float = 0.3
    min_span: float = 0.0
    bandwidth: float = DEFAULT_BANDWIDTH
    inertia: tuple | None = None
    kp: float | tuple | None = None
    ki: float | tuple | None = None
    kd: float | tuple | None = None
    step_size: float = 1e-3

    def __post_init__(self):
        v = tuple(float(x) for x in self.velocities)
        if len(v) < 1 or not all(math.isfinite(x) and x > 0 for x in v):
            raise ValueError(f"velocities = {self.velocities}: give one or more finite speeds > 0 (rad/s)")
        object.__setattr__(self, "velocities", v)
        for name in ("kp", "ki", "kd", "inertia"):
            object.__setattr__(self, name, _per_joint_or_none(getattr(self, name)))
        if isinstance(self.inertia, float):
            raise ValueError(f"inertia = {self.inertia}: one inertia per joint (a sequence), or None")
        if self.inertia is not None and not all(math.isfinite(m) and m > 0 for m in self.inertia):
            raise ValueError(f"inertia = {self.inertia}: every M_ii must be finite and > 0 (kg m^2)")
        for name in ("hold", "ramp", "step_size", "bandwidth"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ValueError(f"{name} = {getattr(self, name)}: must be a finite number > 0")
        for name in ("dwell", "min_span"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"{name} = {getattr(self, name)!r}: must be a finite number >= 0")


def loop_gains(exp: FrictionExperiment, inertia, n: int) -> dict:
    """``{"kp": [...], "ki": [...], "kd": [...]}`` of the ``n`` joints: poles at -bandwidth for each
    ``inertia[i]``, then ``exp.kp`` / ``ki`` / ``kd`` where given."""
    w = exp.bandwidth
    m = [float(x) for x in inertia] if inertia is not None else None
    gains = {}
    for name, factor in (("kp", 3.0 * w * w), ("ki", w ** 3), ("kd", 3.0 * w)):
        given = getattr(exp, name)
        if given is None:
            if m is None:
                raise ValueError(f"{name}: give the joints' inertias or the gain itself")
            g = [factor * mi for mi in m]
        else:
            g = [given] * n if isinstance(given, float) else list(given)
        if len(g) != n:
            raise ValueError(f"{name}: one number, or one per joint ({n}); got {len(g)}")
        gains[name] = g
    if m is not None and len(m) != n:
        raise ValueError(f"inertia: one per joint ({n}); got {len(m)}")
    return gains


def velocity_profile(exp: FrictionExperiment):
    """Piecewise-linear velocity reference: a list of (t_start, t_end, v_start, v_end) segments and the end time."""
    segs, t = [], 0.0

    def add(duration, v0, v1):
        nonlocal t
        if duration > 0:
            segs.append((t, t + duration, v0, v1))
            t += duration

    add(exp.dwell, 0.0, 0.0)
    for v in exp.velocities:
        hold = max(exp.hold, exp.min_span / v)
        for direction in (1.0, -1.0):
            add(exp.ramp, 0.0, direction * v)
            add(hold, direction * v, direction * v)
            add(exp.ramp, direction * v, 0.0)
            add(exp.dwell, 0.0, 0.0)
    return segs, t


class _Reference:
    """(position offset, velocity, acceleration) of a profile at ``t``: v is piecewise linear, so the
    position is its exact integral."""

    def __init__(self, segs):
        self.segs, self.ends, self.q0, q = segs, [s[1] for s in segs], [], 0.0
        for t0, t1, v0, v1 in segs:
            self.q0.append(q)
            q += 0.5 * (v0 + v1) * (t1 - t0)
        self.q_end = q

    def __call__(self, t):
        k = bisect.bisect_right(self.ends, t)
        if k >= len(self.segs):
            return self.q_end, 0.0, 0.0
        t0, t1, v0, v1 = self.segs[k]
        a = (v1 - v0) / (t1 - t0)
        s = max(t - t0, 0.0)
        return self.q0[k] + v0 * s + 0.5 * a * s * s, v0 + a * s, a


class _JointLoops:
    """The experiment's controller as a Python block: PID position loops, the tested joint on the ramp."""

    def __init__(self, segs, j, n, h, gains, inertia):
        self.ref, self.j, self.n, self.h = _Reference(segs), j, n, h
        self.hold = [0.0] * n
        self.integ = [0.0] * n
        self.kp, self.ki, self.kd = gains["kp"], gains["ki"], gains["kd"]
        self.m = float(inertia[j]) if inertia is not None else 0.0

    def __call__(self, t, y):
        n, h, integ = self.n, self.h, self.integ
        q, dq = y[:n], y[n:]
        tau = [0.0] * n
        for i in range(n):
            if i == self.j:
                offset, v, a = self.ref(t)
                err, derr, ff = self.hold[i] + offset - q[i], v - dq[i], self.m * a
            else:
                err, derr, ff = self.hold[i] - q[i], -dq[i], 0.0
            integ[i] += err * h
            tau[i] = self.kp[i] * err + self.ki[i] * integ[i] + self.kd[i] * derr + ff
        return tau


def run_friction_experiment(plant_fmu, joint: int, exp: FrictionExperiment, out_csv=None,
                            plant_values: dict | None = None, progress=None) -> dict:
    """Run the experiment on ``plant_fmu``; returns ``{"t", "q", "tau", "dq", "v_ref", "inertia", "gains"}``
    and writes ``out_csv`` (``t, q, tau, v_ref``)."""
    from fmpy import read_model_description

    md = read_model_description(str(plant_fmu))
    names = {v.name for v in md.modelVariables}
    n = sum(1 for v in md.modelVariables if v.causality == "output" and v.name.startswith("q["))
    if not all(f"{b}[{i}]" in names for b in ("q", "dq", "tau") for i in range(1, n + 1)) or n == 0:
        raise ValueError(f"{plant_fmu}: a plant FMU needs inputs tau[i] and outputs q[i], dq[i]")
    if not 1 <= joint <= n:
        raise ValueError(f"--joint {joint}: the plant has joints 1..{n}")
    inertia = exp.inertia
    if inertia is None and None in (exp.kp, exp.ki, exp.kd):
        from .inertia_experiment import identify_inertia

        inertia = tuple(float(x) for x in identify_inertia(plant_fmu, plant_values=plant_values,
                                                           check=False)["M_diag"])
        if not all(math.isfinite(x) and x > 0 for x in inertia):
            raise ValueError(f"{plant_fmu}: the torque pulses gave inertias {inertia}: give the experiment "
                             "its inertias or gains")
    if inertia is not None and len(inertia) != n:
        raise ValueError(f"inertia: one per joint ({n}); got {len(inertia)}")
    gains = loop_gains(exp, inertia, n)
    segs, duration = velocity_profile(exp)
    h = exp.step_size
    with Cosimulation(h) as sim:
        sim.add_fmu("plant", plant_fmu, plant_values)
        loops = _JointLoops(segs, joint - 1, n, h, gains, inertia)
        sim.add_block("loop", loops,
                              inputs=[f"{b}[{i}]" for b in ("q", "dq") for i in range(1, n + 1)],
                              outputs=[f"tau[{i}]" for i in range(1, n + 1)])
        for b in ("q", "dq"):
            for i in range(1, n + 1):
                sim.connect(f"plant.{b}[{i}]", f"loop.{b}[{i}]")
        for i in range(1, n + 1):
            sim.connect(f"loop.tau[{i}]", f"plant.tau[{i}]")
        sim.record([f"plant.q[{joint}]", f"plant.dq[{joint}]", f"loop.tau[{joint}]"])
        sim.initialize()
        loops.hold = sim.get("plant", [f"q[{i}]" for i in range(1, n + 1)])
        data = sim.run(duration, progress=progress, label=f"friction experiment, joint {joint}")
    t = np.asarray(data["time"], dtype=float)
    log = {"t": t, "q": data[f"plant.q[{joint}]"], "dq": data[f"plant.dq[{joint}]"],
           "tau": data[f"loop.tau[{joint}]"], "v_ref": np.array([loops.ref(x)[1] for x in t]),
           "inertia": None if inertia is None else list(inertia), "gains": gains}
    if out_csv is not None:
        from ..simulation import write_csv

        table = np.empty(t.size, dtype=[("t", float), ("q", float), ("tau", float), ("v_ref", float)])
        for c in ("t", "q", "tau", "v_ref"):
            table[c] = log[c]
        Path(out_csv).parent.mkdir(parents=True, exist_ok=True)
        write_csv(table, out_csv)
    return log
