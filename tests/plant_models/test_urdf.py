"""Tests of plant_models.arms.urdf: read_urdf's errors and decisions, and its descriptions against pinocchio.

The dynamics check is independent of the library: a small numpy reference here computes, from an
ArmDescription alone, the mass matrix ``M(q) = sum_i J_i^T M_i J_i`` (per-link Jacobians at the link
origins, world-axes spatial inertias) and the bias ``C(q, v) v + G(q)`` (the links' accelerations at
``ddq = 0`` by a forward pass, then ``tau = sum_i J_i^T (F_i, N_i)`` with Euler's equations about each
link origin); pinocchio computes the same from the URDF file itself (``crba``, ``rnea(q, v, 0)``) on the
model reduced to the description's moving joints (the others locked at pinocchio's neutral = 0).
"""
from __future__ import annotations

import math
import site
import sysconfig
from pathlib import Path

import numpy as np
import pytest

from plant_models.arms.description import DEFAULT_COULOMB_RATE, PRISMATIC, REVOLUTE
from plant_models.arms.urdf import UrdfError, _axis_rotation, read_urdf

N_STATES = 20
REL_TOL = 1.0e-10
GRAVITY = 9.81


# ------------------------------------------------------------------------------------------- small URDF files
def _inertial(mass=1.0, inertia=(0.01, 0.0, 0.0, 0.01, 0.0, 0.01), com="0 0 0.1", rpy="0 0 0"):
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    return (f'<inertial><origin xyz="{com}" rpy="{rpy}"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/></inertial>')


def _link(name, inertial=None):
    return f'<link name="{name}">{_inertial() if inertial is None else inertial}</link>'


def _joint(name, parent, child, kind="revolute", xyz="0 0 0.1", rpy="0 0 0", axis="0 0 1", extra=""):
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
            f'<limit effort="10" lower="-3" upper="3" velocity="2"/>{extra}</joint>')


def _robot(*parts, name="arm"):
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n' + "\n".join(parts) + "\n</robot>\n"


def _chain(*kinds, **overrides):
    """base -> l1 -> l2 ... with joints j1, j2 ... of the given kinds; overrides[jK] / [lK] replace one part."""
    parts = [overrides.get("base", _link("base"))]
    for k, kind in enumerate(kinds, 1):
        parent = "base" if k == 1 else f"l{k - 1}"
        parts.append(overrides.get(f"l{k}", _link(f"l{k}")))
        parts.append(overrides.get(f"j{k}", _joint(f"j{k}", parent, f"l{k}", kind)))
    return _robot(*parts, *overrides.get("extra", ()))


def _write(tmp_path, text, file="ARM.urdf"):
    path = tmp_path / file
    path.write_text(text, encoding="utf-8")
    return path


