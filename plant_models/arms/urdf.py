"""Read a URDF file into an :class:`~plant_models.arms.description.ArmDescription`.

:func:`read_urdf` parses the file with :mod:`xml.etree`, builds the kinematic tree, picks the serial chain
from ``base`` to ``tip`` and brings it to the engine's conventions:

* the moving joints are the revolute, continuous (read as revolute) and prismatic joints on the path
  ``base -> tip`` (or only those named in ``joints``); every other joint below the base is *locked at 0*
  or fixed, and every body below the base that is not a moving link (fixed links, locked joints' links,
  side branches such as a gripper's fingers, links beyond the tip) is merged rigidly into the moving link
  it hangs from; what hangs rigidly off the base (before the first moving joint) does not move and is
  dropped; links above the base are ignored;
* a joint's axis ``a`` is turned onto its local z: its engine frame is ``origin`` then ``R_rpy Ra`` with
  ``Ra e_z = a`` (identity when ``a = z``, an exact signed permutation when ``a`` is +-x, +-y or -z), and
  everything fixed to its child link is re-expressed through ``Ra^T``;
* angles within ``ROUNDED_ANGLE_TOL`` (1e-4 rad) of a multiple of pi/2 are read as that multiple
  (:func:`plant_models.elfin3.params.snap_quarter_turn`), so that the fixed rotations stay exact;
* inertias are checked as the Elfin3's are (:func:`plant_models.elfin3.params._check_inertia`) and summed
  about each moving frame's origin (parallel-axis theorem).

The whole file is checked (every joint's type, every link's ``<inertial>``, the tree), not only the chain.
Every problem is one :class:`UrdfError` whose one-line message names the file and the joint or link.
What was decided (locked, merged, dropped, snapped...) is listed in the description's ``notes``.
"""
from __future__ import annotations

import math
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Iterable, Sequence

from ..elfin3.kernels import inertia_about_origin, matmul3, matvec3, rpy_matrix
from ..elfin3.params import ROUNDED_ANGLE_TOL, _check_inertia, snap_quarter_turn
from .description import DEFAULT_COULOMB_RATE, PRISMATIC, REVOLUTE, ArmDescription

__all__ = ["UrdfError", "read_urdf", "JOINT_KINDS", "MOVING_KINDS"]

#: The joint types of the URDF specification.
JOINT_KINDS = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: The types that can be a moving joint of the chain.
MOVING_KINDS = ("revolute", "continuous", "prismatic")
_FREE_KINDS = ("floating", "planar")          # moving, but not along one axis: never on the chain
_ENGINE_TYPE = {"revolute": REVOLUTE, "continuous": REVOLUTE, "prismatic": PRISMATIC}
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
_ZERO = (0.0, 0.0, 0.0)
_FEW = 8                                       # names listed in a message before "... and N more"


class UrdfError(ValueError):
    """A URDF file that cannot be read into an arm; the one-line message names the file and the joint or link."""


# ---------------------------------------------------------------------------------------------- the parsed file
@dataclass(frozen=True)
class _Inertial:
    mass: float
    com: tuple[float, float, float]                 # in the link frame
    rotation: tuple[tuple[float, ...], ...]         # inertial frame in the link frame
    inertia: tuple[float, ...]                      # (ixx, ixy, ixz, iyy, iyz, izz) about the com, inertial axes


@dataclass(frozen=True)
class _Joint:
    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]                # as written (default (1, 0, 0)), not normalised
    effort: float
    lower: float
    upper: float
    velocity: float
    damping: float
    friction: float
    mimic: str | None
    limits_equal: bool                              # <limit lower = upper> given (read as no position limits)


def _short_list(names: Sequence[str]) -> str:
    names = list(names)
    shown = ", ".join(names[:_FEW])
    return shown + (f" ... and {len(names) - _FEW} more" if len(names) > _FEW else "")


def _local(tag) -> str:
    return tag.rpartition("}")[2] if isinstance(tag, str) else ""


def _children(element, tag: str):
    return [c for c in element if _local(c.tag) == tag]


