"""Section 4 of the paper, reproduced in pure Python: the claims as assertions."""
import json

import numpy as np
import pytest

from pcvg_fmu.analysis.theorem1 import lyapunov_matrix, theorem1_diagnostic
from pcvg_fmu.core.params import paper_ppc_params
from pcvg_fmu.studies.paper_2link import write_outputs
from pcvg_fmu.studies.scenarios import PaperTwoLinkCase

CASE = PaperTwoLinkCase()


@pytest.fixture(scope="module")
def study(python_study):
    return python_study


def test_ppc_vgfeso_stays_in_the_funnel_and_never_saturates(study):
    _, metrics = study
    for j in metrics["controllers"]["ppc_vgfeso"]["joints"]:
        assert j["fraction_inside_bounds"] == 1.0
        assert j["first_violation_time"] is None
        assert j["fraction_saturated"] == 0.0


def test_the_funnel_covers_the_payload_step(study):
    results, _ = study
    t = results["ppc_vgfeso"].data["time"]
    assert t[-1] == pytest.approx(10.0 - 1e-3) and np.any(np.isclose(t, 3.0))
    e = results["ppc_vgfeso"].column("e")
    upper = results["ppc_vgfeso"].column("e_upper")
    after = (t > 3.0) & (t < 3.5)
    assert np.all(np.abs(e[after]) < upper[after])


@pytest.mark.parametrize("name", ["adrc", "pid"])
def test_baselines_leave_the_funnel(study, name):
    _, metrics = study
    for j in metrics["controllers"][name]["joints"]:
        assert j["fraction_inside_bounds"] < 1.0
        assert j["first_violation_time"] is not None


def test_ppc_has_the_smallest_steady_error(study):
    _, metrics = study
    c = metrics["controllers"]
    for j in range(2):
        ppc = c["ppc_vgfeso"]["joints"][j]["rms_error_1_10"]
        assert ppc < c["adrc"]["joints"][j]["rms_error_1_10"] and ppc < c["pid"]["joints"][j]["rms_error_1_10"]


def test_vgfeso_removes_the_startup_peaking(study):
    _, metrics = study
    obs = metrics["observer_comparison"]
    for vg, le in zip(obs["vgfeso_peak_abs_x3_hat_0_0.5"], obs["leso_peak_abs_x3_hat_0_0.5"]):
        assert le >= 10 * vg
        assert le > 1000          # the paper's "about 1900"


def test_friction_model_improves_the_estimate_after_startup(study):
    _, metrics = study
    obs = metrics["observer_comparison"]
    for vg, le in zip(obs["vgfeso_rms_estimation_error_1_10"], obs["leso_rms_estimation_error_1_10"]):
        assert vg < le


def test_outputs_written(study, tmp_path):
    results, metrics = study
    written = write_outputs(results, metrics, CASE, tmp_path)
    names = {p.name for p in written}
    assert {"metrics.json", "timeseries_ppc_vgfeso.csv", "fig2_errors_in_funnel.png",
            "fig3_observer_errors.png", "fig4_torques.png", "table.txt"} <= names
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["scenario"] == "paper-2link"
    assert set(m["controllers"]) == {"ppc_vgfeso", "adrc", "pid"}
    keys = {"max_abs_error_0_0.5", "max_abs_error_0.5_3", "max_abs_error_3_10", "rms_error_1_10",
            "fraction_inside_bounds", "first_violation_time", "max_abs_torque", "fraction_saturated",
            "peak_abs_x3_hat_0_0.5"}
    assert set(m["controllers"]["pid"]["joints"][0]) == keys
    header = (tmp_path / "timeseries_ppc_vgfeso.csv").read_text().splitlines()[0]
    for col in ("time", '"q[1]"', '"q_ref[2]"', '"e[1]"', '"bound_upper[1]"', '"tau[2]"', '"x3_hat[1]"', '"f[2]"'):
        assert col in header.split(",")
    assert not list(tmp_path.glob("*.partial*"))


def test_theorem1_diagnostic():
    P = lyapunov_matrix()
    A = np.array([[-3.0, 1, 0], [-3, 0, 1], [-1, 0, 0]])
    assert np.allclose(A.T @ P + P @ A, -np.eye(3))
    assert np.all(np.linalg.eigvalsh(P) > 0)
    d = theorem1_diagnostic(paper_ppc_params())
    assert d["P_norm"] == pytest.approx(4.337, abs=1e-3)
    assert d["c"][0] == pytest.approx(0.8 * (0.5 * 940 + 2500 + 3))
    assert d["bound"][0] == pytest.approx(4 * d["c"][0] * d["P_norm"])
    assert d["satisfied"] == [False, False]       # the sufficient condition is far from met at omegaT = 120


@pytest.mark.parametrize("name", ["adrc", "pid"])
def test_baselines_hit_the_actuator_limits(study, name):
    """Section 4: 'the actuators in PID and ADRC may operate at the upper/lower saturation limits'."""
    _, metrics = study
    joints = metrics["controllers"][name]["joints"]
    assert max(j["fraction_saturated"] for j in joints) > 0.0
    assert joints[0]["max_abs_torque"] == pytest.approx(300.0)