# ------------------------------------------------------------------------------------------- bad input
BAD = {
    "malformed XML": (_robot(_link("base")).replace("</link>", "", 1), {},
                      ("not well-formed XML: line 4, column 3: mismatched tag",)),
    "root not robot": ('<?xml version="1.0"?><sdf version="1.6"/>', {}, ("<sdf>", "<robot>")),
    "floating on the chain": (_chain("floating", "revolute"), {}, ("joint 'j1'", "floating")),
    "planar on the chain": (_chain("revolute", "planar", "revolute"), {}, ("joint 'j2'", "planar")),
    "closed chain": (_chain("revolute", "revolute", extra=[_joint("j3", "base", "l2")]), {},
                     ("closed chain", "link 'l2'", "'j2'", "'j3'")),
    "mimic on a moving joint": (_chain("revolute", "revolute", j2=_joint(
        "j2", "l1", "l2", extra='<mimic joint="j1" multiplier="1"/>')), {}, ("joint 'j2'", "mimics joint 'j1'")),
    "negative mass": (_chain("revolute", l1=_link("l1", _inertial(mass=-1.0))), {}, ("link 'l1'", "non-positive mass")),
    "mass 0, inertia not 0": (_chain("revolute", l1=_link("l1", _inertial(mass=0.0))), {},
                              ("link 'l1'", "non-positive mass")),
    "inertia not PSD": (_chain("revolute", l1=_link("l1", _inertial(inertia=(1.0, 2.0, 0.0, 1.0, 0.0, 1.0)))), {},
                        ("link 'l1'", "not a physical inertia")),
    "triangle inequality": (_chain("revolute", "revolute", l2=_link("l2", _inertial(inertia=(1.0, 0, 0, 1.0, 0, 3.0)))),
                            {}, ("link 'l2'", "triangle inequality")),
    "zero-length axis": (_chain("revolute", "revolute", j2=_joint("j2", "l1", "l2", axis="0 0 0")), {},
                         ("joint 'j2'", "zero-length axis")),
    "unknown joint type": (_chain("revolute", "ball"), {}, ("joint 'j2'", "unknown type 'ball'")),
    "tip not below base": (_chain("revolute", "revolute"), dict(base="l2", tip="l1"),
                           ("--tip l1 is not below --base l2",)),
    "unknown tip link": (_chain("revolute"), dict(tip="gripper"), ("--tip gripper: no such link", "known: base, l1")),
    "unknown base link": (_chain("revolute"), dict(base="floor"), ("--base floor: no such link",)),
    "missing parent link": (_chain("revolute", j1=_joint("j1", "bse", "l1")), {},
                            ("joint 'j1'", "parent link 'bse' does not exist")),
    "cycle": (_robot(_link("base"), _link("a"), _link("b"), _joint("ja", "a", "b"), _joint("jb", "b", "a")),
              dict(base="base"), ("cycle", "ja", "jb")),
    "several roots": (_robot(_link("base"), _link("other"), _link("l1"), _joint("j1", "base", "l1")), {},
                      ("several root links (base, other)", "--base")),
    "branches": (_chain("revolute", extra=[_link("f1"), _link("f2"), _joint("jf1", "l1", "f1", "prismatic"),
                                           _joint("jf2", "l1", "f2", "prismatic")]), {},
                 ("the tree branches at link l1 (children f1, f2): pass --tip",)),
    "chosen joint off the chain": (_chain("revolute", "revolute", extra=[_link("f"), _joint("jf", "l1", "f")]),
                                   dict(tip="l2", joints=["j1", "jf"]), ("joint 'jf' is not on the chain base -> l2",)),
    "chosen joint unknown": (_chain("revolute"), dict(joints=["j9"]), ("--joints j9: no such joint",)),
    "chosen joint fixed": (_chain("revolute", "fixed"), dict(joints=["j2"]), ("joint 'j2' is fixed",)),
    "no moving joint": (_chain("fixed"), dict(tip="l1"), ("no moving joint on the chain base -> l1",)),
    "bad number": (_chain("revolute", j1=_joint("j1", "base", "l1", xyz="0 0 abc")), {}, ("joint 'j1'", "'abc'")),
    "bad name": (_chain("revolute"), dict(name="my arm"), ("name 'my arm'",)),
    "bad tool point": (_chain("revolute"), dict(tool_point=(0.0, 1.0)), ("tool_point", "link l1")),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_urdf_error_naming_the_file_and_the_culprit(tmp_path, case):
    text, kwargs, expected = BAD[case]
    path = _write(tmp_path, text)
    with pytest.raises(UrdfError) as info:
        read_urdf(path, **kwargs)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: "), message
    for piece in expected:
        assert piece in message, (piece, message)
    assert isinstance(info.value, ValueError)


def test_a_missing_file(tmp_path):
    with pytest.raises(UrdfError, match=r"ARM\.urdf: no such file$"):
        read_urdf(tmp_path / "ARM.urdf")


def test_the_xml_error_position(tmp_path):
    path = _write(tmp_path, '<robot name="a">\n  <link name="x">\n</robot>\n')
    with pytest.raises(UrdfError) as info:
        read_urdf(path)
    assert str(info.value) == f"{path}: not well-formed XML: line 3, column 3: mismatched tag"


# ------------------------------------------------------------------------------------------- what is read
def test_joints_listed_tip_first_come_base_to_tip_with_their_names_kept(tmp_path):
    parts = [_link("base"), _link("l1"), _link("l2"), _link("l3"), _link("${prefix}eef"),
             _joint("${prefix}joint_eef", "l3", "${prefix}eef", "fixed", xyz="0.05 0 0"),
             _joint("${prefix}joint_3", "l2", "l3", "prismatic", axis="1 0 0"),
             _joint("${prefix}joint_2", "l1", "l2", "continuous", axis="0 1 0"),
             _joint("${prefix}joint_1", "base", "l1")]
    d = read_urdf(_write(tmp_path, _robot(*parts)), tip="${prefix}eef")
    assert d.joint_names == ("${prefix}joint_1", "${prefix}joint_2", "${prefix}joint_3")
    assert d.joint_types == (REVOLUTE, REVOLUTE, PRISMATIC)
    assert d.link_names == ("l1", "l2", "l3")
    assert (d.base_link, d.tip_link) == ("base", "${prefix}eef")
    assert d.lower[1] == -math.inf and d.upper[1] == math.inf and d.lower[0] == -3.0
    # the fixed tip joint's 0.05 m along the prismatic joint's x, which is its engine frame's z
    assert d.tool_point == (0.0, 0.0, 0.05)


def test_fixed_bodies_merge_by_the_parallel_axis_theorem(tmp_path):
    """l1 (2 kg at z = 0.1, I = 0.01 E) carries a fixed l1b (1 kg, I = 0.02 E) 0.5 m up, turned pi/2 about z."""
    parts = [_link("base"), _link("l1", _inertial(2.0, com="0 0 0.1")),
             _link("l1b", _inertial(1.0, (0.02, 0, 0, 0.03, 0, 0.04), com="0 0 0")), _link("l2"),
             _joint("j1", "base", "l1"),
             _joint("fix", "l1", "l1b", "fixed", xyz="0 0 0.5", rpy="0 0 1.5707963267948966"),
             _joint("j2", "l1b", "l2", xyz="0.2 0 0")]
    d = read_urdf(_write(tmp_path, _robot(*parts)))
    m, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz = d.links[0]
    assert (m, hx, hy, hz) == (3.0, 0.0, 0.0, pytest.approx(2.0 * 0.1 + 1.0 * 0.5))
    # l1b's (0.02, 0.03, 0.04) turned a quarter about z: (0.03, 0.02, 0.04) in l1's axes
    assert ixx == pytest.approx(0.01 + 2.0 * 0.01 + 0.03 + 1.0 * 0.25)
    assert iyy == pytest.approx(0.01 + 2.0 * 0.01 + 0.02 + 1.0 * 0.25)
    assert izz == pytest.approx(0.01 + 0.04)
    assert (ixy, ixz, iyz) == (0.0, 0.0, 0.0)
    # joint 2 sits 0.5 m up and 0.2 m along l1b's x = l1's y; its frame turned with l1b
    assert d.origin_xyz[1] == (0.0, 0.2, 0.5)
    assert d.fixed_rows[1] == (0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    assert "merged into l1: l1b" in d.notes
    assert "dropped (fixed to the base, does not move): base" in d.notes


def test_what_hangs_off_the_base_is_dropped_and_above_the_base_ignored(tmp_path):
    parts = [_link("world"), _link("base"), _link("plate"), _link("l1"), _link("side"),
             _joint("mount", "world", "base", "fixed", xyz="1 2 3"),
             _joint("plate_joint", "base", "plate", "fixed", xyz="0 0 0.2", rpy="0 0 3.141592653589793"),
             _joint("j1", "plate", "l1", xyz="0.1 0 0"), _joint("side_joint", "base", "side", "revolute")]
    d = read_urdf(_write(tmp_path, _robot(*parts)), base="base", tip="l1")
    assert d.joint_names == ("j1",)
    assert d.origin_xyz[0] == (-0.1, 0.0, 0.2)
    assert d.fixed_rows[0] == (-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0)
    assert d.links[0][:4] == (1.0, 0.0, 0.0, 0.1)
    assert "dropped (fixed to the base, does not move): base, plate, side" in d.notes
    assert "ignored (not below the base): world" in d.notes
    assert "locked at 0: side_joint" in d.notes


def test_limits_friction_gears_and_names(tmp_path):
    j1 = ('<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
          '<limit lower="-1" upper="2" velocity="3"/><dynamics damping="0.5" friction="1.5"/></joint>')
    j2 = ('<joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><axis xyz="0 0 1"/>'
          '<limit effort="0" velocity="0"/><dynamics damping="0.25"/></joint>')
    transmission = ('<transmission name="t1"><type>transmission_interface/SimpleTransmission</type>'
                    '<joint name="j1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>'
                    '<actuator name="m1"><mechanicalReduction>100</mechanicalReduction></actuator></transmission>')
    text = _robot(_link("base"), _link("l1"), _link("l2"), j1, j2, transmission, name="my-robot arm_2")
    d = read_urdf(_write(tmp_path, text))
    assert d.name == "MyRobotArm2"
    assert d.effort_limit == (math.inf, math.inf)
    assert (d.lower, d.upper, d.velocity_limit) == ((-1.0, -math.inf), (2.0, math.inf), (3.0, math.inf))
    assert d.friction == ((0.0, 0.0, 0.0, 1.5, DEFAULT_COULOMB_RATE, 0.5), (0.0, 0.0, 0.0, 0.0, 0.0, 0.25))
    assert d.gear_ratio == (100.0, 1.0)
    # j1's default axis (1, 0, 0) is turned onto z: an exact quarter turn about y
    assert d.fixed_rows[0] == (0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0)
    assert read_urdf(_write(tmp_path, text), name="Arm_7").name == "Arm_7"
    assert read_urdf(_write(tmp_path, text.replace("my-robot arm_2", "2dof_planar"))).name == "Arm2dofPlanar"
    assert d.source == str(tmp_path / "ARM.urdf")


def test_a_frame_only_inertial_is_massless_and_limits_lower_equal_upper_are_none(tmp_path):
    frame = _link("tool0", _inertial(0.0, (0.0,) * 6, com="0 0 0"))
    text = _chain("revolute", extra=[frame, _joint("tool_joint", "l1", "tool0", "fixed", xyz="0 0 0.3")])
    text = text.replace('lower="-3" upper="3"', 'lower="0" upper="0"')
    d = read_urdf(_write(tmp_path, text), tip="tool0")
    assert d.links[0] == read_urdf(_write(tmp_path, _chain("revolute"))).links[0]
    assert d.tool_point == (0.0, 0.0, 0.3)
    assert "massless (mass 0 and zero inertia, read as a frame): tool0" in d.notes
    assert (d.lower, d.upper) == ((-math.inf,), (math.inf,))


def test_chosen_joints_lock_the_others_and_set_the_default_tip(tmp_path):
    d = read_urdf(_write(tmp_path, _chain("revolute", "prismatic", "revolute")), joints=["j1", "j2"])
    assert d.joint_names == ("j1", "j2") and d.tip_link == "l2"
    assert "locked at 0: j3" in d.notes and "merged into l2: l3" in d.notes


@pytest.mark.parametrize("axis", [(0, 0, 1), (0, 0, -1), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0),
                                  (0.6, 0.0, 0.8), (0.48, -0.6, -0.64), (1e-9, 0.0, -1.0)])
def test_the_axis_rotation_takes_z_onto_the_axis_exactly_for_coordinate_axes(axis):
    a = np.array(axis, dtype=float) / np.linalg.norm(axis)
    r = np.array(_axis_rotation(tuple(a)))
    np.testing.assert_allclose(r @ [0.0, 0.0, 1.0], a, atol=1e-15)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-15)
    if sorted(abs(x) for x in axis) == [0, 0, 1]:
        assert set(r.ravel()) <= {0.0, 1.0, -1.0} and np.all(r @ [0, 0, 1] == a)
    if axis == (0, 0, 1):
        assert _axis_rotation((0.0, 0.0, 1.0)) == ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


