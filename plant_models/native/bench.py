"""The speed of the rigid-body engine (``arm_engine.c``) of the plant FMUs, timed in C through its probe library.

:func:`engine_speed` times, for one arm, the forward dynamics (what the FMU's integrator calls: RNEA for
C dq + G, CRBA, Cholesky), one RK4 step (4 forward dynamics with the torque held, the framework's
``plant_rk4.c``), the mass matrix and the inverse dynamics, on random states drawn before any timing,
in batches, each in C (:class:`~plant_models.native.probe.EngineProbe`'s timers: ``clock_gettime``, no
ctypes call inside a batch); the figures are the median (and the fastest) batch, ns per call.

The states are drawn as the pinocchio anchor ``pin_bench`` draws them (q uniform within the position limits,
clipped to +-pi where a limit is absent or wider than 10; v and a uniform in [-1, 1]; tau uniform in
[-10, 10]; h = 1e-4 s), so its figures compare with this module's on the same machine in the same run::

    python -m plant_models.native.bench elfin3 ur5 panda --pin-bench ../shared/tools/pin_bench/run.py

(the URDF arms need pinocchio or plant_models.arms.urdf; with ``--pin-bench`` each arm is handed to
pin_bench as the URDF of its description, :func:`plant_models.native.probe.arm_urdf`, so both time the same
chain: the Panda's seven arm joints, not its fingers).
"""
from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["engine_speed", "random_states", "arm_by_name", "EXAMPLE_ROBOTS"]

#: example-robot-data arms by name: (URDF under <cmeel.prefix>/share/example-robot-data/robots, joints kept
#: (None: every moving joint)).
EXAMPLE_ROBOTS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None),
    "panda": ("panda_description/urdf/panda.urdf", tuple(f"panda_joint{i}" for i in range(1, 8))),
    "kinova": ("kinova_description/robots/kinova.urdf", None),
    "double_pendulum": ("double_pendulum_description/urdf/double_pendulum.urdf", None),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", None),
    "z1": ("z1_description/urdf/z1.urdf", None),
}


def random_states(arm, states: int = 1000, seed: int = 1):
    """(q, v, a, tau), each ``(states, n)``: pin_bench's distribution (see the module docstring)."""
    rng = np.random.default_rng(seed)
    lo = np.array([x if math.isfinite(x) and x >= -10.0 else -math.pi for x in arm.lower])
    hi = np.array([x if math.isfinite(x) and x <= 10.0 else math.pi for x in arm.upper])
    lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
    n = arm.n
    q = rng.uniform(lo, hi, (states, n))
    return q, rng.uniform(-1, 1, (states, n)), rng.uniform(-1, 1, (states, n)), 10.0 * rng.uniform(-1, 1, (states, n))


def engine_speed(arm, batches: int = 11, calls: int = 20000, states: int = 1000, seed: int = 1, h: float = 1e-4,
                 probe=None) -> dict:
    """ns per call of the engine of ``arm`` (an :class:`~plant_models.arms.ArmDescription`).

    Returns a dict: ``fd_ns`` (forward dynamics), ``rk4_ns`` (one RK4 step), ``mass_matrix_ns`` (CRBA),
    ``rnea_ns`` (inverse dynamics): the median over ``batches`` batches of ``calls`` calls (after one untimed
    warm-up batch) on ``states`` random states; ``min``: the fastest batch of each; ``rk4_per_fd``; the arm's
    name and joint count and the settings.

    Raises NativeBuildUnavailable when the probe library cannot be built (no C compiler).
    """
    from .probe import EngineProbe

    if batches < 1 or calls < 1 or states < 1 or not h > 0:
        raise ValueError("batches, calls, states and h must be positive")
    probe = probe or EngineProbe(arm)
    q, v, a, tau = random_states(arm, states, seed)
    timers = {"fd_ns": lambda: probe.time_fd(q, v, tau, calls),
              "rk4_ns": lambda: probe.time_rk4(q, v, tau, h, calls),
              "mass_matrix_ns": lambda: probe.time_mass_matrix(q, calls),
              "rnea_ns": lambda: probe.time_rnea(q, v, a, calls)}
    result = {"arm": arm.name, "n": arm.n, "joint_types": list(arm.joint_types)}
    fastest = {}
    for key, timer in timers.items():
        timer()                                     # warm-up, not timed
        runs = [timer() for _ in range(batches)]
        result[key] = statistics.median(runs)
        fastest[key] = min(runs)
    result["rk4_per_fd"] = result["rk4_ns"] / result["fd_ns"]
    result["min"] = fastest
    result.update(batches=batches, calls=calls, states=states, seed=seed, h=h,
                  results_finite=bool(np.isfinite(probe._sink).all()))
    return result


def fmu_dynamics_speed(fmu, work, batches: int = 5, calls: int = 5000) -> dict:
    """ns per forward-dynamics call and per RK4 step of a native plant FMU's engine, compiled from the FMU's own
    ``sources/`` (its generated tables) into ``work``; {} if the FMU is not an arm over the engine."""
    import types
    import zipfile

    from .probe import EngineProbe, fmu_probe_library

    work = Path(work)
    with zipfile.ZipFile(fmu) as zf:
        members = [m for m in zf.namelist() if m.startswith("sources/") and not m.endswith("/")]
        if not members:
            return {}
        zf.extractall(work / "fmu", members)
    library = fmu_probe_library(work / "fmu" / "sources", work / "probe")
    if library is None:
        return {}
    import ctypes

    n = ctypes.CDLL(str(library)).arm_probe_joints()
    arm = types.SimpleNamespace(name=Path(fmu).stem, n=n, gravity=9.81, joint_types=("revolute",) * n,
                                lower=(-math.pi,) * n, upper=(math.pi,) * n, velocity_limit=(math.inf,) * n)
    probe = EngineProbe(arm, library=library)
    result = engine_speed(arm, batches=batches, calls=calls, states=200, probe=probe)
    return {"fd_ns": result["fd_ns"], "rk4_ns": result["rk4_ns"]}


