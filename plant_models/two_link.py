"""Planar two-link arm in a vertical plane (Section 4 of Chen et al., Table 1).

Angles are measured from the horizontal; joint 2 is relative to link 1.

    M11 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I1 + I2
    M12 = m2 (lc2^2 + l1 lc2 cos q2) + I2,  M22 = m2 lc2^2 + I2
    C dq = [-h (2 dq1 dq2 + dq2^2), h dq1^2],  h = m2 l1 lc2 sin q2
    G1 = (m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2),  G2 = m2 lc2 g cos(q1 + q2)

    M ddq + C dq + G + F(dq) = sat(tau) + tau_d(t) + tau_ext

The payload is modelled as a step of the second link's mass m2 at
``payload_step_time`` (the paper's 2 -> 6 kg at 3 s).  The external disturbance
is a sum of two sines per joint (the paper's case) plus a held input torque.

Drive imperfections (:mod:`plant_models.drive`, all off by default): encoder
noise and latency on the measured q, dq; torque ripple; joint elasticity (a
motor of inertia ``motor_inertia`` behind a gear spring, the friction then on the
motor side); a Stribeck friction law with memory.  With the defaults
:meth:`TwoLinkArm.step` integrates the rigid equations above, unchanged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Sequence

from .drive import (DriveParams, MeasurementChannel, ripple_torque, stribeck_defaults, stribeck_torque,
                    substep_problem)
from .friction import JointFriction, friction_torque as _friction
from .integrators import METHODS, substep_count

__all__ = ["TwoLinkParams", "TwoLinkArm", "PAPER_FRICTION", "PAPER_DISTURBANCE"]

#: True joint friction of Section 4: 0.5 (tanh 1000v - tanh 60v) + 2.5 tanh 1000v + 3v.
PAPER_FRICTION = JointFriction(0.5, 1000.0, 60.0, 2.5, 1000.0, 3.0)

#: Section 4 disturbance: joint 1: 0.2 sin t + 0.05 sin 200 pi t; joint 2: 0.05 sin 200 pi t.
#: Per joint: ((amplitude N m, angular frequency rad/s), (amplitude, angular frequency)).
PAPER_DISTURBANCE = (((0.2, 1.0), (0.05, 200.0 * math.pi)), ((0.0, 0.0), (0.05, 200.0 * math.pi)))

#: Events (the payload step) are taken at the first substep that starts no
#: earlier than this before the event time: communication times are sums of
#: floats and land a few ulps either side of 3.0.
EVENT_TIME_TOLERANCE = 1e-9


def _check(name, value, rule, ok):
    value = float(value)
    if not math.isfinite(value) or not ok(value):
        raise ValueError(f"{name} = {value}: {rule}")
    return value


@dataclass(frozen=True)
class TwoLinkParams:
    """Physical parameters of the two-link arm (defaults: the paper's Table 1 and case)."""

    m1: float = 4.0
    m2: float = 2.0
    l1: float = 0.5
    l2: float = 0.25
    lc1: float = 0.25
    lc2: float = 0.15
    I1: float = 1.0
    I2: float = 0.8
    gravity: float = 9.8
    friction: tuple[JointFriction, JointFriction] = (PAPER_FRICTION, PAPER_FRICTION)
    torque_limit: tuple[float, float] = (300.0, 200.0)
    disturbance: tuple = PAPER_DISTURBANCE
    payload_step_time: float = 3.0
    m2_after_step: float = 6.0
    max_substep: float = 5e-5
    method: str = "rk4"
    drive: DriveParams | None = None      # None: the ideal drive (every imperfection off)

    def __post_init__(self):
        if self.drive is None:
            object.__setattr__(self, "drive", DriveParams(2, **stribeck_defaults(self.friction)))
        if not isinstance(self.drive, DriveParams) or self.drive.n != 2:
            raise ValueError(f"drive: expected DriveParams for 2 joints, got {self.drive!r}")
        for i, elastic in enumerate(self.drive.elastic):
            if elastic and not self.drive.motor_inertia[i] > 0.0:
                raise ValueError(f"gear_stiffness[{i + 1}] = {self.drive.gear_stiffness[i]!r}: an elastic joint needs "
                                 f"motor_inertia[{i + 1}] > 0 (got {self.drive.motor_inertia[i]!r})")
        positive = ("must be finite and > 0", lambda v: v > 0)
        for name in ("m1", "m2", "l1", "l2", "lc1", "lc2", "I1", "I2", "m2_after_step", "max_substep"):
            _check(name, getattr(self, name), *positive)
        _check("gravity", self.gravity, "must be finite", lambda v: True)
        if not float(self.payload_step_time) >= 0:
            raise ValueError(f"payload_step_time = {self.payload_step_time}: must be >= 0 (inf: no step)")
        if len(self.friction) != 2 or not all(isinstance(f, JointFriction) for f in self.friction):
            raise ValueError(f"friction: expected 2 JointFriction, got {self.friction!r}")
        if len(self.torque_limit) != 2:
            raise ValueError(f"torque_limit: expected 2 values, got {len(self.torque_limit)}")
        for i, lim in enumerate(self.torque_limit):
            if not float(lim) > 0:
                raise ValueError(f"torque_limit[{i + 1}] = {lim}: must be > 0 (inf: no limit)")
        if len(self.disturbance) != 2 or any(len(j) != 2 or any(len(term) != 2 for term in j) for j in self.disturbance):
            raise ValueError("disturbance: expected 2 joints x 2 terms x (amplitude, angular frequency)")
        for i, joint in enumerate(self.disturbance):
            for k, (a, w) in enumerate(joint):
                _check(f"disturbance[{i + 1}][{k + 1}] amplitude", a, "must be finite", lambda v: True)
                _check(f"disturbance[{i + 1}][{k + 1}] frequency", w, "must be finite", lambda v: True)
        if self.method not in METHODS:
            raise ValueError(f"method = {self.method!r}: must be one of {sorted(METHODS)}")

    def without_friction_and_disturbance(self) -> "TwoLinkParams":
        """The same arm with no friction, no disturbance and no payload step (for energy checks)."""
        none = JointFriction()
        return replace(self, friction=(none, none), disturbance=(((0.0, 0.0),) * 2,) * 2,
                       payload_step_time=math.inf)


class TwoLinkArm:
    """State and dynamics of the two-link arm.

    The state is ``(q1, q2, dq1, dq2)`` in plain floats, with the time ``t``;
    with an elastic joint it continues with the motor states
    ``(theta1, theta2, dtheta1, dtheta2)`` (those of a rigid joint stay put and
    are not used), then, with the Stribeck law's memory, ``(vf1, vf2)``.
    ``step(tau, dt)`` holds the commanded torque for ``dt`` seconds (zero-order
    hold) and integrates with equal substeps of at most ``params.max_substep``;
    it then takes a measurement (:class:`plant_models.drive.MeasurementChannel`):
    :meth:`measured_q` and :meth:`measured_dq` are what the encoders report.
    """

    n_joints = 2

    def __init__(self, params: TwoLinkParams | None = None, q0: Sequence[float] = (0.5, 0.5),
                 dq0: Sequence[float] = (0.0, 0.0), t0: float = 0.0):
        self.params = params or TwoLinkParams()
        self._step = METHODS[self.params.method]
        self._fr = [f.as_tuple() for f in self.params.friction]
        d = self.drive = self.params.drive
        #: offsets of the motor block and of the friction memory in the state (None: absent)
        self._motor = 4 if d.any_elastic else None
        self._memory = (8 if d.any_elastic else 4) if d.memory else None
        self._channel = MeasurementChannel(d)
        self.reset(q0, dq0, t0)
        problem = substep_problem(d, self.params.max_substep, self._inverse_mass_diagonal(), d.motor_inertia) \
            if d.any_elastic or d.friction_law == 1 else None
        if problem is not None:
            raise ValueError(problem)

    # ----------------------------------------------------------------- state
    def reset(self, q0: Sequence[float] = (0.5, 0.5), dq0: Sequence[float] = (0.0, 0.0), t0: float = 0.0):
        if len(q0) != 2 or len(dq0) != 2:
            raise ValueError(f"initial state: expected 2 positions and 2 velocities, got {len(q0)} and {len(dq0)}")
        x = [float(v) for v in (*q0, *dq0)] + [float(t0)]
        if not all(math.isfinite(v) for v in x):
            raise ValueError("initial state: positions, velocities and time must be finite")
        self.x = x[:4]
        self.t = x[4]
        self.tau_applied = [0.0, 0.0]
        d = self.drive
        if self._motor is not None:         # at rest under gravity: theta0 = q0 + G(q0) / K
            g = self.gravity_torque(self.x[:2], self.payload_mass(self.t))
            theta = [q + gi / k if e else q for q, gi, k, e in zip(self.x[:2], g, d.gear_stiffness, d.elastic)]
            self.x += theta + self.x[2:4]
        if self._memory is not None:
            self.x += self.x[2:4] if self._motor is None else self.x[6:8]
        self._channel.reset(*self._sensed())

    def _sensed(self):
        """(angles, velocities) at the encoders: the motor side of an elastic joint when encoder_side = 1."""
        if self._motor is None or self.drive.encoder_side == 0:
            return self.x[:2], self.x[2:4]
        e = self.drive.elastic
        return ([self.x[4 + i] if e[i] else self.x[i] for i in range(2)],
                [self.x[6 + i] if e[i] else self.x[2 + i] for i in range(2)])

    def get_state(self) -> dict:
        """The whole state as plain data (for FMU get/set state)."""
        return {"x": list(self.x), "t": self.t, "tau_applied": list(self.tau_applied),
                "measurement": self._channel.get_state()}

    def set_state(self, state: dict) -> None:
        x = [float(v) for v in state["x"]]
        if len(x) != len(self.x):
            raise ValueError(f"state x: expected {len(self.x)} values, got {len(x)}")
        self.x = x
        self.t = float(state["t"])
        self.tau_applied = [float(v) for v in state["tau_applied"]]
        if "measurement" in state:
            self._channel.set_state(state["measurement"])
        else:
            self._channel.reset(*self._sensed())

    @property
    def q(self) -> list[float]:
        """True link positions."""
        return self.x[:2]

    @property
    def dq(self) -> list[float]:
        return self.x[2:4]

    def measured_q(self) -> list[float]:
        """Positions as the encoders report them (noise, latency, encoder side)."""
        return list(self._channel.output[0])

    def measured_dq(self) -> list[float]:
        """Velocities as reported (latency, encoder side; no noise)."""
        return list(self._channel.output[1])

    def _inverse_mass_diagonal(self):
        (a, b), (_, d) = self.mass_matrix(self.x[:2], self.payload_mass(self.t))
        det = a * d - b * b
        return [d / det, a / det]

    def energy(self) -> float:
        """Kinetic (links and motors) + spring + gravitational energy (J) at the current state."""
        m2 = self.payload_mass(self.t)
        q, dq = self.x[:2], self.x[2:4]
        total = self.kinetic_energy(q, dq, m2) + self.potential_energy(q, m2)
        if self._motor is not None:
            d = self.drive
            for i in range(2):
                if d.elastic[i]:
                    twist = self.x[4 + i] - q[i]
                    total += 0.5 * d.motor_inertia[i] * self.x[6 + i] ** 2 + 0.5 * d.gear_stiffness[i] * twist * twist
        return total

    # -------------------------------------------------------------- dynamics
    def payload_mass(self, t: float) -> float:
        p = self.params
        return p.m2_after_step if t >= p.payload_step_time - EVENT_TIME_TOLERANCE else p.m2

    def mass_matrix(self, q, m2: float | None = None):
        p = self.params
        m2 = p.m2 if m2 is None else m2
        c2 = math.cos(q[1])
        m12 = m2 * (p.lc2 ** 2 + p.l1 * p.lc2 * c2) + p.I2
        m11 = p.m1 * p.lc1 ** 2 + m2 * (p.l1 ** 2 + p.lc2 ** 2 + 2.0 * p.l1 * p.lc2 * c2) + p.I1 + p.I2
        m22 = m2 * p.lc2 ** 2 + p.I2
        return [[m11, m12], [m12, m22]]

    def coriolis(self, q, dq, m2: float | None = None):
        """The vector C(q, dq) dq."""
        p = self.params
        m2 = p.m2 if m2 is None else m2
        h = m2 * p.l1 * p.lc2 * math.sin(q[1])
        return [-h * (2.0 * dq[0] * dq[1] + dq[1] ** 2), h * dq[0] ** 2]

    def gravity_torque(self, q, m2: float | None = None):
        p = self.params
        m2 = p.m2 if m2 is None else m2
        c12 = math.cos(q[0] + q[1])
        return [(p.m1 * p.lc1 + m2 * p.l1) * p.gravity * math.cos(q[0]) + m2 * p.lc2 * p.gravity * c12,
                m2 * p.lc2 * p.gravity * c12]

    def potential_energy(self, q, m2: float | None = None) -> float:
        p = self.params
        m2 = p.m2 if m2 is None else m2
        return p.gravity * ((p.m1 * p.lc1 + m2 * p.l1) * math.sin(q[0]) + m2 * p.lc2 * math.sin(q[0] + q[1]))

    def kinetic_energy(self, q, dq, m2: float | None = None) -> float:
        (a, b), (_, d) = self.mass_matrix(q, m2)
        return 0.5 * (a * dq[0] ** 2 + 2.0 * b * dq[0] * dq[1] + d * dq[1] ** 2)

    def friction_torque(self, dq):
        return [_friction(v, *g) for v, g in zip(dq, self._fr)]

    def disturbance(self, t: float):
        return [sum(a * math.sin(w * t) for a, w in joint) for joint in self.params.disturbance]

    def saturate(self, tau):
        return [min(max(float(u), -lim), lim) for u, lim in zip(tau, self.params.torque_limit)]

    def _rhs(self, u1, u2):
        """The state derivative f(t, x) for held inputs (u1, u2), on plain floats."""
        p = self.params
        (a11, w11), (a12, w12) = p.disturbance[0]
        (a21, w21), (a22, w22) = p.disturbance[1]
        s1, sa1, sb1, c1, k1, d1 = self._fr[0]
        s2, sa2, sb2, c2_, k2, d2 = self._fr[1]
        m1lc1sq_I = p.m1 * p.lc1 * p.lc1 + p.I1 + p.I2
        l1sq_lc2sq = p.l1 * p.l1 + p.lc2 * p.lc2
        l1lc2, lc2sq, I2, g, lc2 = p.l1 * p.lc2, p.lc2 * p.lc2, p.I2, p.gravity, p.lc2
        m1lc1, l1 = p.m1 * p.lc1, p.l1
        t_step = p.payload_step_time - EVENT_TIME_TOLERANCE
        m2a, m2b = p.m2, p.m2_after_step
        sin, cos, tanh = math.sin, math.cos, math.tanh

        def f(t, x):
            q1, q2, dq1, dq2 = x
            m2 = m2b if t >= t_step else m2a
            c2, s2_ = cos(q2), sin(q2)
            m11 = m1lc1sq_I + m2 * (l1sq_lc2sq + 2.0 * l1lc2 * c2)
            m12 = m2 * (lc2sq + l1lc2 * c2) + I2
            m22 = m2 * lc2sq + I2
            h = m2 * l1lc2 * s2_
            g12 = m2 * lc2 * g * cos(q1 + q2)
            f1 = s1 * (tanh(sa1 * dq1) - tanh(sb1 * dq1)) + c1 * tanh(k1 * dq1) + d1 * dq1
            f2 = s2 * (tanh(sa2 * dq2) - tanh(sb2 * dq2)) + c2_ * tanh(k2 * dq2) + d2 * dq2
            r1 = (u1 + a11 * sin(w11 * t) + a12 * sin(w12 * t) + h * (2.0 * dq1 * dq2 + dq2 * dq2)
                  - (m1lc1 + m2 * l1) * g * cos(q1) - g12 - f1)
            r2 = u2 + a21 * sin(w21 * t) + a22 * sin(w22 * t) - h * dq1 * dq1 - g12 - f2
            det = m11 * m22 - m12 * m12
            return (dq1, dq2, (m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det)

        return f

    def _rhs_drive(self, u, e):
        """f(t, x) with the drive imperfections: saturated torques ``u`` (motor side), external ``e`` (link side)."""
        p, d = self.params, self.drive
        (a11, w11), (a12, w12) = p.disturbance[0]
        (a21, w21), (a22, w22) = p.disturbance[1]
        m1lc1sq_I = p.m1 * p.lc1 * p.lc1 + p.I1 + p.I2
        l1sq_lc2sq = p.l1 * p.l1 + p.lc2 * p.lc2
        l1lc2, lc2sq, I2, g, lc2 = p.l1 * p.lc2, p.lc2 * p.lc2, p.I2, p.gravity, p.lc2
        m1lc1, l1 = p.m1 * p.lc1, p.l1
        t_step = p.payload_step_time - EVENT_TIME_TOLERANCE
        m2a, m2b = p.m2, p.m2_after_step
        sin, cos = math.sin, math.cos
        motor, memory, law, ripple = self._motor, self._memory, d.friction_law, d.ripple
        elastic, lag = d.elastic, d.friction_lag
        joints = []
        for i in range(2):
            joints.append((i, u[i], float(e[i]), elastic[i], d.gear_stiffness[i], d.gear_damping[i],
                           d.motor_inertia[i], self._fr[i], d.stribeck(i), lag[i],
                           d.ripple_amplitude[i], d.ripple_order[i], d.ripple_phase[i]))
        size = len(self.x)

        def f(t, x):
            q1, q2, dq1, dq2 = x[0], x[1], x[2], x[3]
            dx = [0.0] * size
            dx[0], dx[1] = dq1, dq2
            torque = [0.0, 0.0]
            for i, ui, ei, el, k, dmp, jm, fr, st, tau_h, amp, order, phase in joints:
                if el:
                    th, v = x[motor + i], x[motor + 2 + i]
                else:
                    th, v = x[i], x[2 + i]
                if law == 0:
                    fric = _friction(v, *fr)
                else:
                    vf = x[memory + i] if tau_h > 0.0 else v
                    fric = stribeck_torque(v, vf, *st)
                    if tau_h > 0.0:
                        dx[memory + i] = (v - vf) / tau_h
                drive = ui + ripple_torque(th, amp, order, phase) if ripple else ui
                if el:
                    spring = k * (th - x[i]) + dmp * (v - x[2 + i])
                    torque[i] = spring + ei
                    dx[motor + i] = v
                    dx[motor + 2 + i] = (drive - fric - spring) / jm
                else:
                    torque[i] = drive + ei - fric
            m2 = m2b if t >= t_step else m2a
            c2, s2_ = cos(q2), sin(q2)
            m11 = m1lc1sq_I + m2 * (l1sq_lc2sq + 2.0 * l1lc2 * c2)
            m12 = m2 * (lc2sq + l1lc2 * c2) + I2
            m22 = m2 * lc2sq + I2
            h = m2 * l1lc2 * s2_
            g12 = m2 * lc2 * g * cos(q1 + q2)
            r1 = (torque[0] + a11 * sin(w11 * t) + a12 * sin(w12 * t) + h * (2.0 * dq1 * dq2 + dq2 * dq2)
                  - (m1lc1 + m2 * l1) * g * cos(q1) - g12)
            r2 = torque[1] + a21 * sin(w21 * t) + a22 * sin(w22 * t) - h * dq1 * dq1 - g12
            det = m11 * m22 - m12 * m12
            dx[2] = (m22 * r1 - m12 * r2) / det
            dx[3] = (m11 * r2 - m12 * r1) / det
            return dx

        return f

    def _derivative_for(self, u, tau_ext):
        if self.drive.dynamics:
            return self._rhs_drive(u, tau_ext)
        return self._rhs(u[0] + float(tau_ext[0]), u[1] + float(tau_ext[1]))

    def step(self, tau: Sequence[float], dt: float, tau_ext: Sequence[float] = (0.0, 0.0)) -> None:
        """Advance by ``dt`` holding ``sat(tau)`` and ``tau_ext``; the disturbance acts continuously."""
        if not dt > 0:
            raise ValueError(f"dt = {dt}: must be > 0")
        u = self.saturate(tau)
        self.tau_applied = u
        f = self._derivative_for(u, tau_ext)
        n = substep_count(dt, self.params.max_substep)
        h = dt / n
        x, t0, step = self.x, self.t, self._step
        for i in range(n):
            x = step(f, t0 + i * h, x, h)
        self.x = list(x)
        self.t = t0 + dt
        self._channel.sample(*self._sensed())

    def acceleration_now(self, tau: Sequence[float] | None = None, tau_ext: Sequence[float] = (0.0, 0.0)):
        """ddq at the current state and time, with torque ``tau`` (saturated) or the last applied one."""
        u = self.saturate(tau) if tau is not None else self.tau_applied
        f = self._derivative_for(u, tau_ext)
        return list(f(self.t, self.x)[2:4])
