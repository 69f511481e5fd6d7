"""Section 5 Cartesian references: S-curve, Elfin3 kinematics, the square of Cases 3-5."""
import math

import numpy as np
import pytest

from pcvg_fmu.references.cartesian import (
    DEFAULT_START_POSE,
    PAPER_CASE_LIMITS,
    SQUARE_SIDE_M,
    CartesianSquareReference,
    SCurveProfile,
    cartesian_errors,
)
from pcvg_fmu.references.kinematics import (
    KinematicChain,
    elfin3_chain,
    forward_kinematics,
    inverse_kinematics,
    jacobian_dot_qdot,
    position_jacobian,
)

# Hand-derived from elfin3.json (origins along the arm; every fixed rotation is
# a quarter or half turn, and at q = 0 they cancel out so the arm stands up).
BASE_TO_SHOULDER_M = 0.1925
UPPER_ARM_M = 0.266
FOREARM_M = 0.324
TOOL_M = 0.1565

DENSE_SAMPLES = 20001
LIMIT_RTOL = 1e-9           # limits hold up to roundoff
DIFF_STEP_S = 1e-6          # central differences in time
RNG_SEED = 20240423
ROUND_TRIP_TOL_M = 1e-9     # stricter than the 1e-6 m asked of the inverse kinematics


# ----------------------------------------------------------------- S-curve
# (L, v_max, a_max, j_max, v reached, a reached)
MOVES = {
    "long": (1.0, 0.3, 0.6, 4.0, True, True),
    "long-jerk-limited": (1.0, 0.05, 0.6, 4.0, True, False),   # v j < a^2: a_max never needed
    "medium": (0.1, 0.3, 0.6, 4.0, False, True),                # one side of Case 3
    "short": (0.01, 0.3, 0.6, 4.0, False, False),                # L < 2 a^3 / j^2 = 27 mm
}


@pytest.fixture(params=sorted(MOVES), ids=sorted(MOVES))
def move(request):
    L, v, a, j, v_hit, a_hit = MOVES[request.param]
    return SCurveProfile(L, v, a, j), v_hit, a_hit


def _dense(profile):
    t = np.linspace(0.0, profile.duration, DENSE_SAMPLES)
    return (t, *profile.evaluate(t))


def test_scurve_respects_limits_and_reaches_them_when_it_should(move):
    profile, v_hit, a_hit = move
    _, _, ds, dds, ddds = _dense(profile)
    assert np.max(np.abs(ds)) <= profile.v_max * (1 + LIMIT_RTOL)
    assert np.max(np.abs(dds)) <= profile.a_max * (1 + LIMIT_RTOL)
    assert np.max(np.abs(ddds)) <= profile.j_max * (1 + LIMIT_RTOL)
    assert np.all(ds >= 0.0)
    assert profile.reaches_velocity_limit is v_hit
    assert profile.reaches_acceleration_limit is a_hit
    assert math.isclose(np.max(ds), profile.v_max, rel_tol=1e-9) is v_hit
    assert math.isclose(np.max(np.abs(dds)), profile.a_max, rel_tol=1e-6) is a_hit
    # The jerk limit is always used: the profile is time-optimal in each phase.
    assert np.max(np.abs(ddds)) == pytest.approx(profile.j_max)


def test_scurve_reaches_exactly_L_at_rest(move):
    profile, _, _ = move
    T = profile.duration
    assert profile.evaluate(T) == (profile.distance, 0.0, 0.0, 0.0)
    assert profile.evaluate(0.0) == (0.0, 0.0, 0.0, 0.0)
    assert profile.evaluate(-1.0) == (0.0, 0.0, 0.0, 0.0)
    assert profile.evaluate(T + 1.0) == (profile.distance, 0.0, 0.0, 0.0)
    s, ds, dds, _ = profile.evaluate(T - DIFF_STEP_S)
    assert s == pytest.approx(profile.distance, abs=1e-15)
    assert abs(ds) < 1e-11 and abs(dds) < 1e-5      # O(j h^2), O(j h) approach to rest
    assert sum(profile.phase_durations) == pytest.approx(T)


