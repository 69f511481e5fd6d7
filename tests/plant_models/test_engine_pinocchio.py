"""The rigid-body engine of the plant FMUs (plant_models/native/arm.c) against pinocchio.

Through its probe library (:class:`plant_models.native.probe.EngineProbe`, the FMUs' sources and flags), at
100 seeded random states per arm:

* M(q) against ``pin.crba`` (symmetrised), C dq + G against ``pin.rnea(q, v, 0)``, M ddq + C dq + G against
  ``pin.rnea``, the forward dynamics against ``pin.aba`` (relative error per state <= 1e-10) and the tool
  point against pinocchio's joint placement;
* for the UR5, the Panda (its seven arm joints, the fingers locked), the Kinova (three continuous joints:
  (cos, sin) in pinocchio), the double pendulum (joints about x), the Elfin3 (its description, as a
  pinocchio model built joint by joint) and synthetic chains with prismatic joints first, in the middle and
  last along axes off z (y, (1 1 0)/sqrt 2, -z, ...); a rotor term against pinocchio's armature;
* the descriptions of the URDF files come from plant_models.arms.urdf.read_urdf, and from pinocchio's models
  (probe.arm_from_pinocchio, the benchmark's fallback); a description written as a URDF (probe.arm_urdf)
  reads back to the same tables;
* the probe's RK4 step against a classical RK4 over ``pin.aba``; no compiler: NativeBuildUnavailable;
* a closed loop (PD + gravity from pinocchio at every 1 ms step, 2 s) of the UR5's native FMU (FMI 2, fmpy)
  equals pinocchio + RK4 in Python at the FMU's substep (0.5 ms, torque held over the step) within 1e-8 rad.
"""
from __future__ import annotations

import math
import sysconfig
import tempfile
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from plant_models.arms.description import PRISMATIC, ArmDescription  # noqa: E402
from plant_models.arms.elfin3 import elfin3_description  # noqa: E402
from plant_models.native.build import NativeBuildUnavailable, find_compiler  # noqa: E402
from plant_models.native.probe import (EngineProbe, arm_from_pinocchio, arm_urdf, pinocchio_configuration,  # noqa: E402
                                       pinocchio_model)

ROBOTS = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
#: name -> (URDF under ROBOTS, joints to lock at pinocchio's neutral configuration)
URDF_ARMS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", ()),
    "panda": ("panda_description/urdf/panda.urdf", ("panda_finger_joint1", "panda_finger_joint2")),
    "kinova": ("kinova_description/robots/kinova.urdf", ()),
    "double_pendulum": ("double_pendulum_description/urdf/double_pendulum.urdf", ()),
    # ours: the paper's two-link arm (an absolute path: ROBOTS / it is it)
    "two_link": (str(Path(__file__).resolve().parents[2] / "plant_models" / "data" / "two_link.urdf"), ()),
}
STATES = 100
TOLERANCE = 1e-10
TOOL = (0.012, -0.021, 0.093)       # a tool point in the last joint's pinocchio frame
S = 2 ** -0.5
#: Synthetic chains: (joint type, axis) base to tip.
SYNTHETIC = {
    "prismatic_middle": (("revolute", (0, 0, 1)), ("prismatic", (0, 1, 0)), ("revolute", (S, S, 0)),
                         ("prismatic", (S, S, 0)), ("revolute", (1, 0, 0))),
    "prismatic_ends": (("prismatic", (0, S, S)), ("revolute", (0, -1, 0)), ("prismatic", (0, 0, -1))),
    "one_slide": (("prismatic", (0.6, 0.0, 0.8)),),
}


def _skip_without_compiler():
    try:
        find_compiler()
    except NativeBuildUnavailable as exc:
        pytest.skip(str(exc))


def _urdf_model(name):
    path, locked = URDF_ARMS[name]
    model = pin.buildModelFromUrdf(str(ROBOTS / path))
    if locked:
        model = pin.buildReducedModel(model, [model.getJointId(j) for j in locked], pin.neutral(model))
    return model


