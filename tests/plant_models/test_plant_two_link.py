"""The two-link plant on its own: energy, M, gravity, integrator convergence, events, validation."""
import math

import numpy as np
import pytest

from plant_models.friction import JointFriction
from plant_models.integrators import substep_count
from plant_models.two_link import TwoLinkArm, TwoLinkParams


def _energy(arm, m2=None):
    return arm.kinetic_energy(arm.q, arm.dq, m2) + arm.potential_energy(arm.q, m2)


def test_energy_conserved_without_friction_and_input():
    arm = TwoLinkArm(TwoLinkParams(max_substep=1e-4).without_friction_and_disturbance(), q0=(0.5, -0.3), dq0=(1.0, -2.0))
    e0 = _energy(arm)
    for _ in range(2000):
        arm.step((0.0, 0.0), 1e-3)
    drift = abs(_energy(arm) - e0) / abs(e0)
    assert drift < 1e-8
    assert max(abs(v) for v in arm.dq) > 0.5          # it really moved


@pytest.mark.parametrize("q2", np.linspace(-math.pi, math.pi, 9))
def test_mass_matrix_symmetric_positive_definite(q2):
    arm = TwoLinkArm()
    for m2 in (2.0, 6.0):
        M = np.array(arm.mass_matrix([0.3, q2], m2))
        assert np.array_equal(M, M.T)
        assert np.all(np.linalg.eigvalsh(M) > 0)


def test_gravity_is_gradient_of_potential():
    arm = TwoLinkArm()
    h = 1e-6
    for q in ([0.3, 0.5], [-1.0, 2.0], [2.0, -0.7]):
        g = arm.gravity_torque(q)
        for i in range(2):
            qp, qm = list(q), list(q)
            qp[i] += h
            qm[i] -= h
            assert g[i] == pytest.approx((arm.potential_energy(qp) - arm.potential_energy(qm)) / (2 * h), rel=1e-7)


def test_coriolis_matches_the_mass_matrix():
    """C dq from the Christoffel symbols of M (finite differences) equals the closed form."""
    arm = TwoLinkArm()
    q, dq, h = [0.3, 0.8], [1.2, -0.7], 1e-6
    dM = []
    for k in range(2):
        qp, qm = list(q), list(q)
        qp[k] += h
        qm[k] -= h
        dM.append((np.array(arm.mass_matrix(qp)) - np.array(arm.mass_matrix(qm))) / (2 * h))
    c = np.zeros(2)
    for i in range(2):
        for j in range(2):
            for k in range(2):
                c[i] += 0.5 * (dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) * dq[j] * dq[k]
    assert np.allclose(c, arm.coriolis(q, dq), rtol=1e-7)


def _final_state(max_substep, method="rk4", duration=0.5):
    arm = TwoLinkArm(TwoLinkParams(max_substep=max_substep, method=method), q0=(0.5, 0.5))
    for k in range(int(duration / 1e-3)):
        t = k * 1e-3
        arm.step((60.0 * math.sin(8 * t), 25.0 * math.cos(11 * t)), 1e-3)   # sweeps through v = 0
    return np.array(arm.x)


def test_rk4_converges_when_halving_the_substep():
    """Differences between successive halvings shrink; positions at 50 us agree with 25 us to < 1e-6 rad.

    Velocities converge more slowly and less regularly: the true friction's
    tanh(1000 v) turns every velocity reversal into a short stiff stick phase.
    """
    hs = (2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5)
    x = [_final_state(h) for h in hs]
    dq_pos = [np.max(np.abs(a[:2] - b[:2])) for a, b in zip(x, x[1:])]
    dq_vel = [np.max(np.abs(a[2:] - b[2:])) for a, b in zip(x, x[1:])]
    assert dq_pos[0] > dq_pos[2] > dq_pos[3]
    assert dq_pos[2] < 1e-6
    assert dq_vel[3] < dq_vel[1] / 10


def test_two_integrators_agree():
    rk4 = _final_state(1.25e-5, "rk4")
    heun = _final_state(5e-6, "heun")
    assert np.max(np.abs(rk4 - heun)) < 1e-6


def test_payload_step_changes_the_gravity_torque_at_its_time():
    arm = TwoLinkArm(TwoLinkParams(payload_step_time=0.01))
    assert arm.payload_mass(0.0) == 2.0 and arm.payload_mass(0.01) == 6.0
    assert arm.payload_mass(sum([0.001] * 10)) == 6.0     # 0.009999999999999998 counts as 0.01


def test_torque_is_saturated():
    arm = TwoLinkArm()
    arm.step((1e4, -1e4), 1e-3)
    assert arm.tau_applied == [300.0, -200.0]


def test_substep_count():
    assert substep_count(1e-3, 5e-5) == 20 and substep_count(2.5e-4, 5e-5) == 5 and substep_count(1e-6, 5e-5) == 1


@pytest.mark.parametrize("kw, match", [
    (dict(m1=-1.0), r"m1 = -1.0: must be finite and > 0"),
    (dict(max_substep=0.0), r"max_substep = 0.0"),
    (dict(I2=float("nan")), r"I2 = nan"),
    (dict(torque_limit=(300.0,)), r"torque_limit: expected 2 values"),
    (dict(torque_limit=(300.0, -1.0)), r"torque_limit\[2\] = -1.0: must be > 0"),
    (dict(method="euler"), r"method = 'euler': must be one of"),
    (dict(payload_step_time=-1.0), r"payload_step_time = -1.0"),
])
def test_invalid_parameters(kw, match):
    with pytest.raises(ValueError, match=match):
        TwoLinkParams(**kw)


def test_invalid_friction_and_state():
    with pytest.raises(ValueError, match="joint friction viscous = -1.0"):
        JointFriction(viscous=-1.0)
    with pytest.raises(ValueError, match="initial state"):
        TwoLinkArm(q0=(0.0, float("inf")))
    with pytest.raises(ValueError, match="dt = 0"):
        TwoLinkArm().step((0, 0), 0)