def test_scurve_is_continuous_up_to_acceleration(move):
    profile, _, _ = move
    _, s, ds, dds, _ = _dense(profile)
    dt = profile.duration / (DENSE_SAMPLES - 1)
    # Steps between neighbours stay within what the next derivative allows.
    assert np.max(np.abs(np.diff(s))) <= profile.v_max * dt * (1 + LIMIT_RTOL)
    assert np.max(np.abs(np.diff(ds))) <= profile.a_max * dt * (1 + LIMIT_RTOL)
    assert np.max(np.abs(np.diff(dds))) <= profile.j_max * dt * (1 + LIMIT_RTOL)
    # ... and across every phase boundary s' and s'' have no jump.
    for tb in profile.phase_boundaries[1:-1]:
        before, after = profile.evaluate(tb - 1e-12), profile.evaluate(tb + 1e-12)
        assert after[1] == pytest.approx(before[1], abs=1e-11)
        assert after[2] == pytest.approx(before[2], abs=1e-10)


def test_scurve_derivatives_match_numerical_differentiation(move):
    profile, _, _ = move
    rng = np.random.default_rng(RNG_SEED)
    t = rng.uniform(DIFF_STEP_S, profile.duration - DIFF_STEP_S, 200)
    h = DIFF_STEP_S
    plus, minus, mid = profile.evaluate(t + h), profile.evaluate(t - h), profile.evaluate(t)
    for k in range(3):
        numeric = (plus[k] - minus[k]) / (2 * h)
        # Central difference error: O(h^2 j) for s, and O(h) only where the jerk jumps.
        assert np.allclose(numeric, mid[k + 1], atol=profile.j_max * h * 2), f"derivative {k + 1}"


def test_scurve_short_move_closed_form():
    L, _, _, j, _, _ = MOVES["short"]
    profile = SCurveProfile(*MOVES["short"][:4])
    tj = (L / (2 * j)) ** (1 / 3)
    assert profile.duration == pytest.approx(4 * tj)
    assert profile.peak_velocity == pytest.approx(j * tj**2)


def test_scurve_long_move_cruises_at_v_max():
    L, v, a, j, _, _ = MOVES["long"]
    profile = SCurveProfile(L, v, a, j)
    # Accelerating takes v/a + a/j and covers v (v/a + a/j) / 2, twice.
    t_acc = v / a + a / j
    assert profile.cruise_time == pytest.approx((L - v * t_acc) / v)
    assert profile.duration == pytest.approx(2 * t_acc + profile.cruise_time)


