"""VGFESO (14)-(15): the bandwidth schedule, convergence, the LESO special case."""
import math

import numpy as np
import pytest

from pcvg_fmu.core.friction import FrictionModel
from pcvg_fmu.core.observer import ExtendedStateObserver, bandwidth, leso_params
from pcvg_fmu.core.params import ObserverParams

TS = 1e-3


def test_bandwidth_schedule_14():
    assert bandwidth(0.0, 0.0, 120.0, 0.5) == 0.0
    assert bandwidth(0.25, 0.0, 120.0, 0.5) == pytest.approx(120.0 / 8)
    assert bandwidth(0.5, 0.0, 120.0, 0.5) == 120.0
    assert bandwidth(7.0, 0.0, 120.0, 0.5) == 120.0
    assert bandwidth(0.0, 0.0, 120.0, 0.0) == 120.0      # tL = 0: constant gain
    w = [bandwidth(t, 10.0, 120.0, 0.5) for t in np.linspace(0, 1, 101)]
    assert np.all(np.diff(w) >= 0)


def _simulate_joint(obs_params, duration=3.0, b0=1.0, friction=None):
    """A unit-inertia joint x'' = d(t) - F(x') + u, driven by a smooth torque; returns errors."""
    obs = ExtendedStateObserver(obs_params)
    x, v = 0.2, 0.0
    h = 1e-5
    out = []
    for k in range(int(duration / TS)):
        t = k * TS
        u = 2.0 * math.sin(3 * t)
        obs.update(t, [x], [u])
        for i in range(int(TS / h)):
            tt = t + i * h
            d = 1.5 + 0.5 * math.sin(2 * tt)
            fr = friction(np.array([v]))[0] if friction is not None else 0.0
            a = d - fr + u
            x, v = x + h * v, v + h * a
        fr_nominal = obs_params.friction(np.array([v]))[0] if obs_params.friction is not None else 0.0
        f_true = a + b0 * (fr_nominal - u)        # eq. (3) with M = 1
        out.append((obs.x2[0] - v, obs.x3[0] - f_true))
    return np.array(out)


def test_leso_converges_on_a_smooth_plant():
    err = _simulate_joint(leso_params(1, 1.0, 60.0, TS))
    late = np.abs(err[2000:])
    assert late[:, 0].max() < 1e-2 and late[:, 1].max() < 0.2


def test_vgfeso_with_exact_friction_model_converges():
    F = FrictionModel([[0.5, 100.0, 10.0, 1.0, 100.0, 0.5]])
    p = ObserverParams(n_joints=1, b0=1.0, omegaT=60.0, omega0=0.0, tL=0.5, friction=F)
    err = _simulate_joint(p, friction=F)
    late = np.abs(err[2000:])
    assert late[:, 0].max() < 1e-2 and late[:, 1].max() < 0.2


@pytest.mark.slow
def test_friction_model_in_observer_beats_leso_on_a_frictional_plant():
    F = FrictionModel([[0.5, 1000.0, 60.0, 2.5, 1000.0, 3.0]])
    with_model = ObserverParams(n_joints=1, b0=1.0, omegaT=60.0, friction=F.scaled(0.8))
    e_model = _simulate_joint(with_model, friction=F)
    e_leso = _simulate_joint(leso_params(1, 1.0, 60.0, TS), friction=F)
    # the velocity reversals of sin(3t) driving give friction jumps: the model removes most of them
    assert np.max(np.abs(e_model[1000:, 1])) < 0.5 * np.max(np.abs(e_leso[1000:, 1]))


def test_leso_is_the_constant_gain_special_case():
    p = leso_params(2, (0.5, 1.0), 120.0, TS)
    assert p.omega0 == p.omegaT == (120.0, 120.0) and p.friction is None
    obs = ExtendedStateObserver(p)
    obs.update(0.0, [0.5, 0.5], [0.0, 0.0])
    # first Euler sample from zero: x1 += Ts 3 w e, x2 += Ts 3 w^2 e, x3 += Ts w^3 e
    assert obs.x1 == pytest.approx([TS * 360 * 0.5] * 2)
    assert obs.x3 == pytest.approx([TS * 120.0 ** 3 * 0.5] * 2)


def test_observer_state_round_trip():
    obs = ExtendedStateObserver(leso_params(1, 1.0, 50.0, TS))
    for k in range(50):
        obs.update(k * TS, [0.1], [1.0])
    saved = obs.get_state()
    obs.update(0.05, [0.2], [0.0])
    after = obs.get_state()
    obs.set_state(saved)
    obs.update(0.05, [0.2], [0.0])
    assert obs.get_state() == after
