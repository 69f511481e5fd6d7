"""The rigid-body engine of the plant FMUs (``arm_engine.c``) as a ctypes library, for tests and benchmarks.

An FMU hides the engine's functions; :class:`EngineProbe` compiles the same sources for one arm (``arm.c``,
the framework's ``plant_core.c``, ``plant_rk4.c`` and ``plant_drive.c``, no FMI entry point) with
``arm_probe.c``, which exports them, into a shared library kept in a cache folder under a digest of what
it is made of, and offers them on numpy arrays::

    probe = EngineProbe(elfin3_description())
    probe.mass_matrix(q)              # M(q) (+ diag(rotor))
    probe.bias(q, dq)                 # C(q, dq) dq + G(q)
    probe.rnea(q, dq, ddq)            # M ddq + C dq + G
    probe.forward_dynamics(q, dq, tau)
    probe.tool_position(q)
    probe.time_fd(q, dq, tau, calls)  # ns per call, timed in C (see plant_models.native.bench)

The library is compiled with the FMUs' flags (:data:`plant_models.native.build.CFLAGS`), so what it computes
is what an FMU computes; there is no payload, the rotor term is zero unless given, gravity is the arm's
unless given.  :func:`arm_urdf` writes an arm as a URDF, to hand the same arm to another engine (pinocchio).
"""
from __future__ import annotations

import ctypes
import hashlib
import math
import os
import shutil
import sys
import tempfile
from ctypes import POINTER, c_double, c_int, c_long
from pathlib import Path

import numpy as np

from .build import CFLAGS, FRAMEWORK_HEADERS, FRAMEWORK_SOURCES, NATIVE_DIR, PLANT_DIR, NativeBuildUnavailable, \
    compile_c, find_compiler

__all__ = ["EngineProbe", "probe_library", "fmu_probe_library", "cache_dir", "arm_urdf", "arm_from_pinocchio", "pinocchio_model",
           "pinocchio_configuration", "PROBE_SOURCES"]

#: The C sources of the probe library: the engine, the framework it links against, the exporter.
PROBE_SOURCES = ("arm_engine.c", "arm.c", *FRAMEWORK_SOURCES, "arm_probe.c")
PROBE_HEADERS = ("arm_engine.h", "arm.h", *FRAMEWORK_HEADERS)
#: The Python files whose text shapes the library (the generated header and the compile).
_PYTHON_FILES = ("native/generate.py", "native/build.py", "native/probe.py", "fmi/arm.py", "fmi/specs.py",
                 "fmi/drive_params.py", "fmi/limits.py", "arms/description.py", "drive.py")
_D = POINTER(c_double)


def cache_dir() -> Path:
    """Where the probe libraries are kept: ``$PCVG_CACHE_DIR``, else ``$XDG_CACHE_HOME/pcvg-fmu`` or
    ``~/.cache/pcvg-fmu``, in ``engine_probe/`` (build products, remade when a source changes)."""
    if os.environ.get("PCVG_CACHE_DIR"):
        base = Path(os.environ["PCVG_CACHE_DIR"])
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "pcvg-fmu"
    return base / "engine_probe"


def _suffix() -> str:
    if sys.platform.startswith("linux"):
        return ".so"
    if sys.platform == "darwin":
        return ".dylib"
    raise NativeBuildUnavailable(f"the engine probe is not built on {sys.platform} (linux and darwin only)")


def _digest(arm, cc: str) -> str:
    h = hashlib.sha256()
    h.update(repr(arm).encode() + b"\0" + cc.encode() + b"\0" + " ".join(CFLAGS).encode() + b"\0")
    for f in sorted({*PROBE_SOURCES, *PROBE_HEADERS}):
        h.update(f.encode() + b"\0" + (NATIVE_DIR / f).read_bytes())
    for f in _PYTHON_FILES:
        path = PLANT_DIR / f
        if path.is_file():
            h.update(f.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:20]