# ------------------------------------------------------------------------------------------- against pinocchio
def _robots_folder() -> Path | None:
    places = [sysconfig.get_paths()["purelib"], *site.getsitepackages()]
    for place in places:
        folder = Path(place) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if folder.is_dir():
            return folder
    return None


ROBOTS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", {}),
    "ur5_tool0": ("ur_description/urdf/ur5_robot.urdf", dict(tip="tool0", tool_point=(0.01, -0.02, 0.03))),
    "panda": ("panda_description/urdf/panda.urdf", dict(tip="panda_hand_tcp")),
    "kinova": ("kinova_description/robots/kinova.urdf", {}),
    "double_pendulum": ("double_pendulum_description/urdf/double_pendulum.urdf", {}),
}


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _rot_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def reference_dynamics(d, q, v, gravity=GRAVITY):
    """(M, C v + G, tool point) of an ArmDescription at (q, v), in base axes: per-link Jacobians."""
    n = d.n
    g = np.array([0.0, 0.0, -gravity])
    rot, pos = np.eye(3), np.zeros(3)
    w, alpha, acc = np.zeros(3), np.zeros(3), np.zeros(3)      # of the current origin, at ddq = 0
    axes, origins, frames = [], [], []
    for i in range(n):
        joint_rot = rot @ np.array(d.fixed_rows[i]).reshape(3, 3)
        z = joint_rot[:, 2]
        r = rot @ np.array(d.origin_xyz[i])
        prismatic = d.joint_types[i] == PRISMATIC
        if prismatic:
            r = r + z * q[i]
        acc = acc + np.cross(alpha, r) + np.cross(w, np.cross(w, r))
        if prismatic:
            acc = acc + 2.0 * np.cross(w, z) * v[i]
            rot = joint_rot
        else:
            alpha = alpha + np.cross(w, z) * v[i]
            w = w + z * v[i]
            rot = joint_rot @ _rot_z(q[i])
        pos = pos + r
        axes.append(z)
        origins.append(pos)
        frames.append((rot, pos, w, alpha, acc))
    mass = np.zeros((n, n))
    bias = np.zeros(n)
    for i, (rot, pos, w, alpha, acc) in enumerate(frames):
        jac = np.zeros((6, n))
        for j in range(i + 1):
            if d.joint_types[j] == PRISMATIC:
                jac[:3, j] = axes[j]
            else:
                jac[:3, j] = np.cross(axes[j], pos - origins[j])
                jac[3:, j] = axes[j]
        m, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz = d.links[i]
        h = rot @ np.array([hx, hy, hz])
        inertia = rot @ np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]) @ rot.T
        spatial = np.block([[m * np.eye(3), -_skew(h)], [_skew(h), inertia]])
        mass += jac.T @ spatial @ jac
        force = m * (acc - g) + np.cross(alpha, h) + np.cross(w, np.cross(w, h))
        moment = inertia @ alpha + np.cross(w, inertia @ w) + np.cross(h, acc - g)
        bias += jac[:3].T @ force + jac[3:].T @ moment
    rot, pos = frames[-1][:2]
    return mass, bias, pos + rot @ np.array(d.tool_point)


