"""Tests of the six-joint Elfin3 plant (plant_models.elfin3).

The dynamics are checked by pairs of independent computations: the
composite-rigid-body mass matrix against Newton-Euler columns, the
Newton-Euler gravity torque against the gradient of the potential energy
from the homogeneous-transform chain, 0.5 dq^T M dq against a sum over the
links of the kinetic energy from numerically differentiated link poses,
and energy conservation of the integrated motion without friction or input.
"""
from __future__ import annotations

import json
import math
import random
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from plant_models.elfin3 import (DATA_FILE, DEFAULT_MAX_SUBSTEP, GRAVITY, N_JOINTS, TRUE_FRICTION_RATE,
                                 TRUE_STICTION_RATIO, TRUE_STRIBECK_SLOW_RATE, Elfin3Arm, Elfin3Params,
                                 rpy_matrix, snap_quarter_turn)
from plant_models.friction import NO_FRICTION, JointFriction

REPO = Path(__file__).resolve().parents[2]
SHARED_DATA = REPO.parent / "shared" / "data" / "elfin3.json"

# Hand derivation from the json at q = 0: frame 2 is Rx(pi/2); frame 3 is placed at
# (0, 0.266, 0) of frame 2, i.e. 0.266 m up; the fixed rotations of frames 2, 3 and 4 compose
# to the identity and those of 5 and 6 too, so the 0.324 m forearm offset of joint 5 and the
# 0.1565 m tool offset are along base z as well.
# The arm stands straight up: tool at (0, 0, 0.1925 + 0.266 + 0.324 + 0.1565) = (0, 0, 0.939).
BASE_HEIGHT, UPPER_ARM, FOREARM, TOOL = 0.1925, 0.266, 0.324, 0.1565
TOOL_AT_ZERO = (0.0, 0.0, BASE_HEIGHT + UPPER_ARM + FOREARM + TOOL)
# Joint 2 turns about base -y: q2 = pi/2 lays the arm along base -x at shoulder height.
TOOL_AT_Q2_QUARTER = (-(UPPER_ARM + FOREARM + TOOL), 0.0, BASE_HEIGHT)

POSE = (0.3, -0.6, 0.9, 0.2, -0.5, 0.4)
VELOCITY = (0.8, -0.7, 1.0, -1.2, 1.1, 1.5)
N_RANDOM_POSES = 5
POSE_RANGE = 2.5
VELOCITY_RANGE = 1.5
FD_STEP = 1.0e-6
STEP = 1.0e-3
ZERO = (0.0,) * N_JOINTS
PD_KP = (400.0, 400.0, 300.0, 60.0, 60.0, 30.0)
PD_KD = (40.0, 40.0, 30.0, 6.0, 6.0, 3.0)
REF_AMPLITUDE = 0.0873          # rad, the paper's Case 2 amplitude
REF_FREQUENCY = 2.0 * math.pi   # rad/s, the paper's Case 2 frequency
REF_SPREAD = 0.1                # joint i runs at (1 + REF_SPREAD i) REF_FREQUENCY


def random_vectors(seed, n, scale):
    rng = random.Random(seed)
    return [[rng.uniform(-scale, scale) for _ in range(N_JOINTS)] for _ in range(n)]


def shifted(q, j, h):
    return [x + (h if i == j else 0.0) for i, x in enumerate(q)]


def generic_geometry(seed=9, length=0.2):
    """Offsets on every joint and arbitrary fixed rotations: exercises the kernels' general paths
    (the Elfin3 has exact quarter turns and offsets on joints 1, 3 and 5 only)."""
    rng = random.Random(seed)
    return dict(origin_xyz=[[rng.uniform(-length, length) for _ in range(3)] for _ in range(N_JOINTS)],
                origin_rpy=[[rng.uniform(-math.pi, math.pi) for _ in range(3)] for _ in range(N_JOINTS)])


@pytest.fixture(scope="module", params=["elfin3", "generic"])
def arm(request):
    geometry = generic_geometry() if request.param == "generic" else {}
    return Elfin3Arm(Elfin3Params.from_json(payload_mass=1.0, **geometry))


def no_friction_params(**overrides):
    return Elfin3Params.from_json(friction=[NO_FRICTION] * N_JOINTS, **overrides)


