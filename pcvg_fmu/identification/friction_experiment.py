"""`pcvg experiment friction`: constant-velocity runs on a plant FMU (the paper's Section 5.2 procedure).

The joint under test follows a velocity profile (ramp to +v, hold over a
position span, ramp down; the same span back at -v) under a PI velocity loop
on the plant's measured velocity; the other joints hold their start
positions under a PID position loop.  The applied torque and the measured
position are logged as the CSV that :func:`pcvg_fmu.identification.identify_friction`
reads (columns ``t``, ``q``, ``tau`` -- one joint).  The plant is never rewound: each experiment is one
continuous run on a fresh instance (experiments that do return a plant to its start use
:mod:`pcvg_fmu.fmi.rewind`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..fmi.master import Cosimulation

__all__ = ["FrictionExperiment", "run_friction_experiment", "velocity_profile"]


@dataclass(frozen=True)
class FrictionExperiment:
    """Settings of the constant-velocity runs.

    Speeds in rad/s (positive; each is run in both directions), ``hold``
    seconds at constant speed (the span is ``v * hold``, at least
    ``min_span``), ``ramp`` seconds to reach the speed, ``dwell`` seconds at
    rest between runs.  Velocity-loop gains ``kv`` (N m s/rad) and ``kiv``
    (N m/rad); position-loop gains of the other joints ``kp``, ``ki``, ``kd``:
    one number for every joint, or one per joint (a wrist and a shoulder
    need gains a thousand times apart).
    """

    velocities: tuple
    hold: float = 2.0
    ramp: float = 0.3
    dwell: float = 0.3
    min_span: float = 0.0
    kv: float = 300.0
    kiv: float = 3000.0
    kp: float | tuple = 3000.0
    ki: float | tuple = 3000.0
    kd: float | tuple = 200.0
    step_size: float = 1e-3

    def __post_init__(self):
        v = tuple(float(x) for x in self.velocities)
        if len(v) < 1 or not all(math.isfinite(x) and x > 0 for x in v):
            raise ValueError(f"velocities = {self.velocities}: give one or more finite speeds > 0 (rad/s)")
        object.__setattr__(self, "velocities", v)
        for name in ("kp", "ki", "kd"):
            g = getattr(self, name)
            if not isinstance(g, (int, float)):
                object.__setattr__(self, name, tuple(float(x) for x in g))
        for name in ("hold", "ramp", "step_size"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ValueError(f"{name} = {getattr(self, name)}: must be a finite number > 0")
        if not (math.isfinite(self.min_span) and self.min_span >= 0):
            raise ValueError(f"min_span = {self.min_span!r}: must be a finite number >= 0")


def velocity_profile(exp: FrictionExperiment):
    """Piecewise-linear velocity reference: a list of (t_start, t_end, v_start, v_end) segments and the end time."""
    segs, t = [], 0.0

    def add(duration, v0, v1):
        nonlocal t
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


def _v_ref(segs, t):
    for t0, t1, v0, v1 in segs:
        if t < t1:
            return v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    return 0.0


class _JointLoops:
    """The experiment's controller as a Python block: a PI velocity loop on the tested joint, PID holds on the rest."""

    def __init__(self, exp, segs, j, n, h):
        self.exp, self.segs, self.j, self.n, self.h = exp, segs, j, n, h
        self.hold = [0.0] * n
        self.integ = [0.0] * n
        per_joint = (lambda g: list(g) if isinstance(g, tuple) else [g] * n)
        self.kp, self.ki, self.kd = per_joint(exp.kp), per_joint(exp.ki), per_joint(exp.kd)
        if not len(self.kp) == len(self.ki) == len(self.kd) == n:
            raise ValueError(f"hold gains kp, ki, kd: one number, or one per joint ({n})")

    def __call__(self, t, y):
        exp, n, h, integ = self.exp, self.n, self.h, self.integ
        q, dq = y[:n], y[n:]
        tau = [0.0] * n
        for i in range(n):
            if i == self.j:
                err = _v_ref(self.segs, t) - dq[i]
                integ[i] += err * h
                tau[i] = exp.kv * err + exp.kiv * integ[i]
            else:
                err = self.hold[i] - q[i]
                integ[i] += err * h
                tau[i] = self.kp[i] * err + self.ki[i] * integ[i] - self.kd[i] * dq[i]
        return tau


def run_friction_experiment(plant_fmu, joint: int, exp: FrictionExperiment, out_csv=None,
                            plant_values: dict | None = None, progress=None) -> dict:
    """Run the experiment on ``plant_fmu``; returns ``{"t", "q", "tau", "dq"}`` arrays and writes ``out_csv``."""
    from fmpy import read_model_description

    md = read_model_description(str(plant_fmu))
    names = {v.name for v in md.modelVariables}
    n = sum(1 for v in md.modelVariables if v.causality == "output" and v.name.startswith("q["))
    if not all(f"{b}[{i}]" in names for b in ("q", "dq", "tau") for i in range(1, n + 1)) or n == 0:
        raise ValueError(f"{plant_fmu}: a plant FMU needs inputs tau[i] and outputs q[i], dq[i]")
    if not 1 <= joint <= n:
        raise ValueError(f"--joint {joint}: the plant has joints 1..{n}")
    segs, duration = velocity_profile(exp)
    h = exp.step_size
    with Cosimulation(h) as sim:
        sim.add_fmu("plant", plant_fmu, plant_values)
        loop = sim.add_block("loop", _JointLoops(exp, segs, joint - 1, n, h),
                             inputs=[f"{b}[{i}]" for b in ("q", "dq") for i in range(1, n + 1)],
                             outputs=[f"tau[{i}]" for i in range(1, n + 1)])
        for b in ("q", "dq"):
            for i in range(1, n + 1):
                sim.connect(f"plant.{b}[{i}]", f"loop.{b}[{i}]")
        for i in range(1, n + 1):
            sim.connect(f"loop.tau[{i}]", f"plant.tau[{i}]")
        sim.record([f"plant.q[{joint}]", f"plant.dq[{joint}]", f"loop.tau[{joint}]"])
        sim.initialize()
        loop.fn.hold = sim.get("plant", [f"q[{i}]" for i in range(1, n + 1)])
        data = sim.run(duration, progress=progress, label=f"friction experiment, joint {joint}")
    steps = len(data)
    log = {"t": data["time"], "q": data[f"plant.q[{joint}]"], "dq": data[f"plant.dq[{joint}]"],
           "tau": data[f"loop.tau[{joint}]"]}
    if out_csv is not None:
        from ..simulation import write_csv

        table = np.empty(steps, dtype=[("t", float), ("q", float), ("tau", float)])
        for c in ("t", "q", "tau"):
            table[c] = log[c]
        Path(out_csv).parent.mkdir(parents=True, exist_ok=True)
        write_csv(table, out_csv)
    return log