def _pinocchio_reduced(pin, path, d):
    model = pin.buildModelFromUrdf(str(path))
    moving = set(d.joint_names)
    locked = [jid for jid in range(1, model.njoints) if model.names[jid] not in moving]
    reduced = pin.buildReducedModel(model, locked, pin.neutral(model)) if locked else model
    assert sorted(reduced.names[1:]) == sorted(moving)
    return reduced


def _pin_state(pin, model, d, q, v):
    """pinocchio's (q, v) of the description's joint angles and speeds (a continuous joint: cos, sin)."""
    qp, vp = pin.neutral(model), np.zeros(model.nv)
    for i, joint_name in enumerate(d.joint_names):
        joint = model.joints[model.getJointId(joint_name)]
        if joint.nq == 2:
            qp[joint.idx_q:joint.idx_q + 2] = (math.cos(q[i]), math.sin(q[i]))
        else:
            qp[joint.idx_q] = q[i]
        vp[joint.idx_v] = v[i]
    return qp, vp


def _pin_order(model, d):
    return [model.joints[model.getJointId(name)].idx_v for name in d.joint_names]


def _random_states(d, seed):
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        q = np.array([rng.uniform(-0.3, 0.3) if t == PRISMATIC else rng.uniform(-math.pi, math.pi)
                      for t in d.joint_types])
        yield q, rng.uniform(-2.0, 2.0, d.n)