def pd_run(params, duration, q0=POSE):
    """A 1 kHz sampled PD + gravity-compensation loop tracking sines (velocity reversals)."""
    kp, kd = PD_KP, PD_KD
    amplitude, base_freq, spread = REF_AMPLITUDE, REF_FREQUENCY, REF_SPREAD
    arm = Elfin3Arm(params, q0=q0)
    for k in range(int(round(duration / STEP))):
        t = k * STEP
        q, dq = arm.q, arm.dq
        g = arm.gravity_torque(q)
        tau = []
        for i in range(N_JOINTS):
            w = base_freq * (1.0 + spread * i)
            ref, dref = q0[i] + amplitude * math.sin(w * t), amplitude * w * math.cos(w * t)
            tau.append(g[i] + kp[i] * (ref - q[i]) + kd[i] * (dref - dq[i]))
        arm.step(tau, STEP)
    return np.array(arm.q + arm.dq)


# ---------------------------------------------------------------------------
# data and parameters
# ---------------------------------------------------------------------------
def test_package_ships_its_own_copy_of_the_data():
    assert DATA_FILE.is_file()
    assert DATA_FILE.parent.parent == REPO / "plant_models"
    if not SHARED_DATA.is_file():
        pytest.skip("the project's shared/data folder is not beside this checkout")
    assert json.loads(DATA_FILE.read_text()) == json.loads(SHARED_DATA.read_text())


def test_plant_imports_nothing_from_the_controller_package():
    code = ("import sys, plant_models.elfin3, plant_models.fmi.specs; "
            "print([m for m in sys.modules if m.split('.')[0] == 'pcvg_fmu'])")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_rounded_angles_read_as_exact_quarter_turns():
    assert snap_quarter_turn(1.5708) == math.pi / 2
    assert snap_quarter_turn(3.1416) == math.pi
    assert snap_quarter_turn(-1.5708) == -math.pi / 2
    assert snap_quarter_turn(0.5) == 0.5
    rot = rpy_matrix((math.pi, 0.0, math.pi / 2))    # joint 3: Rz(pi/2) Rx(pi)
    assert rot == ((0.0, 1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, -1.0))


def test_derived_drive_figures():
    p = Elfin3Params.from_json()
    assert p.reflected_rotor_inertia[0] == pytest.approx(101 ** 2 * 1.5e-5)
    assert p.reflected_rotor_inertia[5] == pytest.approx(101 ** 2 * 5e-6)
    assert p.encoder_resolution[2] == pytest.approx(2 * math.pi / (131072 * 101))
    f = p.friction[1]   # joint 2: file Coulomb 2.5 N m, viscous 2.0 N m s/rad
    assert (f.coulomb, f.viscous, f.stiction) == (2.5, 2.0, pytest.approx(TRUE_STICTION_RATIO * 2.5))
    assert (f.stribeck_fast, f.stribeck_slow, f.coulomb_rate) == (
        TRUE_FRICTION_RATE, TRUE_STRIBECK_SLOW_RATE, TRUE_FRICTION_RATE)
    assert p.max_substep == DEFAULT_MAX_SUBSTEP and p.gravity == GRAVITY
    assert not p.quantise_encoder