def probe_library(arm, directory=None) -> Path:
    """Path of the probe library of ``arm`` (an :class:`~plant_models.arms.ArmDescription`), compiled into
    ``directory`` (default :func:`cache_dir`) unless a current one is there.

    Raises
    ------
    NativeBuildUnavailable
        No C compiler, or a platform other than linux and darwin.
    NativeCompileError
        The compiler refused the sources.
    """
    from . import generate

    cc = find_compiler()
    suffix = _suffix()
    digest = _digest(arm, cc)
    safe = "".join(c if c.isalnum() or c in "_-" else "_" for c in arm.name)[:40] or "arm"
    directory = Path(directory) if directory is not None else cache_dir()
    path = directory / f"{safe}_{digest}{suffix}"
    if path.is_file():
        return path
    identifier = f"{safe}_probe"
    header = generate.config_header(generate.arm_table(arm), identifier, f"probe-{digest}", 2)
    directory.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="plant_probe_build_") as tmp:
        src = Path(tmp)
        for f in (*PROBE_SOURCES, *PROBE_HEADERS):
            shutil.copyfile(NATIVE_DIR / f, src / f)
        (src / "plant_config.h").write_text(header, encoding="utf-8")
        partial = src / f"probe{suffix}"
        compile_c([src / f for f in PROBE_SOURCES], partial, include_dirs=[src], cc=cc)
        staged = path.with_name(f".{path.name}.{os.getpid()}.partial")
        shutil.copyfile(partial, staged)
        os.replace(staged, path)        # atomic: a parallel process sees no file or a whole one
    return path


def fmu_probe_library(sources, directory) -> Path | None:
    """The probe library compiled from a native plant FMU's own ``sources/`` folder (its generated
    ``plant_config.h`` and engine) into ``directory``; None if the FMU is not an arm over the engine."""
    sources, directory = Path(sources), Path(directory)
    contract = next((f for f in ("arm.c", "two_link.c") if (sources / f).is_file()), None)
    if not (sources / "arm_engine.c").is_file() or contract is None or not (sources / "plant_config.h").is_file():
        return None
    directory.mkdir(parents=True, exist_ok=True)
    src = directory / "src"
    shutil.copytree(sources, src, dirs_exist_ok=True)
    shutil.copyfile(NATIVE_DIR / "arm_probe.c", src / "arm_probe.c")
    path = directory / f"probe{_suffix()}"
    files = ["arm_engine.c", contract, *FRAMEWORK_SOURCES, "arm_probe.c"]
    compile_c([src / f for f in files], path, include_dirs=[src])
    return path


def _vector(x, n: int, what: str) -> np.ndarray:
    a = np.ascontiguousarray(x, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{what}: shape {a.shape}, expected ({n},)")
    return a


def _batch(x, n: int, what: str) -> np.ndarray:
    a = np.ascontiguousarray(np.atleast_2d(np.asarray(x, dtype=float)))
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(f"{what}: shape {np.shape(x)}, expected (states, {n})")
    return a


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_D)


