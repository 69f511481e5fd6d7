"""Issue 11, loop delay: ``loop_delay`` (and PPC-VGFESO's ``zr_weight``) on every law and controller FMU.

* With one sample of delay between controller and drive, the paper's law leaves its funnel (about 25 % of the
  samples inside, 80 % saturated); with ``loop_delay = 1`` (every other value the FMU's start value) it holds
  it on both joints at every sample, start-up included: in the pure-Python loop, in our master in Jacobi
  order, and in libcosim (the paper's reference from the reference FMU).
* ``loop_delay = 0`` with ``zr_weight = 1`` is the paper's law; the prediction's state (the torques in flight)
  is part of the controller's state and of the FMUs' saved states.
* The pythonfmu and native FMUs give the same torques bit for bit with ``loop_delay = 1``.
"""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pcvg_fmu.core.controllers import make_controller
from pcvg_fmu.core.params import ParameterError, paper_ppc_params
from pcvg_fmu.references.trajectories import PaperTwoLinkReference
from pcvg_fmu.simulation import run_closed_loop
from pcvg_fmu.studies.scenarios import PaperTwoLinkCase

MU0, MU_INF, L, RHO = 0.51, 0.005, 4.0, 1.1


def _inside(t, q, q_ref):
    mu = (MU0 - MU_INF) * np.exp(-L * np.asarray(t)) + MU_INF
    e = np.asarray(q) - np.asarray(q_ref)
    return (np.abs(e) < RHO * mu[:, None]).mean(axis=0)


class _LatePlant:
    """The plant of a parallel master: it applies the torque of the previous sample (0 at first)."""

    def __init__(self, plant, n=2):
        self.plant, self.last = plant, [0.0] * n

    q = property(lambda self: self.plant.q)
    dq = property(lambda self: self.plant.dq)

    def step(self, tau, dt):
        self.plant.step(self.last, dt)
        self.last = list(tau)


def _python_run(loop_delay, late=True, duration=10.0):
    case = PaperTwoLinkCase()
    params = replace(case.controller_params()["ppc_vgfeso"], observer_start=1.0, loop_delay=loop_delay)
    plant = _LatePlant(case.make_plant()) if late else case.make_plant()
    res = run_closed_loop(make_controller("ppc_vgfeso", params), plant, case.reference(), duration)
    d = res.data
    q = np.column_stack([d["q[1]"], d["q[2]"]])
    q_ref = np.column_stack([d["q_ref[1]"], d["q_ref[2]"]])
    return d["time"], q, q_ref, np.mean([d["saturated[1]"].mean(), d["saturated[2]"].mean()])


@pytest.mark.slow
def test_one_sample_of_delay_breaks_the_paper_law_and_loop_delay_one_holds_the_funnel():
    t, q, q_ref, sat = _python_run(0)
    plain = _inside(t, q, q_ref)
    assert plain.max() < 0.5 and sat > 0.5                       # ~25 % inside, ~80 % saturated
    t, q, q_ref, sat = _python_run(1)
    assert _inside(t, q, q_ref).tolist() == [1.0, 1.0] and sat == 0.0
    after = t >= 1.0
    assert np.sqrt(np.mean((q - q_ref)[after] ** 2, axis=0)).max() < 1e-4


#: The paper's law before loop_delay and zr_weight existed (commit 6fc9377): the torque and q after 500 samples
#: of the loop below, written by that commit's core.
BEFORE_THE_CHANGE = ([-0.9351403379138157, -1.517960935006605], [0.03871249211496299, 0.04300922931699069])


def _toy_loop(params, steps=500):
    ref = PaperTwoLinkReference()
    c = make_controller("ppc_vgfeso", params)
    q = [0.5, 0.5]
    for k in range(steps):
        t = k * 1e-3
        tau = c.step(t, q, *ref.evaluate(t))
        q = [x + 1e-4 * v for x, v in zip(q, tau)]
    return tau, q


def test_zr_weight_one_and_no_delay_is_the_paper_law():
    """zr_weight 1 and loop_delay 0 give, bit for bit, what the paper's law gave before they existed."""
    assert _toy_loop(paper_ppc_params(zr_weight=1.0, loop_delay=0)) == BEFORE_THE_CHANGE
    assert _toy_loop(paper_ppc_params(zr_weight=0.5)) != BEFORE_THE_CHANGE          # the weight is used