@pytest.mark.parametrize("overrides, match", [
    ({"link_mass": [1.0, -1.4, 1.4, 1.0, 1.2, 0.3]}, r"link_mass\[1\] = -1.4: must be > 0"),
    ({"max_substep": 0.0}, r"max_substep = 0.0: must be > 0"),
    ({"max_substep": -1e-4}, r"max_substep = -0.0001: must be > 0"),
    ({"max_substep": math.inf}, r"max_substep = inf: must be finite"),
    ({"payload_mass": -0.5}, r"payload_mass = -0.5: must be >= 0"),
    ({"payload_step_time": 1.0, "payload_mass_after": -1.0}, r"payload_mass_after = -1.0: must be >= 0"),
    ({"payload_step_time": 1.0}, r"payload_step_time and payload_mass_after: give both"),
    ({"friction": [NO_FRICTION] * 5}, r"friction: expected 6 entries, got 5"),
    ({"friction": [(0.1, 10.0, 100.0, 1.0, 100.0, 1.0)] * 6},
     r"friction\[0\]\.stribeck_fast = 10.0: must be >= stribeck_slow"),
    ({"friction": [(0.0, 0.0, 0.0, -1.0, 0.0, 0.0)] * 6}, r"friction\[0\]: joint friction coulomb"),
    ({"tool_offset_z": math.nan}, r"tool_offset_z = nan: must be finite"),
    ({"gravity": math.inf}, r"gravity = inf: must be finite"),
    ({"link_com": [[0.0, 0.0, math.nan]] + [[0.0, 0.0, 0.0]] * 5}, r"link_com\[0\]\[2\] = nan"),
    ({"rotor_inertia": [1e-5] * 5 + [-1e-6]}, r"rotor_inertia\[5\] = -1e-06: must be >= 0"),
    ({"effort_limit": [0.0] * 6}, r"effort_limit\[0\] = 0.0: must be > 0"),
    ({"gear_ratio": [101.0] * 7}, r"gear_ratio: expected 6 entries, got 7"),
    ({"link_inertia": [[1.0, 0.0, 0.0, 1.0, 0.0, 3.0]] * 6}, r"link_inertia\[0\].*triangle inequality"),
    ({"encoder_counts_per_motor_rev": 0}, r"encoder_counts_per_motor_rev = 0: must be an integer > 0"),
    ({"integrator": "euler"}, r"integrator = 'euler': must be one of"),
    ({"payload_kg": 1.0}, r"unknown Elfin3Params field\(s\) \['payload_kg'\]"),
])
def test_invalid_parameters_rejected_with_a_message(overrides, match):
    with pytest.raises(ValueError, match=match):
        Elfin3Params.from_json(**overrides)


def test_friction_given_as_plain_numbers_is_accepted():
    p = Elfin3Params.from_json(friction=[(0.1, 150.0, 10.0, 0.5, 150.0, 0.3)] * N_JOINTS)
    assert p.friction[3] == JointFriction(0.1, 150.0, 10.0, 0.5, 150.0, 0.3)


# ---------------------------------------------------------------------------
# kinematics
# ---------------------------------------------------------------------------
def test_tool_point_at_hand_derived_poses():
    arm = Elfin3Arm()
    assert arm.forward_kinematics(ZERO) == pytest.approx(TOOL_AT_ZERO, abs=1e-12)
    q = (0.0, math.pi / 2, 0.0, 0.0, 0.0, 0.0)
    assert arm.forward_kinematics(q) == pytest.approx(TOOL_AT_Q2_QUARTER, abs=1e-12)


@pytest.mark.parametrize("q", random_vectors(1, N_RANDOM_POSES, POSE_RANGE))
def test_jacobian_matches_finite_differences_of_forward_kinematics(arm, q):
    jac = np.array(arm.jacobian(q))
    numeric = np.column_stack([
        (np.array(arm.forward_kinematics(shifted(q, j, FD_STEP)))
         - np.array(arm.forward_kinematics(shifted(q, j, -FD_STEP)))) / (2 * FD_STEP)
        for j in range(N_JOINTS)])
    assert np.abs(jac - numeric).max() < 1e-8
    assert np.abs(jac).max() > 0.1     # not trivially zero


# ---------------------------------------------------------------------------
# dynamics: independent computations agree
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("q", random_vectors(2, N_RANDOM_POSES, POSE_RANGE))
def test_mass_matrix_symmetric_positive_definite(arm, q):
    m = np.array(arm.mass_matrix(q))
    assert np.abs(m - m.T).max() < 1e-14
    assert np.linalg.eigvalsh(m).min() > 0.0


@pytest.mark.parametrize("q", random_vectors(3, N_RANDOM_POSES, POSE_RANGE))
def test_mass_matrix_equals_newton_euler_columns(arm, q):
    g = np.array(arm.rnea(q, ZERO, ZERO))
    columns = [np.array(arm.rnea(q, ZERO, np.eye(N_JOINTS)[j].tolist())) - g for j in range(N_JOINTS)]
    m = np.array(arm.mass_matrix(q))
    assert np.abs(m - np.column_stack(columns)).max() < 1e-12 * np.abs(m).max()


@pytest.mark.parametrize("q", random_vectors(4, N_RANDOM_POSES, POSE_RANGE))
def test_gravity_torque_is_gradient_of_potential_energy(arm, q):
    grad = [(arm.potential_energy(shifted(q, j, FD_STEP)) - arm.potential_energy(shifted(q, j, -FD_STEP)))
            / (2 * FD_STEP) for j in range(N_JOINTS)]
    g = arm.gravity_torque(q)
    assert np.abs(np.array(g) - grad).max() < 1e-7 * max(1.0, np.abs(g).max())
    assert np.abs(g).max() > 1.0