def _synthetic_urdf(name) -> str:
    """A chain of links with off-axis centres of mass, rotated inertias and rotated joint origins."""
    parts = [f'<robot name="{name}">', '<link name="base"/>']
    parent = "base"
    for k, (kind, axis) in enumerate(SYNTHETIC[name]):
        parts += [f'<link name="l{k}"><inertial><origin xyz="{0.05 * k} 0.02 {0.1 + 0.01 * k}" rpy="0.1 -0.2 0.3"/>'
                  f'<mass value="{1.0 + 0.3 * k}"/><inertia ixx="{0.02 + 0.001 * k}" ixy="0.001" ixz="-0.002" '
                  'iyy="0.03" iyz="0.0015" izz="0.025"/></inertial></link>',
                  f'<joint name="j{k}" type="{kind}"><parent link="{parent}"/><child link="l{k}"/>'
                  f'<origin xyz="0.1 {0.02 * k} 0.3" rpy="{0.3 * k} -0.4 0.2"/>'
                  f'<axis xyz="{" ".join(repr(float(a)) for a in axis)}"/>'
                  '<limit effort="100" velocity="2" lower="-0.5" upper="0.5"/></joint>']
        parent = f"l{k}"
    return "\n".join(parts + ["</robot>"])


def _read_urdf():
    try:
        from plant_models.arms.urdf import read_urdf
    except ImportError:
        pytest.skip("plant_models.arms.urdf (read_urdf) is not there yet")
    return read_urdf


def _case(name, source="urdf", folder=None):
    """(pinocchio model, the arm's description, the tool point in pinocchio's last joint frame).

    ``source``: "urdf", the description read_urdf makes of the file (its tool point TOOL in the tip link, the
    last moving joint's child, whose frame is pinocchio's last joint frame); "pinocchio", the description of
    pinocchio's model (probe.arm_from_pinocchio).  The Elfin3: its own description, and pinocchio's model of it
    built joint by joint."""
    if name not in URDF_ARMS and name not in SYNTHETIC:
        arm = elfin3_description()
        return pinocchio_model(arm), arm, arm.tool_point
    if name in URDF_ARMS:
        model, path = _urdf_model(name), ROBOTS / URDF_ARMS[name][0]
    else:
        text = _synthetic_urdf(name)
        model = pin.buildModelFromXML(text)
        path = Path(folder or tempfile.mkdtemp(prefix="engine_pinocchio_")) / f"{name}.urdf"
        path.write_text(text, encoding="utf-8")
    if source == "pinocchio":
        return model, arm_from_pinocchio(model, name=name, tool_point=TOOL), TOOL
    joints = [model.names[i] for i in range(1, model.njoints)] if name in URDF_ARMS and URDF_ARMS[name][1] else None
    arm = _read_urdf()(path, joints=joints, tool_point=TOOL, name=name)
    assert arm.n == model.nv
    return model, arm, TOOL


def _states(arm, seed, count=STATES):
    """q uniform within the position limits (clipped to +-pi; a slide within +-0.5 m beyond its limits),
    dq in [-2, 2], ddq and tau in [-10, 10]."""
    rng = np.random.default_rng(seed)
    lo = np.array([max(lo, -math.pi) for lo in arm.lower])
    hi = np.array([min(hi, math.pi) for hi in arm.upper])
    for i, kind in enumerate(arm.joint_types):
        if kind == PRISMATIC:
            lo[i], hi[i] = lo[i] - 0.5, hi[i] + 0.5
    n = arm.n
    return [(rng.uniform(lo, hi), rng.uniform(-2, 2, n), rng.uniform(-10, 10, n), rng.uniform(-10, 10, n))
            for _ in range(count)]


def _rel(x, ref):
    return float(np.linalg.norm(np.asarray(x) - ref) / np.linalg.norm(ref))