class EngineProbe:
    """The engine of one arm, loaded from its probe library (:func:`probe_library`).

    Parameters
    ----------
    arm : ArmDescription
    rotor : sequence of float, optional
        The rotor term added to M's diagonal per joint (the FMU's ``gear_ratio^2 rotor_inertia``); default 0.
    gravity : float, optional
        Upward acceleration of the base along its z (m/s^2); default the arm's.
    directory : path-like, optional
        Where the library is kept (default :func:`cache_dir`).

    Vectors are per joint, base to tip (numpy arrays of shape ``(n,)``; the results are new arrays).
    """

    def __init__(self, arm, rotor=None, gravity: float | None = None, directory=None, library=None):
        self.arm = arm
        self.n = n = arm.n
        self.gravity = float(arm.gravity if gravity is None else gravity)
        self.rotor = _vector(np.zeros(n) if rotor is None else rotor, n, "rotor")
        self.path = Path(library) if library is not None else probe_library(arm, directory)
        lib = self._lib = ctypes.CDLL(str(self.path))
        signatures = {
            "arm_probe_joints": (c_int, []),
            "arm_probe_links": (None, [_D]),
            "arm_probe_mass_matrix": (None, [_D, _D, _D]),
            "arm_probe_rnea": (None, [_D, _D, _D, _D, c_double, _D]),
            "arm_probe_forward_dynamics": (c_int, [_D, _D, _D, _D, c_double, _D]),
            "arm_probe_tool_position": (None, [_D, _D]),
            "arm_probe_rk4_step": (c_int, [_D, _D, _D, c_double, c_double]),
            "arm_probe_time_fd": (c_double, [c_long, c_int, _D, _D, _D, _D, c_double, _D]),
            "arm_probe_time_rk4": (c_double, [c_long, c_int, _D, _D, _D, _D, c_double, c_double, _D]),
            "arm_probe_time_mass_matrix": (c_double, [c_long, c_int, _D, _D, _D]),
            "arm_probe_time_rnea": (c_double, [c_long, c_int, _D, _D, _D, _D, c_double, _D]),
        }
        for name, (restype, argtypes) in signatures.items():
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = restype, argtypes
        if lib.arm_probe_joints() != n:
            raise RuntimeError(f"{self.path}: {lib.arm_probe_joints()} joints, the arm has {n}")
        self._sink = np.zeros(1)

    # ------------------------------------------------------------------------------------------ dynamics
    @property
    def links(self) -> np.ndarray:
        """The links the library was generated with, ``(n, 10)``: ``(m, m c, I about the origin)``."""
        out = np.empty((self.n, 10))
        self._lib.arm_probe_links(_ptr(out))
        return out

    def mass_matrix(self, q) -> np.ndarray:
        """``M(q) + diag(rotor)`` (the engine's CRBA; symmetric by construction)."""
        q = _vector(q, self.n, "q")
        out = np.empty((self.n, self.n))
        self._lib.arm_probe_mass_matrix(_ptr(self.rotor), _ptr(q), _ptr(out))
        return out

    def rnea(self, q, dq, ddq) -> np.ndarray:
        """``(M(q) + diag(rotor)) ddq + C(q, dq) dq + G(q)`` (the engine's recursive Newton-Euler)."""
        q, dq, ddq = (_vector(x, self.n, w) for x, w in ((q, "q"), (dq, "dq"), (ddq, "ddq")))
        out = np.empty(self.n)
        self._lib.arm_probe_rnea(_ptr(self.rotor), _ptr(q), _ptr(dq), _ptr(ddq), self.gravity, _ptr(out))
        return out

    def bias(self, q, dq) -> np.ndarray:
        """``C(q, dq) dq + G(q)``: :meth:`rnea` with ``ddq = 0``."""
        return self.rnea(q, dq, np.zeros(self.n))

    def gravity_torque(self, q) -> np.ndarray:
        """``G(q)``."""
        return self.rnea(q, np.zeros(self.n), np.zeros(self.n))

    def forward_dynamics(self, q, dq, tau) -> np.ndarray:
        """``ddq`` of ``(M + diag(rotor)) ddq + C dq + G = tau`` (CRBA, RNEA, Cholesky, as in the FMU).

        Raises ValueError when the mass matrix is not positive definite."""
        q, dq, tau = (_vector(x, self.n, w) for x, w in ((q, "q"), (dq, "dq"), (tau, "tau")))
        out = np.empty(self.n)
        if self._lib.arm_probe_forward_dynamics(_ptr(self.rotor), _ptr(q), _ptr(dq), _ptr(tau), self.gravity,
                                                _ptr(out)):
            raise ValueError(f"{self.arm.name}: the mass matrix at q = {q.tolist()} is not positive definite")
        return out

    def rk4_step(self, q, dq, tau, h: float) -> tuple[np.ndarray, np.ndarray]:
        """One classical RK4 step of size ``h`` on ``(q, dq)`` with ``tau`` held (the FMU's integrator,
        ``plant_rk4.c``, over :meth:`forward_dynamics`, no friction); returns the new ``(q, dq)``."""
        q, dq, tau = (_vector(x, self.n, w) for x, w in ((q, "q"), (dq, "dq"), (tau, "tau")))
        x = np.concatenate([q, dq])
        if self._lib.arm_probe_rk4_step(_ptr(self.rotor), _ptr(x), _ptr(tau), self.gravity, float(h)):
            raise ValueError(f"{self.arm.name}: a mass matrix of the RK4 step was not positive definite")
        return x[:self.n].copy(), x[self.n:].copy()

    def tool_position(self, q) -> np.ndarray:
        """The tool point in the base frame."""
        q = _vector(q, self.n, "q")
        out = np.empty(3)
        self._lib.arm_probe_tool_position(_ptr(q), _ptr(out))
        return out

    # ------------------------------------------------------------------------------------------ timers
    # Each runs `calls` calls in C over the states (rows; call i takes row i mod states) and returns the mean
    # ns per call of that one run; plant_models.native.bench takes the median of batches.
    def time_fd(self, q, dq, tau, calls: int) -> float:
        """ns per forward-dynamics call."""
        q, dq, tau = (_batch(x, self.n, w) for x, w in ((q, "q"), (dq, "dq"), (tau, "tau")))
        k = _states(q, dq, tau)
        return self._lib.arm_probe_time_fd(int(calls), k, _ptr(q), _ptr(dq), _ptr(tau), _ptr(self.rotor),
                                           self.gravity, _ptr(self._sink))

    def time_rk4(self, q, dq, tau, h: float, calls: int) -> float:
        """ns per RK4 step of size ``h`` (4 forward dynamics with tau held, the state update included)."""
        q, dq, tau = (_batch(x, self.n, w) for x, w in ((q, "q"), (dq, "dq"), (tau, "tau")))
        k = _states(q, dq, tau)
        return self._lib.arm_probe_time_rk4(int(calls), k, _ptr(q), _ptr(dq), _ptr(tau), _ptr(self.rotor),
                                            self.gravity, float(h), _ptr(self._sink))

    def time_mass_matrix(self, q, calls: int) -> float:
        """ns per mass-matrix (CRBA) call."""
        q = _batch(q, self.n, "q")
        return self._lib.arm_probe_time_mass_matrix(int(calls), len(q), _ptr(q), _ptr(self.rotor),
                                                    _ptr(self._sink))

    def time_rnea(self, q, dq, ddq, calls: int) -> float:
        """ns per inverse-dynamics (RNEA) call."""
        q, dq, ddq = (_batch(x, self.n, w) for x, w in ((q, "q"), (dq, "dq"), (ddq, "ddq")))
        k = _states(q, dq, ddq)
        return self._lib.arm_probe_time_rnea(int(calls), k, _ptr(q), _ptr(dq), _ptr(ddq), _ptr(self.rotor),
                                             self.gravity, _ptr(self._sink))


