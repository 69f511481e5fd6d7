"""Six-joint Elfin3 cases of Section 5 and their fixed gains (pcvg_fmu.studies.elfin)."""
import math

import numpy as np
import pytest

from pcvg_fmu.studies.elfin import (
    CONTROLLER_ORDER,
    ELFIN_B0,
    ELFIN_CASES,
    ELFIN_FUNNEL,
    HOME_POSE,
    N_JOINTS,
    PAPER_TABLE4_MM,
    DelayedReference,
    ElfinCase,
    ShiftedReference,
    elfin_case,
    elfin_controller_params,
    nominal_friction_model,
    plant_inertia_b0,
    plant_torque_limits,
    run_case_python,
    score_case,
)
from pcvg_fmu.references.kinematics import forward_kinematics
from pcvg_fmu.core.params import ADRCParams, PIDParams, PPCParams
from pcvg_fmu.references.trajectories import HoldReference
from plant_models.elfin3 import Elfin3Params

MOVING = (1, 2)                 # joints 2 and 3, 0-based
AMPLITUDE = 0.0873              # rad, the paper's Cases 1-2
START_OFFSET = 0.0175           # rad, 1 deg
PAYLOAD = {1: 0.0, 2: 1.0, 3: 0.0, 4: 0.0, 5: 1.0}
SQUARE_SIDE = 0.1               # m
EXACT = 1e-12                   # rad or m: values that are copied, not computed
IK_TOL = 1e-9                   # m: the square's joint table meets its path
B0_RTOL = 1e-3                  # ELFIN_B0 holds 4 significant digits of 1 / M_ii


# ----------------------------------------------------------------- case definitions
def test_case_table():
    assert list(ELFIN_CASES) == [1, 2, 3, 4, 5] and len(ELFIN_CASES) == 5
    for n in ELFIN_CASES:
        case = ELFIN_CASES[n]
        assert case is elfin_case(n) and case.number == n
        assert case.payload_mass == PAYLOAD[n]
        assert case.cartesian == (n >= 3)
        assert case.joint_offset == (0.0,) * 6         # absolute angles, observers start at q(0)
        assert case.sample_period == 1e-3
    for bad in (0, 6):
        with pytest.raises(ValueError):
            elfin_case(bad)
        assert bad not in ELFIN_CASES


@pytest.mark.parametrize("number, omega", [(1, math.pi), (2, 2.0 * math.pi)])
def test_joint_cases_start_as_documented(number, omega):
    case = elfin_case(number)
    assert case.omega == omega and case.duration == 6.0
    q, dq, ddq = case.reference().evaluate(0.0)
    assert np.allclose(q, HOME_POSE, atol=EXACT, rtol=0) and np.allclose(dq, 0.0, atol=EXACT)
    expected_q0 = [h + (START_OFFSET if j in MOVING else 0.0) for j, h in enumerate(HOME_POSE)]
    assert np.allclose(case.q0, expected_q0, atol=EXACT, rtol=0)
    # e(0) = +1 deg on joints 2-3 and inside the funnel there
    e0 = np.subtract(case.q0, q)
    assert np.allclose(e0[list(MOVING)], START_OFFSET, atol=EXACT)
    assert START_OFFSET < ELFIN_FUNNEL["rho2"] * ELFIN_FUNNEL["mu0"]
    # half a period later joints 2-3 are 2 A above home, the others still hold
    q_half, _, _ = case.reference().evaluate(math.pi / omega)
    for j in range(N_JOINTS):
        rise = 2.0 * AMPLITUDE if j in MOVING else 0.0
        assert q_half[j] == pytest.approx(HOME_POSE[j] + rise, abs=EXACT)
    # the controllers see absolute angles (joint_offset 0): their reference is the plant's
    assert np.allclose(case.controller_reference().evaluate(0.0)[0], q, atol=EXACT, rtol=0)


@pytest.mark.parametrize("number", [3, 4, 5])
def test_cartesian_cases_start_on_the_path(number):
    case = elfin_case(number)
    square = case.square()
    assert case.q0 == HOME_POSE
    assert case.duration == pytest.approx(case.lead_in + square.duration + 0.5, abs=1e-3)
    assert case.score_window == (case.lead_in, case.duration)
    home_point = forward_kinematics(HOME_POSE)
    for t in (0.0, 0.5 * case.lead_in, case.lead_in):
        q, dq, ddq = case.reference().evaluate(t)
        assert np.allclose(q, HOME_POSE, atol=EXACT) and np.allclose(dq, 0.0, atol=EXACT)
        assert np.allclose(case.desired_point(t), home_point, atol=EXACT)
    # the end of the first side is 100 mm away, at the same height
    first_corner = np.array(case.desired_point(case.lead_in + square.side_duration))
    assert np.linalg.norm(first_corner - home_point) == pytest.approx(SQUARE_SIDE, abs=IK_TOL)
    assert first_corner[2] == pytest.approx(home_point[2], abs=IK_TOL)
    # the joint reference traces the desired point
    for t in np.linspace(case.lead_in, case.duration, 7):
        q = case.reference().evaluate(float(t))[0]
        assert np.allclose(forward_kinematics(q), case.desired_point(t), atol=IK_TOL)


