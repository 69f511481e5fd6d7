"""A serial arm as data: the one description the rigid-body engine (``plant_models/native/arm_engine.c``) is
generated from, whatever it came from (a URDF file through :mod:`.urdf`, or the Elfin3's data file).

Conventions (those of the engine, and of :mod:`plant_models.elfin3.kernels`):

* frame 0 is the base; joint frame ``i`` (= the frame of moving link ``i``) sits in frame ``i - 1`` at the
  translation ``origin_xyz[i]`` followed by the fixed rotation ``fixed_rows[i]`` (rows first, 9 floats);
* every joint moves along its local z axis: a revolute joint turns the frame by ``Rz(q_i)`` after the fixed
  rotation, a prismatic joint translates it by ``q_i`` along that z (a URDF axis is rotated onto z when the
  description is made, so the engine knows one axis);
* ``links[i]`` is link ``i`` with every body fixed to it (merged fixed joints, locked joints, branches) as
  ``(m, m c_x, m c_y, m c_z, I_xx, I_yy, I_zz, I_xy, I_xz, I_yz)`` about the frame's origin, in its axes (the
  tensor's entries, not products of inertia: ``I_xy = -sum m x y``);
* ``tool_point`` is the tool point in the last joint frame; the payload is a point mass there.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["ArmDescription", "REVOLUTE", "PRISMATIC", "JOINT_TYPES", "DEFAULT_GRAVITY", "DEFAULT_MAX_SUBSTEP",
           "DEFAULT_ENCODER_COUNTS", "DEFAULT_COULOMB_RATE"]

REVOLUTE = "revolute"
PRISMATIC = "prismatic"
JOINT_TYPES = (REVOLUTE, PRISMATIC)
DEFAULT_GRAVITY = 9.81
DEFAULT_MAX_SUBSTEP = 5.0e-4
#: A 17-bit encoder on the motor (used only when the FMU's quantise_encoder is 1).
DEFAULT_ENCODER_COUNTS = 2 ** 17
#: The Coulomb smoothing rate k (s/rad) given to a URDF joint whose <dynamics friction> is > 0: tanh(k v)
#: reaches 0.9 at 0.01 rad/s (the Elfin3's true-friction rate, plant_models.elfin3.params.TRUE_FRICTION_RATE).
DEFAULT_COULOMB_RATE = 150.0


@dataclass(frozen=True)
class ArmDescription:
    """A serial chain of ``n`` moving joints, base to tip, with the figures the plant FMU starts from."""

    name: str                                   # the FMU's name (model identifier without _fmi2/_fmi3)
    source: str                                 # where it came from (a file path), for messages and docs
    joint_names: tuple[str, ...]                # as the source gives them
    joint_types: tuple[str, ...]                # REVOLUTE or PRISMATIC
    origin_xyz: tuple[tuple[float, float, float], ...]
    fixed_rows: tuple[tuple[float, ...], ...]   # 9 floats each, rows first
    links: tuple[tuple[float, ...], ...]        # 10 floats each (see the module docstring)
    tool_point: tuple[float, float, float]
    effort_limit: tuple[float, ...]             # N m (N for a prismatic joint); inf: no limit
    friction: tuple[tuple[float, ...], ...]     # (s, a, b, c, k, d) per joint (plant_models.friction)
    link_names: tuple[str, ...] = ()            # the moving link of each joint
    base_link: str = ""
    tip_link: str = ""
    gear_ratio: tuple[float, ...] = ()          # default 1 per joint
    rotor_inertia: tuple[float, ...] = ()       # motor side, default 0 per joint
    lower: tuple[float, ...] = ()               # joint position limits (informational; -inf/inf if none)
    upper: tuple[float, ...] = ()
    velocity_limit: tuple[float, ...] = ()
    q0: tuple[float, ...] = ()                  # default start pose, default 0 per joint
    encoder_counts_per_motor_rev: int = DEFAULT_ENCODER_COUNTS
    gravity: float = DEFAULT_GRAVITY
    max_substep: float = DEFAULT_MAX_SUBSTEP
    payload_mass: float = 0.0
    notes: tuple[str, ...] = field(default=())  # what the maker of the description decided (merged, locked...)

    def __post_init__(self):
        n = len(self.joint_names)
        put = object.__setattr__
        if n < 1:
            raise ValueError(f"{self.source}: the chain has no moving joint")
        for key, default in (("gear_ratio", 1.0), ("rotor_inertia", 0.0), ("lower", -math.inf),
                             ("upper", math.inf), ("velocity_limit", math.inf), ("q0", 0.0)):
            if not getattr(self, key):
                put(self, key, (default,) * n)
        if not self.link_names:
            put(self, "link_names", tuple(f"link{i + 1}" for i in range(n)))
        for key in ("joint_types", "origin_xyz", "fixed_rows", "links", "effort_limit", "friction", "link_names",
                    "gear_ratio", "rotor_inertia", "lower", "upper", "velocity_limit", "q0"):
            value = tuple(getattr(self, key))
            if len(value) != n:
                raise ValueError(f"{self.source}: {key} has {len(value)} entries for {n} joints")
            put(self, key, value)
        for i, t in enumerate(self.joint_types):
            if t not in JOINT_TYPES:
                raise ValueError(f"{self.source}: joint {self.joint_names[i]!r}: type {t!r}, not one of {JOINT_TYPES}")
        for key, width in (("origin_xyz", 3), ("fixed_rows", 9), ("links", 10), ("friction", 6)):
            rows = tuple(tuple(float(x) for x in r) for r in getattr(self, key))
            for i, r in enumerate(rows):
                if len(r) != width or not all(math.isfinite(x) for x in r):
                    raise ValueError(f"{self.source}: {key} of joint {self.joint_names[i]!r}: {r}: "
                                     f"must be {width} finite numbers")
            put(self, key, rows)
        tool = tuple(float(x) for x in self.tool_point)
        if len(tool) != 3 or not all(math.isfinite(x) for x in tool):
            raise ValueError(f"{self.source}: tool_point {self.tool_point}: must be 3 finite numbers")
        put(self, "tool_point", tool)
        for key in ("effort_limit", "gear_ratio", "rotor_inertia", "lower", "upper", "velocity_limit", "q0"):
            put(self, key, tuple(float(x) for x in getattr(self, key)))

    @property
    def n(self) -> int:
        return len(self.joint_names)

    @property
    def has_offset(self) -> tuple[bool, ...]:
        """Per joint: whether its frame's origin is away from the parent's (a prismatic joint: always)."""
        return tuple(t == PRISMATIC or any(x != 0.0 for x in xyz)
                     for t, xyz in zip(self.joint_types, self.origin_xyz))

    @property
    def encoder_resolution(self) -> tuple[float, ...]:
        """Joint-side encoder resolution ``2 pi / (counts * gear_ratio)`` (rad, or m for a prismatic joint)."""
        return tuple(2.0 * math.pi / (self.encoder_counts_per_motor_rev * g) for g in self.gear_ratio)