@pytest.mark.parametrize("name", ["distance", "v_max", "a_max", "j_max"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_scurve_validation_names_the_parameter(name, bad):
    values = dict(distance=0.1, v_max=0.3, a_max=0.6, j_max=4.0)
    values[name] = bad
    with pytest.raises(ValueError, match=rf"^{name}"):
        SCurveProfile(**values)


# -------------------------------------------------------------- kinematics
def test_forward_kinematics_at_zero_is_the_upright_arm():
    # p(0) = (0, 0, 0.1925 + 0.266 + 0.324 + 0.1565) = (0, 0, 0.939) m.
    expected = [0.0, 0.0, BASE_TO_SHOULDER_M + UPPER_ARM_M + FOREARM_M + TOOL_M]
    assert forward_kinematics([0.0] * 6) == pytest.approx(expected, abs=1e-15)
    assert expected[2] == pytest.approx(0.939)


def test_forward_kinematics_at_hand_derived_poses():
    # Upper arm leaned to horizontal (q2 = -pi/2 leans it towards +x): the arm lies along +x.
    horizontal = [0.0, -math.pi / 2, 0.0, 0.0, 0.0, 0.0]
    assert forward_kinematics(horizontal) == pytest.approx(
        [UPPER_ARM_M + FOREARM_M + TOOL_M, 0.0, BASE_TO_SHOULDER_M], abs=1e-15)
    # Joint 1 turns it to +y.
    turned = [math.pi / 2, -math.pi / 2, 0.0, 0.0, 0.0, 0.0]
    assert forward_kinematics(turned) == pytest.approx(
        [0.0, UPPER_ARM_M + FOREARM_M + TOOL_M, BASE_TO_SHOULDER_M], abs=1e-15)
    # The default start pose: upper arm 15 deg forward, forearm horizontal, tool straight down.
    lean = math.radians(15.0)
    expected = [UPPER_ARM_M * math.sin(lean) + FOREARM_M, 0.0,
                BASE_TO_SHOULDER_M + UPPER_ARM_M * math.cos(lean) - TOOL_M]
    assert forward_kinematics(DEFAULT_START_POSE) == pytest.approx(expected, abs=1e-15)


def test_rounded_angles_are_snapped_to_exact_quarter_turns():
    rotations = elfin3_chain().joint_origins[:, :3, :3]
    assert set(np.unique(np.round(rotations, 15))) <= {-1.0, 0.0, 1.0}
    assert np.all(np.isin(rotations, [-1.0, 0.0, 1.0]) | (np.abs(rotations) < 1e-15))


def test_jacobian_matches_finite_differences():
    rng = np.random.default_rng(RNG_SEED)
    h = 1e-7
    for q in rng.uniform(-2.0, 2.0, (10, 6)):
        numeric = np.column_stack([
            (forward_kinematics(q + h * e) - forward_kinematics(q - h * e)) / (2 * h) for e in np.eye(6)
        ])
        assert position_jacobian(q) == pytest.approx(numeric, abs=1e-8)


def test_jacobian_dot_qdot_matches_finite_differences():
    rng = np.random.default_rng(RNG_SEED)
    h = 1e-6
    for q, dq in zip(rng.uniform(-2.0, 2.0, (10, 6)), rng.uniform(-1.5, 1.5, (10, 6))):
        numeric = (position_jacobian(q + h * dq) - position_jacobian(q - h * dq)) / (2 * h) @ dq
        assert jacobian_dot_qdot(q, dq) == pytest.approx(numeric, abs=1e-8)


def test_kinematics_is_batched_like_the_single_call():
    rng = np.random.default_rng(RNG_SEED)
    q = rng.uniform(-2.0, 2.0, (5, 6))
    assert forward_kinematics(q) == pytest.approx(np.array([forward_kinematics(row) for row in q]), abs=1e-15)


def test_inverse_kinematics_moves_only_the_active_joints():
    target = forward_kinematics(DEFAULT_START_POSE) + np.array([-0.05, -0.05, 0.02])
    result = inverse_kinematics(target, DEFAULT_START_POSE)
    assert result.converged and result.iterations < 10
    assert forward_kinematics(result.q) == pytest.approx(target, abs=1e-12)
    assert result.q[3:] == pytest.approx(DEFAULT_START_POSE[3:], abs=0.0)


def test_kinematic_validation():
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\)"):
        forward_kinematics([0.0] * 5)
    with pytest.raises(ValueError, match="active_joints"):
        inverse_kinematics([0.3, 0.0, 0.3], DEFAULT_START_POSE, active_joints=(0, 0, 1))
    with pytest.raises(ValueError, match="target"):
        inverse_kinematics([0.3, math.nan, 0.3], DEFAULT_START_POSE)
    with pytest.raises(ValueError, match="position_limits_rad"):
        KinematicChain(np.tile(np.eye(4), (2, 1, 1)), [0, 0, 0.1], [1.0, -1.0], [1.0, 1.0], ("a", "b"))


# ---------------------------------------------------------------- the square
@pytest.fixture(scope="module")
def square():
    return CartesianSquareReference.case(3)


@pytest.fixture(scope="module")
def fast_square():
    return CartesianSquareReference.case(4, dwell=0.2)


@pytest.fixture(scope="module", params=["case3", "case4-dwell"])
def any_square(request, square, fast_square):
    return square if request.param == "case3" else fast_square


def _samples(ref, n=400):
    return np.random.default_rng(RNG_SEED).uniform(0.0, ref.duration, n)


def test_square_geometry(any_square):
    corners = np.array(any_square.corners)
    assert corners[0] == pytest.approx(forward_kinematics(any_square.start_pose), abs=1e-15)
    assert corners[-1] == pytest.approx(corners[0], abs=1e-15)
    sides = np.diff(corners, axis=0)
    assert np.linalg.norm(sides, axis=1) == pytest.approx([SQUARE_SIDE_M] * 4, abs=1e-15)
    assert sides[:, 2] == pytest.approx([0.0] * 4, abs=1e-15)
    for a, b in zip(sides, np.roll(sides, -1, axis=0)):
        assert float(a @ b) == pytest.approx(0.0, abs=1e-15)
    # First side towards the base, turning left seen from above.
    assert sides[0] == pytest.approx([-SQUARE_SIDE_M, 0.0, 0.0], abs=1e-15)
    assert np.cross(sides[0], sides[1])[2] > 0


def test_square_path_is_horizontal_and_on_the_perimeter(any_square):
    corners = np.array(any_square.corners)
    z0 = corners[0, 2]
    t = np.linspace(0.0, any_square.duration, 4001)
    p = np.array([any_square.cartesian(ti) for ti in t])
    assert np.max(np.abs(p[:, 2] - z0)) == 0.0
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    assert np.all(p[:, :2] >= lo[:2] - 1e-15) and np.all(p[:, :2] <= hi[:2] + 1e-15)
    # On the perimeter: at least one coordinate sits on an edge of the bounding box.
    on_edge = np.minimum(np.abs(p[:, :2] - lo[:2]), np.abs(p[:, :2] - hi[:2])).min(axis=1)
    assert np.max(on_edge) < 1e-15


def test_square_stops_on_every_corner(any_square):
    corners = any_square.corners
    for k, (t_leave, t_arrive) in enumerate(any_square.corner_times):
        for t, corner in ((t_leave, corners[k]), (t_arrive, corners[k + 1])):
            p, dp, ddp = any_square.cartesian_state(t)
            assert p == pytest.approx(corner, abs=1e-15)
            assert dp == pytest.approx([0.0] * 3, abs=1e-15)
            assert ddp == pytest.approx([0.0] * 3, abs=1e-12)   # t - k period rounds
            _, dq, ddq = any_square.evaluate(t)
            assert dq == pytest.approx([0.0] * 6, abs=1e-12)
            assert ddq == pytest.approx([0.0] * 6, abs=1e-9)
        # Between corners the tool moves along the side, within the S-curve limits.
        mid = 0.5 * (t_leave + t_arrive)
        _, dp, _ = any_square.cartesian_state(mid)
        direction = np.subtract(corners[k + 1], corners[k]) / SQUARE_SIDE_M
        assert np.cross(dp, direction) == pytest.approx([0.0] * 3, abs=1e-15)
        assert 0.0 < float(np.dot(dp, direction)) <= any_square.v_max


def test_square_dwells_at_the_corners(fast_square):
    t_arrive = fast_square.corner_times[0][1]
    held = [fast_square.evaluate(t_arrive + f * fast_square.dwell) for f in (0.0, 0.3, 0.7, 1.0)]
    for q, dq, ddq in held:
        assert q == pytest.approx(held[0][0], abs=1e-13)
        assert dq == pytest.approx([0.0] * 6, abs=1e-12)
    assert fast_square.duration == pytest.approx(4 * fast_square.side_duration + 3 * fast_square.dwell)


def test_inverse_kinematics_round_trip_on_the_square(any_square):
    t = _samples(any_square)
    q = np.array([any_square.evaluate(ti)[0] for ti in t])
    p_d = np.array([any_square.cartesian(ti) for ti in t])
    assert np.max(np.linalg.norm(forward_kinematics(q) - p_d, axis=1)) < ROUND_TRIP_TOL_M


def test_joint_velocity_reproduces_the_cartesian_velocity(any_square):
    for ti in _samples(any_square, 100):
        q, dq, _ = any_square.evaluate(ti)
        _, dp, _ = any_square.cartesian_state(ti)
        assert position_jacobian(q) @ dq == pytest.approx(dp, abs=1e-10)


def test_joint_derivatives_match_numerical_differentiation(any_square):
    h = DIFF_STEP_S
    for ti in _samples(any_square, 100):
        q, dq, ddq = (np.array(x) for x in any_square.evaluate(ti))
        qp, dqp, _ = (np.array(x) for x in any_square.evaluate(ti + h))
        qm, dqm, _ = (np.array(x) for x in any_square.evaluate(ti - h))
        assert (qp - qm) / (2 * h) == pytest.approx(dq, abs=1e-8)
        # O(h) near a jerk jump of the Cartesian profile, O(h^2) elsewhere.
        assert (dqp - dqm) / (2 * h) == pytest.approx(ddq, abs=1e-4)


def test_interpolation_matches_fresh_inverse_kinematics(square):
    # Midway between table nodes, the interpolant against a fresh IK solve.
    nodes = square.joint_table()[0]
    for i in np.linspace(10, len(nodes) - 10, 25).astype(int):
        t = 0.5 * (nodes[i] + nodes[i + 1])
        q = square.evaluate(t)[0]
        fresh = inverse_kinematics(square.cartesian(t), square.joint_table()[1][i])
        assert q == pytest.approx(fresh.q, abs=1e-12)


def test_square_holds_the_wrist_and_rests_outside_the_run(square):
    start = list(DEFAULT_START_POSE)
    for t in (-1.0, 0.0, square.duration, square.duration + 1.0):
        q, dq, ddq = square.evaluate(t)
        assert q == pytest.approx(start, abs=1e-12)
        assert dq == [0.0] * 6 and ddq == [0.0] * 6
    for ti in _samples(square, 50):
        q, dq, ddq = square.evaluate(ti)
        assert q[3:] == start[3:] and dq[3:] == [0.0] * 3 and ddq[3:] == [0.0] * 3


def test_square_implements_the_reference_protocol(square):
    assert square.n_joints == 6
    out = square.evaluate(0.5 * square.duration)
    assert len(out) == 3
    for values in out:
        assert isinstance(values, list) and len(values) == 6
        assert all(type(v) is float for v in values)


def test_square_stays_regular_and_within_joint_limits(any_square):
    chain = elfin3_chain()
    _, q, dq, _ = any_square.joint_table()
    assert any_square.min_singular_value > 0.15
    assert np.all(np.abs(q) < chain.position_limits_rad)
    assert np.all(np.abs(dq) < chain.velocity_limits_rad_s)


def test_case_factory_uses_the_paper_limits():
    assert PAPER_CASE_LIMITS[3] == (0.3, 0.6, 4.0)
    assert PAPER_CASE_LIMITS[4] == PAPER_CASE_LIMITS[5] == (0.6, 1.2, 8.0)
    with pytest.raises(ValueError, match="case number"):
        CartesianSquareReference.case(2)


@pytest.mark.parametrize("number, peak", [(3, 0.2040), (4, 0.2679)])
def test_a_100_mm_side_never_reaches_the_nominal_speed(number, peak):
    v, a, j = PAPER_CASE_LIMITS[number]
    profile = SCurveProfile(SQUARE_SIDE_M, v, a, j)
    assert not profile.reaches_velocity_limit and profile.reaches_acceleration_limit
    assert profile.peak_velocity == pytest.approx(peak, abs=1e-4)


@pytest.mark.parametrize("options, message", [
    (dict(side=0.0), "distance"),
    (dict(v_max=-0.3), "v_max"),
    (dict(dwell=-0.1), "dwell"),
    (dict(grid_step=0.0), "grid_step"),
    (dict(heading=math.inf), "heading"),
    (dict(start_pose=(0.0,) * 5), "start_pose"),
    (dict(start_pose=(0.0, 3.0, 0.0, 0.0, 0.0, 0.0)), "position limits"),
    (dict(active_joints=(0, 1)), "exactly 3 joints"),
    (dict(start_pose=(0.0,) * 6), "singularity"),
    (dict(side=1.0), "unreachable"),
    (dict(side=0.3), "speed limit"),
])
def test_square_validation(options, message):
    with pytest.raises(ValueError, match=message):
        CartesianSquareReference(**options)


# ------------------------------------------------------------------ metrics
def test_cartesian_errors_in_mm():
    p_d = np.zeros((3, 3))
    p = np.array([[0.0, 0.0, 0.0], [0.003, 0.004, 0.0], [0.0, 0.0, -0.001]])
    result = cartesian_errors(p, p_d)
    assert result.errors_mm == pytest.approx([0.0, 5.0, 1.0])
    assert result.max_mm == pytest.approx(5.0)
    assert result.mean_mm == pytest.approx(2.0)
    e, me, ae = result
    assert me == result.max_mm and ae == result.mean_mm


def test_cartesian_errors_of_the_exact_reference_is_zero(square):
    t = _samples(square, 200)
    q = np.array([square.evaluate(ti)[0] for ti in t])
    p_d = np.array([square.cartesian(ti) for ti in t])
    assert cartesian_errors(forward_kinematics(q), p_d).max_mm < 1e-6


def test_cartesian_errors_validation():
    with pytest.raises(ValueError, match=r"p: expected shape \(N, 3\)"):
        cartesian_errors(np.zeros((4, 2)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="p_d: expected the shape of p"):
        cartesian_errors(np.zeros((4, 3)), np.zeros((5, 3)))
    with pytest.raises(ValueError, match="finite"):
        cartesian_errors([[0.0, math.nan, 0.0]], [[0.0, 0.0, 0.0]])