def _angular_velocity(rot_minus, rot_plus, rot, h):
    """w from [w]x = dR/dt R^T, dR/dt by central differences over 2 h."""
    dr = (np.array(rot_plus) - np.array(rot_minus)) / (2 * h)
    skew = dr @ np.array(rot).T
    return np.array([skew[2, 1], skew[0, 2], skew[1, 0]])


def _com(pose, com_local):
    rot, origin = pose
    return np.array(origin) + np.array(rot) @ np.array(com_local)


@pytest.mark.parametrize("q, dq", list(zip(random_vectors(5, N_RANDOM_POSES, POSE_RANGE),
                                           random_vectors(6, N_RANDOM_POSES, VELOCITY_RANGE))))
def test_kinetic_energy_equals_sum_over_links(arm, q, dq):
    """0.5 dq^T M dq vs sum of 0.5 m v_c^2 + 0.5 w^T I w (+ payload + rotors), with v_c and w
    from central differences of the link poses along the motion q + s dq."""
    p = arm.params
    h = FD_STEP
    plus = arm.link_poses([a + h * b for a, b in zip(q, dq)])
    minus = arm.link_poses([a - h * b for a, b in zip(q, dq)])
    now = arm.link_poses(q)
    energy = 0.0
    for k in range(N_JOINTS):
        v = (_com(plus[k], p.link_com[k]) - _com(minus[k], p.link_com[k])) / (2 * h)
        w = _angular_velocity(minus[k][0], plus[k][0], now[k][0], h)
        rot = np.array(now[k][0])
        ixx, ixy, ixz, iyy, iyz, izz = p.link_inertia[k]
        inertia = rot @ np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]) @ rot.T
        energy += 0.5 * p.link_mass[k] * v @ v + 0.5 * w @ inertia @ w
    v_tool = (np.array(arm.forward_kinematics([a + h * b for a, b in zip(q, dq)]))
              - np.array(arm.forward_kinematics([a - h * b for a, b in zip(q, dq)]))) / (2 * h)
    energy += 0.5 * arm.payload_mass * v_tool @ v_tool
    energy += 0.5 * sum(j * v * v for j, v in zip(p.reflected_rotor_inertia, dq))
    assert arm.kinetic_energy(q, dq) == pytest.approx(energy, rel=1e-8)


@pytest.mark.parametrize("q, dq", list(zip(random_vectors(7, 3, POSE_RANGE),
                                           random_vectors(8, 3, VELOCITY_RANGE))))
def test_forward_dynamics_inverts_newton_euler(arm, q, dq):
    tau = [10.0, -20.0, 5.0, 2.0, -1.0, 0.5]
    ddq = arm.forward_dynamics(q, dq, tau)
    assert arm.rnea(q, dq, ddq) == pytest.approx(tau, abs=1e-10)
    assert arm.bias_torque(q, dq) == pytest.approx(arm.rnea(q, dq, ZERO), abs=0.0)


# ---------------------------------------------------------------------------
# integration
# ---------------------------------------------------------------------------
def test_energy_conserved_without_friction_and_input():
    """2 s of free fall and swinging (kinetic energy up to about 40 J): the total energy stays
    within 1e-6 of the kinetic-energy swing (about 1e-12 measured)."""
    fine = 2.5e-4
    arm = Elfin3Arm(no_friction_params(payload_mass=1.0, max_substep=fine), q0=POSE, dq0=VELOCITY)
    energy = lambda: arm.kinetic_energy(arm.q, arm.dq) + arm.potential_energy(arm.q)
    e0 = energy()
    drift = swing = 0.0
    for _ in range(2000):
        arm.step(ZERO, STEP)
        drift = max(drift, abs(energy() - e0))
        swing = max(swing, arm.kinetic_energy(arm.q, arm.dq))
    assert swing > 10.0
    assert drift < 1e-6 * swing


def test_friction_dissipates_energy():
    arm = Elfin3Arm(Elfin3Params.from_json(), q0=POSE, dq0=VELOCITY)
    e0 = arm.kinetic_energy(arm.q, arm.dq) + arm.potential_energy(arm.q)
    for _ in range(200):
        arm.step(arm.gravity_torque(POSE), STEP)
    assert arm.kinetic_energy(arm.q, arm.dq) + arm.potential_energy(arm.q) < e0