def _errors(model, arm, tool, probe=None, seed=0):
    """Worst relative errors over the states: mass matrix, bias, rnea, forward dynamics; worst tool error (m)."""
    probe = probe or EngineProbe(arm)
    data = model.createData()
    zero = np.zeros(arm.n)
    worst = dict(mass=0.0, bias=0.0, rnea=0.0, aba=0.0, tool=0.0)
    for q, dq, ddq, tau in _states(arm, seed):
        qp = pinocchio_configuration(model, q)
        mass = pin.crba(model, data, qp)
        mass = np.triu(mass) + np.triu(mass, 1).T
        worst["mass"] = max(worst["mass"], _rel(probe.mass_matrix(q), mass))
        worst["bias"] = max(worst["bias"], _rel(probe.bias(q, dq), pin.rnea(model, data, qp, dq, zero)))
        worst["rnea"] = max(worst["rnea"], _rel(probe.rnea(q, dq, ddq), pin.rnea(model, data, qp, dq, ddq)))
        worst["aba"] = max(worst["aba"], _rel(probe.forward_dynamics(q, dq, tau), pin.aba(model, data, qp, dq, tau)))
        pin.forwardKinematics(model, data, qp)
        tip = data.oMi[model.njoints - 1].act(np.asarray(tool, dtype=float))
        worst["tool"] = max(worst["tool"], float(np.linalg.norm(probe.tool_position(q) - tip)))
    return worst


CASES = [*((name, source) for name in (*URDF_ARMS, *SYNTHETIC) for source in ("urdf", "pinocchio")),
         ("elfin3", "own")]


