"""Issue 11, saturation: PPC-VGFESO-AS, PPC-VGFESO with an anti-saturation auxiliary system.

* When nothing saturates it is PPC-VGFESO bit for bit (the paper's Section 4 case).
* On the cosine trajectory with torque limits of 80 / 50 N m (weighted gains), the error stays inside the
  relaxed funnel at every sample, the relaxation returns to zero, the error is back in the paper's funnel
  no later than the stated bound after the last saturated sample, and where the paper's law loses its funnel
  for good (observer started from zero) the variant keeps the error inside it > 95 % of the time.
* Its FMUs (pythonfmu and native) give the pure-Python loop's torques.
"""
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pcvg_fmu.core.controllers import default_params, make_controller
from pcvg_fmu.core.params import AUX_RATE, ParameterError
from pcvg_fmu.studies import saturation as S


def _short(name, duration=3.0):
    return replace(S.CASES[name], duration=duration)


def test_equals_the_parent_law_bit_for_bit_when_nothing_saturates():
    case = _short("paper", 2.0)
    plain, aware = S.run_case(case, "ppc_vgfeso"), S.run_case(case, "ppc_vgfeso_as")
    assert not plain.data["saturated[1]"].any() and not plain.data["saturated[2]"].any()
    for name in plain.names():
        assert np.array_equal(plain.data[name], aware.data[name]), name
    assert not aware.data["relaxation[1]"].any() and not aware.data["relaxation[2]"].any()


@pytest.mark.parametrize("name", ["cosine-80-50-zero", "cosine-80-50-measured"])
def test_relaxed_funnel_holds_at_every_sample_and_the_error_comes_back(name):
    case = _short(name)
    res = S.run_case(case, "ppc_vgfeso_as")
    d = res.data
    for j in (1, 2):
        m = S.joint_summary(res, case, j)
        assert d[f"inside_relaxed[{j}]"].all()                       # the relaxed funnel, every sample
        e = d[f"q[{j}]"] - d[f"q_ref[{j}]"]
        assert np.all(e > d[f"e_lower_relaxed[{j}]"]) and np.all(e < d[f"e_upper_relaxed[{j}]"])
        assert m["saturated"] > 0.005 and m["peak_relaxation_rad"] > 1e-3    # it did saturate and relax
        assert abs(d[f"relaxation[{j}]"][-1]) < 1e-9                  # and the relaxation is gone again
        assert m["recovery_s"] is not None and m["recovery_s"] <= m["recovery_bound_s"] < 0.5
        assert d[f"inside[{j}]"][int(1.0 / 1e-3):].all()             # inside the paper's funnel after 1 s


def test_where_the_paper_law_loses_the_funnel_the_variant_keeps_it():
    case = _short("cosine-80-50-zero")
    plain = S.joint_summary(S.run_case(case, "ppc_vgfeso"), case, 1)
    aware = S.joint_summary(S.run_case(case, "ppc_vgfeso_as"), case, 1)
    assert plain["inside"] < 0.3 and plain["saturated"] > 0.8          # 3 s: mostly outside, saturating
    assert aware["inside"] > 0.9 and aware["saturated"] < 0.1


def test_recovery_bound_is_the_first_time_the_relaxation_is_below_the_room():
    s = S.recovery_bound(0.02, -0.5, 50.0, 1e-4)
    assert math.exp(-50.0 * s) * (0.02 + s * 0.5) == pytest.approx(1e-4, rel=1e-9)
    assert S.recovery_bound(1e-5, 0.0, 50.0, 1e-4) == 0.0
    assert S.recovery_bound(0.02, 0.0, 50.0, 0.0) == math.inf
    assert S.recovery_bound(0.02, 0.0, 100.0, 1e-4) < S.recovery_bound(0.02, 0.0, 50.0, 1e-4)
    # a chi2 that first drives |chi1| up: the first crossing after the peak, not s = 0
    s = S.recovery_bound(0.002, 2.0, 50.0, 1e-3)
    assert s > 0.019 and math.exp(-50.0 * s) * (0.002 + s * 2.0) == pytest.approx(1e-3, rel=1e-9)
    # c1 != c2: beyond the bound the exact chi1(s) stays within the room, and the bound is the first such time
    c1, c2, x1, x2, room = 30.0, 70.0, 0.02, -0.8, 5e-4
    s = S.recovery_bound(x1, x2, c1, room, c2)

    def chi1(t):
        return x1 * math.exp(-c1 * t) + x2 * (math.exp(-c2 * t) - math.exp(-c1 * t)) / (c1 - c2)

    assert all(abs(chi1(s + k * 1e-3)) <= room * (1 + 1e-9) for k in range(2000))
    assert S.recovery_bound(x1, x2, c1, room, c1) != s


def test_the_auxiliary_state_is_saved_and_restored():
    case = _short("cosine-80-50-zero")
    c = make_controller("ppc_vgfeso_as", case.params("ppc_vgfeso_as"))
    ref, q = case.reference, [0.5, 0.5]
    for k in range(40):                                             # saturating from the start
        c.step(k * 1e-3, q, *ref.evaluate(k * 1e-3))
    saved = c.get_state()
    assert any(saved["aux"][0])
    first = [c.step(k * 1e-3, q, *ref.evaluate(k * 1e-3)) for k in range(40, 60)]
    c.set_state(saved)
    assert [c.step(k * 1e-3, q, *ref.evaluate(k * 1e-3)) for k in range(40, 60)] == first


@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), 2e4])
def test_aux_rates_must_be_positive_and_bounded(value):
    with pytest.raises(ParameterError, match="aux_c1"):
        replace(default_params("ppc_vgfeso_as", 2), aux_c1=value)


def test_defaults_are_the_paper_gains_plus_the_auxiliary_rates():
    from dataclasses import fields

    aware, plain = default_params("ppc_vgfeso_as", 2), default_params("ppc_vgfeso", 2)
    assert all(getattr(aware, f.name) == getattr(plain, f.name) for f in fields(plain))
    assert aware.aux_c1 == aware.aux_c2 == (AUX_RATE, AUX_RATE)


@pytest.mark.parametrize("native", [True, False])
def test_fmus_give_the_python_loops_torques(fmu_dir, native):
    from pcvg_fmu.tuning import LoopSpec, run_loop

    suffix = "_fmi2" if native else ""
    ctrl = Path(fmu_dir) / f"PcvgPpcVgfesoAs2{suffix}.fmu"
    plant = Path(fmu_dir) / f"TwoLinkArm{suffix}.fmu"
    if not ctrl.exists():
        pytest.skip("no native FMUs (no C compiler when they were built)")
    from pcvg_fmu.core.params import flat_params

    case = _short("cosine-80-50-zero", 0.5)
    ctrl_values = flat_params(case.params("ppc_vgfeso_as"))        # every value of the case, not a copy of some
    plant_values = {f"torque_limit[{i + 1}]": v for i, v in enumerate(case.torque_limit)}
    run = run_loop(LoopSpec(str(ctrl), str(plant), 2, 1e-3, "gauss-seidel"), case.reference, ctrl_values,
                   plant_values, case.duration)
    python = S.run_case(case, "ppc_vgfeso_as")
    tau = np.column_stack([python.data["tau[1]"], python.data["tau[2]"]])
    assert run.error is None and len(run.t) == len(tau)
    assert np.abs(tau).max(axis=0).tolist() == [80.0, 50.0]             # the limits were reached
    np.testing.assert_allclose(run.tau, tau, rtol=0, atol=1e-9)
