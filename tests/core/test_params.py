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
    (dict(k2=-40.0), r"k2\[1\] = -40.0: must be > 0"),
    (dict(R=0.0), r"R\[1\] = 0.0: must be > 0"),
    (dict(l=-4.0), r"l\[1\] = -4.0: must be > 0"),
    (dict(tL=-0.5), r"tL\[1\] = -0.5: must be >= 0"),
    (dict(omega0=130.0), r"omegaT\[1\] = 120.0: must be >= omega0\[1\] = 130.0"),
    (dict(sample_period=0.0), r"sample_period = 0.0: must be >= 1e-05 and <= 0.1 s"),
    (dict(sample_period=-1e-3), r"sample_period = -0.001: must be >= 1e-05"),
    (dict(b0=(0.5, 0.0)), r"b0\[2\] = 0.0: must be > 0"),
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
    (paper_adrc_params, dict(b0=0.0), r"b0\[1\] = 0.0: must be > 0"),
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


# Issue 13, list 1: values that break the loop were accepted; each is now refused, naming the parameter,
# its value and the rule.
@pytest.mark.parametrize("overrides, match", [
    (dict(b0=-1.0), r"b0\[1\] = -1.0: must be > 0 and <= 1e\+06"),
    (dict(b0=1e300), r"b0\[1\] = 1e\+300: must be > 0 and <= 1e\+06"),
    (dict(sample_period=1e300), r"sample_period = 1e\+300: must be >= 1e-05 and <= 0.1 s"),
    (dict(rho1=1e300), r"rho1\[1\] = 1e\+300: must be > 0 and <= 10"),
    (dict(rho2=1e300), r"rho2\[1\] = 1e\+300"),
    (dict(k1=1e300), r"k1\[1\] = 1e\+300: must be > 0 and <= 1000"),
    (dict(k2=1e300), r"k2\[1\] = 1e\+300"),
    (dict(l=1e300), r"l\[1\] = 1e\+300"),
    (dict(k2=0.0), r"k2\[1\] = 0.0: must be > 0"),
    (dict(omegaT=1e300), r"omegaT\[1\] = 1e\+300: must be > 0 and <= 100000"),
])
def test_values_that_break_the_loop_are_refused(overrides, match):
    with pytest.raises(ParameterError, match=match):
        paper_ppc_params(**overrides)


@pytest.mark.parametrize("g", [1, 4, 6])
def test_a_bad_friction_parameter_is_named(g):
    from pcvg_fmu.core.friction import FrictionModel

    row = [0.4, 800.0, 48.0, 2.0, 800.0, 2.4]
    row[g - 1] = 1e300
    with pytest.raises(ParameterError, match=rf"friction_g{g}\[2\] = 1e\+300: must be >= 0 and <= 10000"):
        paper_ppc_params(friction=FrictionModel([[0.4, 800.0, 48.0, 2.0, 800.0, 2.4], row]))