def _states(*arrays) -> int:
    counts = {len(a) for a in arrays}
    if len(counts) != 1 or 0 in counts:
        raise ValueError(f"the state batches have {sorted(counts)} rows: they must have the same, > 0")
    return counts.pop()


# ---------------------------------------------------------------------------------------- the arm as a URDF
def _rpy(rows) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw of a rotation given rows first: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r = np.asarray(rows, dtype=float).reshape(3, 3)
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if math.hypot(r[0, 0], r[1, 0]) > 1e-12:
        roll = math.atan2(r[2, 1], r[2, 2])
        yaw = math.atan2(r[1, 0], r[0, 0])
    else:                                   # gimbal lock: yaw 0
        roll = math.atan2(-r[1, 2], r[1, 1])
        yaw = 0.0
    return roll, pitch, yaw


def arm_urdf(arm) -> str:
    """``arm`` (an :class:`~plant_models.arms.ArmDescription`) as a URDF text: one link per moving joint with
    its inertia at its centre of mass, each joint along its frame's z; the tool point is the fixed link
    ``probe_tool_point``.  Every joint is ``revolute`` or ``prismatic`` (a joint with no position limits gets
    +-1e3: a URDF revolute joint needs limits, and a ``continuous`` one would be an angle as (cos, sin) in
    pinocchio); the rotations pass through roll-pitch-yaw (a rounding off the description's numbers)."""
    def f(x):
        return repr(float(x))

    def vec(v):
        return " ".join(f(x) for x in v)

    base = arm.base_link or "base"
    names = [ln if ln and ln != base else f"link{i + 1}" for i, ln in enumerate(arm.link_names)]
    lines = ['<?xml version="1.0"?>', f'<robot name="{arm.name}">', f'  <link name="{base}"/>']
    parent = base
    for i in range(arm.n):
        m, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz = arm.links[i]
        c = np.array([hx, hy, hz]) / m if m > 0 else np.zeros(3)
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        inertia = inertia - m * (float(c @ c) * np.eye(3) - np.outer(c, c))       # about the centre of mass
        kind = arm.joint_types[i]
        lo, hi = (arm.lower[i], arm.upper[i]) if math.isfinite(arm.lower[i] + arm.upper[i]) else (-1e3, 1e3)
        limit = (f'    <limit effort="{f(arm.effort_limit[i]) if math.isfinite(arm.effort_limit[i]) else "1e6"}" '
                 f'velocity="{f(arm.velocity_limit[i]) if math.isfinite(arm.velocity_limit[i]) else "1e3"}" '
                 f'lower="{f(lo)}" upper="{f(hi)}"/>')
        lines += [f'  <link name="{names[i]}">', "    <inertial>", f'      <origin xyz="{vec(c)}" rpy="0 0 0"/>',
                  f'      <mass value="{f(m)}"/>',
                  f'      <inertia ixx="{f(inertia[0, 0])}" ixy="{f(inertia[0, 1])}" ixz="{f(inertia[0, 2])}" '
                  f'iyy="{f(inertia[1, 1])}" iyz="{f(inertia[1, 2])}" izz="{f(inertia[2, 2])}"/>',
                  "    </inertial>", "  </link>",
                  f'  <joint name="{arm.joint_names[i]}" type="{kind}">',
                  f'    <parent link="{parent}"/>', f'    <child link="{names[i]}"/>',
                  f'    <origin xyz="{vec(arm.origin_xyz[i])}" rpy="{vec(_rpy(arm.fixed_rows[i]))}"/>',
                  '    <axis xyz="0 0 1"/>', limit, "  </joint>"]
        parent = names[i]
    lines += ['  <link name="probe_tool_point"/>', '  <joint name="probe_tool_joint" type="fixed">',
              f'    <parent link="{parent}"/>', '    <child link="probe_tool_point"/>',
              f'    <origin xyz="{vec(arm.tool_point)}" rpy="0 0 0"/>', "  </joint>", "</robot>", ""]
    return "\n".join(lines)