def _compare_with_pinocchio(path, d, tool_point=None, seed=0):
    """The largest relative errors (M, bias, tool point) over N_STATES random states."""
    pin = pytest.importorskip("pinocchio")
    model = _pinocchio_reduced(pin, path, d)
    data = model.createData()
    order = _pin_order(model, d)
    tip = model.getFrameId(d.tip_link)
    local = np.zeros(3) if tool_point is None else np.array(tool_point)
    worst = [0.0, 0.0, 0.0]
    for q, v in _random_states(d, seed):
        mass, bias, tool = reference_dynamics(d, q, v)
        qp, vp = _pin_state(pin, model, d, q, v)
        mp = pin.crba(model, data, qp)
        mp = np.triu(mp) + np.triu(mp, 1).T
        mp = mp[np.ix_(order, order)]
        bp = pin.rnea(model, data, qp, vp, np.zeros(model.nv))[order]
        pin.framesForwardKinematics(model, data, qp)
        tp = data.oMf[tip].act(local)
        worst[0] = max(worst[0], np.abs(mass - mp).max() / np.abs(mp).max())
        worst[1] = max(worst[1], np.abs(bias - bp).max() / np.abs(bp).max())
        worst[2] = max(worst[2], np.abs(tool - tp).max() / max(np.abs(tp).max(), 1e-3))
    return worst


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_example_robots_agree_with_pinocchio(robot):
    """Relative errors about 1e-15; 1e-11 for the UR5 and the Kinova, whose rounded quarter turns
    (1.57079632679, -1.570796327) the reader takes as exactly pi/2 and pinocchio as written."""
    pytest.importorskip("pinocchio")
    folder = _robots_folder()
    if folder is None:
        pytest.skip("example-robot-data's robots folder not found")
    file, kwargs = ROBOTS[robot]
    path = folder / file
    d = read_urdf(path, **kwargs)
    worst = _compare_with_pinocchio(path, d, kwargs.get("tool_point"))
    assert max(worst) < REL_TOL, worst