def test_plant_parameters_of_the_cases():
    for n in ELFIN_CASES:
        case = elfin_case(n)
        values = case.plant_params()
        assert values["payload_mass"] == PAYLOAD[n]
        assert values["max_substep"] == case.max_substep > 0
        assert values["quantise_encoder"] in (0.0, 1.0)
        for i in range(N_JOINTS):
            assert values[f"q0[{i + 1}]"] == case.q0[i] and values[f"dq0[{i + 1}]"] == 0.0
        params = Elfin3Params.from_json(**case.plant_overrides())
        assert params.payload_mass == PAYLOAD[n]
        arm = case.make_plant()
        assert arm.q == pytest.approx(case.q0) and arm.dq == pytest.approx((0.0,) * N_JOINTS)
        assert arm.payload_mass == PAYLOAD[n]


def test_reference_wrappers():
    hold = HoldReference([1.0, 2.0])
    shifted = ShiftedReference(hold, (0.5, -1.0))
    assert shifted.n_joints == 2 and shifted.evaluate(3.0)[0] == [0.5, 3.0]
    moving = elfin_case(1).reference()
    late = DelayedReference(moving, 2.0)
    assert late.evaluate(1.0) == (moving.evaluate(0.0)[0], [0.0] * N_JOINTS, [0.0] * N_JOINTS)
    assert late.evaluate(2.7) == moving.evaluate(2.7 - 2.0)


# ----------------------------------------------------------------- parameters
def test_controller_parameters_are_valid_for_six_joints():
    sets = elfin_controller_params()
    assert list(sets) == list(CONTROLLER_ORDER)
    assert isinstance(sets["ppc_vgfeso"], PPCParams)
    assert isinstance(sets["adrc"], ADRCParams)
    assert isinstance(sets["pid"], PIDParams)
    limits = plant_torque_limits()
    assert limits == tuple(Elfin3Params.from_json().effort_limit)
    for p in sets.values():
        assert p.n_joints == N_JOINTS and p.sample_period == 1e-3
        assert p.torque_limit == limits
    ppc, adrc = sets["ppc_vgfeso"], sets["adrc"]
    # b0 from the plant's inertia at home, shared by the two ESO-based controllers
    assert np.allclose(ELFIN_B0, plant_inertia_b0(), rtol=B0_RTOL, atol=0)
    assert ppc.b0 == adrc.b0 == ELFIN_B0
    # the paper's funnel, containing the joint cases' initial error
    for name, value in ELFIN_FUNNEL.items():
        assert getattr(ppc, name) == (value,) * N_JOINTS
    # friction model: 0.8 x the plant's true friction, in the order (s, a, b, c, k, d)
    true = np.array([f.as_tuple() for f in Elfin3Params.from_json().friction])
    model = ppc.friction.gamma
    assert np.allclose(model[:, [0, 3, 5]], 0.8 * true[:, [0, 3, 5]], rtol=1e-12, atol=0)
    assert np.array_equal(model[:, [1, 2, 4]], true[:, [1, 2, 4]])
    assert ppc.friction == nominal_friction_model()
    # the observer ramp (14) is a gain pcvg tune searched: one value on every joint
    for p in (ppc, adrc):
        assert len(set(p.omega0)) == len(set(p.tL)) == 1 and p.omega0[0] <= p.omegaT[0]
    # the sample period is passed on
    assert all(p.sample_period == 2e-3 for p in elfin_controller_params(2e-3).values())


def test_the_gains_are_what_pcvg_tune_wrote_and_it_found_them_admissible():
    """Issue 10.5: the gains file holds one pcvg tune result per controller, admissible in every scenario
    (nominal, b0 x 0.7, b0 x 1.4, the rated 3 kg payload), and the study uses exactly those values."""
    import json

    from pcvg_fmu.core.params import flat_params
    from pcvg_fmu.studies.elfin.retune import GAINS_FILE, PAYLOAD_KG, fixed_values

    data = json.loads(GAINS_FILE.read_text())
    sets = elfin_controller_params()
    for kind in CONTROLLER_ORDER:
        rep = data[kind]["report"]
        assert rep["admissible"] and rep["reference"] == "elfin-case-1" and rep["payload_kg"] == PAYLOAD_KG
        assert [r["label"] for r in rep["scenarios"]] == ["nominal", "b0 x 0.7", "b0 x 1.4", "payload 3 kg"]
        assert all(r["admissible"] for r in rep["scenarios"])
        flat = flat_params(sets[kind])
        assert all(flat[k] == v for k, v in data[kind]["controller"].items() if k != "sample_period")
    # the search started from the paper's Section 4 gains, not from the file it replaced
    assert fixed_values("ppc_vgfeso")["k2[1]"] == 40.0 and fixed_values("adrc")["kp[1]"] == 400.0


# ----------------------------------------------------------------- closed loop
@pytest.fixture(scope="module")
def case1_ppc():
    case = elfin_case(1)
    return case, run_case_python(case, "ppc_vgfeso")


