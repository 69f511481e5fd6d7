"""The master's steps in C (pcvg_fmu/native/stepper.c) give the Python steps' rows bit for bit, and fail the same."""
import math

import numpy as np
import pytest

from pcvg_fmu.fmi import stepper
from pcvg_fmu.fmi.loops import LoopConfig, cosimulate_closed_loop
from pcvg_fmu.fmi.master import CosimError
from pcvg_fmu.references.trajectories import PaperTwoLinkReference

pytestmark = pytest.mark.skipif(not stepper.available(), reason="no C compiler: the master steps in Python")


def _run(fmu_dir, monkeypatch, in_c, suffix="", order="gauss-seidel", reference=None, duration=1.0):
    monkeypatch.setenv(stepper.ENV, "1" if in_c else "0")
    cfg = LoopConfig(fmu_dir / f"PcvgPpcVgfeso2{suffix}.fmu", fmu_dir / f"TwoLinkArm{suffix}.fmu",
                     reference or PaperTwoLinkReference(), duration, 1e-3, order=order,
                     controller_params={"observer_start": 0.0}, plant_params={"q0[1]": 0.5, "q0[2]": 0.5})
    return cosimulate_closed_loop(cfg).data


@pytest.mark.parametrize("order", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("suffix", ["", "_fmi2"])
def test_rows_are_the_python_steps_rows_bit_for_bit(fmu_dir, monkeypatch, suffix, order):
    if not (fmu_dir / f"TwoLinkArm{suffix}.fmu").exists():
        pytest.skip("no native FMUs")
    py = _run(fmu_dir, monkeypatch, False, suffix, order)
    c = _run(fmu_dir, monkeypatch, True, suffix, order)
    assert py.dtype.names == c.dtype.names and len(py) == len(c) == 1000
    for name in py.dtype.names:
        assert np.array_equal(py[name], c[name]), name


class _BadAfter(PaperTwoLinkReference):
    """The paper's reference, NaN from t = 0.3 s on: the controller refuses the step (fmi2Discard)."""

    def evaluate(self, t):
        q, dq, ddq = super().evaluate(t)
        return ([math.nan] * len(q), dq, ddq) if t >= 0.3 else (q, dq, ddq)


def test_a_refused_step_fails_the_same_way_with_the_rows_before_it(fmu_dir, monkeypatch):
    errors = []
    for in_c in (False, True):
        with pytest.raises(CosimError) as info:
            _run(fmu_dir, monkeypatch, in_c, "_fmi2", reference=_BadAfter())
        errors.append(info.value)
    py, c = errors
    assert (py.fmu, py.function, py.status, py.time) == (c.fmu, c.function, c.status, c.time) == (
        "controller", "doStep", 2, pytest.approx(0.3))
    assert len(py.partial) == len(c.partial) == 300
    for name in py.partial.dtype.names:
        assert np.array_equal(py.partial[name], c.partial[name]), name
    assert any("q_ref[1] = nan" in m for m in c.messages)