def test_the_panda_default_tip_branches_at_the_fingers_and_its_fingers_lock():
    folder = _robots_folder()
    if folder is None:
        pytest.skip("example-robot-data's robots folder not found")
    path = folder / "panda_description/urdf/panda.urdf"
    with pytest.raises(UrdfError, match=r"branches at link panda_hand \(children panda_leftfinger, "
                                        r"panda_rightfinger\): pass --tip"):
        read_urdf(path)
    d = read_urdf(path, tip="panda_hand")
    assert d.name == "Panda" and d.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert "locked at 0: panda_finger_joint1, panda_finger_joint2" in d.notes
    assert ("merged into panda_link7: panda_link8, panda_hand, panda_hand_tcp, panda_leftfinger, "
            "panda_rightfinger") in d.notes
    assert d.tool_point == (0.0, 0.0, 0.107)


def test_the_ur5_frames_are_exact_signed_permutations():
    folder = _robots_folder()
    if folder is None:
        pytest.skip("example-robot-data's robots folder not found")
    d = read_urdf(folder / "ur_description/urdf/ur5_robot.urdf")
    assert d.name == "Ur5" and d.tip_link == "wrist_3_link" and d.base_link == "world"
    assert all(set(rows) <= {0.0, 1.0, -1.0} for rows in d.fixed_rows)
    assert d.effort_limit == (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)


