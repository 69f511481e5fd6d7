"""`pcvg margin` (issue 11): the delay and gain margins of a controller's discrete loop.

* The linear model is the law as coded: the nonlinear controller with the nominal joint, started 1e-7 rad off
  at the funnel's end, settles with a loop delay just inside the small-signal margin and diverges just
  outside it.
* The predicted delay margin against the delay at which the paper's case first leaves its funnel: within a
  factor of 2 on at least three gain sets (slow).
* The warning for a parallel master: printed by ``pcvg margin``, ``pcvg simulate --order jacobi`` and in the FMU
  documentation when the margin is below one step, and not with ``loop_delay = 1``.
"""
import math
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pcvg_fmu.analysis import margins as M
from pcvg_fmu.studies.margin_check import check_against_simulation, paper_gain_sets
from pcvg_fmu.core.controllers import make_controller


def _paper(**kw):
    return replace(paper_gain_sets()["paper (Section 4)"], **kw)


def _nonlinear_run(params, delay_steps, start_error=1e-7, steps=4000, v0=M.OPERATING_VELOCITY):
    """The law as coded against the controller's nominal joint (no friction), frozen at the funnel's end."""
    n = params.n_joints
    c = make_controller("ppc_vgfeso", params)
    c.set_state(M._operating_state(c, "ppc_vgfeso", n, v0, [0.0] * n))
    b0 = np.array(params.b0)
    q, v, qref = np.full(n, start_error), np.full(n, v0), 0.0
    line = [np.zeros(n)] * delay_steps
    err = []
    for _ in range(steps):
        u = np.array(c.step(M.T_END, list(q), [qref] * n, [v0] * n, [0.0] * n))
        line.append(u)
        ua = line.pop(0)
        q, v, qref = q + 1e-3 * v + 0.5e-6 * b0 * ua, v + 1e-3 * b0 * ua, qref + v0 * 1e-3
        err.append(np.abs(q - qref).max())
    return err


def test_the_small_signal_margin_is_where_the_coded_law_turns_unstable():
    p = _paper(friction=None)
    small = min(m.small_signal_delay_margin_s for m in M.margins("ppc_vgfeso", p)) / p.sample_period
    assert 2.0 < small < 3.0                                  # 2.73 samples
    settled = _nonlinear_run(p, 2)
    grown = _nonlinear_run(p, 3)
    assert settled[-1] < 1e-12 and grown[-1] > 1e-3


def test_the_gain_margin_brackets_the_nominal_gain_and_matches_the_spectral_radius():
    p = _paper(friction=None)
    A, B, C, D, _ = M.linearise("ppc_vgfeso", p)
    blocks = M._joint_blocks(A, B, C, D, 2, 0)
    up, down = M.gain_margins(blocks, 1e-3, 0.0, p.b0[0], 0.0)
    assert down < 1.0 < up
    for k, stable in ((0.99 * up, True), (1.01 * up, False), (1.01 * down, True), (0.99 * down, False)):
        assert (M._radius(M.closed_loop(blocks, 1e-3, 0.0, k * p.b0[0], 0.0)) < 1.0) == stable


def test_loop_delay_one_widens_the_margin_past_one_step():
    plain = min(m.delay_margin_s for m in M.margins("ppc_vgfeso", _paper()))
    delayed = min(m.delay_margin_s for m in M.margins("ppc_vgfeso", _paper(loop_delay=1.0)))
    assert plain < 1e-3 < delayed
    assert M.parallel_master_warning(M.margins("ppc_vgfeso", _paper()), 1e-3) is not None
    assert M.parallel_master_warning(M.margins("ppc_vgfeso", _paper(loop_delay=1.0)), 1e-3, 1) is None


@pytest.mark.parametrize("kind", ["adrc", "pid"])
def test_the_baselines_have_margins_too(kind):
    from pcvg_fmu.core.controllers.registry import default_params

    rows = M.margins(kind, default_params(kind, 2), plant_b0=(0.5, 1.0))
    assert len(rows) == 2 and all(r.delay_margin_s > 1e-3 and r.gain_margin_down < 1 < r.gain_margin_up
                                  for r in rows)
    with pytest.raises(ValueError, match="plant_b0"):
        M.margins("pid", default_params("pid", 2))


@pytest.mark.slow
def test_predicted_delay_margins_against_simulation():
    rows = check_against_simulation(paper_gain_sets())
    for r in rows:
        print(f"\n{r['gain_set']:<26} predicted {r['predicted_ms']:.3f} ms, simulated {r['simulated_ms']:.3f} ms, "
              f"ratio {r['ratio']:.2f}")
    within = [r for r in rows if math.isfinite(r["ratio"]) and 0.5 <= r["ratio"] <= 2.0]
    assert len(within) >= 3


def _pcvg(*argv):
    from tests.cli._run import run_cli

    return run_cli(argv, timeout=300)


def test_the_command_warns_for_a_parallel_master_and_not_with_loop_delay_one():
    proc = _pcvg("margin")
    assert proc.returncode == 0, proc.stderr
    assert "delay margin" in proc.stdout and "warning: the delay margin of joint" in proc.stdout
    proc = _pcvg("margin", "--set", "loop_delay=1")
    assert proc.returncode == 0 and "warning" not in proc.stdout and "within the delay margin" in proc.stdout
    proc = _pcvg("margin", "--controller", "lqr")
    assert proc.returncode == 2 and "lqr" in proc.stderr


def test_fmu_documentation_and_simulate_carry_the_warning(fmu_dir, tmp_path):
    ctrl = Path(fmu_dir) / "PcvgPpcVgfeso2_fmi2.fmu"
    if not ctrl.exists():
        pytest.skip("no native FMUs")
    for fmu in (ctrl, Path(fmu_dir) / "PcvgPpcVgfeso2.fmu"):
        with zipfile.ZipFile(fmu) as zf:
            doc = zf.read("documentation/index.html").decode()
        assert "Stability margins of the start values" in doc and "WARNING: the delay margin" in doc
    args = ("simulate", "--order", "jacobi", "--controller", str(ctrl), "--plant",
            str(Path(fmu_dir) / "TwoLinkArm_fmi2.fmu"), "--stop-time", "0.1", "--quiet")
    proc = _pcvg(*args, "--out", str(tmp_path / "a.csv"))
    assert proc.returncode == 0 and "warning: the delay margin" in proc.stderr
    proc = _pcvg(*args, "--set", "controller.loop_delay=1", "--out", str(tmp_path / "b.csv"))
    assert proc.returncode == 0 and "warning" not in proc.stderr