def _robots_dir() -> Path:
    import sysconfig

    return Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"


def arm_by_name(name: str):
    """An arm's description: ``elfin3``, an example-robot-data arm of :data:`EXAMPLE_ROBOTS`, or a URDF path
    (by :func:`plant_models.arms.urdf.read_urdf` when it is there, else through pinocchio's parser,
    :func:`plant_models.native.probe.arm_from_pinocchio`; the locked joints at 0)."""
    if name == "elfin3":
        from ..arms.elfin3 import elfin3_description

        return elfin3_description()
    if name in EXAMPLE_ROBOTS:
        rel, joints = EXAMPLE_ROBOTS[name]
        path, label = _robots_dir() / rel, name
    else:
        path, joints, label = Path(name), None, Path(name).stem
    if not path.is_file():
        raise ValueError(f"{name}: neither elfin3, one of {', '.join(EXAMPLE_ROBOTS)} nor a URDF file")
    try:
        from ..arms.urdf import read_urdf
    except ImportError:
        read_urdf = None
    if read_urdf is not None:
        return read_urdf(path, joints=joints, name=label)
    import pinocchio as pin

    from .probe import arm_from_pinocchio

    model = pin.buildModelFromUrdf(str(path))
    if joints is not None:
        locked = [i for i in range(1, model.njoints) if model.names[i] not in joints]
        model = pin.buildReducedModel(model, locked, pin.neutral(model))
    return arm_from_pinocchio(model, name=label, source=str(path))


def _pin_bench(run_py, arms, batches, calls, states) -> dict:
    """pin_bench's JSON result per arm name, each arm given as the URDF of its description."""
    from .probe import arm_urdf

    out = {}
    with tempfile.TemporaryDirectory(prefix="engine_bench_urdf_") as tmp:
        paths = []
        for arm in arms:
            p = Path(tmp) / f"{arm.name}.urdf"
            p.write_text(arm_urdf(arm), encoding="utf-8")
            paths.append(str(p))
        cmd = [sys.executable, str(run_py), *paths, "--json", "--batches", str(batches), "--calls", str(calls),
               "--states", str(states)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        rows = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
        for arm, path in zip(arms, paths):
            row = next((r for r in rows if r.get("urdf") == path), None)
            out[arm.name] = row if row is not None else {"error": (proc.stdout + proc.stderr).strip()[-300:]}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="ns per call of the plant FMUs' rigid-body engine (arm_engine.c), timed in C")
    ap.add_argument("arms", nargs="*", default=["elfin3", "ur5", "panda"],
                    help=f"elfin3, {', '.join(EXAMPLE_ROBOTS)} or URDF paths (default: elfin3 ur5 panda)")
    ap.add_argument("--batches", type=int, default=11)
    ap.add_argument("--calls", type=int, default=20000)
    ap.add_argument("--states", type=int, default=1000)
    ap.add_argument("--pin-bench", metavar="RUN_PY", help="pin_bench's run.py: time pinocchio on the same arms")
    ap.add_argument("--json", action="store_true", help="print one JSON line per arm")
    a = ap.parse_args(argv)
    arms = [arm_by_name(name) for name in a.arms]
    rows = [engine_speed(arm, a.batches, a.calls, a.states) for arm in arms]
    pins = _pin_bench(a.pin_bench, arms, a.batches, a.calls, a.states) if a.pin_bench else {}
    for row in rows:
        row["pinocchio"] = pins.get(row["arm"])
        if a.json:
            print(json.dumps(row))
    w = max(8, *(len(r["arm"]) for r in rows))
    head = f"{'arm':<{w}} {'n':>2} | {'FD':>7} {'RK4':>8} {'CRBA':>7} {'RNEA':>7}"
    if pins:
        head += f" | {'ABA':>7} {'RK4':>8} {'ABA lib':>7} {'RK4 lib':>8} | {'FD/ABA':>6} {'RK4/RK4':>7}"
    print(f"ns per call, median of {a.batches} batches x {a.calls} calls on {a.states} random states; "
          "left: the engine (C, the FMUs' flags)"
          + ("; right: pinocchio (pin_bench, the same arm as a URDF)" if pins else ""))
    print(head)
    print("-" * len(head))
    for r in rows:
        line = f"{r['arm']:<{w}} {r['n']:>2} | {r['fd_ns']:>7.0f} {r['rk4_ns']:>8.0f} {r['mass_matrix_ns']:>7.0f} " \
               f"{r['rnea_ns']:>7.0f}"
        p = r.get("pinocchio")
        if p and "error" not in p:
            line += (f" | {p['aba_ns']:>7.0f} {p['rk4_ns']:>8.0f} {p['lib']['aba_ns']:>7.0f} {p['lib']['rk4_ns']:>8.0f}"
                     f" | {r['fd_ns'] / p['aba_ns']:>6.2f} {r['rk4_ns'] / p['rk4_ns']:>7.2f}")
        elif p:
            line += f" | pin_bench: {p['error']}"
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