def _child(element, tag: str):
    found = _children(element, tag)
    return found[0] if found else None


class _Reader:
    """One file's parse: the links, the joints and the messages that name the file."""

    def __init__(self, source: str):
        self.source = source
        self.snapped: list[str] = []

    def error(self, message: str) -> UrdfError:
        return UrdfError(" ".join(f"{self.source}: {message}".split()))

    # -- numbers ----------------------------------------------------------------------------------------------
    def number(self, text, where: str, attribute: str) -> float:
        text = (text or "").strip()
        if not _NUMBER.fullmatch(text):
            raise self.error(f"{where}: {attribute}={text!r}: not a finite number")
        value = float(text)
        if not math.isfinite(value):
            raise self.error(f"{where}: {attribute}={text!r}: not a finite number")
        return value

    def numbers(self, element, attribute: str, count: int, default, where: str) -> tuple[float, ...]:
        if element is None or element.get(attribute) is None:
            return default
        text = element.get(attribute)
        parts = text.split()
        if len(parts) != count:
            raise self.error(f"{where}: {_local(element.tag)} {attribute}={text!r}: expected {count} numbers")
        return tuple(self.number(p, where, f"{_local(element.tag)} {attribute}") for p in parts)

    def origin(self, element, where: str):
        """(xyz, rotation) of an ``<origin>`` (identity if absent); rpy snapped to quarter turns."""
        origin = _child(element, "origin")
        xyz = self.numbers(origin, "xyz", 3, _ZERO, where)
        rpy = self.numbers(origin, "rpy", 3, _ZERO, where)
        snapped = tuple(snap_quarter_turn(a) for a in rpy)
        if snapped != rpy:
            self.snapped.append(where)
        return xyz, snapped

    # -- elements ---------------------------------------------------------------------------------------------
    def link(self, element) -> tuple[str, _Inertial | None, bool]:
        """(name, inertial or None, whether it was a massless frame: mass 0 and zero inertia)."""
        name = element.get("name")
        if not name:
            raise self.error("a <link> without a name")
        where = f"link {name!r}"
        inertial = _child(element, "inertial")
        if inertial is None:
            return name, None, False
        mass_element = _child(inertial, "mass")
        if mass_element is None or mass_element.get("value") is None:
            raise self.error(f"{where}: <inertial> without <mass value>")
        mass = self.number(mass_element.get("value"), where, "mass value")
        inertia_element = _child(inertial, "inertia")
        if inertia_element is None:
            raise self.error(f"{where}: <inertial> without <inertia>")
        inertia = []
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            if inertia_element.get(key) is None:
                raise self.error(f"{where}: <inertia> without {key}")
            inertia.append(self.number(inertia_element.get(key), where, f"inertia {key}"))
        inertia = tuple(inertia)
        if mass == 0.0 and not any(inertia):
            # the xacro idiom of a frame-only link (UR's tool0, Panda's link8): massless, as without <inertial>
            return name, None, True
        if not mass > 0.0:
            raise self.error(f"{where}: non-positive mass {mass:g} kg in its <inertial>")
        try:
            _check_inertia("inertia", inertia)
        except ValueError as exc:
            raise self.error(f"{where}: {exc}") from None
        xyz, rpy = self.origin(inertial, f"{where} <inertial>")
        return name, _Inertial(mass, xyz, rpy_matrix(rpy), inertia), False

    def joint(self, element) -> _Joint:
        name = element.get("name")
        if not name:
            raise self.error("a <joint> without a name")
        where = f"joint {name!r}"
        kind = element.get("type")
        if kind not in JOINT_KINDS:
            raise self.error(f"{where}: unknown type {kind!r} (a URDF joint is one of {', '.join(JOINT_KINDS)})")
        ends = []
        for tag in ("parent", "child"):
            end = _child(element, tag)
            if end is None or not end.get("link"):
                raise self.error(f"{where}: no <{tag} link=...>")
            ends.append(end.get("link"))
        xyz, rpy = self.origin(element, where)
        axis = self.numbers(_child(element, "axis"), "xyz", 3, (1.0, 0.0, 0.0), where)
        limit = _child(element, "limit")
        values = {}
        for key, default in (("effort", 0.0), ("lower", None), ("upper", None), ("velocity", 0.0)):
            text = None if limit is None else limit.get(key)
            values[key] = default if text is None else self.number(text, where, f"limit {key}")
        for key in ("effort", "velocity"):
            if values[key] < 0.0:
                raise self.error(f"{where}: limit {key}={values[key]:g}: must be >= 0")
        lower, upper = values["lower"], values["upper"]
        equal = lower is not None and upper is not None and lower == upper
        if lower is not None and upper is not None and lower > upper:
            raise self.error(f"{where}: limit lower={lower:g} > upper={upper:g}")
        if kind == "continuous" or equal:
            lower, upper = None, None
        dynamics = _child(element, "dynamics")
        damping = friction = 0.0
        if dynamics is not None:
            if dynamics.get("damping") is not None:
                damping = self.number(dynamics.get("damping"), where, "dynamics damping")
            if dynamics.get("friction") is not None:
                friction = self.number(dynamics.get("friction"), where, "dynamics friction")
            if damping < 0.0 or friction < 0.0:
                raise self.error(f"{where}: dynamics damping={damping:g} friction={friction:g}: must be >= 0")
        mimic = _child(element, "mimic")
        return _Joint(name=name, kind=kind, parent=ends[0], child=ends[1], xyz=xyz, rpy=rpy, axis=axis,
                      effort=math.inf if values["effort"] == 0.0 else values["effort"],
                      lower=-math.inf if lower is None else lower, upper=math.inf if upper is None else upper,
                      velocity=math.inf if values["velocity"] == 0.0 else values["velocity"],
                      damping=damping, friction=friction,
                      mimic=None if mimic is None else (mimic.get("joint") or "?"), limits_equal=equal)

    def reductions(self, root) -> tuple[dict[str, float], list[str]]:
        """Per joint, the ``<mechanicalReduction>`` of the ``<transmission>`` that drives it alone."""
        out: dict[str, float] = {}
        notes = []
        for transmission in _children(root, "transmission"):
            tname = transmission.get("name") or "?"
            joints = [j.get("name") for j in _children(transmission, "joint")]
            if len(joints) != 1 or not joints[0]:
                if joints:
                    notes.append(f"transmission {tname} drives {len(joints)} joints: its reduction is not used")
                continue
            values = [e.text for e in transmission.iter() if _local(e.tag) == "mechanicalReduction"]
            if not values:
                continue
            where = f"transmission {tname!r} of joint {joints[0]!r}"
            ratio = self.number(values[0], where, "mechanicalReduction")
            if ratio == 0.0:
                raise self.error(f"{where}: mechanicalReduction 0")
            if ratio < 0.0:
                notes.append(f"gear ratio of {joints[0]}: |{ratio:g}| (the sign of a reduction is a direction)")
                ratio = -ratio
            if joints[0] in out and out[joints[0]] != ratio:
                raise self.error(f"{where}: mechanicalReduction {ratio:g}, another transmission gives "
                                 f"{out[joints[0]]:g}")
            out[joints[0]] = ratio
        return out, notes