def test_rk4_converges_when_halving_the_substep():
    """PD loop at 1 kHz with the true friction, substeps 0.5, 0.25, 0.125, 0.0625 ms: each
    halving shrinks the difference by more than 6 (about 10 measured; 16 in the asymptotic
    RK4 regime, which the sharp friction at velocity reversals reaches only at finer steps)."""
    duration = 0.3
    substeps = [DEFAULT_MAX_SUBSTEP / 2 ** k for k in range(4)]
    runs = [pd_run(Elfin3Params.from_json(max_substep=h), duration) for h in substeps]
    diffs = [np.abs(a - b).max() for a, b in zip(runs, runs[1:])]
    assert diffs[1] < diffs[0] / 6
    assert diffs[2] < diffs[1] / 6
    assert diffs[0] < 1e-5    # the default substep agrees with half of it


def test_rk4_agrees_with_heun_at_a_fine_step():
    """Second-order Heun converges to the RK4 solution: 4x finer step, > 8x closer."""
    duration, fine = 0.2, 1.0 / 32 * 1e-3
    rk4 = pd_run(Elfin3Params.from_json(max_substep=fine), duration)
    heun = pd_run(Elfin3Params.from_json(max_substep=fine, integrator="heun"), duration)
    coarse_heun = pd_run(Elfin3Params.from_json(max_substep=4 * fine, integrator="heun"), duration)
    assert np.abs(rk4 - heun).max() < 1e-6
    assert np.abs(rk4 - coarse_heun).max() > 8 * np.abs(rk4 - heun).max()


# ---------------------------------------------------------------------------
# inputs, outputs, state
# ---------------------------------------------------------------------------
def test_payload_step_changes_gravity_torque_at_the_step_time():
    mass_after = 1.0
    t_step = 10.5 * STEP     # inside the 11th communication step
    params = Elfin3Params.from_json(payload_step_time=t_step, payload_mass_after=mass_after)
    arm = Elfin3Arm(params, q0=POSE)
    for _ in range(10):
        arm.step(arm.gravity_torque(POSE), STEP)
    g_before = np.array(arm.gravity_torque(POSE))
    assert arm.payload_mass == 0.0
    hold = arm.gravity_torque(POSE)
    state = arm.get_state()
    arm.step(hold, STEP)                         # crosses t_step
    assert arm.payload_mass == mass_after
    delta = np.array(arm.gravity_torque(POSE)) - g_before
    # the point mass adds m g dz_tool/dq = m g J_z to the gravity torque
    assert delta == pytest.approx(mass_after * GRAVITY * np.array(arm.jacobian(POSE)[2]), abs=1e-12)
    assert np.abs(delta).max() > 1.0
    # the step takes effect at t_step, not at the end of the communication step
    split = Elfin3Arm(params)
    split.set_state(state)
    split.step(hold, t_step - split.t)
    split.step(hold, arm.t - split.t)
    assert split.get_state()["dq"] == pytest.approx(arm.get_state()["dq"], abs=1e-12)
    late = Elfin3Arm(Elfin3Params.from_json(payload_step_time=arm.t, payload_mass_after=mass_after))
    late.set_state(state)
    late.step(hold, STEP)
    assert np.abs(np.array(late.dq) - arm.dq).max() > 1e-6


def test_torque_is_clipped_to_the_effort_limits():
    limits = Elfin3Params.from_json().effort_limit
    over = [3.0 * lim * sign for lim, sign in zip(limits, (1, -1, 1, -1, 1, -1))]
    at_limit = [lim * sign for lim, sign in zip(limits, (1, -1, 1, -1, 1, -1))]
    clipped, exact = Elfin3Arm(q0=POSE), Elfin3Arm(q0=POSE)
    for _ in range(5):
        clipped.step(over, STEP)
        exact.step(at_limit, STEP)
    assert clipped.tau_applied == tuple(at_limit)
    assert clipped.get_state() == exact.get_state()
    unclipped = Elfin3Arm(Elfin3Params.from_json(effort_limit=[1e4] * N_JOINTS), q0=POSE)
    for _ in range(5):
        unclipped.step(over, STEP)
    assert np.abs(np.array(unclipped.q) - clipped.q).max() > 1e-3


