"""Elfin3 data and parameters: the data file, the constants, :class:`Elfin3Params` and its validation.

The arm's kinematic and inertial data come from ``data/elfin3.json`` (shipped
with the package, one folder up from this module), which transcribes the
vendor's URDF description:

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
from typing import Any

from ..drive import DriveParams, stribeck_defaults
from ..friction import JointFriction
from ..integrators import METHODS

__all__ = [
    "N_JOINTS",
    "GRAVITY",
    "DATA_FILE",
    "DEFAULT_MAX_SUBSTEP",
    "TRUE_STICTION_RATIO",
    "TRUE_FRICTION_RATE",
    "TRUE_STRIBECK_SLOW_RATE",
    "INERTIA_KEYS",
    "Elfin3Params",
    "default_true_friction",
    "snap_quarter_turn",
]

N_JOINTS = 6
"""Number of joints of the Elfin3."""

GRAVITY = 9.81
"""Gravitational acceleration (m/s^2), along -z of the base frame."""

DATA_FILE = Path(__file__).resolve().parent.parent / "data" / "elfin3.json"
#: The package's data, read once at import.  Inside an FMU the module stays imported after the folder it
#: was extracted to is removed (fmpy removes it after a run; the next instance reuses the module), so the
#: default data must not be read from the file again later.
_DEFAULT_DATA_TEXT = DATA_FILE.read_text(encoding="utf-8")
"""The package's own copy of the Elfin3 data, ``plant_models/data/elfin3.json`` (found relative to
this module, so that it still loads when the package is bundled under another name)."""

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


# ---------------------------------------------------------------------------
# validation helpers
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
    drive : DriveParams, optional
        The drive imperfections (:mod:`plant_models.drive`); default: none.  An
        elastic joint's motor inertia is the reflected rotor inertia
        ``gear_ratio**2 * rotor_inertia`` (then on the motor side, no longer in
        ``M``); ``drive.motor_inertia`` is not used.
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
    drive: DriveParams | None = None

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
        if self.drive is None:
            put(self, "drive", DriveParams(n, **stribeck_defaults(self.friction)))
        if not isinstance(self.drive, DriveParams) or self.drive.n != n:
            raise ValueError(f"drive: expected DriveParams for {n} joints, got {self.drive!r}")
        for i, elastic in enumerate(self.drive.elastic):
            if elastic and not self.rotor_inertia[i] > 0.0:
                raise ValueError(f"gear_stiffness[{i + 1}] = {self.drive.gear_stiffness[i]!r}: an elastic joint needs "
                                 f"rotor_inertia[{i + 1}] > 0 (got {self.rotor_inertia[i]!r})")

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
        if path is None:
            data = json.loads(_DEFAULT_DATA_TEXT)
        else:
            with open(path, encoding="utf-8") as stream:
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
