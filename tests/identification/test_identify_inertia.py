"""``pcvg identify-inertia``: the mass matrix of a plant FMU at a pose from torque pulses (issue 10, item 2).

The plant is treated as a black box; the truth to compare with comes from plant_models' own dynamics.
The issue asks for the diagonal within 5 %; on our plants it comes within 1 %.
"""
import json

import numpy as np
import pytest

from pcvg_fmu.identification.inertia import inertia_from_pulses
from pcvg_fmu.identification.inertia_experiment import MULTIPLES, identify_inertia


def _true_two_link(pose):
    from plant_models.two_link import TwoLinkArm

    return np.array(TwoLinkArm(q0=pose).mass_matrix(pose))


def _true_elfin(pose):
    from plant_models.elfin3 import Elfin3Arm, Elfin3Params

    return np.array(Elfin3Arm(Elfin3Params.from_json(), q0=pose).mass_matrix(pose))   # rotors included


def test_the_estimate_recovers_a_known_matrix_despite_gravity_and_coulomb_offsets():
    rng = np.random.default_rng(3)
    a = rng.standard_normal((4, 4))
    m = a @ a.T + 4 * np.eye(4)
    minv, T = np.linalg.inv(m), 2e-3
    amps = np.array([[k * (5.0 + j) for k in MULTIPLES] for j in range(4)])
    gravity = rng.standard_normal(4)
    coulomb = rng.uniform(0.5, 3.0, 4)
    resp = np.empty((4, len(MULTIPLES), 4))
    for j in range(4):
        for k, amp in enumerate(amps[j]):
            tau = np.zeros(4)
            tau[j] = amp
            resp[j, k] = minv @ (tau - gravity - np.sign(amp) * coulomb) * T
    est = inertia_from_pulses(amps, resp, T)
    assert np.allclose(est["M"], m, rtol=1e-10) and np.allclose(est["b0"], 1 / np.diag(m), rtol=1e-10)
    with pytest.raises(ValueError, match="two pulses of each sign"):
        inertia_from_pulses(amps[:, :3], resp[:, :3], T)


@pytest.mark.parametrize("suffix", ["", "_fmi2"])
@pytest.mark.parametrize("pose", [None, (1.2, -0.7)])
def test_two_link_diagonal_within_one_percent(fmu_dir, suffix, pose):
    path = fmu_dir / f"TwoLinkArm{suffix}.fmu"
    if not path.exists():
        pytest.skip(f"{path.name} not built (no C compiler)")
    est = identify_inertia(path, pose)
    truth = _true_two_link(est["pose"])
    assert np.max(np.abs(est["M_diag"] / np.diag(truth) - 1)) < 0.01
    assert np.max(np.abs(est["M"] - truth)) < 0.01 * np.max(np.diag(truth))


@pytest.mark.parametrize("pose", [None, (0.3, -0.8, 1.2, 0.5, -0.7, 0.2)])
def test_elfin3_diagonal_within_one_percent_rotor_inertia_included(fmu_dir, pose):
    est = identify_inertia(fmu_dir / "Elfin3Arm.fmu", pose)
    truth = _true_elfin(est["pose"])
    assert np.max(np.abs(est["M_diag"] / np.diag(truth) - 1)) < 0.01


def test_cli_writes_b0_as_start_values_and_refuses_a_bad_pose(fmu_dir, tmp_path):
    out = tmp_path / "inertia.json"
    from tests.cli._run import run_cli

    cmd = ["identify-inertia", "--plant", str(fmu_dir / "TwoLinkArm.fmu"), "--out", str(out)]
    r = run_cli(cmd + ["--pose", "0.5,0.5"])
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    truth = _true_two_link(data["pose"])
    assert data["controller"]["b0[1]"] == pytest.approx(1 / truth[0, 0], rel=0.01)
    bad = run_cli(cmd + ["--pose", "0.5,0.5,0.5"])
    assert bad.returncode == 2 and "has 2 joints" in bad.stderr and "--pose has 3 (3 angles)" in bad.stderr
    bad = run_cli(cmd + ["--pulse", "-3"])
    assert bad.returncode == 2 and "--pulse" in bad.stderr