@pytest.mark.parametrize("name, source", CASES)
def test_engine_matches_pinocchio(name, source, tmp_path):
    _skip_without_compiler()
    model, arm, tool = _case(name, source, tmp_path)
    if name in SYNTHETIC:
        assert PRISMATIC in arm.joint_types
    worst = _errors(model, arm, tool, seed=sum(map(ord, name)))
    print(f"{name} ({source}): worst relative error over {STATES} states: "
          + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    for key in ("mass", "bias", "rnea", "aba"):
        assert worst[key] <= TOLERANCE, (name, key, worst)
    # read_urdf reads angles near quarter turns as quarter turns (ur5_robot.urdf's 1.57079632679 is 5e-12 off
    # pi/2; pinocchio takes the file's numbers): the two models differ by that much
    assert worst["tool"] <= (1e-10 if source == "urdf" else 1e-12), (name, worst)


def test_rotor_term_matches_pinocchio_armature():
    """The rotor term on M's diagonal (the FMU's gear^2 rotor_inertia) is pinocchio's armature."""
    _skip_without_compiler()
    model, arm, tool = _case("panda", "pinocchio")
    rotor = np.linspace(0.05, 0.4, arm.n)
    model.armature = rotor.copy()
    worst = _errors(model, arm, tool, probe=EngineProbe(arm, rotor=rotor), seed=7)
    for key in ("mass", "rnea", "aba"):
        assert worst[key] <= TOLERANCE, (key, worst)


def test_the_converters_round_trip():
    """A description through pinocchio (built joint by joint, or written as a URDF and parsed) and back gives
    its own tables; the synthetic chain's axes are rotated onto z (no axis left off z in the description)."""
    arm = elfin3_description()
    for model in (pinocchio_model(arm), pin.buildModelFromXML(arm_urdf(arm))):
        back = arm_from_pinocchio(model, tool_point=arm.tool_point)
        assert back.joint_types == arm.joint_types
        for key, tol in (("origin_xyz", 1e-15), ("fixed_rows", 1e-15), ("links", 1e-15), ("tool_point", 1e-15)):
            assert np.abs(np.array(getattr(back, key)) - np.array(getattr(arm, key))).max() <= tol, key
    model, synthetic, _ = _case("prismatic_middle", "pinocchio")
    for model in (pinocchio_model(synthetic), pin.buildModelFromXML(arm_urdf(synthetic))):
        again = arm_from_pinocchio(model)
        assert again.joint_types == synthetic.joint_types
        for key in ("origin_xyz", "fixed_rows", "links"):
            assert np.allclose(getattr(again, key), getattr(synthetic, key), rtol=0, atol=1e-14), key


def test_probe_rk4_step_is_classical_rk4():
    _skip_without_compiler()
    model, arm, _ = _case("ur5", "pinocchio")
    probe = EngineProbe(arm)
    data = model.createData()
    h = 5e-4
    for q, dq, _, tau in _states(arm, seed=3, count=10):
        def f(x):
            return np.concatenate([x[arm.n:], pin.aba(model, data, x[:arm.n], x[arm.n:], tau)])
        x = np.concatenate([q, dq])
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        ref = x + h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
        got = np.concatenate(probe.rk4_step(q, dq, tau, h))
        assert np.abs(got - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max())


def test_probe_timers_run():
    _skip_without_compiler()
    probe = EngineProbe(elfin3_description())
    q, dq, tau = np.zeros((3, 6)), np.ones((3, 6)), np.zeros((3, 6))
    for t in (probe.time_fd(q, dq, tau, 100), probe.time_rk4(q, dq, tau, 1e-4, 100),
              probe.time_mass_matrix(q, 100), probe.time_rnea(q, dq, tau, 100)):
        assert 0.0 < t < 1e6
    assert math.isfinite(probe._sink[0])


def test_no_compiler_is_native_build_unavailable(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", "no-such-compiler-here")
    with pytest.raises(NativeBuildUnavailable):
        EngineProbe(elfin3_description(), directory=tmp_path)


def test_probe_refuses_wrong_shapes():
    _skip_without_compiler()
    probe = EngineProbe(elfin3_description())
    with pytest.raises(ValueError, match="expected"):
        probe.mass_matrix(np.zeros(5))
    with pytest.raises(ValueError, match="positive definite"):
        singular = ArmDescription(name="Massless", source="test", joint_names=("j1",), joint_types=("revolute",),
                                  origin_xyz=((0.0, 0.0, 0.0),), fixed_rows=((1, 0, 0, 0, 1, 0, 0, 0, 1),),
                                  links=((0.0,) * 10,), tool_point=(0.0, 0.0, 0.0), effort_limit=(math.inf,),
                                  friction=((0.0,) * 6,))
        EngineProbe(singular).forward_dynamics([0.0], [0.0], [1.0])


# ------------------------------------------------------------------------------------------- closed loop
STEP = 1e-3
DURATION = 2.0


@pytest.mark.parametrize("payload", [0.0, 2.0])
def test_ur5_fmu_closed_loop_matches_pinocchio_rk4(tmp_path, payload):
    """PD + gravity feedback from pinocchio at each 1 ms step: the UR5's native FMU (FMI 2) against pinocchio's
    ABA integrated by RK4 in Python at the FMU's substep (max_substep 0.5 ms: 2 per step, torque held); with a
    payload, a point mass at the tool point in both; the FMU's tool point x, y, z against pinocchio's."""
    _skip_without_compiler()
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from plant_models.native.build import build_native_plant

    model, arm, tool = _case("ur5")           # read_urdf's description of ur5_robot.urdf
    n = arm.n
    if payload:
        model = model.copy()
        model.appendBodyToJoint(n, pin.Inertia(payload, np.array(tool), np.zeros((3, 3))), pin.SE3.Identity())
    data = model.createData()
    substeps = math.ceil(STEP / arm.max_substep * (1.0 - 1e-9))
    assert substeps == 2
    h = STEP / substeps
    q0 = np.array([0.1, -1.2, 1.4, -0.6, 0.9, 0.3])
    q_ref = q0 + np.array([0.3, -0.25, 0.35, 0.4, -0.3, 0.5])
    diag = np.diag(pin.crba(model, data, q0))
    omega = 10.0
    kp, kd = omega ** 2 * diag, 2.0 * omega * diag           # critically damped at 10 rad/s, joint by joint
    limit = np.array(arm.effort_limit)

    def control(q, dq):
        return np.clip(pin.computeGeneralizedGravity(model, data, q) + kp * (q_ref - q) - kd * dq, -limit, limit)

    fmu_path = build_native_plant(arm, tmp_path / "fmu", fmi_version=2)
    tool_data = model.createData()

    def tool_point(q):
        pin.forwardKinematics(model, tool_data, q)
        return tool_data.oMi[n].act(np.array(tool))

    folder = extract(str(fmu_path), unzipdir=str(tmp_path / "unzipped"))
    md = read_model_description(folder)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="ur5")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr[f"q0[{i + 1}]"] for i in range(n)] + [vr["payload_mass"]], [*q0, payload])
        fmu.exitInitializationMode()
        tau_vr = [vr[f"tau[{i + 1}]"] for i in range(n)]
        out_vr = [vr[f"{name}[{i + 1}]"] for name in ("q", "dq", "q_link") for i in range(n)] + [vr[a] for a in "xyz"]
        q, dq = q0.copy(), np.zeros(n)                 # the Python reference
        worst = worst_tool = 0.0
        steps = round(DURATION / STEP)
        for k in range(steps):
            y = np.array(fmu.getReal(out_vr))
            qf, dqf, q_link = y[:n], y[n:2 * n], y[2 * n:3 * n]
            worst = max(worst, float(np.abs(qf - q).max()), float(np.abs(q_link - q).max()))
            worst_tool = max(worst_tool, float(np.abs(y[3 * n:] - tool_point(q)).max()))
            fmu.setReal(tau_vr, list(control(qf, dqf)))
            fmu.doStep(k * STEP, STEP)
            tau = control(q, dq)
            for _ in range(substeps):
                def f(qq, vv):
                    return pin.aba(model, data, qq, vv, tau)
                a1 = f(q, dq)
                q2, v2 = q + 0.5 * h * dq, dq + 0.5 * h * a1
                a2 = f(q2, v2)
                q3, v3 = q + 0.5 * h * v2, dq + 0.5 * h * a2
                a3 = f(q3, v3)
                q4, v4 = q + h * v3, dq + h * a3
                a4 = f(q4, v4)
                q, dq = q + h / 6.0 * (dq + 2.0 * (v2 + v3) + v4), dq + h / 6.0 * (a1 + 2.0 * (a2 + a3) + a4)
        y = np.array(fmu.getReal(out_vr))
        worst = max(worst, float(np.abs(y[:n] - q).max()))
        fmu.terminate()
    finally:
        fmu.freeInstance()
    print(f"ur5 closed loop, payload {payload} kg, {DURATION} s at {STEP} s: max |q_fmu - q_pinocchio| = "
          f"{worst:.3e} rad, tool point {worst_tool:.3e} m; final error to the reference "
          f"{np.abs(q - q_ref).max():.2e} rad")
    assert np.abs(q - q_ref).max() < 0.05         # the loop did move the arm to the reference
    assert worst <= 1e-8
    assert worst_tool <= 1e-8


def test_the_two_link_urdf_is_the_paper_arm_of_the_closed_form_model():
    """plant_models/data/two_link.urdf over the engine gives TwoLinkArm's M, C dq and G (its closed form)."""
    from pathlib import Path

    from plant_models.arms.urdf import read_urdf
    from plant_models.native.probe import EngineProbe
    from plant_models.two_link import TwoLinkArm, TwoLinkParams

    arm = read_urdf(Path(__file__).resolve().parents[2] / "plant_models" / "data" / "two_link.urdf")
    ref = TwoLinkArm(TwoLinkParams())
    probe = EngineProbe(arm, gravity=ref.params.gravity)
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(100):
        q, dq = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3, 3, 2)
        m = np.array(ref.mass_matrix(q))
        bias = np.array(ref.coriolis(q, dq)) + np.array(ref.gravity_torque(q))
        worst = max(worst, np.abs(probe.mass_matrix(q) - m).max() / np.abs(m).max(),
                    np.abs(probe.bias(q, dq) - bias).max() / max(np.abs(bias).max(), 1.0))
    assert worst < 1e-12, worst