# ------------------------------------------------------------------------------- the arm and pinocchio's model
# Pinocchio (an optional dependency, imported by these functions only) as the reference engine of the tests and
# benchmarks: a serial pinocchio model as a description, a description as a pinocchio model.
def _onto_z(axis) -> np.ndarray:
    """A rotation C with C z = axis (unit): exact for the coordinate axes (I for +z, a half turn about x for
    -z), else the smallest rotation."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    c = float(a[2])
    if c > 1.0 - 1e-15:
        return np.eye(3)
    if c < -1.0 + 1e-15:
        return np.diag([1.0, -1.0, -1.0])
    v = np.array([-a[1], a[0], 0.0])                        # z x a
    k = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + k + (k @ k) / (1.0 + c)


def arm_from_pinocchio(model, name: str | None = None, tool_point=(0.0, 0.0, 0.0), source: str = ""):
    """The :class:`~plant_models.arms.ArmDescription` of a fixed-base serial pinocchio ``model`` whose joints
    each turn about or slide along one axis (RX/RY/RZ, their unbounded forms, revolute or prismatic
    unaligned, PX/PY/PZ; lock the others with ``pin.buildReducedModel`` first).

    Each joint frame is pinocchio's turned by a fixed rotation taking z onto the joint's axis, so that the
    joint moves along the local z; ``tool_point`` is given in the last joint's pinocchio frame.  Effort and
    velocity limits and position limits (of one-coordinate joints) come from the model; no friction."""
    import pinocchio as pin

    from ..arms.description import PRISMATIC, REVOLUTE, ArmDescription

    n = model.njoints - 1
    data = model.createData()
    q0 = pin.neutral(model)
    types, origins, rows, links, turns = [], [], [], [], [np.eye(3)]
    lower, upper, effort, velocity = [], [], [], []
    for i in range(1, n + 1):
        joint = model.joints[i]
        if model.parents[i] != i - 1 or joint.nv != 1:
            raise ValueError(f"{model.name}: joint {model.names[i]!r} ({joint.shortname()}): not a one-axis joint "
                             "of a serial chain")
        s = np.asarray(pin.computeJointJacobian(model, data, q0, i)).reshape(6, -1)[:, joint.idx_v]  # S, own frame
        lin, ang = s[:3], s[3:]
        if np.linalg.norm(ang) < 1e-12 and abs(np.linalg.norm(lin) - 1.0) < 1e-9:
            kind, axis = PRISMATIC, lin
        elif np.linalg.norm(lin) < 1e-12 and abs(np.linalg.norm(ang) - 1.0) < 1e-9:
            kind, axis = REVOLUTE, ang
        else:
            raise ValueError(f"{model.name}: joint {model.names[i]!r} ({joint.shortname()}): motion {s} is neither "
                             "a turn nor a slide")
        c = _onto_z(axis)
        placement = model.jointPlacements[i]
        parent = turns[-1]
        origins.append(tuple(parent.T @ np.asarray(placement.translation)))
        rows.append(tuple((parent.T @ np.asarray(placement.rotation) @ c).ravel()))
        inertia = model.inertias[i]
        m = float(inertia.mass)
        com = c.T @ np.asarray(inertia.lever)
        about = c.T @ np.asarray(inertia.inertia) @ c + m * (float(com @ com) * np.eye(3) - np.outer(com, com))
        links.append((m, *(m * com), about[0, 0], about[1, 1], about[2, 2], about[0, 1], about[0, 2], about[1, 2]))
        types.append(kind)
        turns.append(c)
        one = joint.nq == 1
        lower.append(float(model.lowerPositionLimit[joint.idx_q]) if one else -math.inf)
        upper.append(float(model.upperPositionLimit[joint.idx_q]) if one else math.inf)
        effort.append(float(model.effortLimit[joint.idx_v]) if model.effortLimit[joint.idx_v] > 0 else math.inf)
        velocity.append(float(model.velocityLimit[joint.idx_v]) if model.velocityLimit[joint.idx_v] > 0
                        else math.inf)
    return ArmDescription(
        name=name or "".join(ch if ch.isalnum() else "_" for ch in model.name) or "PinocchioArm",
        source=source or f"pinocchio model {model.name}", joint_names=tuple(model.names[1:]), joint_types=tuple(types),
        origin_xyz=tuple(origins), fixed_rows=tuple(rows), links=tuple(links),
        tool_point=tuple(turns[-1].T @ np.asarray(tool_point, dtype=float)), effort_limit=tuple(effort),
        friction=((0.0,) * 6,) * n, lower=tuple(lower), upper=tuple(upper), velocity_limit=tuple(velocity))


def pinocchio_model(arm):
    """``arm`` as a pinocchio model, built joint by joint from its tables (exact: no URDF in between): joint i is
    a JointModelRZ or JointModelPZ at ``(fixed_rows[i], origin_xyz[i])`` in its parent, carrying link i."""
    import pinocchio as pin

    model = pin.Model()
    model.name = arm.name
    parent = 0
    for i in range(arm.n):
        placement = pin.SE3(np.asarray(arm.fixed_rows[i], dtype=float).reshape(3, 3), np.asarray(arm.origin_xyz[i]))
        joint = pin.JointModelPZ() if arm.joint_types[i] == "prismatic" else pin.JointModelRZ()
        parent = model.addJoint(parent, joint, placement, arm.joint_names[i])
        m, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz = arm.links[i]
        c = np.array([hx, hy, hz]) / m if m > 0 else np.zeros(3)
        about = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        model.appendBodyToJoint(parent, pin.Inertia(m, c, about - m * (float(c @ c) * np.eye(3) - np.outer(c, c))),
                                pin.SE3.Identity())
    model.gravity.linear = np.array([0.0, 0.0, -arm.gravity])
    return model


def pinocchio_configuration(model, q) -> np.ndarray:
    """pinocchio's configuration of the joint positions ``q`` (one per joint of a serial one-axis model): an
    unbounded revolute joint's angle as ``(cos, sin)``."""
    out = np.empty(model.nq)
    for i in range(1, model.njoints):
        joint = model.joints[i]
        angle = float(q[joint.idx_v])
        if joint.nq == 2:
            out[joint.idx_q:joint.idx_q + 2] = (math.cos(angle), math.sin(angle))
        else:
            out[joint.idx_q] = angle
    return out