# ---------------------------------------------------------------------------------------------- geometry
def _transpose(a):
    return tuple(tuple(a[c][r] for c in range(3)) for r in range(3))


def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _axis_rotation(axis) -> tuple[tuple[float, ...], ...]:
    """A rotation ``Ra`` with ``Ra e_z = axis`` (a unit vector).

    The smallest rotation from z (Rodrigues: ``I + [v]x + [v]x^2 / (1 + a_z)``, ``v = z x a``) when
    ``a_z >= 0``, else ``R(-a) Rx(pi)``: the identity for z, exact signed permutations for +-x, +-y and -z,
    and never a division by a small ``1 + a_z``.
    """
    x, y, z = axis
    if (x, y, z) == (0.0, 0.0, 1.0):
        return _IDENTITY
    flip = z < 0.0
    if flip:
        x, y, z = -x, -y, -z
    vx, vy = -y, x                              # v = e_z x a, v_z = 0
    k = 1.0 / (1.0 + z)
    # [v]x = [[0, 0, vy], [0, 0, -vx], [-vy, vx, 0]];  [v]x^2 = v v^T - |v|^2 E
    rot = ((1.0 - k * vy * vy, k * vx * vy, vy),
           (k * vx * vy, 1.0 - k * vx * vx, -vx),
           (-vy, vx, 1.0 - k * (vx * vx + vy * vy)))
    if flip:                                    # R = R(-a) Rx(pi): R e_z = R(-a) (-e_z) = a
        rot = tuple((r[0], -r[1], -r[2]) for r in rot)
    return rot