def test_external_torque_is_added_unclipped():
    limits = Elfin3Params.from_json().effort_limit
    a, b = Elfin3Arm(q0=POSE), Elfin3Arm(q0=POSE)
    ext = [0.5 * lim for lim in limits]
    a.step(list(limits), STEP, tau_ext=ext)
    b.step(list(limits), STEP)
    assert a.tau_applied == b.tau_applied == tuple(limits)
    assert all(x > y for x, y in zip(a.dq, b.dq))


def test_encoder_quantisation_gives_multiples_of_the_resolution():
    params = Elfin3Params.from_json(quantise_encoder=True)
    arm = Elfin3Arm(params, q0=POSE, dq0=VELOCITY)
    arm.step(ZERO, STEP)
    measured = arm.measured_q()
    for m, q, r in zip(measured, arm.q, params.encoder_resolution):
        counts = m / r
        assert abs(counts - round(counts)) < 1e-6
        assert abs(m - q) <= 0.5 * r * (1 + 1e-9)
    assert measured != list(arm.q)
    plain = Elfin3Arm(q0=POSE, dq0=VELOCITY)
    plain.step(ZERO, STEP)
    assert plain.measured_q() == list(plain.q) == list(arm.q)


def test_state_round_trip_gives_bit_identical_continuation():
    params = Elfin3Params.from_json(payload_step_time=0.0125, payload_mass_after=1.5)
    arm = Elfin3Arm(params, q0=POSE, dq0=VELOCITY)
    tau = [5.0, -30.0, 10.0, 1.0, -2.0, 0.5]
    for _ in range(10):
        arm.step(tau, STEP)
    saved = arm.get_state()
    assert json.loads(json.dumps(saved)) == saved       # plain data
    for _ in range(5):
        arm.step(tau, STEP)
    reference = arm.get_state()
    other = Elfin3Arm(params)
    other.set_state(saved)
    for _ in range(5):
        other.step(tau, STEP)
    assert other.get_state() == reference
    assert other.payload_mass == 1.5
    arm.set_state(saved)
    assert arm.get_state() == saved and arm.payload_mass == 0.0


def test_divergence_is_reported_and_leaves_the_state():
    """Free fall integrated with 0.5 s substeps blows up within a few steps; the step says so."""
    coarse = 0.5
    arm = Elfin3Arm(Elfin3Params.from_json(max_substep=coarse), q0=POSE, dq0=VELOCITY)
    with pytest.raises(FloatingPointError, match=r"max_substep = 0.5 s is too large"):
        for _ in range(100):
            before = arm.get_state()
            arm.step(ZERO, coarse)
    assert arm.get_state() == before
    assert all(math.isfinite(x) for x in arm.q + arm.dq)


def test_too_coarse_substep_shows_as_spurious_friction_chatter():
    """Above RK4's stability limit at rest (about 1.06 ms) the tanh friction does not blow up:
    it saturates into a limit cycle.  An arm held still by gravity compensation and nudged
    keeps moving at 5 ms substeps, and comes to rest at the default substep."""
    nudge = [0.01] * N_JOINTS
    speeds = {}
    for h in (DEFAULT_MAX_SUBSTEP, 5e-3):
        arm = Elfin3Arm(Elfin3Params.from_json(max_substep=h), q0=POSE, dq0=nudge)
        hold = arm.gravity_torque(POSE)
        for _ in range(int(round(0.5 / h))):
            arm.step(hold, h)
        speeds[h] = max(map(abs, arm.dq))
    assert speeds[DEFAULT_MAX_SUBSTEP] < 1e-6
    assert speeds[5e-3] > 1e-3


@pytest.mark.parametrize("call, match", [
    (lambda a: a.step([0.0, 0.0, math.nan, 0.0, 0.0, 0.0], STEP), r"tau\[2\] = nan: must be finite"),
    (lambda a: a.step(ZERO, 0.0), r"dt = 0.0: must be > 0"),
    (lambda a: a.step(ZERO, STEP, tau_ext=[0.0] * 5), r"tau_ext: expected 6 entries, got 5"),
    (lambda a: a.reset([0.0] * 6, [math.inf] + [0.0] * 5), r"dq0\[0\] = inf: must be finite"),
    (lambda a: a.set_state({"t": 0.0, "q": [0.0] * 6}), r"state: missing key\(s\) \['dq', 'tau_applied'\]"),
])
def test_bad_inputs_rejected_with_a_message(call, match):
    with pytest.raises(ValueError, match=match):
        call(Elfin3Arm())