@pytest.mark.parametrize("kind", ["ppc_vgfeso", "adrc", "pid"])
def test_the_torques_in_flight_are_state(kind):
    """get_state at k, run on, set_state: the same torques again (the pending torques are restored)."""
    from pcvg_fmu.core.controllers.registry import default_params

    p = default_params(kind, 2)
    c = make_controller(kind, replace(p, loop_delay=3))
    ref = PaperTwoLinkReference()
    q = [0.5, 0.5]
    for k in range(50):
        c.step(k * 1e-3, q, *ref.evaluate(k * 1e-3))
    saved = c.get_state()
    assert len(saved["pending"]) == 3
    first = [c.step(k * 1e-3, q, *ref.evaluate(k * 1e-3)) for k in range(50, 60)]
    c.set_state(saved)
    assert [c.step(k * 1e-3, q, *ref.evaluate(k * 1e-3)) for k in range(50, 60)] == first


@pytest.mark.parametrize("value, why", [(0.5, "whole number"), (9, "0 to 8"), (-1, "whole number"),
                                        (float("nan"), "whole number")])
def test_loop_delay_must_be_a_whole_number_of_steps(value, why):
    with pytest.raises(ParameterError, match=why):
        paper_ppc_params(loop_delay=value)


@pytest.mark.parametrize("value", [0.0, -1.0, 11.0, float("inf")])
def test_zr_weight_range(value):
    with pytest.raises(ParameterError, match="zr_weight"):
        paper_ppc_params(zr_weight=value)


# ------------------------------------------------------------------------------ FMUs
def _native(fmu_dir):
    ctrl, plant = Path(fmu_dir) / "PcvgPpcVgfeso2_fmi2.fmu", Path(fmu_dir) / "TwoLinkArm_fmi2.fmu"
    if not ctrl.exists():
        pytest.skip("no native FMUs (no C compiler when they were built)")
    return ctrl, plant


def _loop(ctrl, plant, loop_delay, order="jacobi", duration=10.0):
    from pcvg_fmu.tuning import LoopSpec, run_loop

    run = run_loop(LoopSpec(str(ctrl), str(plant), 2, 1e-3, order), PaperTwoLinkReference(),
                   {"loop_delay": float(loop_delay)}, {}, duration)
    return run


def test_native_fmu_in_jacobi_order_holds_the_funnel_with_loop_delay_one(fmu_dir):
    ctrl, plant = _native(fmu_dir)
    late = _loop(ctrl, plant, 0)
    assert _inside(late.t, late.q, late.q_ref).max() < 0.5
    held = _loop(ctrl, plant, 1)
    assert _inside(held.t, held.q, held.q_ref).tolist() == [1.0, 1.0]
    assert np.max(np.abs(held.tau) / np.array([300.0, 200.0])) < 1.0  # never saturated
    assert held.error is None and len(held.t) == 10000


def test_python_and_native_fmus_agree_bitwise_with_loop_delay(fmu_dir):
    ctrl, plant = _native(fmu_dir)
    native = _loop(ctrl, plant, 1, duration=1.0)
    python = _loop(Path(fmu_dir) / "PcvgPpcVgfeso2.fmu", plant, 1, duration=1.0)
    assert np.array_equal(native.tau, python.tau) and np.array_equal(native.q, python.q)


def test_libcosim_with_the_paper_reference_holds_the_funnel_with_loop_delay_one(fmu_dir, tmp_path):
    """The paper's case (reference FMU, trajectory 0) in libcosim, which steps in parallel: loop_delay = 1 holds
    the funnel at every sample, and libcosim equals our master in Jacobi order."""
    from pcvg_fmu.fmi import engines
    from pcvg_fmu.fmi.ssp import export_ssp

    why = engines.unavailable("libcosim")
    if why:
        pytest.skip(why)
    ctrl, plant = _native(fmu_dir)
    values = {"controller": {"loop_delay": 1.0}, "reference": {"trajectory": 0.0}}
    ssp = export_ssp(ctrl, plant, tmp_path / "loop.ssp", reference_fmu=Path(fmu_dir) / "PcvgElfinReference.fmu",
                     start_values=values, stop_time=10.0)
    cosim = engines.run("libcosim", ssp)
    ours = engines.run("pcvg", ssp, order="jacobi")
    d = cosim.data
    q = np.column_stack([d["q[1]"], d["q[2]"]])
    q_ref = np.column_stack([d["q_ref[1]"], d["q_ref[2]"]])
    assert np.ptp(q_ref[:, 0]) > 0.5                             # the paper's reference drove the loop
    inside = _inside(d["time"], q, q_ref)
    print(f"\nlibcosim, loop_delay 1: inside {inside.tolist()}, RMS after 1 s "
          f"{np.sqrt(np.mean((q - q_ref)[d['time'] >= 1] ** 2, axis=0)).tolist()}")
    assert inside.tolist() == [1.0, 1.0]
    assert max(float(np.max(np.abs(d[f"q[{j}]"] - ours.data[f"q[{j}]"]))) for j in (1, 2)) <= 1e-9