def test_the_elfin3_kernels_agree_on_the_six_joint_arms():
    """The Elfin3's CRBA and RNEA (plant_models.elfin3.kernels, six revolute joints) read the same data."""
    from plant_models.elfin3.kernels import crba, link_rotations, rnea

    folder = _robots_folder()
    if folder is None:
        pytest.skip("example-robot-data's robots folder not found")
    for file in ("ur_description/urdf/ur5_robot.urdf", "kinova_description/robots/kinova.urdf"):
        d = read_urdf(folder / file)
        rotor = (0.0,) * 6
        for q, v in _random_states(d, 1):
            rotations = link_rotations(d.fixed_rows, list(q))
            mass, bias, _ = reference_dynamics(d, q, v)
            mk = np.array(crba(d.links, d.origin_xyz, d.has_offset, rotor, rotations))
            bk = np.array(rnea(d.links, d.origin_xyz, d.has_offset, rotor, rotations, list(v), [0.0] * 6, GRAVITY))
            assert np.abs(mk - mass).max() < REL_TOL * np.abs(mass).max()
            assert np.abs(bk - bias).max() < REL_TOL * np.abs(bias).max()


def _random_arm(rng) -> str:
    """A tree with every case at once: generic and coordinate axes, prismatic and continuous joints, fixed and
    locked joints between the moving ones, a side branch, bodies beyond the tip, turned inertial frames."""
    def angles():
        return " ".join(f"{x:.17g}" for x in rng.uniform(-math.pi, math.pi, 3))

    def vector(scale=0.2):
        return " ".join(f"{x:.17g}" for x in rng.uniform(-scale, scale, 3))

    def body(name):
        a = rng.normal(size=(3, 3)) * 0.1
        sigma = a @ a.T                                 # a second moment: I = tr(S) E - S is physical
        i = np.trace(sigma) * np.eye(3) - sigma
        inertial = _inertial(f"{rng.uniform(0.2, 3.0):.17g}", (i[0, 0], i[0, 1], i[0, 2], i[1, 1], i[1, 2], i[2, 2]),
                             com=vector(0.1), rpy=angles())
        return _link(name, inertial)

    axes = ["0 0 1", "0 -1 0", "1 0 0", "0 0 -1", vector(1.0), "-0.3 0.2 -0.9"]
    kinds = ["revolute", "prismatic", "continuous", "revolute", "revolute", "prismatic"]
    parts = [body("base")]
    parent = "base"
    for k, (kind, axis) in enumerate(zip(kinds, axes), 1):
        if k in (2, 4):                                 # a fixed joint, then a locked revolute, between two moving
            extra = "fixed" if k == 2 else "revolute"
            parts += [body(f"x{k}"), _joint(f"extra{k}", parent, f"x{k}", extra, xyz=vector(), rpy=angles(),
                                            axis=vector(1.0))]
            parent = f"x{k}"
        parts += [body(f"l{k}"), _joint(f"j{k}", parent, f"l{k}", kind, xyz=vector(), rpy=angles(), axis=axis)]
        parent = f"l{k}"
    parts += [body("side"), _joint("side_joint", "l3", "side", "prismatic", xyz=vector(), rpy=angles()),
              body("side2"), _joint("side_fixed", "side", "side2", "fixed", xyz=vector(), rpy=angles()),
              body("beyond"), _joint("beyond_joint", "l6", "beyond", "revolute", xyz=vector(), rpy=angles(),
                                     axis=vector(1.0))]
    return _robot(*parts, name="random_arm")


def test_a_random_tree_agrees_with_pinocchio(tmp_path):
    pytest.importorskip("pinocchio")
    rng = np.random.default_rng(7)
    path = _write(tmp_path, _random_arm(rng), "random_arm.urdf")
    joints = ["j1", "j2", "j3", "j4", "j5", "j6"]
    d = read_urdf(path, tip="l6", joints=joints, tool_point=(0.05, -0.04, 0.03))
    assert d.joint_names == tuple(joints) and d.name == "RandomArm"
    assert "locked at 0: extra4, side_joint, beyond_joint" in d.notes
    assert "merged into l3: x4, side, side2" in d.notes and "merged into l6: beyond" in d.notes
    worst = _compare_with_pinocchio(path, d, (0.05, -0.04, 0.03), seed=3)
    assert max(worst) < REL_TOL, worst