def _inertial_in(inertial: _Inertial, rotation, offset) -> tuple[float, ...]:
    """The 10-tuple of a link's inertial about the origin of a frame where the link sits at (rotation, offset)."""
    r = matmul3(rotation, inertial.rotation)
    ixx, ixy, ixz, iyy, iyz, izz = inertial.inertia
    tensor = ((ixx, ixy, ixz), (ixy, iyy, iyz), (ixz, iyz, izz))
    t = matmul3(matmul3(r, tensor), _transpose(r))
    com = _add(matvec3(rotation, inertial.com), offset)
    return inertia_about_origin(inertial.mass, com, (t[0][0], t[0][1], t[0][2], t[1][1], t[1][2], t[2][2]))


def _default_name(robot_name: str, fallback: str) -> str:
    parts = re.findall(r"[A-Za-z0-9]+", robot_name or "") or re.findall(r"[A-Za-z0-9]+", fallback)
    camel = "".join(p[0].upper() + p[1:] for p in parts)
    return camel if camel[:1].isalpha() else "Arm" + camel


# ---------------------------------------------------------------------------------------------- the reader
def read_urdf(path, *, base: str | None = None, tip: str | None = None, joints: Iterable[str] | None = None,
              tool_point: Sequence[float] | None = None, name: str | None = None) -> ArmDescription:
    """The serial arm ``base -> tip`` of a URDF file, as an :class:`ArmDescription`.

    Parameters
    ----------
    path : path-like
        The URDF file (xacro already expanded).
    base : str, optional
        The base link; default: the root link (the one link that is no joint's child).
    tip : str, optional
        The last link of the chain; default: the end (the child link of the last moving joint) of the
        deepest chain of moving joints below the base, or of the joints named in ``joints``; an error when
        two branches are equally deep.
    joints : iterable of str, optional
        The joints that move, all on the path ``base -> tip``; the path's other joints are locked at 0.
        Default: every revolute, continuous and prismatic joint of the path.
    tool_point : 3 floats, optional
        The tool point in the tip link's frame (m); default its origin.
    name : str, optional
        The arm's name (an FMU model identifier, ``[A-Za-z][A-Za-z0-9_]*``); default: the robot's name
        in CamelCase (``ur5`` -> ``Ur5``; ``Arm`` is put in front of a leading digit).

    Returns
    -------
    ArmDescription
        ``source`` is ``str(path)``; ``notes`` lists what was decided.

    Raises
    ------
    UrdfError
        Whatever makes the file unreadable as an arm, in one line naming the file and the joint or link.

    Notes
    -----
    A ``<limit>`` effort or velocity of 0 (or none) is no limit (inf); ``lower = upper`` is read as no
    position limits (an exporter's placeholder); a continuous joint has none.  ``<dynamics damping
    friction>`` gives the friction ``(0, 0, 0, friction, k, damping)`` with ``k = DEFAULT_COULOMB_RATE``
    when ``friction > 0``.  An ``<inertial>`` of mass 0 *and* zero inertia is read as a massless frame (the
    xacro idiom of ``tool0``-like links); any other mass <= 0 is an error.
    """
    source = str(path)
    reader = _Reader(source)
    error = reader.error
    try:
        with open(path, "rb") as stream:
            data = stream.read()
    except FileNotFoundError:
        raise error("no such file") from None
    except IsADirectoryError:
        raise error("a folder, not a URDF file") from None
    except OSError as exc:
        raise error(f"cannot be read: {exc.strerror or exc}") from None
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        line, column = exc.position
        reason = str(exc).rsplit(": line ", 1)[0]
        raise error(f"not well-formed XML: line {line}, column {column + 1}: {reason}") from None
    if _local(root.tag) != "robot":
        raise error(f"the root element is <{_local(root.tag)}>, not <robot>")

    # -- links and joints --------------------------------------------------------------------------------------
    inertials: dict[str, _Inertial | None] = {}
    frames: set[str] = set()                     # mass 0, zero inertia
    for element in _children(root, "link"):
        link_name, inertial, frame = reader.link(element)
        if link_name in inertials:
            raise error(f"link {link_name!r} is defined twice")
        inertials[link_name] = inertial
        if frame:
            frames.add(link_name)
    if not inertials:
        raise error("no <link>")
    joint_of: dict[str, _Joint] = {}
    for element in _children(root, "joint"):
        joint = reader.joint(element)
        if joint.name in joint_of:
            raise error(f"joint {joint.name!r} is defined twice")
        joint_of[joint.name] = joint
    parent_joint: dict[str, _Joint] = {}
    child_joints: dict[str, list[_Joint]] = {n: [] for n in inertials}
    known = sorted(inertials)
    for joint in joint_of.values():
        for role, link_name in (("parent", joint.parent), ("child", joint.child)):
            if link_name not in inertials:
                raise error(f"joint {joint.name!r}: {role} link {link_name!r} does not exist")
        if joint.child in parent_joint:
            raise error(f"closed chain: link {joint.child!r} is the child of joints "
                        f"{parent_joint[joint.child].name!r} and {joint.name!r}")
        parent_joint[joint.child] = joint
        child_joints[joint.parent].append(joint)
    roots = [n for n in inertials if n not in parent_joint]
    reached, stack = set(roots), list(roots)
    while stack:
        for joint in child_joints[stack.pop()]:
            reached.add(joint.child)
            stack.append(joint.child)
    if len(reached) < len(inertials):
        start = next(n for n in inertials if n not in reached)
        cycle, link_name = [], start
        while True:                              # walk up until a link repeats: that loop is the cycle
            joint = parent_joint[link_name]
            if joint.name in cycle:
                cycle = cycle[cycle.index(joint.name):]
                break
            cycle.append(joint.name)
            link_name = joint.parent
        raise error(f"the joints form a cycle through link {link_name!r} "
                    f"(joints {', '.join(reversed(cycle))})")

    def check_link(link_name, option):
        if link_name not in inertials:
            raise error(f"{option} {link_name}: no such link (known: {_short_list(known)})")

    # -- base, tip, the path -----------------------------------------------------------------------------------
    notes: list[str] = []
    if base is None:
        if len(roots) > 1:
            raise error(f"several root links ({_short_list(roots)}): pass --base")
        base = roots[0]
        notes.append(f"base: {base} (the root link)")
    else:
        check_link(base, "--base")
        notes.append(f"base: {base} (given)")
    chosen: set[str] | None = None
    if joints is not None:
        if isinstance(joints, str):
            raise error(f"joints={joints!r}: expected a list of joint names")
        chosen = set()
        for joint_name in joints:
            if joint_name not in joint_of:
                raise error(f"--joints {joint_name}: no such joint (known: {_short_list(sorted(joint_of))})")
            kind = joint_of[joint_name].kind
            if kind == "fixed":
                raise error(f"joint {joint_name!r} is fixed: it cannot be a moving joint")
            chosen.add(joint_name)
        if not chosen:
            raise error("--joints: no joint given")

    def counts(joint: _Joint) -> int:
        if chosen is not None:
            return int(joint.name in chosen)
        return int(joint.kind in MOVING_KINDS or joint.kind in _FREE_KINDS)

    if tip is None:
        depth: dict[str, int] = {}               # moving joints on the deepest way down from each link
        order, todo = [], [base]
        while todo:
            current = todo.pop()
            order.append(current)
            todo.extend(j.child for j in child_joints[current])
        for current in reversed(order):
            depth[current] = max((counts(j) + depth[j.child] for j in child_joints[current]), default=0)
        tip = base
        while depth[tip] > 0:
            best = [j for j in child_joints[tip] if counts(j) + depth[j.child] == depth[tip]]
            if len(best) > 1:
                raise error(f"the tree branches at link {tip} (children {', '.join(j.child for j in best)}): "
                            "pass --tip")
            tip = best[0].child
        what = "the given joints" if chosen is not None else "moving joints"
        notes.append(f"tip: {tip} (the end of the deepest chain of {what})")
    else:
        check_link(tip, "--tip")
        notes.append(f"tip: {tip} (given)")
    path_joints: list[_Joint] = []
    link_name = tip
    while link_name != base:
        joint = parent_joint.get(link_name)
        if joint is None:
            raise error(f"--tip {tip} is not below --base {base}")
        path_joints.append(joint)
        link_name = joint.parent
    path_joints.reverse()
    on_path = {j.name for j in path_joints}
    for joint in path_joints:
        if joint.kind in _FREE_KINDS:
            raise error(f"joint {joint.name!r} on the chain {base} -> {tip} is {joint.kind}: only revolute, "
                        "continuous and prismatic joints can move (pass another --base/--tip)")
    if chosen is not None:
        for joint_name in sorted(chosen - on_path):
            raise error(f"joint {joint_name!r} is not on the chain {base} -> {tip}")
        moving = [j for j in path_joints if j.name in chosen]
    else:
        moving = [j for j in path_joints if j.kind in MOVING_KINDS]
    if not moving:
        raise error(f"no moving joint on the chain {base} -> {tip}")
    for joint in moving:
        if joint.mimic is not None:
            raise error(f"joint {joint.name!r} mimics joint {joint.mimic!r}: a moving joint must be "
                        "independent (lock it with --joints, or pass another --tip)")
    moving_names = {j.name for j in moving}

    # -- the engine frames and the bodies, one walk down from the base -----------------------------------------
    # place[link] = (body, R, p): the link's frame in the frame of moving body `body` (0: the base)
    n = len(moving)
    place: dict[str, tuple[int, tuple, tuple]] = {base: (0, _IDENTITY, _ZERO)}
    origin_xyz: list = [None] * n
    fixed_rows: list = [None] * n
    index = {j.name: i for i, j in enumerate(moving)}
    bodies: list[list[str]] = [[] for _ in range(n + 1)]
    links = [(0.0,) * 10 for _ in range(n + 1)]
    locked, turned, massless = [], [], []
    todo = [base]
    while todo:
        link_name = todo.pop(0)
        body, rot, offset = place[link_name]
        bodies[body].append(link_name)
        inertial = inertials[link_name]
        if inertial is None:
            massless.append(link_name)
        else:
            links[body] = tuple(a + b for a, b in zip(links[body], _inertial_in(inertial, rot, offset)))
        for joint in child_joints[link_name]:
            origin = _add(matvec3(rot, joint.xyz), offset)
            rotation = matmul3(rot, rpy_matrix(joint.rpy))
            if joint.name in moving_names:
                length = math.sqrt(sum(a * a for a in joint.axis))
                if not length > 0.0:
                    raise error(f"joint {joint.name!r}: zero-length axis {joint.axis}")
                axis = tuple(a / length for a in joint.axis)
                turn = _axis_rotation(axis)
                if turn is not _IDENTITY:
                    turned.append(f"{joint.name} ({', '.join(f'{a:g}' for a in joint.axis)})")
                i = index[joint.name]
                origin_xyz[i] = origin
                fixed_rows[i] = matmul3(rotation, turn)
                place[joint.child] = (i + 1, _transpose(turn), _ZERO)
            else:
                if joint.kind != "fixed":
                    locked.append(joint.name)
                place[joint.child] = (body, rotation, origin)
            todo.append(joint.child)

    tip_body, tip_rot, tip_offset = place[tip]
    assert tip_body == n
    if tool_point is None:
        point = _ZERO
        notes.append(f"tool point: the origin of {tip}")
    else:
        try:
            point = tuple(float(x) for x in tool_point)
        except (TypeError, ValueError):
            point = ()
        if len(point) != 3 or not all(math.isfinite(x) for x in point):
            raise error(f"tool_point {tool_point!r}: expected 3 finite numbers (m, in the frame of link {tip})")
        notes.append(f"tool point: ({', '.join(f'{x:g}' for x in point)}) in the frame of {tip}")
    tool = _add(matvec3(tip_rot, point), tip_offset)

    # -- the rest of the description ---------------------------------------------------------------------------
    if name is None:
        name = _default_name(root.get("name") or "", os.path.splitext(os.path.basename(source))[0])
    elif not isinstance(name, str) or not _NAME.fullmatch(name):
        raise error(f"name {name!r}: must be [A-Za-z][A-Za-z0-9_]* (it becomes the FMU's model identifier)")
    reductions, transmission_notes = reader.reductions(root)
    notes.append("moving: " + ", ".join(f"{j.name} ({j.kind})" for j in moving))
    continuous = [j.name for j in moving if j.kind == "continuous"]
    if continuous:
        notes.append(f"continuous read as revolute (no position limits): {', '.join(continuous)}")
    if turned:
        notes.append(f"axis turned onto the local z: {', '.join(turned)}")
    if locked:
        notes.append(f"locked at 0: {', '.join(locked)}")
    for i in range(1, n + 1):
        if len(bodies[i]) > 1:
            notes.append(f"merged into {bodies[i][0]}: {', '.join(bodies[i][1:])}")
    if bodies[0]:
        notes.append(f"dropped (fixed to the base, does not move): {', '.join(bodies[0])}")
    above = [x for x in inertials if x not in place]
    if above:
        notes.append(f"ignored (not below the base): {_short_list(above)}")
    used_massless = [x for x in massless if place[x][0] > 0]
    if used_massless:
        framed = [x for x in used_massless if x in frames]
        bare = [x for x in used_massless if x not in frames]
        if bare:
            notes.append(f"massless (no <inertial>): {', '.join(bare)}")
        if framed:
            notes.append(f"massless (mass 0 and zero inertia, read as a frame): {', '.join(framed)}")
    if reader.snapped:
        notes.append(f"rpy within {ROUNDED_ANGLE_TOL:g} rad of a multiple of pi/2 read as that multiple: "
                     f"{_short_list(reader.snapped)}")
    equal = [j.name for j in moving if j.limits_equal]
    if equal:
        notes.append(f"limit lower = upper read as no position limits: {', '.join(equal)}")
    geared = [f"{j.name} {reductions[j.name]:g}" for j in moving if reductions.get(j.name, 1.0) != 1.0]
    if geared:
        notes.append(f"gear ratio from <transmission>: {', '.join(geared)}")
    notes.extend(transmission_notes)
    try:
        return ArmDescription(
            name=name, source=source,
            joint_names=tuple(j.name for j in moving),
            joint_types=tuple(_ENGINE_TYPE[j.kind] for j in moving),
            origin_xyz=tuple(origin_xyz),
            fixed_rows=tuple(tuple(x for row in r for x in row) for r in fixed_rows),
            links=tuple(links[1:]),
            tool_point=tool,
            effort_limit=tuple(j.effort for j in moving),
            friction=tuple((0.0, 0.0, 0.0, j.friction, DEFAULT_COULOMB_RATE if j.friction > 0.0 else 0.0,
                            j.damping) for j in moving),
            link_names=tuple(j.child for j in moving),
            base_link=base, tip_link=tip,
            gear_ratio=tuple(reductions.get(j.name, 1.0) for j in moving),
            lower=tuple(j.lower for j in moving), upper=tuple(j.upper for j in moving),
            velocity_limit=tuple(j.velocity for j in moving),
            notes=tuple(notes))
    except ValueError as exc:                    # the description's own checks (already name the file)
        raise UrdfError(" ".join(str(exc).split())) from None
