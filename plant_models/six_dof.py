"""Six-joint Han's Robot Elfin3 arm: a rigid-body plant for co-simulation.

The arm is a serial chain of six revolute joints.  Its kinematic and inertial
data come from ``data/elfin3.json`` (shipped with this package), which
transcribes the vendor's URDF description:

* joint frame ``i`` is placed in the frame of link ``i - 1`` (link 0 is the
  base) by the translation ``origin_xyz`` and then the fixed rotation
  ``R0 = Rz(yaw) Ry(pitch) Rx(roll)`` of ``origin_rpy``; the joint then turns
  about its local z axis, so the pose of link ``i`` in its parent is
  ``(R0 Rz(q_i), origin_xyz)``;
* link ``i``'s centre of mass and inertia tensor (about the centre of mass) are
  given in that link frame;
* the rounded angles 1.5708 and 3.1416 of the source are read as exactly pi/2
  and pi (any angle within ``ROUNDED_ANGLE_TOL`` of a multiple of pi/2 is
  snapped), so that the fixed rotations are exact signed permutations.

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
are not modelled.

Numerics.  ``M`` comes from the composite-rigid-body algorithm and
``C q' + G`` from one recursive Newton-Euler pass, both in link coordinates on
plain Python floats (numpy's per-call overhead dominates at this size); the
acceleration is solved with a small Cholesky factorisation of the symmetric
positive definite ``M + diag(Jr)``.  :meth:`Elfin3Arm.step` holds the clipped
torque over the communication step and integrates with equal substeps of at
most ``max_substep`` using :mod:`plant_models.integrators`.  Kinematic
quantities for outputs and checks (:meth:`Elfin3Arm.link_poses`,
:meth:`Elfin3Arm.forward_kinematics`, :meth:`Elfin3Arm.potential_energy`)
use a separate, plain homogeneous-transform chain.

True friction.  The file gives assumed ("not_from_vendor") Coulomb torques
``c_i`` and viscous coefficients ``d_i``; :func:`default_true_friction` turns
them into the smooth law ``s (tanh(a v) - tanh(b v)) + c tanh(k v) + d v`` with
``s = TRUE_STICTION_RATIO * c`` (a 20 % break-away excess, the ratio g1/g4 of
the paper's identified Table 2), Stribeck rates ``a = k = TRUE_FRICTION_RATE``
(150 rad/s: tanh(150 v) reaches 0.9 at 0.01 rad/s, sharp next to the 1.57 rad/s
velocity limit) and ``b = TRUE_STRIBECK_SLOW_RATE`` (10 rad/s, the slow/fast
ratio of about 1/15 of Table 2).  The rates are kept moderate on purpose: the
friction slope at rest, ``s (a - b) + c k + d``, divided by the joint inertia
is the plant's stiff eigenvalue.  With 150 rad/s the largest eigenvalue of
``M^-1 diag(slope)`` over random poses is about 2.6e3 1/s, so RK4 is stable
for substeps up to about 1.06 ms (2.785 / 2.6e3) and ``DEFAULT_MAX_SUBSTEP``
(0.5 ms) keeps a factor-2 margin; the paper's own rates (1500-1800 rad/s)
would put it near 2.6e4 1/s and need RK4 substeps below about 0.1 ms.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields
from os import PathLike
from pathlib import Path
from typing import Any, Mapping, Sequence

from .friction import JointFriction
from .integrators import METHODS, integrate

__all__ = [
    "N_JOINTS",
    "GRAVITY",
    "DATA_FILE",
    "DEFAULT_MAX_SUBSTEP",
    "TRUE_STICTION_RATIO",
    "TRUE_FRICTION_RATE",
    "TRUE_STRIBECK_SLOW_RATE",
    "Elfin3Params",
    "Elfin3Arm",
    "default_true_friction",
    "rpy_matrix",
    "snap_quarter_turn",
    "INERTIA_KEYS",
    "STATE_KEYS",
]

N_JOINTS = 6
"""Number of joints of the Elfin3."""

GRAVITY = 9.81
"""Gravitational acceleration (m/s^2), along -z of the base frame."""

DATA_FILE = Path(__file__).resolve().parent / "data" / "elfin3.json"
"""The package's own copy of the Elfin3 data (found relative to this module,
so that it still loads when the package is bundled under another name)."""

QUARTER_TURN = 0.5 * math.pi
ROUNDED_ANGLE_TOL = 1.0e-4
"""Angles this close (rad) to a multiple of pi/2 are read as that multiple
(|1.5708 - pi/2| = 3.7e-6, |3.1416 - pi| = 7.3e-6)."""

DEFAULT_MAX_SUBSTEP = 5.0e-4
"""Default largest integration substep (s): two RK4 substeps per 1 ms step."""

TRUE_STICTION_RATIO = 0.2
"""Break-away excess over the Coulomb torque, s / c (paper Table 2: 0.20, 0.23)."""

TRUE_FRICTION_RATE = 150.0
"""Fast Stribeck rate a and Coulomb smoothing rate k of the true friction (rad/s)^-1."""

TRUE_STRIBECK_SLOW_RATE = 10.0
"""Slow Stribeck rate b of the true friction (rad/s)^-1."""

FULL_TURN = 2.0 * math.pi
PAYLOAD_TIME_TOL = 1.0e-9
"""Times closer than this (s) to ``payload_step_time`` count as at the step."""

INERTIA_REL_TOL = 1.0e-12
"""Relative slack of the physical-realisability test of an inertia tensor."""

JOINT_AXIS = (0.0, 0.0, 1.0)
"""The only joint axis supported: every joint turns about its local z."""

INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
"""Order of the six inertia entries in :attr:`Elfin3Params.link_inertia`."""

STATE_KEYS = ("t", "q", "dq", "tau_applied")
"""Keys of the plain-data state of :meth:`Elfin3Arm.get_state`."""

_ZERO_VECTOR = (0.0,) * N_JOINTS


# ---------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------
def snap_quarter_turn(angle: float) -> float:
    """Return ``angle`` or, within ``ROUNDED_ANGLE_TOL``, the nearest multiple of pi/2.

    Parameters
    ----------
    angle : float
        Angle (rad).

    Returns
    -------
    float
        ``k * pi / 2`` when ``|angle - k pi/2| <= ROUNDED_ANGLE_TOL``, else ``angle``.

    Examples
    --------
    >>> snap_quarter_turn(1.5708) == math.pi / 2
    True
    """
    turns = round(angle / QUARTER_TURN)
    if abs(angle - turns * QUARTER_TURN) <= ROUNDED_ANGLE_TOL:
        return turns * QUARTER_TURN
    return float(angle)


def _cos_sin(angle: float) -> tuple[float, float]:
    """cos and sin, exact (0, +-1) at multiples of pi/2."""
    turns = round(angle / QUARTER_TURN)
    if angle == turns * QUARTER_TURN:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[turns % 4]
    return math.cos(angle), math.sin(angle)


def rpy_matrix(rpy: Sequence[float]) -> tuple[tuple[float, float, float], ...]:
    """URDF fixed-axis rotation ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

    Parameters
    ----------
    rpy : sequence of 3 floats
        ``(roll, pitch, yaw)`` in rad.  Exact multiples of pi/2 give exact
        entries 0 and +-1.

    Returns
    -------
    tuple of 3 row tuples
        The rotation matrix, rows first.
    """
    cr, sr = _cos_sin(rpy[0])
    cp, sp = _cos_sin(rpy[1])
    cy, sy = _cos_sin(rpy[2])
    return ((cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
            (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
            (-sp, cp * sr, cp * cr))


def _matmul3(a, b):
    return tuple(tuple(sum(a[r][k] * b[k][c] for k in range(3)) for c in range(3)) for r in range(3))


def _matvec3(a, v):
    return tuple(a[r][0] * v[0] + a[r][1] * v[1] + a[r][2] * v[2] for r in range(3))


def _rot_z(angle: float):
    c, s = math.cos(angle), math.sin(angle)
    return ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))


def _inertia_about_origin(mass, com, inertia_com):
    """(m, h = m c, I_O) with I_O = I_c + m (|c|^2 E - c c^T), entries (xx, yy, zz, xy, xz, yz)."""
    ixx, ixy, ixz, iyy, iyz, izz = inertia_com
    cx, cy, cz = com
    return (mass, mass * cx, mass * cy, mass * cz,
            ixx + mass * (cy * cy + cz * cz),
            iyy + mass * (cx * cx + cz * cz),
            izz + mass * (cx * cx + cy * cy),
            ixy - mass * cx * cy,
            ixz - mass * cx * cz,
            iyz - mass * cy * cz)


def _add_point_mass(inertial, mass, point):
    """Add a point mass at ``point`` to an (m, h, I_O) tuple."""
    m, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz = inertial
    px, py, pz = point
    return (m + mass, hx + mass * px, hy + mass * py, hz + mass * pz,
            ixx + mass * (py * py + pz * pz), iyy + mass * (px * px + pz * pz),
            izz + mass * (px * px + py * py),
            ixy - mass * px * py, ixz - mass * px * pz, iyz - mass * py * pz)


def _check_finite(name: str, value: Any) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: must be a finite number") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} = {x}: must be finite")
    return x


def _check_real(name: str, value: Any, rule: str = "") -> float:
    """Finite float satisfying ``rule`` in {'', '>0', '>=0'}."""
    x = _check_finite(name, value)
    if rule == ">0" and not x > 0.0:
        raise ValueError(f"{name} = {x}: must be > 0")
    if rule == ">=0" and not x >= 0.0:
        raise ValueError(f"{name} = {x}: must be >= 0")
    return x


def _check_length(name: str, values: Any, length: int) -> list:
    if isinstance(values, (str, bytes)):
        raise ValueError(f"{name}: expected a sequence of {length} entries, got {values!r}")
    try:
        items = list(values)
    except TypeError:
        raise ValueError(f"{name}: expected a sequence of {length} entries, got {values!r}") from None
    if len(items) != length:
        raise ValueError(f"{name}: expected {length} entries, got {len(items)}")
    return items


def _vector(name: str, values: Any, length: int, rule: str = "") -> tuple[float, ...]:
    items = _check_length(name, values, length)
    return tuple(_check_real(f"{name}[{i}]", v, rule) for i, v in enumerate(items))


def _check_inertia(name: str, entries: tuple[float, ...]) -> None:
    """Physically realisable inertia: Sigma = tr(I)/2 E - I (the second moment of
    the mass distribution) is positive semi-definite, which is equivalent to
    non-negative principal moments obeying the triangle inequality."""
    ixx, ixy, ixz, iyy, iyz, izz = entries
    half_trace = 0.5 * (ixx + iyy + izz)
    sxx, syy, szz = half_trace - ixx, half_trace - iyy, half_trace - izz
    sxy, sxz, syz = -ixy, -ixz, -iyz
    scale = max(abs(half_trace), 1.0e-300)
    tol = INERTIA_REL_TOL
    minors1 = (sxx, syy, szz)
    minors2 = (sxx * syy - sxy * sxy, sxx * szz - sxz * sxz, syy * szz - syz * syz)
    minor3 = (sxx * (syy * szz - syz * syz) - sxy * (sxy * szz - syz * sxz)
              + sxz * (sxy * syz - syy * sxz))
    if (min(minors1) < -tol * scale or min(minors2) < -tol * scale ** 2
            or minor3 < -tol * scale ** 3):
        raise ValueError(f"{name} = {entries}: not a physical inertia (principal moments must be "
                         ">= 0 and satisfy the triangle inequality)")


def default_true_friction(coulomb: float, viscous: float) -> JointFriction:
    """The plant's true friction of one joint built from its Coulomb and viscous figures.

    Parameters
    ----------
    coulomb : float
        Coulomb torque ``c`` (N m).
    viscous : float
        Viscous coefficient ``d`` (N m s/rad).

    Returns
    -------
    JointFriction
        ``s = TRUE_STICTION_RATIO c``, ``a = k = TRUE_FRICTION_RATE``,
        ``b = TRUE_STRIBECK_SLOW_RATE``, ``c``, ``d``.
    """
    return JointFriction(stiction=TRUE_STICTION_RATIO * coulomb,
                         stribeck_fast=TRUE_FRICTION_RATE,
                         stribeck_slow=TRUE_STRIBECK_SLOW_RATE,
                         coulomb=coulomb,
                         coulomb_rate=TRUE_FRICTION_RATE,
                         viscous=viscous)


def _as_friction(name: str, value: Any) -> JointFriction:
    if isinstance(value, JointFriction):
        friction = value
    else:
        items = _check_length(name, value, len(JointFriction.__dataclass_fields__))
        try:
            friction = JointFriction(*items)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name}: {exc}") from None
    if friction.stiction > 0.0 and friction.stribeck_fast < friction.stribeck_slow:
        raise ValueError(f"{name}.stribeck_fast = {friction.stribeck_fast}: must be >= "
                         f"stribeck_slow = {friction.stribeck_slow} (the break-away hump "
                         "must add to the Coulomb torque)")
    return friction


# ---------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Elfin3Params:
    """Physical and numerical parameters of the Elfin3 plant, validated on construction.

    Every per-joint field holds ``N_JOINTS`` entries, joint 1 first.  Lists
    are accepted and stored as tuples of floats.  A bad value raises
    ``ValueError`` naming the field (and index) and the rule.

    Parameters
    ----------
    joint_names : sequence of str
        Joint names (informational).
    origin_xyz : sequence of 3-sequences
        Joint frame origin in the parent link frame (m).
    origin_rpy : sequence of 3-sequences
        Fixed roll, pitch, yaw of the joint frame (rad), snapped to exact
        multiples of pi/2 within ``ROUNDED_ANGLE_TOL``.
    link_mass : sequence of float
        Link masses (kg), > 0.
    link_com : sequence of 3-sequences
        Link centres of mass in the link frame (m).
    link_inertia : sequence of 6-sequences
        Link inertia about the centre of mass in the link frame (kg m^2), in
        the order ``INERTIA_KEYS`` = (ixx, ixy, ixz, iyy, iyz, izz); must be
        physically realisable.
    gear_ratio : sequence of float
        Gear reduction (motor turns per joint turn), > 0.
    rotor_inertia : sequence of float
        Motor rotor inertia on the motor side (kg m^2), >= 0; it enters
        ``M`` as ``gear_ratio**2 * rotor_inertia`` on the diagonal.
    effort_limit : sequence of float
        Torque limits (N m), > 0; the commanded torque is clipped to them.
    friction : sequence of JointFriction or 6-sequences
        True joint friction (6-sequences are read as the fields of
        :class:`JointFriction` in order).
    tool_offset_z : float
        Tool point along the last joint's z axis (m).
    encoder_counts_per_motor_rev : int
        Encoder counts per motor revolution, > 0.
    payload_mass : float, default 0
        Point mass at the tool point (kg), >= 0.
    payload_step_time : float or None, default None
        Time (s) at which the payload becomes ``payload_mass_after``.
    payload_mass_after : float or None, default None
        Payload after the step (kg), >= 0; required with ``payload_step_time``.
    gravity : float, default GRAVITY
        Gravitational acceleration along -z of the base (m/s^2).
    quantise_encoder : bool, default False
        When true :meth:`Elfin3Arm.measured_q` rounds to the encoder resolution
        ``2 pi / (encoder_counts_per_motor_rev * gear_ratio)``.
    max_substep : float, default DEFAULT_MAX_SUBSTEP
        Largest integration substep (s), > 0.
    integrator : str, default "rk4"
        A key of :data:`plant_models.integrators.METHODS` ("rk4" or "heun").
    """

    joint_names: tuple[str, ...]
    origin_xyz: tuple[tuple[float, float, float], ...]
    origin_rpy: tuple[tuple[float, float, float], ...]
    link_mass: tuple[float, ...]
    link_com: tuple[tuple[float, float, float], ...]
    link_inertia: tuple[tuple[float, ...], ...]
    gear_ratio: tuple[float, ...]
    rotor_inertia: tuple[float, ...]
    effort_limit: tuple[float, ...]
    friction: tuple[JointFriction, ...]
    tool_offset_z: float
    encoder_counts_per_motor_rev: int
    payload_mass: float = 0.0
    payload_step_time: float | None = None
    payload_mass_after: float | None = None
    gravity: float = GRAVITY
    quantise_encoder: bool = False
    max_substep: float = DEFAULT_MAX_SUBSTEP
    integrator: str = "rk4"

    def __post_init__(self):
        n = N_JOINTS
        put = object.__setattr__
        names = _check_length("joint_names", self.joint_names, n)
        put(self, "joint_names", tuple(str(x) for x in names))
        for key in ("origin_xyz", "link_com"):
            rows = _check_length(key, getattr(self, key), n)
            put(self, key, tuple(_vector(f"{key}[{i}]", r, 3) for i, r in enumerate(rows)))
        rows = _check_length("origin_rpy", self.origin_rpy, n)
        put(self, "origin_rpy", tuple(tuple(snap_quarter_turn(a) for a in _vector(f"origin_rpy[{i}]", r, 3))
                                      for i, r in enumerate(rows)))
        put(self, "link_mass", _vector("link_mass", self.link_mass, n, ">0"))
        rows = _check_length("link_inertia", self.link_inertia, n)
        inertia = tuple(_vector(f"link_inertia[{i}]", r, len(INERTIA_KEYS)) for i, r in enumerate(rows))
        for i, entries in enumerate(inertia):
            _check_inertia(f"link_inertia[{i}]", entries)
        put(self, "link_inertia", inertia)
        put(self, "gear_ratio", _vector("gear_ratio", self.gear_ratio, n, ">0"))
        put(self, "rotor_inertia", _vector("rotor_inertia", self.rotor_inertia, n, ">=0"))
        put(self, "effort_limit", _vector("effort_limit", self.effort_limit, n, ">0"))
        rows = _check_length("friction", self.friction, n)
        put(self, "friction", tuple(_as_friction(f"friction[{i}]", r) for i, r in enumerate(rows)))
        put(self, "tool_offset_z", _check_real("tool_offset_z", self.tool_offset_z))
        counts = self.encoder_counts_per_motor_rev
        if isinstance(counts, bool) or not isinstance(counts, int) or counts <= 0:
            raise ValueError(f"encoder_counts_per_motor_rev = {counts!r}: must be an integer > 0")
        put(self, "payload_mass", _check_real("payload_mass", self.payload_mass, ">=0"))
        if (self.payload_step_time is None) != (self.payload_mass_after is None):
            raise ValueError("payload_step_time and payload_mass_after: give both or neither "
                             f"(got {self.payload_step_time!r} and {self.payload_mass_after!r})")
        if self.payload_step_time is not None:
            put(self, "payload_step_time", _check_real("payload_step_time", self.payload_step_time, ">=0"))
            put(self, "payload_mass_after", _check_real("payload_mass_after", self.payload_mass_after, ">=0"))
        put(self, "gravity", _check_real("gravity", self.gravity))
        if not isinstance(self.quantise_encoder, bool):
            raise ValueError(f"quantise_encoder = {self.quantise_encoder!r}: must be True or False")
        put(self, "max_substep", _check_real("max_substep", self.max_substep, ">0"))
        if self.integrator not in METHODS:
            raise ValueError(f"integrator = {self.integrator!r}: must be one of {sorted(METHODS)}")

    # -- derived figures ----------------------------------------------------
    @property
    def reflected_rotor_inertia(self) -> tuple[float, ...]:
        """``gear_ratio**2 * rotor_inertia`` per joint (kg m^2), added to the diagonal of M."""
        return tuple(g * g * j for g, j in zip(self.gear_ratio, self.rotor_inertia))

    @property
    def encoder_resolution(self) -> tuple[float, ...]:
        """Joint-side encoder resolution ``2 pi / (counts * gear_ratio)`` (rad)."""
        return tuple(FULL_TURN / (self.encoder_counts_per_motor_rev * g) for g in self.gear_ratio)

    def payload_mass_at(self, t: float) -> float:
        """Payload mass (kg) in force at time ``t`` (s)."""
        if self.payload_step_time is not None and t >= self.payload_step_time - PAYLOAD_TIME_TOL:
            return self.payload_mass_after
        return self.payload_mass

    # -- construction from the data file --------------------------------------
    @classmethod
    def from_json(cls, path: str | PathLike | None = None, **overrides: Any) -> "Elfin3Params":
        """Parameters from an Elfin3 data file, with field overrides.

        Parameters
        ----------
        path : path-like, optional
            The json file; default ``DATA_FILE`` (the package's own copy).
        **overrides
            Any field of :class:`Elfin3Params`, e.g. ``payload_mass=1.0`` or
            ``friction=[NO_FRICTION] * 6``.

        Returns
        -------
        Elfin3Params

        Raises
        ------
        ValueError
            A malformed file, an unknown override or a bad value.

        Examples
        --------
        >>> p = Elfin3Params.from_json(payload_mass=1.0)
        >>> p.payload_mass, round(p.reflected_rotor_inertia[0], 6)
        (1.0, 0.153015)
        """
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ValueError(f"unknown Elfin3Params field(s) {unknown}; known: {sorted(known)}")
        with open(DATA_FILE if path is None else path, encoding="utf-8") as stream:
            data = json.load(stream)
        try:
            joints = data["joints"]
            drive = data["not_from_vendor"]
            for i, joint in enumerate(joints):
                axis = tuple(float(a) for a in joint["axis"])
                if axis != JOINT_AXIS:
                    raise ValueError(f"joints[{i}].axis = {axis}: only {JOINT_AXIS} (the local z) "
                                     "is supported")
            values = dict(
                joint_names=[j["name"] for j in joints],
                origin_xyz=[j["origin_xyz_m"] for j in joints],
                origin_rpy=[j["origin_rpy_rad"] for j in joints],
                link_mass=[j["link_mass_kg"] for j in joints],
                link_com=[j["link_com_m"] for j in joints],
                link_inertia=[[j["link_inertia_kgm2"][k] for k in INERTIA_KEYS] for j in joints],
                gear_ratio=[j["gear_ratio"] for j in joints],
                rotor_inertia=drive["rotor_inertia_motor_side_kgm2"],
                effort_limit=[j["effort_limit_Nm"] for j in joints],
                friction=[default_true_friction(float(c), float(d))
                          for c, d in zip(drive["coulomb_friction_Nm"],
                                          drive["viscous_friction_Nms_per_rad"])],
                tool_offset_z=data["tool_offset_z_m"],
                encoder_counts_per_motor_rev=data["encoder_counts_per_motor_rev"],
            )
        except (KeyError, TypeError) as exc:
            raise ValueError(f"malformed Elfin3 data file: missing or bad entry {exc}") from None
        values.update(overrides)
        return cls(**values)


# ---------------------------------------------------------------------------
# the arm
# ---------------------------------------------------------------------------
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
        links = [_inertia_about_origin(m, c, i) for m, c, i in zip(p.link_mass, p.link_com, p.link_inertia)]
        self._links_by_payload = {}
        for mass in {p.payload_mass, p.payload_mass_after}:
            if mass is not None:
                last = _add_point_mass(links[-1], mass, self._tool_point)
                self._links_by_payload[mass] = tuple(links[:-1]) + (last,)
        self._rotor = p.reflected_rotor_inertia
        self._friction = tuple(f.as_tuple() for f in p.friction)
        self._limits = p.effort_limit
        self._resolution = p.encoder_resolution
        self._tau_total = list(_ZERO_VECTOR)
        self.reset(_ZERO_VECTOR if q0 is None else q0, dq0, t0)

    # -- state ----------------------------------------------------------------
    def reset(self, q0: Sequence[float], dq0: Sequence[float] | None = None, t0: float = 0.0) -> None:
        """Set the state: positions ``q0`` (rad), velocities ``dq0`` (default 0), time ``t0`` (s)."""
        q = _vector("q0", q0, N_JOINTS)
        dq = _ZERO_VECTOR if dq0 is None else _vector("dq0", dq0, N_JOINTS)
        self._t = _check_real("t0", t0)
        self._x = list(q) + list(dq)
        self._tau_applied = list(_ZERO_VECTOR)
        self._select_payload(self._t)

    def _select_payload(self, t: float) -> None:
        self._payload = self.params.payload_mass_at(t)
        self._links = self._links_by_payload[self._payload]

    @property
    def q(self) -> tuple[float, ...]:
        """Joint positions (rad)."""
        return tuple(self._x[:N_JOINTS])

    @property
    def dq(self) -> tuple[float, ...]:
        """Joint velocities (rad/s)."""
        return tuple(self._x[N_JOINTS:])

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

        With ``params.quantise_encoder`` each position is rounded to the nearest
        multiple of the joint-side resolution ``params.encoder_resolution``;
        otherwise the exact positions.
        """
        q = self._x[:N_JOINTS]
        if not self.params.quantise_encoder:
            return list(q)
        return [round(x / r) * r for x, r in zip(q, self._resolution)]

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
        return {"t": self._t, "q": list(self._x[:N_JOINTS]), "dq": list(self._x[N_JOINTS:]),
                "tau_applied": list(self._tau_applied)}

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
        self._t = t
        self._x = list(q) + list(dq)
        self._tau_applied = list(tau)
        self._select_payload(t)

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
        t0, x = self._t, self._x
        t_end = t0 + dt
        t_split = self.params.payload_step_time
        max_substep = self.params.max_substep
        method = self.params.integrator
        try:
            if t_split is not None and t0 + PAYLOAD_TIME_TOL < t_split < t_end - PAYLOAD_TIME_TOL:
                x = integrate(self._derivative, t0, x, t_split - t0, max_substep, method)
                self._select_payload(t_split)
                x = integrate(self._derivative, t_split, x, t_end - t_split, max_substep, method)
            else:
                x = integrate(self._derivative, t0, x, dt, max_substep, method)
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

    def _derivative(self, t: float, x: Sequence[float]) -> list[float]:
        """State derivative (dq, ddq) under the held torque and the true friction."""
        n = N_JOINTS
        q, dq = x[:n], x[n:]
        tanh = math.tanh
        rhs = []
        for tau, v, (s, a, b, c, k, d) in zip(self._tau_total, dq, self._friction):
            rhs.append(tau - (s * (tanh(a * v) - tanh(b * v)) + c * tanh(k * v) + d * v))
        rotations = self._rotations(q)
        bias = self._rnea(rotations, dq, _ZERO_VECTOR, self.params.gravity)
        for i in range(n):
            rhs[i] -= bias[i]
        ddq = _solve_spd(self._crba(rotations), rhs)
        return dq + ddq

    # -- dynamics (public) ------------------------------------------------------
    def mass_matrix(self, q: Sequence[float]) -> list[list[float]]:
        """Joint-space inertia ``M(q) + diag(Jr)`` (kg m^2), composite-rigid-body algorithm."""
        return self._crba(self._rotations(_vector("q", q, N_JOINTS)))

    def rnea(self, q: Sequence[float], dq: Sequence[float], ddq: Sequence[float]) -> list[float]:
        """Inverse dynamics ``(M + diag(Jr)) ddq + C dq + G`` (N m), recursive Newton-Euler."""
        q = _vector("q", q, N_JOINTS)
        return self._rnea(self._rotations(q), _vector("dq", dq, N_JOINTS),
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
        rotations = self._rotations(q)
        bias = self._rnea(rotations, dq, _ZERO_VECTOR, self.params.gravity)
        return _solve_spd(self._crba(rotations), [a - b for a, b in zip(tau, bias)])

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
            energy += mass * g * (origin[2] + _matvec3(rot, com)[2])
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
            offset = _matvec3(rot, xyz)
            origin = (origin[0] + offset[0], origin[1] + offset[1], origin[2] + offset[2])
            rot = _matmul3(_matmul3(rot, fixed), _rot_z(angle))
            poses.append((rot, origin))
        return poses

    def forward_kinematics(self, q: Sequence[float]) -> tuple[float, float, float]:
        """Tool point (x, y, z) in the base frame (m)."""
        rot, origin = self.link_poses(q)[-1]
        offset = _matvec3(rot, self._tool_point)
        return (origin[0] + offset[0], origin[1] + offset[1], origin[2] + offset[2])

    def jacobian(self, q: Sequence[float]) -> list[list[float]]:
        """Positional Jacobian of the tool point, 3x6 (m/rad): column j = z_j x (p - o_j)."""
        poses = self.link_poses(q)
        rot, origin = poses[-1]
        offset = _matvec3(rot, self._tool_point)
        p = tuple(o + d for o, d in zip(origin, offset))
        jac = [[0.0] * N_JOINTS for _ in range(3)]
        for j, (r, o) in enumerate(poses):
            zx, zy, zz = r[0][2], r[1][2], r[2][2]
            dx, dy, dz = p[0] - o[0], p[1] - o[1], p[2] - o[2]
            jac[0][j] = zy * dz - zz * dy
            jac[1][j] = zz * dx - zx * dz
            jac[2][j] = zx * dy - zy * dx
        return jac

    # -- kernels on plain floats (hot path) -------------------------------------
    def _rotations(self, q: Sequence[float]) -> list[tuple[float, ...]]:
        """Rows-first R_i = R0_i Rz(q_i) (link i axes in its parent) as 9-tuples."""
        cos, sin = math.cos, math.sin
        out = []
        for (b00, b01, b02, b10, b11, b12, b20, b21, b22), angle in zip(self._R0, q):
            c, s = cos(angle), sin(angle)
            out.append((c * b00 + s * b01, c * b01 - s * b00, b02,
                        c * b10 + s * b11, c * b11 - s * b10, b12,
                        c * b20 + s * b21, c * b21 - s * b20, b22))
        return out

    def _rnea(self, rotations, dq, ddq, gravity) -> list[float]:
        """Recursive Newton-Euler in link coordinates, moments about the link origins.

        Gravity enters as an upward acceleration of the base.  Returns
        ``(M + diag(Jr)) ddq + C dq + G``.
        """
        links, offsets, has_offset = self._links, self._P, self._has_offset
        wx = wy = wz = dwx = dwy = dwz = 0.0
        ax, ay, az = 0.0, 0.0, gravity
        forces = []
        for i in range(N_JOINTS):
            a00, a01, a02, a10, a11, a12, a20, a21, a22 = rotations[i]
            if has_offset[i]:
                px, py, pz = offsets[i]
                cx, cy, cz = wy * pz - wz * py, wz * px - wx * pz, wx * py - wy * px
                bx = ax + dwy * pz - dwz * py + wy * cz - wz * cy
                by = ay + dwz * px - dwx * pz + wz * cx - wx * cz
                bz = az + dwx * py - dwy * px + wx * cy - wy * cx
            else:
                bx, by, bz = ax, ay, az
            ax = a00 * bx + a10 * by + a20 * bz
            ay = a01 * bx + a11 * by + a21 * bz
            az = a02 * bx + a12 * by + a22 * bz
            ux = a00 * wx + a10 * wy + a20 * wz
            uy = a01 * wx + a11 * wy + a21 * wz
            uz = a02 * wx + a12 * wy + a22 * wz
            v = dq[i]
            ex = a00 * dwx + a10 * dwy + a20 * dwz + uy * v
            ey = a01 * dwx + a11 * dwy + a21 * dwz - ux * v
            dwz = a02 * dwx + a12 * dwy + a22 * dwz + ddq[i]
            dwx, dwy = ex, ey
            wx, wy, wz = ux, uy, uz + v
            m, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz = links[i]
            # force m a_com = m a + dw x h + w x (w x h)
            cx, cy, cz = wy * hz - wz * hy, wz * hx - wx * hz, wx * hy - wy * hx
            fx = m * ax + dwy * hz - dwz * hy + wy * cz - wz * cy
            fy = m * ay + dwz * hx - dwx * hz + wz * cx - wx * cz
            fz = m * az + dwx * hy - dwy * hx + wx * cy - wy * cx
            # moment about the origin I dw + w x (I w) + h x a
            lx = ixx * wx + ixy * wy + ixz * wz
            ly = ixy * wx + iyy * wy + iyz * wz
            lz = ixz * wx + iyz * wy + izz * wz
            forces.append((fx, fy, fz,
                           ixx * dwx + ixy * dwy + ixz * dwz + wy * lz - wz * ly + hy * az - hz * ay,
                           ixy * dwx + iyy * dwy + iyz * dwz + wz * lx - wx * lz + hz * ax - hx * az,
                           ixz * dwx + iyz * dwy + izz * dwz + wx * ly - wy * lx + hx * ay - hy * ax))
        tau = [0.0] * N_JOINTS
        rotor = self._rotor
        last = N_JOINTS - 1
        fx, fy, fz, nx, ny, nz = forces[last]
        tau[last] = nz + rotor[last] * ddq[last]
        for i in range(last - 1, -1, -1):
            a00, a01, a02, a10, a11, a12, a20, a21, a22 = rotations[i + 1]
            px, py, pz = offsets[i + 1]
            gx = a00 * fx + a01 * fy + a02 * fz
            gy = a10 * fx + a11 * fy + a12 * fz
            gz = a20 * fx + a21 * fy + a22 * fz
            lx, ly, lz, mx, my, mz = forces[i]
            nx, ny, nz = (mx + a00 * nx + a01 * ny + a02 * nz + py * gz - pz * gy,
                          my + a10 * nx + a11 * ny + a12 * nz + pz * gx - px * gz,
                          mz + a20 * nx + a21 * ny + a22 * nz + px * gy - py * gx)
            fx, fy, fz = lx + gx, ly + gy, lz + gz
            tau[i] = nz + rotor[i] * ddq[i]
        return tau

    def _crba(self, rotations) -> list[list[float]]:
        """Composite-rigid-body algorithm in link coordinates; returns ``M + diag(Jr)``.

        One sweep from the tool to the base.  At frame ``i`` the composite
        body of links i..6 is formed (mass, first moment and inertia about
        origin i), and the spatial forces ``(f, n)`` that unit motions of the
        joints j >= i produce on their composites are carried into frame i:
        ``M_ij = n_z``.  Frame 1 needs only ``n_z``.
        """
        n = N_JOINTS
        links, offsets, has_offset, rotor = self._links, self._P, self._has_offset, self._rotor
        mass = [[0.0] * n for _ in range(n)]
        comp = links[n - 1]
        cm, chx, chy, chz, cxx, cyy, czz, cxy, cxz, cyz = comp
        mass[n - 1][n - 1] = czz + rotor[n - 1]
        # joint motion s = (z, 0) at the origin: n = I_O z, f = z x h
        pending = [(-chy, chx, 0.0, cxz, cyz, czz)]
        for i in range(n - 2, -1, -1):
            a00, a01, a02, a10, a11, a12, a20, a21, a22 = rotations[i + 1]
            offset = has_offset[i + 1]
            px, py, pz = offsets[i + 1]
            row = mass[i]
            if i:
                moved = []
                for j, (fx, fy, fz, nx, ny, nz) in enumerate(pending, i + 1):
                    gx = a00 * fx + a01 * fy + a02 * fz
                    gy = a10 * fx + a11 * fy + a12 * fz
                    gz = a20 * fx + a21 * fy + a22 * fz
                    ex = a00 * nx + a01 * ny + a02 * nz
                    ey = a10 * nx + a11 * ny + a12 * nz
                    ez = a20 * nx + a21 * ny + a22 * nz
                    if offset:
                        ex += py * gz - pz * gy
                        ey += pz * gx - px * gz
                        ez += px * gy - py * gx
                    moved.append((gx, gy, gz, ex, ey, ez))
                    row[j] = mass[j][i] = ez
                pending = moved
            else:
                for j, (fx, fy, fz, nx, ny, nz) in enumerate(pending, 1):
                    ez = a20 * nx + a21 * ny + a22 * nz
                    if offset:
                        ez += px * (a10 * fx + a11 * fy + a12 * fz) - py * (a00 * fx + a01 * fy + a02 * fz)
                    row[j] = mass[j][0] = ez
            # the child composite (about its origin p, child axes) into this frame
            hx = a00 * chx + a01 * chy + a02 * chz
            hy = a10 * chx + a11 * chy + a12 * chz
            hz = a20 * chx + a21 * chy + a22 * chz
            t00 = a00 * cxx + a01 * cxy + a02 * cxz
            t01 = a00 * cxy + a01 * cyy + a02 * cyz
            t02 = a00 * cxz + a01 * cyz + a02 * czz
            t10 = a10 * cxx + a11 * cxy + a12 * cxz
            t11 = a10 * cxy + a11 * cyy + a12 * cyz
            t12 = a10 * cxz + a11 * cyz + a12 * czz
            t20 = a20 * cxx + a21 * cxy + a22 * cxz
            t21 = a20 * cxy + a21 * cyy + a22 * cyz
            t22 = a20 * cxz + a21 * cyz + a22 * czz
            jxx = t00 * a00 + t01 * a01 + t02 * a02
            jyy = t10 * a10 + t11 * a11 + t12 * a12
            jzz = t20 * a20 + t21 * a21 + t22 * a22
            jxy = t00 * a10 + t01 * a11 + t02 * a12
            jxz = t00 * a20 + t01 * a21 + t02 * a22
            jyz = t10 * a20 + t11 * a21 + t12 * a22
            if offset:
                # move the reference point from the child origin p to this origin:
                # I_A = I_B + (2 h.p - m|p|^2) E - h p^T - p h^T + m p p^T, h about A
                hx += cm * px
                hy += cm * py
                hz += cm * pz
                s = 2.0 * (hx * px + hy * py + hz * pz) - cm * (px * px + py * py + pz * pz)
                jxx += s - 2.0 * hx * px + cm * px * px
                jyy += s - 2.0 * hy * py + cm * py * py
                jzz += s - 2.0 * hz * pz + cm * pz * pz
                jxy += cm * px * py - hx * py - px * hy
                jxz += cm * px * pz - hx * pz - px * hz
                jyz += cm * py * pz - hy * pz - py * hz
            m, ohx, ohy, ohz, oxx, oyy, ozz, oxy, oxz, oyz = links[i]
            cm, chx, chy, chz = m + cm, ohx + hx, ohy + hy, ohz + hz
            cxx, cyy, czz, cxy, cxz, cyz = oxx + jxx, oyy + jyy, ozz + jzz, oxy + jxy, oxz + jxz, oyz + jyz
            row[i] = czz + rotor[i]
            pending.insert(0, (-chy, chx, 0.0, cxz, cyz, czz))
        return mass


def _solve_spd(matrix: Sequence[Sequence[float]], rhs: Sequence[float]) -> list[float]:
    """Solve ``matrix x = rhs`` for a symmetric positive definite 6x6 ``matrix``.

    Cholesky factorisation ``matrix = L L^T`` (lower triangle read) and two
    triangular solves, written out for n = ``N_JOINTS`` = 6: on plain floats
    the unrolled form is about five times faster than loops.

    Raises
    ------
    ValueError
        ``matrix`` is not positive definite.
    """
    sqrt = math.sqrt
    ((m00, _, _, _, _, _),
     (m10, m11, _, _, _, _),
     (m20, m21, m22, _, _, _),
     (m30, m31, m32, m33, _, _),
     (m40, m41, m42, m43, m44, _),
     (m50, m51, m52, m53, m54, m55)) = matrix
    d0 = m00
    if not d0 > 0.0:
        raise ValueError(f"mass matrix not positive definite (pivot 0 = {d0})")
    l00 = sqrt(d0)
    i0 = 1.0 / l00
    l10, l20, l30, l40, l50 = m10 * i0, m20 * i0, m30 * i0, m40 * i0, m50 * i0
    d1 = m11 - l10 * l10
    if not d1 > 0.0:
        raise ValueError(f"mass matrix not positive definite (pivot 1 = {d1})")
    i1 = 1.0 / sqrt(d1)
    l21 = (m21 - l20 * l10) * i1
    l31 = (m31 - l30 * l10) * i1
    l41 = (m41 - l40 * l10) * i1
    l51 = (m51 - l50 * l10) * i1
    d2 = m22 - l20 * l20 - l21 * l21
    if not d2 > 0.0:
        raise ValueError(f"mass matrix not positive definite (pivot 2 = {d2})")
    i2 = 1.0 / sqrt(d2)
    l32 = (m32 - l30 * l20 - l31 * l21) * i2
    l42 = (m42 - l40 * l20 - l41 * l21) * i2
    l52 = (m52 - l50 * l20 - l51 * l21) * i2
    d3 = m33 - l30 * l30 - l31 * l31 - l32 * l32
    if not d3 > 0.0:
        raise ValueError(f"mass matrix not positive definite (pivot 3 = {d3})")
    i3 = 1.0 / sqrt(d3)
    l43 = (m43 - l40 * l30 - l41 * l31 - l42 * l32) * i3
    l53 = (m53 - l50 * l30 - l51 * l31 - l52 * l32) * i3
    d4 = m44 - l40 * l40 - l41 * l41 - l42 * l42 - l43 * l43
    if not d4 > 0.0:
        raise ValueError(f"mass matrix not positive definite (pivot 4 = {d4})")
    i4 = 1.0 / sqrt(d4)
    l54 = (m54 - l50 * l40 - l51 * l41 - l52 * l42 - l53 * l43) * i4
    d5 = m55 - l50 * l50 - l51 * l51 - l52 * l52 - l53 * l53 - l54 * l54
    if not d5 > 0.0:
        raise ValueError(f"mass matrix not positive definite (pivot 5 = {d5})")
    i5 = 1.0 / sqrt(d5)
    b0, b1, b2, b3, b4, b5 = rhs
    y0 = b0 * i0
    y1 = (b1 - l10 * y0) * i1
    y2 = (b2 - l20 * y0 - l21 * y1) * i2
    y3 = (b3 - l30 * y0 - l31 * y1 - l32 * y2) * i3
    y4 = (b4 - l40 * y0 - l41 * y1 - l42 * y2 - l43 * y3) * i4
    y5 = (b5 - l50 * y0 - l51 * y1 - l52 * y2 - l53 * y3 - l54 * y4) * i5
    x5 = y5 * i5
    x4 = (y4 - l54 * x5) * i4
    x3 = (y3 - l43 * x4 - l53 * x5) * i3
    x2 = (y2 - l32 * x3 - l42 * x4 - l52 * x5) * i2
    x1 = (y1 - l21 * x2 - l31 * x3 - l41 * x4 - l51 * x5) * i1
    x0 = (y0 - l10 * x1 - l20 * x2 - l30 * x3 - l40 * x4 - l50 * x5) * i0
    return [x0, x1, x2, x3, x4, x5]
