"""Position kinematics of the Elfin3 tool point (the controller side's own copy).

The chain is read from ``pcvg_fmu/data/elfin3.json`` (the package ships its own
copy of the robot data; it does not import the plant package).  Following the
URDF convention stated in that file, joint ``i`` sits in the frame of link
``i - 1`` at

    T_i(q_i) = Trans(origin_xyz_i) . Rz(yaw) Ry(pitch) Rx(roll) . Rz(q_i),

and the tool point is ``tool_offset_z_m`` along the z axis of the last joint
frame, so that

    p(q) = [T_1(q_1) T_2(q_2) ... T_6(q_6) Trans(0, 0, d_tool)]_translation.

The rounded angles of the source (1.5708, 3.1416) are snapped to exact
multiples of pi/2 (``ANGLE_SNAP_TOLERANCE_RAD``).

At q = 0 every fixed rotation cancels out along the arm (joint frames 4 and 6
are parallel to the base) and the arm stands straight up: the tool point is

    p(0) = (0, 0, 0.1925 + 0.266 + 0.324 + 0.1565) = (0, 0, 0.939) m,

the base height of joint 2 plus upper arm, forearm and tool offset (0.59 m of
which is the vendor's reach).  Joint 1 turns about +z, joints 2 and 3 about
-y and +y of the base at q = 0 (so a positive q2 leans the upper arm towards
-x and a positive q3 folds the forearm towards +x), joint 4 about the forearm,
joint 5 about +y and joint 6 about the tool axis.

All kinematic functions take a joint vector of shape (6,) -- a plain list of
floats is fine -- or a stack of shape (..., 6), and return numpy arrays.

Examples
--------
>>> from pcvg_fmu.references.kinematics import forward_kinematics
>>> [round(float(x), 6) for x in forward_kinematics([0.0] * 6)]
[0.0, 0.0, 0.939]
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from os import PathLike
from typing import Sequence

import numpy as np

__all__ = [
    "KinematicChain",
    "IKResult",
    "elfin3_chain",
    "forward_kinematics",
    "position_jacobian",
    "jacobian_dot_qdot",
    "inverse_kinematics",
    "ELFIN3_DATA_FILE",
    "ANGLE_SNAP_TOLERANCE_RAD",
]

#: Package resource holding the robot's kinematic (and inertial) data.
ELFIN3_DATA_FILE = "data/elfin3.json"
_PACKAGE = (__package__ or "pcvg_fmu.references").rpartition(".")[0]  # the top package (a bundle inside an FMU reads its own data)

#: Source angles within this distance of a multiple of pi/2 are taken as exact
#: (1.5708 - pi/2 = 3.7e-6, 3.1416 - pi = 7.3e-6).
ANGLE_SNAP_TOLERANCE_RAD = 1e-4
_QUARTER_TURN = 0.5 * math.pi

#: Default inverse-kinematics settings: tool-point residual (m), iteration cap,
#: damping of the damped least squares step (m; small against the
#: Jacobian's singular values of ~0.1 m, so the step is practically Newton's).
IK_TOLERANCE_M = 1e-12
IK_MAX_ITERATIONS = 50
IK_DAMPING_M = 1e-4

#: Joints moved by default when placing the tool point (0-based): the arm
#: joints 1, 2 and 3; the wrist is held.
ARM_JOINTS = (0, 1, 2)


def _snap_angle(angle: float) -> float:
    """Replace a rounded multiple of pi/2 by the exact value."""
    quarters = round(angle / _QUARTER_TURN)
    if abs(angle - quarters * _QUARTER_TURN) < ANGLE_SNAP_TOLERANCE_RAD:
        return quarters * _QUARTER_TURN
    return angle


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def _as_joint_array(q, n_joints: int, name: str = "q") -> np.ndarray:
    """Float array of shape (..., n_joints), with a message naming the expected shape."""
    arr = np.asarray(q, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != n_joints:
        raise ValueError(f"{name}: expected shape ({n_joints},) or (..., {n_joints}), got {arr.shape}")
    return arr


@dataclass(frozen=True)
class IKResult:
    """Outcome of :meth:`KinematicChain.inverse_kinematics`.

    Attributes
    ----------
    q : numpy.ndarray, shape (n,)
        Joint solution (joints outside ``active_joints`` equal the initial guess).
    residual_m : float
        Distance between the tool point at ``q`` and the target.
    iterations : int
        Steps taken.
    converged : bool
        ``residual_m <= tol``.
    """

    q: np.ndarray
    residual_m: float
    iterations: int
    converged: bool


@dataclass(frozen=True, eq=False)
class KinematicChain:
    """Serial chain of revolute joints turning about their local z axes.

    Compared and hashed by identity (it holds arrays).

    Parameters
    ----------
    joint_origins : array_like, shape (n, 4, 4)
        Fixed transform of each joint frame in its parent (translation then
        rotation, before the joint's own ``Rz(q_i)``).
    tool_offset_m : array_like, shape (3,)
        Tool point in the last joint frame.
    position_limits_rad : array_like, shape (n,)
        Symmetric joint position limits ``|q_i| <= limit_i``.
    velocity_limits_rad_s : array_like, shape (n,)
        Joint speed limits.
    joint_names : tuple of str
        One name per joint.
    """

    joint_origins: np.ndarray
    tool_offset_m: np.ndarray
    position_limits_rad: np.ndarray
    velocity_limits_rad_s: np.ndarray
    joint_names: tuple

    def __post_init__(self):
        origins = np.array(self.joint_origins, dtype=float)
        if origins.ndim != 3 or origins.shape[1:] != (4, 4) or origins.shape[0] == 0:
            raise ValueError(f"joint_origins: expected shape (n, 4, 4), got {origins.shape}")
        n = origins.shape[0]
        tool = np.array(self.tool_offset_m, dtype=float)
        if tool.shape != (3,):
            raise ValueError(f"tool_offset_m: expected shape (3,), got {tool.shape}")
        arrays = {"joint_origins": origins, "tool_offset_m": tool}
        for name in ("position_limits_rad", "velocity_limits_rad_s"):
            arr = np.array(getattr(self, name), dtype=float)
            if arr.shape != (n,):
                raise ValueError(f"{name}: expected shape ({n},), got {arr.shape}")
            if np.any(arr <= 0):
                raise ValueError(f"{name}: every limit must be > 0, got {arr.tolist()}")
            arrays[name] = arr
        for name, arr in arrays.items():
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name}: every entry must be finite")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if len(self.joint_names) != n:
            raise ValueError(f"joint_names: expected {n} names, got {len(self.joint_names)}")
        object.__setattr__(self, "joint_names", tuple(self.joint_names))

    # ------------------------------------------------------------- loading
    @classmethod
    def from_dict(cls, data: dict) -> "KinematicChain":
        """Build the chain from the robot-data layout of ``elfin3.json``."""
        try:
            joints = data["joints"]
            origins, names, plim, vlim = [], [], [], []
            for joint in joints:
                if [float(a) for a in joint["axis"]] != [0.0, 0.0, 1.0]:
                    raise ValueError(f"joint {joint['name']}: only local z axes are supported, got {joint['axis']}")
                roll, pitch, yaw = (_snap_angle(float(a)) for a in joint["origin_rpy_rad"])
                tf = np.eye(4)
                tf[:3, :3] = _rpy_matrix(roll, pitch, yaw)
                tf[:3, 3] = [float(x) for x in joint["origin_xyz_m"]]
                origins.append(tf)
                names.append(str(joint["name"]))
                plim.append(float(joint["position_limit_rad"]))
                vlim.append(float(joint["velocity_limit_rad_s"]))
            tool = [0.0, 0.0, float(data["tool_offset_z_m"])]
        except (KeyError, TypeError) as exc:
            raise ValueError(f"robot data: missing or malformed kinematic entry ({exc!r})") from None
        return cls(np.array(origins), tool, plim, vlim, tuple(names))

    @classmethod
    def load(cls, path: str | PathLike) -> "KinematicChain":
        """Read a robot-data json file (layout of ``elfin3.json``)."""
        with open(path, encoding="utf-8") as fh:
            return cls.from_dict(json.load(fh))

    # --------------------------------------------------------------- basics
    @property
    def n_joints(self) -> int:
        return self.joint_origins.shape[0]

    def _frames(self, q: np.ndarray):
        """Joint axes z_i, joint origins o_i (world) and tool point, for q of shape (..., n)."""
        batch = q.shape[:-1]
        tf = np.broadcast_to(np.eye(4), batch + (4, 4))
        axes, origins = [], []
        for i in range(self.n_joints):
            tf = tf @ self.joint_origins[i]
            # Rz(q_i) leaves the joint axis and origin unchanged: record them first.
            axes.append(tf[..., :3, 2])
            origins.append(tf[..., :3, 3])
            c, s = np.cos(q[..., i]), np.sin(q[..., i])
            rot = np.zeros(batch + (4, 4))
            rot[..., 0, 0], rot[..., 0, 1] = c, -s
            rot[..., 1, 0], rot[..., 1, 1] = s, c
            rot[..., 2, 2] = rot[..., 3, 3] = 1.0
            tf = tf @ rot
        tool = tf[..., :3, :3] @ self.tool_offset_m + tf[..., :3, 3]
        return np.stack(axes, axis=-2), np.stack(origins, axis=-2), tool

    def forward_kinematics(self, q) -> np.ndarray:
        """Tool point p(q) in the base frame (m), shape (..., 3)."""
        q = _as_joint_array(q, self.n_joints)
        return self._frames(q)[2]

    def position_jacobian(self, q) -> np.ndarray:
        """Positional Jacobian dp/dq, shape (..., 3, n): column i is z_i x (p - o_i)."""
        q = _as_joint_array(q, self.n_joints)
        axes, origins, tool = self._frames(q)
        cols = np.cross(axes, tool[..., None, :] - origins)
        return np.swapaxes(cols, -1, -2)

    def jacobian_dot_qdot(self, q, dq) -> np.ndarray:
        """The velocity-product term J'(q, q') q' of p'' = J q'' + J' q', shape (..., 3).

        It is the tool-point acceleration at q'' = 0, propagated from the base:
        with w, al the angular velocity and acceleration of link i, and v, a
        the velocity and acceleration of its joint origin,

            w_i = w_{i-1} + z_i q'_i,     al_i = al_{i-1} + w_{i-1} x z_i q'_i,
            v_{i+1} = v_i + w_i x r,      a_{i+1} = a_i + al_i x r + w_i x (w_i x r),

        with r = o_{i+1} - o_i (the tool point after the last joint).
        """
        q = _as_joint_array(q, self.n_joints)
        dq = _as_joint_array(dq, self.n_joints, "dq")
        axes, origins, tool = self._frames(q)
        shape = np.broadcast_shapes(tool.shape, dq.shape[:-1] + (3,))
        omega = np.zeros(shape)
        alpha = np.zeros(shape)
        acc = np.zeros(shape)
        for i in range(self.n_joints):
            spin = axes[..., i, :] * dq[..., i, None]
            alpha = alpha + np.cross(omega, spin)
            omega = omega + spin
            nxt = origins[..., i + 1, :] if i + 1 < self.n_joints else tool
            r = nxt - origins[..., i, :]
            acc = acc + np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))
        return acc

    # ------------------------------------------------------ inverse kinematics
    def inverse_kinematics(
        self,
        target,
        q_init,
        active_joints: Sequence[int] = ARM_JOINTS,
        tol: float = IK_TOLERANCE_M,
        max_iter: int = IK_MAX_ITERATIONS,
        damping: float = IK_DAMPING_M,
    ) -> IKResult:
        """Place the tool point at ``target`` by damped least squares.

        Only the joints in ``active_joints`` move; the others keep the values
        of ``q_init``.  Each step solves

            dq_a = J_a^T (J_a J_a^T + damping^2 I)^-1 (target - p(q)),

        which is Newton's step when ``damping = 0`` and J_a is square.  The
        step is deterministic: the same inputs always give the same solution,
        the one reached from ``q_init`` (warm-start from a neighbouring
        solution to stay on its branch).

        Parameters
        ----------
        target : array_like, shape (3,)
            Desired tool point (m).
        q_init : array_like, shape (n,)
            Initial guess; also the held values of the inactive joints.
        active_joints : sequence of int
            0-based indices of the joints that move.
        tol : float
            Convergence threshold on the tool-point distance (m).
        max_iter : int
            Iteration cap.
        damping : float
            Damping of the least-squares step (m), >= 0.

        Returns
        -------
        IKResult
        """
        target = np.asarray(target, dtype=float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise ValueError(f"target: expected 3 finite coordinates, got {np.asarray(target).tolist()}")
        q = _as_joint_array(q_init, self.n_joints, "q_init").copy()
        if q.ndim != 1 or not np.all(np.isfinite(q)):
            raise ValueError(f"q_init: expected {self.n_joints} finite values, got {q.tolist()}")
        active = self._check_active(active_joints)
        if not (math.isfinite(tol) and tol > 0):
            raise ValueError(f"tol = {tol}: must be finite and > 0")
        if not (math.isfinite(damping) and damping >= 0):
            raise ValueError(f"damping = {damping}: must be finite and >= 0")
        eye = np.eye(3) * damping**2
        err = target - self.forward_kinematics(q)
        residual = float(np.linalg.norm(err))
        it = 0
        while residual > tol and it < max_iter:
            ja = self.position_jacobian(q)[:, active]
            q[active] += ja.T @ np.linalg.solve(ja @ ja.T + eye, err)
            err = target - self.forward_kinematics(q)
            residual = float(np.linalg.norm(err))
            it += 1
        return IKResult(q, residual, it, residual <= tol)

    def _check_active(self, active_joints: Sequence[int]) -> list[int]:
        active = [int(i) for i in active_joints]
        if not active or len(set(active)) != len(active) or min(active) < 0 or max(active) >= self.n_joints:
            raise ValueError(
                f"active_joints = {list(active_joints)}: expected distinct 0-based indices in [0, {self.n_joints - 1}]"
            )
        return active


@lru_cache(maxsize=1)
def elfin3_chain() -> KinematicChain:
    """The Elfin3 chain from the package's own ``data/elfin3.json``."""
    text = resources.files(_PACKAGE).joinpath(ELFIN3_DATA_FILE).read_text(encoding="utf-8")
    return KinematicChain.from_dict(json.loads(text))


def forward_kinematics(q) -> np.ndarray:
    """Elfin3 tool point (m) for joint angles ``q`` (6 floats, or (..., 6))."""
    return elfin3_chain().forward_kinematics(q)


def position_jacobian(q) -> np.ndarray:
    """Elfin3 positional Jacobian dp/dq, shape (3, 6) (or (..., 3, 6))."""
    return elfin3_chain().position_jacobian(q)


def jacobian_dot_qdot(q, dq) -> np.ndarray:
    """Elfin3 velocity-product term J'(q, q') q' (m/s^2), shape (3,) (or (..., 3))."""
    return elfin3_chain().jacobian_dot_qdot(q, dq)


def inverse_kinematics(target, q_init, active_joints: Sequence[int] = ARM_JOINTS, **options) -> IKResult:
    """Elfin3 tool-point inverse kinematics; see :meth:`KinematicChain.inverse_kinematics`."""
    return elfin3_chain().inverse_kinematics(target, q_init, active_joints, **options)
