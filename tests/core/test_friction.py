"""Friction model (10): values, slope, Lipschitz constant, validation, files."""
import numpy as np
import pytest

from pcvg_fmu.core.friction import FrictionModel
from pcvg_fmu.core.params import PAPER_TRUE_FRICTION

TABLE2_JOINT2 = (0.0386, 1500.0, 99.0837, 0.1970, 1500.0, 0.3320)


def test_value_matches_equation_10():
    F = FrictionModel([PAPER_TRUE_FRICTION])
    v = 0.01
    expected = 0.5 * (np.tanh(10.0) - np.tanh(0.6)) + 2.5 * np.tanh(10.0) + 0.03
    assert F(np.array([v]))[0] == pytest.approx(expected, rel=1e-14)


def test_odd_symmetry():
    F = FrictionModel([TABLE2_JOINT2])
    v = np.linspace(-1, 1, 101)[:, None]
    assert np.allclose(F(v), -F(-v), atol=1e-15)


@pytest.mark.parametrize("gamma", [PAPER_TRUE_FRICTION, TABLE2_JOINT2, (0.3, 20, 1, 0.3, 50, 0.01)])
def test_derivative_matches_finite_difference(gamma):
    F = FrictionModel([gamma])
    v = np.linspace(-0.05, 0.05, 41)[:, None] + 1e-4
    h = 1e-7
    fd = (F(v + h) - F(v - h)) / (2 * h)
    assert np.allclose(F.derivative(v), fd, rtol=1e-5, atol=1e-4)


@pytest.mark.parametrize("gamma", [PAPER_TRUE_FRICTION, TABLE2_JOINT2, (0.3, 1, 20, 0.3, 50, 0.01)])
def test_lipschitz_constant_is_max_slope(gamma):
    F = FrictionModel([gamma])
    v = np.linspace(-2, 2, 400001)[:, None]
    max_slope = np.max(np.abs(F.derivative(v)))
    assert F.lipschitz_constant()[0] == pytest.approx(max_slope, rel=1e-4)


def test_paper_lipschitz_closed_form():
    g1, g2, g3, g4, g5, g6 = PAPER_TRUE_FRICTION
    assert FrictionModel([PAPER_TRUE_FRICTION]).lipschitz_constant()[0] == pytest.approx(g1 * (g2 - g3) + g4 * g5 + g6)


def test_scaled_scales_the_curve():
    F = FrictionModel([PAPER_TRUE_FRICTION])
    v = np.linspace(-1, 1, 11)[:, None]
    assert np.allclose(F.scaled(0.8)(v), 0.8 * F(v))


@pytest.mark.parametrize("gamma, match", [
    ([[1, 2, 3]], r"expected shape \(n, 6\)"),
    ([[1, 2, 3, 4, 5, float("nan")]], "must be finite"),
    ([[1, 2, 3, -4, 5, 6]], "g4 of joint 1 = -4.0: friction parameters must be >= 0"),
])
def test_invalid(gamma, match):
    with pytest.raises(ValueError, match=match):
        FrictionModel(gamma)


def test_json_round_trip(tmp_path):
    F = FrictionModel([PAPER_TRUE_FRICTION, TABLE2_JOINT2])
    F.save(tmp_path / "f.json")
    G = FrictionModel.load(tmp_path / "f.json")
    assert np.array_equal(F.gamma, G.gamma)
    with pytest.raises(ValueError, match="expected"):
        FrictionModel.from_dict({"joints": [{"g1": 1}]})
