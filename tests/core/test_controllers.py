"""Controllers: explicit state (reset, get/set), saturation, the observer fed the applied torque."""
import json
import math

import pytest

from pcvg_fmu.core.controllers import ADRC, PID, PPCVGFESO, make_controller
from pcvg_fmu.core.params import paper_adrc_params, paper_pid_params, paper_ppc_params
from pcvg_fmu.references.trajectories import PaperTwoLinkReference
from plant_models.two_link import TwoLinkArm, TwoLinkParams

PARAMS = {"ppc_vgfeso": paper_ppc_params, "adrc": paper_adrc_params, "pid": paper_pid_params}


def _loop(ctrl, arm, ref, k0, k1):
    taus = []
    for k in range(k0, k1):
        t = k * 1e-3
        tau = list(ctrl.step(t, arm.q, *ref.evaluate(t)))
        arm.step(tau, 1e-3)
        taus.append(tau)
    return taus


@pytest.mark.parametrize("name", sorted(PARAMS))
def test_get_set_state_rolls_back(name):
    ctrl = make_controller(name, PARAMS[name]())
    arm = TwoLinkArm(TwoLinkParams(max_substep=2e-4))
    ref = PaperTwoLinkReference()
    _loop(ctrl, arm, ref, 0, 300)
    saved_c, saved_p = json.loads(json.dumps(ctrl.get_state())), arm.get_state()   # plain data
    first = _loop(ctrl, arm, ref, 300, 500)
    ctrl.set_state(saved_c)
    arm.set_state(saved_p)
    again = _loop(ctrl, arm, ref, 300, 500)
    assert first == again


@pytest.mark.parametrize("name", sorted(PARAMS))
def test_reset_restarts_identically(name):
    ctrl = make_controller(name, PARAMS[name]())
    ref = PaperTwoLinkReference()
    a = _loop(ctrl, TwoLinkArm(TwoLinkParams(max_substep=2e-4)), ref, 0, 200)
    ctrl.reset()
    b = _loop(ctrl, TwoLinkArm(TwoLinkParams(max_substep=2e-4)), ref, 0, 200)
    assert a == b


@pytest.mark.parametrize("name", sorted(PARAMS))
def test_torque_saturates_and_flags(name):
    ctrl = make_controller(name, PARAMS[name](torque_limit=(1.0, 2.0)))
    tau = ctrl.step(0.01, [0.5, -0.5], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    tau = ctrl.step(0.02, [0.5, -0.5], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    assert abs(tau[0]) == 1.0 and abs(tau[1]) == 2.0
    assert ctrl.signals["saturated"] == [1.0, 1.0]
    assert abs(ctrl.signals["tau_command"][0]) > 1.0


def test_observer_is_fed_the_saturated_torque():
    p = paper_adrc_params(torque_limit=(1.0, 1.0))
    ctrl = ADRC(p)
    ctrl.step(0.0, [0.0, 0.0], [0.3, 0.3], [0.0, 0.0], [0.0, 0.0])
    # x2h after one sample from zero state and zero innovation: Ts * b0 * tau_applied
    assert ctrl.observer.x2 == pytest.approx([1e-3 * 0.5 * 1.0, 1e-3 * 1.0 * 1.0])


def test_pid_sign_is_negative_feedback():
    ctrl = PID(paper_pid_params())
    tau = ctrl.step(0.0, [0.01, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    assert tau[0] < 0 and tau[1] == 0.0


def test_ppc_law_26_by_hand():
    """One sample of (21), (25), (26) against the formulas written out."""
    p = paper_ppc_params()
    ctrl = PPCVGFESO(p)
    t, q, qd, dqd = 0.0, [0.5, 0.3], [0.0, 0.0], [0.1, 0.0]
    tau = ctrl.step(t, q, qd, dqd, [0.0, 0.0])
    for i in range(2):
        mu, dmu = p.mu0[i], -p.l[i] * (p.mu0[i] - p.mu_inf[i])
        e = q[i] - qd[i]
        lam = e / mu
        z = 0.5 * math.log((lam + p.rho1[i]) / (p.rho2[i] - lam))
        r = (0.5 / mu) * (1 / (lam + p.rho1[i]) - 1 / (lam - p.rho2[i]))
        alpha1 = -p.k1[i] * z * r + dqd[i] + e * dmu / mu
        # TD starts at its first input: r1 = alpha1, r2 = 0 -> r2 after one sample is Ts * fhan(0, 0) = 0
        u = (0.0 + 0.0 - z * r - p.k2[i] * (0.0 - alpha1)) / p.b0[i] + 0.0   # observer states zero
        assert tau[i] == pytest.approx(max(min(u, p.torque_limit[i]), -p.torque_limit[i]), rel=1e-12)
        assert ctrl.signals["alpha1"][i] == pytest.approx(alpha1)


def test_wrong_params_type_rejected():
    with pytest.raises(TypeError, match="PPCVGFESO needs PPCParams"):
        PPCVGFESO(paper_adrc_params())
    with pytest.raises(ValueError, match="unknown controller 'lqr'"):
        make_controller("lqr", paper_pid_params())
