"""Every invalid parameter is rejected with a message naming it and the rule."""
import math

import pytest

from pcvg_fmu.core.params import (ADRCParams, ObserverParams, ParameterError, PIDParams, paper_adrc_params,
                             paper_pid_params, paper_ppc_params)


@pytest.mark.parametrize("overrides, match", [
    (dict(mu_inf=0.51), r"mu_inf\[1\] = 0.51: must be < mu0\[1\] = 0.51"),
    (dict(mu_inf=0.6), r"mu_inf\[1\] = 0.6: must be < mu0"),
    (dict(mu_inf=0.0), r"mu_inf\[1\] = 0.0: must be > 0"),
    (dict(rho1=0.0), r"rho1\[1\] = 0.0: must be > 0"),
    (dict(rho2=(1.1, -1.0)), r"rho2\[2\] = -1.0: must be > 0"),
    (dict(k1=-0.01), r"k1\[1\] = -0.01: must be > 0"),
    (dict(k2=-40.0), r"k2\[1\] = -40.0: must be >= 0"),
    (dict(R=0.0), r"R\[1\] = 0.0: must be > 0"),
    (dict(l=-4.0), r"l\[1\] = -4.0: must be > 0"),
    (dict(tL=-0.5), r"tL\[1\] = -0.5: must be >= 0"),
    (dict(omega0=130.0), r"omegaT\[1\] = 120.0: must be >= omega0\[1\] = 130.0"),
    (dict(sample_period=0.0), r"sample_period = 0.0: must be finite and > 0"),
    (dict(sample_period=-1e-3), r"sample_period = -0.001: must be finite and > 0"),
    (dict(b0=(0.5, 0.0)), r"b0\[2\] = 0.0: must be nonzero"),
    (dict(b0=(0.5, 1.0, 2.0)), r"b0: expected 2 values \(one per joint\), got 3"),
    (dict(k2=float("nan")), r"k2\[1\] = nan: must be finite"),
    (dict(mu0=math.inf), r"mu0\[1\] = inf: must be finite"),
    (dict(torque_limit=(300.0, 0.0)), r"torque_limit\[2\] = 0.0: must be > 0"),
    (dict(n_joints=0), r"n_joints = 0: must be an integer >= 1"),
    (dict(k1="abc"), r"k1: expected a number or 2 numbers"),
])
def test_ppc_params_rejected(overrides, match):
    with pytest.raises(ParameterError, match=match):
        paper_ppc_params(**overrides)


def test_parameter_error_is_a_value_error():
    assert issubclass(ParameterError, ValueError)


@pytest.mark.parametrize("factory, overrides, match", [
    (paper_adrc_params, dict(kp=-1.0), r"kp\[1\] = -1.0: must be >= 0"),
    (paper_adrc_params, dict(b0=0.0), r"b0\[1\] = 0.0: must be nonzero"),
    (paper_adrc_params, dict(omegaT=100.0), r"omegaT\[1\] = 100.0: must be >= omega0\[1\] = 120.0"),
    (paper_adrc_params, dict(tL=-1.0), r"tL\[1\] = -1.0: must be >= 0"),
    (paper_pid_params, dict(kd=(400.0, -1.0)), r"kd\[2\] = -1.0: must be >= 0"),
    (paper_pid_params, dict(ki=(1.0,)), r"ki: expected 2 values"),
    (paper_pid_params, dict(sample_period=float("nan")), r"sample_period = nan"),
])
def test_baseline_params_rejected(factory, overrides, match):
    with pytest.raises(ParameterError, match=match):
        factory(**overrides)


def test_friction_of_wrong_joint_count_rejected():
    from pcvg_fmu.core.friction import FrictionModel

    with pytest.raises(ParameterError, match="friction: expected parameters for 2 joints, got 3"):
        paper_ppc_params(friction=FrictionModel([[1, 1, 1, 1, 1, 1]] * 3))


def test_scalars_broadcast_and_are_frozen():
    p = paper_ppc_params(k2=30)
    assert p.k2 == (30.0, 30.0)
    with pytest.raises(AttributeError):
        p.k2 = 1.0
    assert ObserverParams(n_joints=3, b0=1.0, omegaT=50.0).omegaT == (50.0,) * 3
    assert isinstance(paper_adrc_params(), ADRCParams) and isinstance(paper_pid_params(), PIDParams)