def test_case1_ppc_stays_inside_its_funnel_without_saturating(case1_ppc):
    case, res = case1_ppc
    t = res.data["time"]
    assert t.size == round(case.duration / case.sample_period) and t[-1] == pytest.approx(case.duration - 1e-3)
    # positions are reported in absolute angles
    assert np.allclose(res.column("q")[0], case.q0, atol=1e-6)
    assert np.allclose(res.column("q_ref")[0], HOME_POSE, atol=EXACT)
    scores = score_case({"ppc_vgfeso": res}, case)
    joints = scores["controllers"]["ppc_vgfeso"]["joints"]
    limits = plant_torque_limits()
    for j in MOVING:
        assert joints[j]["fraction_inside_bounds"] == 1.0, (j + 1, joints[j])
        assert joints[j]["fraction_saturated"] == 0.0
        assert joints[j]["max_abs_torque"] < limits[j]
        key = f"rms_error_1_{case.duration:g}"
        assert joints[j][key] < ELFIN_FUNNEL["mu_inf"]
        assert "rms_error_1_10" not in joints[j]        # the windows end with the run
    lower, upper = case.funnel().bounds(t)
    e = res.column("q") - res.column("q_ref")
    assert np.all((e[:, list(MOVING)] > lower[:, list(MOVING)]) & (e[:, list(MOVING)] < upper[:, list(MOVING)]))


@pytest.fixture(scope="module")
def case3_runs():
    case = elfin_case(3)
    return case, {name: run_case_python(case, name) for name in ("ppc_vgfeso", "pid")}


@pytest.mark.slow
def test_case3_ppc_beats_pid_through_the_whole_square(case3_runs):
    case, results = case3_runs
    for res in results.values():
        for col in ("x", "y", "z", "x_d", "y_d", "z_d"):
            assert col in res.names()
        p_d = np.column_stack([res.data[c] for c in ("x_d", "y_d", "z_d")])
        start = forward_kinematics(HOME_POSE)
        # the run covers the whole square: its far corner is sqrt(2) sides away
        assert np.max(np.linalg.norm(p_d - start, axis=1)) == pytest.approx(math.sqrt(2.0) * SQUARE_SIDE, abs=1e-6)
        assert np.allclose(p_d[-1], start, atol=IK_TOL)
    scores = score_case(results, case)
    ppc, pid = scores["controllers"]["ppc_vgfeso"], scores["controllers"]["pid"]
    assert ppc["Me_mm"] < pid["Me_mm"] and ppc["Ae_mm"] < pid["Ae_mm"]
    ratios = scores["ratios_ppc_vgfeso_over_pid"]
    assert ratios["Me"] == pytest.approx(ppc["Me_mm"] / pid["Me_mm"])
    paper = PAPER_TABLE4_MM[3]
    assert scores["paper_ratios_ppc_vgfeso_over_pid"]["Ae"] == pytest.approx(paper["ppc_vgfeso"][1] / paper["pid"][1])
    assert min(j["fraction_inside_bounds"] for j in ppc["joints"]) == 1.0


def test_case_description_is_plain_data():
    import json

    for n in ELFIN_CASES:
        text = json.dumps(elfin_case(n).to_dict())
        assert json.loads(text)["number"] == n
    assert isinstance(elfin_case(1), ElfinCase)


@pytest.mark.slow
def test_the_stored_ppc_gains_are_admissible_when_scored_again(fmu_dir):
    """Not only the stored flag: pcvg tune's objective scores the file's PPC-VGFESO set again on the Elfin3 FMU,
    every scenario (nominal, b0 x 0.7, b0 x 1.4, 3 kg), and finds it admissible."""
    from pcvg_fmu.studies.elfin.gains import nominal_friction_model, tuned_values
    from pcvg_fmu.studies.elfin.retune import DURATION, PAYLOAD_KG, case1_plant, fixed_values
    from pcvg_fmu.tuning import Executor
    from pcvg_fmu.tuning.tuner import prepare

    plant = fmu_dir / "Elfin3Arm_fmi2.fmu"
    if not plant.exists():
        pytest.skip("no native FMUs")
    funnel = [ELFIN_FUNNEL[k] for k in ("mu0", "mu_inf", "l", "rho1", "rho2")]
    with Executor(workers=1) as ex:
        setup = prepare("ppc_vgfeso", plant, "elfin-case-1", executor=ex, payloads=(PAYLOAD_KG,), funnel=funnel,
                        friction=nominal_friction_model(), duration=DURATION, fmu_dir=fmu_dir,
                        controller_values=fixed_values("ppc_vgfeso"), plant_values=case1_plant())
    ev = setup.problem.evaluate({**dict(setup.problem.base), **tuned_values("ppc_vgfeso")}, full=True)
    assert [r.label for r in ev.runs] == ["nominal", "b0 x 0.7", "b0 x 1.4", "payload 3 kg"]
    assert ev.admissible, [(r.label, r.checks) for r in ev.runs]
