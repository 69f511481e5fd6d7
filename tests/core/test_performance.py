"""Prescribed performance function (5) and error transform (7)-(9)."""
import math

import numpy as np
import pytest

from pcvg_fmu.core.performance import (FUNNEL_MARGIN, error_transform, inverse_transform, performance_function,
                                  transform_scalar)

MU0, MU_INF, L, RHO1, RHO2 = 0.51, 0.005, 4.0, 1.1, 0.9


def test_ppf_limits_and_derivative():
    t = np.linspace(0, 5, 5001)
    mu, dmu = performance_function(t, MU0, MU_INF, L)
    assert mu[0] == pytest.approx(MU0) and mu[-1] == pytest.approx(MU_INF, rel=1e-6)
    assert np.all(np.diff(mu) < 0)
    assert np.allclose(dmu[1:-1], np.gradient(mu, t)[1:-1], rtol=1e-4)


def test_inverse_transform_inverts_8():
    mu = 0.2
    e = np.linspace(-RHO1 * mu, RHO2 * mu, 2001)[1:-1]
    z, r, inside = error_transform(e, mu, RHO1, RHO2)
    assert inside.all()
    assert np.allclose(inverse_transform(z, mu, RHO1, RHO2), e, rtol=0, atol=1e-14)


def test_r_is_dz_de():
    mu = 0.2
    e = np.linspace(-0.9 * RHO1 * mu, 0.9 * RHO2 * mu, 101)
    h = 1e-8
    z_plus, _, _ = error_transform(e + h, mu, RHO1, RHO2)
    z_minus, _, _ = error_transform(e - h, mu, RHO1, RHO2)
    _, r, _ = error_transform(e, mu, RHO1, RHO2)
    assert np.all(r > 0)
    assert np.allclose(r, (z_plus - z_minus) / (2 * h), rtol=1e-6)


def test_z_is_zero_at_the_centre_of_a_symmetric_funnel():
    z, r, _ = error_transform(0.0, 0.3, 1.1, 1.1)
    assert z == pytest.approx(0.0, abs=1e-15)
    assert r == pytest.approx((0.5 / 0.3) * 2 / 1.1)


@pytest.mark.parametrize("e", [10.0, -10.0, RHO2 * 0.2, -RHO1 * 0.2, float("1e300")])
def test_outside_is_clipped_flagged_never_nan(e):
    z, r, inside = error_transform(e, 0.2, RHO1, RHO2)
    assert not inside and np.isfinite(z) and np.isfinite(r)
    zs, rs, ins = transform_scalar(e, 0.2, RHO1, RHO2)
    assert not ins and math.isfinite(zs) and math.isfinite(rs)
    lam_edge = RHO2 - FUNNEL_MARGIN * (RHO1 + RHO2) if e > 0 else -RHO1 + FUNNEL_MARGIN * (RHO1 + RHO2)
    assert inverse_transform(z, 0.2, RHO1, RHO2) == pytest.approx(0.2 * lam_edge)


def test_scalar_kernel_equals_array_version():
    rng = np.random.default_rng(0)
    e = rng.uniform(-0.5, 0.5, 200)
    z, r, inside = error_transform(e, 0.3, RHO1, RHO2)
    for k in range(e.size):
        zs, rs, ins = transform_scalar(float(e[k]), 0.3, RHO1, RHO2)
        assert zs == pytest.approx(z[k], rel=1e-12, abs=1e-15) and rs == pytest.approx(r[k], rel=1e-12)
        assert ins == inside[k]
