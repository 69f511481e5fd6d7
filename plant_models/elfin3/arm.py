"""The six-joint Han's Robot Elfin3 arm: state, dynamics and a fixed-step ``step``.

Equations of motion (eq. 1 of the paper, with the rotor inertia made explicit)::

    (M(q) + diag(Jr)) q'' + C(q, q') q' + G(q) = sat(tau) - F(q') + tau_ext

with ``Jr_i = gear_ratio_i**2 * rotor_inertia_i`` the rotor inertia reflected
through the gear (the rotors' gyroscopic coupling is neglected, the usual
simplification for high gear ratios), ``F`` the true joint friction of
:class:`plant_models.friction.JointFriction`, ``sat`` the clipping to the
effort limits and gravity ``GRAVITY`` along -z of the base frame.  A payload is
a point mass at the tool point, ``tool_offset_z`` along the last joint's z
axis; its mass can change once, at ``payload_step_time`` (the joint velocities
are continuous across the change: the mass is taken as already moving with the
tool).  There are no joint stops: the vendor's position and velocity limits
are not modelled.  The data and parameters are in :mod:`.params`.

``M`` and ``C q' + G`` come from the kernels of :mod:`.kernels` (CRBA, RNEA,
Cholesky).  :meth:`Elfin3Arm.step` holds the clipped torque over the
communication step and integrates with equal substeps of at most
``max_substep`` using :mod:`plant_models.integrators`.  Kinematic quantities
for outputs and checks (:meth:`Elfin3Arm.link_poses`,
:meth:`Elfin3Arm.forward_kinematics`, :meth:`Elfin3Arm.potential_energy`)
use a separate, plain homogeneous-transform chain.

Drive imperfections (:mod:`plant_models.drive`, ``params.drive``, all off by
default): encoder noise (true angle -> noise -> quantisation) and latency,
torque ripple, joint elasticity (the rotor inertia of an elastic joint leaves
``M`` for the motor side), a Stribeck friction law with memory.  The tool point
is always computed from the true link angles.
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

from ..drive import MeasurementChannel, ripple_torque, stribeck_torque, substep_problem
from ..integrators import integrate
from .kernels import (add_point_mass, crba, inertia_about_origin, link_rotations, matmul3, matvec3, rnea,
                      rot_z, rpy_matrix, solve_spd)
from .params import N_JOINTS, PAYLOAD_TIME_TOL, Elfin3Params, _check_real, _vector

__all__ = ["Elfin3Arm", "STATE_KEYS"]

STATE_KEYS = ("t", "q", "dq", "tau_applied")
"""Keys of the plain-data state of :meth:`Elfin3Arm.get_state`."""

_ZERO_VECTOR = (0.0,) * N_JOINTS


class Elfin3Arm:
    """The Elfin3 plant: rigid-body dynamics, state, and a fixed-step ``step``.

    Joint-space vectors are sequences of ``N_JOINTS`` floats; results are
    lists of floats (matrices are lists of row lists).  Dynamics methods use
    the payload in force at the arm's current time :attr:`t`.

    Parameters
    ----------
    params : Elfin3Params, optional
        Default ``Elfin3Params.from_json()``.
    q0, dq0 : sequence of float, optional
        Initial joint positions (rad) and velocities (rad/s), default zeros.
    t0 : float, default 0
        Initial time (s).

    Examples
    --------
    >>> arm = Elfin3Arm()
    >>> [round(x, 4) for x in arm.tool_position()]
    [0.0, 0.0, 0.939]
    >>> arm.step(arm.gravity_torque(arm.q), 1e-3)
    """

    def __init__(self, params: Elfin3Params | None = None,
                 q0: Sequence[float] | None = None, dq0: Sequence[float] | None = None,
                 t0: float = 0.0):
        self.params = Elfin3Params.from_json() if params is None else params
        p = self.params
        self._fixed_rotations = tuple(rpy_matrix(rpy) for rpy in p.origin_rpy)
        self._R0 = tuple(tuple(x for row in r for x in row) for r in self._fixed_rotations)
        self._P = p.origin_xyz
        self._has_offset = tuple(any(x != 0.0 for x in xyz) for xyz in p.origin_xyz)
        self._tool_point = (0.0, 0.0, p.tool_offset_z)
        links = [inertia_about_origin(m, c, i) for m, c, i in zip(p.link_mass, p.link_com, p.link_inertia)]
        self._links_by_payload = {}
        for mass in {p.payload_mass, p.payload_mass_after}:
            if mass is not None:
                last = add_point_mass(links[-1], mass, self._tool_point)
                self._links_by_payload[mass] = tuple(links[:-1]) + (last,)
        d = self.drive = p.drive
        #: the reflected rotor inertia: in M for a rigid joint, on the motor side for an elastic one
        self._motor_inertia = p.reflected_rotor_inertia
        self._rotor = tuple(0.0 if e else j for e, j in zip(d.elastic, self._motor_inertia))
        self._friction = tuple(f.as_tuple() for f in p.friction)
        self._limits = p.effort_limit
        self._resolution = p.encoder_resolution
        self._tau_total = list(_ZERO_VECTOR)
        self._tau_ext = list(_ZERO_VECTOR)
        #: offsets of the motor block and of the friction memory in the state (None: absent)
        self._motor = 2 * N_JOINTS if d.any_elastic else None
        self._memory = (4 * N_JOINTS if d.any_elastic else 2 * N_JOINTS) if d.memory else None
        self._channel = MeasurementChannel(d, self._quantise if p.quantise_encoder else None)
        self.reset(_ZERO_VECTOR if q0 is None else q0, dq0, t0)
        if d.any_elastic or d.friction_law == 1:
            problem = substep_problem(d, p.max_substep, self._inverse_mass_diagonal(), self._motor_inertia)
            if problem is not None:
                raise ValueError(problem)

    # -- state ----------------------------------------------------------------
    def reset(self, q0: Sequence[float], dq0: Sequence[float] | None = None, t0: float = 0.0) -> None:
        """Set the state: positions ``q0`` (rad), velocities ``dq0`` (default 0), time ``t0`` (s)."""
        q = _vector("q0", q0, N_JOINTS)
        dq = _ZERO_VECTOR if dq0 is None else _vector("dq0", dq0, N_JOINTS)
        self._t = _check_real("t0", t0)
        self._x = list(q) + list(dq)
        self._tau_applied = list(_ZERO_VECTOR)
        self._select_payload(self._t)
        d = self.drive
        if self._motor is not None:         # at rest under gravity: theta0 = q0 + G(q0) / K
            g = self.gravity_torque(q)
            self._x += [qi + gi / k if e else qi for qi, gi, k, e in zip(q, g, d.gear_stiffness, d.elastic)]
            self._x += list(dq)
        if self._memory is not None:
            self._x += list(dq) if self._motor is None else self._x[3 * N_JOINTS:4 * N_JOINTS]
        self._channel.reset(*self._sensed())

    def _quantise(self, angles):
        return [round(x / r) * r for x, r in zip(angles, self._resolution)]

    def _sensed(self):
        """(angles, velocities) at the encoders: the motor side of an elastic joint when encoder_side = 1."""
        n, x = N_JOINTS, self._x
        if self._motor is None or self.drive.encoder_side == 0:
            return x[:n], x[n:2 * n]
        e, m = self.drive.elastic, self._motor
        return ([x[m + i] if e[i] else x[i] for i in range(n)],
                [x[m + n + i] if e[i] else x[n + i] for i in range(n)])

    def _inverse_mass_diagonal(self):
        """(M^-1)_ii at the current pose (the link side: rotors of elastic joints excluded)."""
        m = self.mass_matrix(self._x[:N_JOINTS])
        return [solve_spd(m, [1.0 if j == i else 0.0 for j in range(N_JOINTS)])[i] for i in range(N_JOINTS)]

    def _select_payload(self, t: float) -> None:
        self._payload = self.params.payload_mass_at(t)
        self._links = self._links_by_payload[self._payload]
        #: The chain's constants as the kernels take them: links (with the payload in force), offsets, rotors.
        self._chain = (self._links, self._P, self._has_offset, self._rotor)

    @property
    def q(self) -> tuple[float, ...]:
        """Joint positions (rad)."""
        return tuple(self._x[:N_JOINTS])

    @property
    def dq(self) -> tuple[float, ...]:
        """Joint velocities (rad/s)."""
        return tuple(self._x[N_JOINTS:2 * N_JOINTS])

    @property
    def t(self) -> float:
        """Current time (s)."""
        return self._t

    @property
    def tau_applied(self) -> tuple[float, ...]:
        """Commanded torque after clipping, held over the last step (N m)."""
        return tuple(self._tau_applied)

    @property
    def payload_mass(self) -> float:
        """Payload mass in force now (kg)."""
        return self._payload

    def measured_q(self) -> list[float]:
        """Joint positions as the encoders report them (rad).

        The angle at the encoder (link, or motor with ``drive.encoder_side = 1``)
        plus the encoder noise, then, with ``params.quantise_encoder``, rounded to
        the nearest multiple of the resolution ``params.encoder_resolution``;
        ``drive.measurement_latency`` samples old.  With the defaults: the exact
        positions.
        """
        return list(self._channel.output[0])

    def measured_dq(self) -> list[float]:
        """Joint velocities as reported (encoder side and latency; no noise) (rad/s)."""
        return list(self._channel.output[1])

    def energy(self) -> float:
        """Kinetic (links, rigid joints' rotors and motors) + spring + gravitational energy (J)."""
        n, x = N_JOINTS, self._x
        total = self.kinetic_energy(x[:n], x[n:2 * n]) + self.potential_energy(x[:n])
        if self._motor is not None:
            d, m = self.drive, self._motor
            for i in range(n):
                if d.elastic[i]:
                    twist = x[m + i] - x[i]
                    total += 0.5 * self._motor_inertia[i] * x[m + n + i] ** 2 + 0.5 * d.gear_stiffness[i] * twist * twist
        return total

    def tool_position(self) -> tuple[float, float, float]:
        """Tool point (x, y, z) in the base frame (m) at the current state."""
        return self.forward_kinematics(self._x[:N_JOINTS])

    def get_state(self) -> dict[str, Any]:
        """The full state as plain data (floats and lists), for an FMU's getFMUstate.

        Returns
        -------
        dict
            ``{"t": float, "q": list, "dq": list, "tau_applied": list}``.
        """
        return {"t": self._t, "q": list(self._x[:N_JOINTS]), "dq": list(self._x[N_JOINTS:2 * N_JOINTS]),
                "tau_applied": list(self._tau_applied), "drive_x": list(self._x[2 * N_JOINTS:]),
                "measurement": self._channel.get_state()}

    def set_state(self, data: Mapping[str, Any]) -> None:
        """Restore a state from :meth:`get_state`; continuation is bit-identical.

        Raises
        ------
        ValueError
            A missing key, a wrong length or a non-finite value.
        """
        missing = [k for k in STATE_KEYS if k not in data]
        if missing:
            raise ValueError(f"state: missing key(s) {missing}")
        t = _check_real("state t", data["t"])
        q = _vector("state q", data["q"], N_JOINTS)
        dq = _vector("state dq", data["dq"], N_JOINTS)
        tau = _vector("state tau_applied", data["tau_applied"], N_JOINTS)
        extra = [float(v) for v in data.get("drive_x", ())]
        if len(extra) != len(self._x) - 2 * N_JOINTS:
            raise ValueError(f"state drive_x: expected {len(self._x) - 2 * N_JOINTS} values, got {len(extra)}")
        self._t = t
        self._x = list(q) + list(dq) + extra
        self._tau_applied = list(tau)
        self._select_payload(t)
        if "measurement" in data:
            self._channel.set_state(data["measurement"])
        else:
            self._channel.reset(*self._sensed())

    # -- stepping -------------------------------------------------------------
    def step(self, tau: Sequence[float], dt: float, tau_ext: Sequence[float] | None = None) -> None:
        """Advance the arm by ``dt`` holding the commanded torque ``tau``.

        The torque is clipped to ``params.effort_limit``; the external torque
        ``tau_ext`` (not clipped) and the true friction are added, and the
        motion is integrated with equal substeps of at most
        ``params.max_substep``.  A payload step inside the interval splits it
        at the step time.

        Parameters
        ----------
        tau : sequence of float
            Commanded joint torques (N m).
        dt : float
            Step (s), > 0.
        tau_ext : sequence of float, optional
            External (disturbance) joint torques (N m), default zero.

        Raises
        ------
        ValueError
            A non-finite or wrong-length input, or ``dt <= 0``.
        FloatingPointError
            The integration diverged (a substep far too large); the state is
            left as it was before the call.
        """
        dt = _check_real("dt", dt, ">0")
        applied = [min(max(x, -lim), lim) for x, lim in zip(_vector("tau", tau, N_JOINTS), self._limits)]
        total = applied
        if tau_ext is not None:
            total = [a + e for a, e in zip(applied, _vector("tau_ext", tau_ext, N_JOINTS))]
        self._tau_applied = applied
        self._tau_total = total
        self._tau_ext = list(_ZERO_VECTOR) if tau_ext is None else list(_vector("tau_ext", tau_ext, N_JOINTS))
        derivative = self._derivative_drive if self.drive.dynamics else self._derivative
        t0, x = self._t, self._x
        t_end = t0 + dt
        t_split = self.params.payload_step_time
        max_substep = self.params.max_substep
        method = self.params.integrator
        try:
            if t_split is not None and t0 + PAYLOAD_TIME_TOL < t_split < t_end - PAYLOAD_TIME_TOL:
                x = integrate(derivative, t0, x, t_split - t0, max_substep, method)
                self._select_payload(t_split)
                x = integrate(derivative, t_split, x, t_end - t_split, max_substep, method)
            else:
                x = integrate(derivative, t0, x, dt, max_substep, method)
            diverged = not math.isfinite(sum(x))
        except ValueError:      # cos(inf), or a NaN pivot, from a state that blew up
            diverged = True
        if diverged:
            self._select_payload(t0)
            raise FloatingPointError(
                f"Elfin3Arm.step: the state became non-finite between t = {t0} and {t_end} s; "
                f"max_substep = {max_substep} s is too large for this motion (state left at t = {t0})")
        self._x = x
        self._t = t_end
        self._select_payload(t_end)
        self._channel.sample(*self._sensed())

    def _derivative(self, t: float, x: Sequence[float]) -> list[float]:
        """State derivative (dq, ddq) under the held torque and the true friction."""
        n = N_JOINTS
        q, dq = x[:n], x[n:]
        tanh = math.tanh
        rhs = []
        for tau, v, (s, a, b, c, k, d) in zip(self._tau_total, dq, self._friction):
            rhs.append(tau - (s * (tanh(a * v) - tanh(b * v)) + c * tanh(k * v) + d * v))
        rotations = link_rotations(self._R0, q)
        bias = rnea(*self._chain, rotations, dq, _ZERO_VECTOR, self.params.gravity)
        for i in range(n):
            rhs[i] -= bias[i]
        ddq = solve_spd(crba(*self._chain, rotations), rhs)
        return dq + ddq

    def _derivative_drive(self, t: float, x: Sequence[float]) -> list[float]:
        """State derivative with the drive imperfections (:mod:`plant_models.drive`)."""
        n, d = N_JOINTS, self.drive
        q, dq = x[:n], x[n:2 * n]
        motor, memory, law, ripple = self._motor, self._memory, d.friction_law, d.ripple
        dx = [0.0] * len(x)
        rhs = []
        for i in range(n):
            elastic = d.elastic[i]
            if elastic:
                th, v = x[motor + i], x[motor + n + i]
            else:
                th, v = q[i], dq[i]
            if law == 0:
                s, a, b, c, k, dv = self._friction[i]
                fric = s * (math.tanh(a * v) - math.tanh(b * v)) + c * math.tanh(k * v) + dv * v
            else:
                lag = d.friction_lag[i]
                vf = x[memory + i] if lag > 0.0 else v
                fric = stribeck_torque(v, vf, *d.stribeck(i))
                if lag > 0.0:
                    dx[memory + i] = (v - vf) / lag
            drive = self._tau_applied[i]
            if ripple:
                drive = drive + ripple_torque(th, d.ripple_amplitude[i], d.ripple_order[i], d.ripple_phase[i])
            if elastic:
                spring = d.gear_stiffness[i] * (th - q[i]) + d.gear_damping[i] * (v - dq[i])
                rhs.append(spring + self._tau_ext[i])
                dx[motor + i] = v
                dx[motor + n + i] = (drive - fric - spring) / self._motor_inertia[i]
            else:
                rhs.append(drive + self._tau_ext[i] - fric)
        rotations = link_rotations(self._R0, q)
        bias = rnea(*self._chain, rotations, dq, _ZERO_VECTOR, self.params.gravity)
        for i in range(n):
            rhs[i] -= bias[i]
        ddq = solve_spd(crba(*self._chain, rotations), rhs)
        for i in range(n):
            dx[i] = dq[i]
            dx[n + i] = ddq[i]
        return dx

    # -- dynamics (public) ------------------------------------------------------
    def mass_matrix(self, q: Sequence[float]) -> list[list[float]]:
        """Joint-space inertia ``M(q) + diag(Jr)`` (kg m^2), composite-rigid-body algorithm."""
        return crba(*self._chain, link_rotations(self._R0, _vector("q", q, N_JOINTS)))

    def rnea(self, q: Sequence[float], dq: Sequence[float], ddq: Sequence[float]) -> list[float]:
        """Inverse dynamics ``(M + diag(Jr)) ddq + C dq + G`` (N m), recursive Newton-Euler."""
        q = _vector("q", q, N_JOINTS)
        return rnea(*self._chain, link_rotations(self._R0, q), _vector("dq", dq, N_JOINTS),
                    _vector("ddq", ddq, N_JOINTS), self.params.gravity)

    def gravity_torque(self, q: Sequence[float]) -> list[float]:
        """Gravity torque ``G(q)`` (N m): the torque that holds the arm still at ``q``."""
        return self.rnea(q, _ZERO_VECTOR, _ZERO_VECTOR)

    def bias_torque(self, q: Sequence[float], dq: Sequence[float]) -> list[float]:
        """``C(q, dq) dq + G(q)`` (N m)."""
        return self.rnea(q, dq, _ZERO_VECTOR)

    def forward_dynamics(self, q: Sequence[float], dq: Sequence[float],
                         tau_applied_total: Sequence[float]) -> list[float]:
        """Joint accelerations (rad/s^2) for the total joint torque (friction included by the caller).

        Solves ``(M + diag(Jr)) ddq = tau_applied_total - C dq - G`` by Cholesky.
        """
        q = _vector("q", q, N_JOINTS)
        dq = _vector("dq", dq, N_JOINTS)
        tau = _vector("tau_applied_total", tau_applied_total, N_JOINTS)
        rotations = link_rotations(self._R0, q)
        bias = rnea(*self._chain, rotations, dq, _ZERO_VECTOR, self.params.gravity)
        return solve_spd(crba(*self._chain, rotations), [a - b for a, b in zip(tau, bias)])

    def kinetic_energy(self, q: Sequence[float], dq: Sequence[float]) -> float:
        """``0.5 dq^T (M + diag(Jr)) dq`` (J), rotors included."""
        dq = _vector("dq", dq, N_JOINTS)
        m = self.mass_matrix(q)
        return 0.5 * sum(dq[i] * m[i][j] * dq[j] for i in range(N_JOINTS) for j in range(N_JOINTS))

    def potential_energy(self, q: Sequence[float]) -> float:
        """Gravitational energy ``sum m g z_com`` of the links and payload (J), zero at base z = 0."""
        g = self.params.gravity
        energy = 0.0
        poses = self.link_poses(q)
        for (rot, origin), mass, com in zip(poses, self.params.link_mass, self.params.link_com):
            energy += mass * g * (origin[2] + matvec3(rot, com)[2])
        energy += self._payload * g * self.forward_kinematics(q)[2]
        return energy

    # -- kinematics (public) ----------------------------------------------------
    def link_poses(self, q: Sequence[float]) -> list[tuple[tuple, tuple]]:
        """Pose of every link frame in the base frame.

        Returns
        -------
        list of (R, origin)
            ``R`` rows-first 3x3 tuple (link axes in base coordinates as
            columns), ``origin`` a 3-tuple (m), joint 1 first.
        """
        q = _vector("q", q, N_JOINTS)
        rot = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
        origin = (0.0, 0.0, 0.0)
        poses = []
        for fixed, xyz, angle in zip(self._fixed_rotations, self._P, q):
            offset = matvec3(rot, xyz)
            origin = (origin[0] + offset[0], origin[1] + offset[1], origin[2] + offset[2])
            rot = matmul3(matmul3(rot, fixed), rot_z(angle))
            poses.append((rot, origin))
        return poses

    def forward_kinematics(self, q: Sequence[float]) -> tuple[float, float, float]:
        """Tool point (x, y, z) in the base frame (m)."""
        rot, origin = self.link_poses(q)[-1]
        offset = matvec3(rot, self._tool_point)
        return (origin[0] + offset[0], origin[1] + offset[1], origin[2] + offset[2])

    def jacobian(self, q: Sequence[float]) -> list[list[float]]:
        """Positional Jacobian of the tool point, 3x6 (m/rad): column j = z_j x (p - o_j)."""
        poses = self.link_poses(q)
        rot, origin = poses[-1]
        offset = matvec3(rot, self._tool_point)
        p = tuple(o + d for o, d in zip(origin, offset))
        jac = [[0.0] * N_JOINTS for _ in range(3)]
        for j, (r, o) in enumerate(poses):
            zx, zy, zz = r[0][2], r[1][2], r[2][2]
            dx, dy, dz = p[0] - o[0], p[1] - o[1], p[2] - o[2]
            jac[0][j] = zy * dz - zz * dy
            jac[1][j] = zz * dx - zx * dz
            jac[2][j] = zx * dy - zy * dx
        return jac
