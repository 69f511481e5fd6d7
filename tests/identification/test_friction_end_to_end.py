"""Section 5.2 end to end on a plant FMU: experiment, identification, the controller with the identified model."""
import json

import numpy as np
import pytest

pytestmark = pytest.mark.slow       # experiments on plant FMUs and fits: the long end-to-end runs

from pcvg_fmu.cli import main
from pcvg_fmu.fmi.build import friction_start_values
from pcvg_fmu.fmi.loops import LoopConfig, cosimulate_closed_loop
from pcvg_fmu.core.friction import FrictionModel
from pcvg_fmu.core.params import PAPER_TRUE_FRICTION, flat_params, paper_ppc_params
from pcvg_fmu.references.trajectories import PaperTwoLinkReference

#: Quiet plant for the experiment: no disturbance, no payload step.
QUIET = {"disturbance_amplitude[1,1]": 0.0, "disturbance_amplitude[1,2]": 0.0, "disturbance_amplitude[2,2]": 0.0,
         "payload_step_time": 1e9}
SPEEDS = ["0.003", "0.008", "0.02", "0.06", "0.15", "0.4", "1.0"]


@pytest.fixture(scope="module")
def identified(fmu_dir, tmp_path_factory):
    """`pcvg experiment friction` on the two-link plant's joint 2, then `pcvg identify-friction`."""
    d = tmp_path_factory.mktemp("friction")
    values = d / "plant.json"
    values.write_text(json.dumps({"plant": QUIET}))
    csv = d / "joint2.csv"
    assert main(["experiment", "friction", "--plant", str(fmu_dir / "TwoLinkArm.fmu"), "--joint", "2",
                 "--velocities", *SPEEDS, "--hold", "1.0", "--min-span", "0.01", "--start-values", str(values),
                 "--out", str(csv), "--quiet"]) == 0
    out = d / "params.json"
    assert main(["identify-friction", str(csv), "--out", str(out)]) == 0
    return out


def test_identified_curve_matches_the_plant_friction(identified):
    fit = FrictionModel.load(identified)
    true = FrictionModel([PAPER_TRUE_FRICTION])
    v = np.linspace(-1.0, 1.0, 4001)[:, None]
    v = v[np.abs(v[:, 0]) >= 0.003]                 # the tested range
    rms = np.sqrt(np.mean((fit(v) - true(v)) ** 2))
    assert rms < 0.05 * np.max(np.abs(true(v)))
    assert identified.with_suffix(".png").stat().st_size > 10_000


def test_controller_with_identified_friction_tracks_at_least_as_well(identified, fmu_dir):
    nominal = flat_params(paper_ppc_params())
    with_fit = dict(nominal)
    with_fit.update(friction_start_values(identified, 2, joint=2))
    runs = {}
    for name, values in (("nominal", nominal), ("identified", with_fit)):
        res = cosimulate_closed_loop(LoopConfig(fmu_dir / "PcvgPpcVgfeso2.fmu", fmu_dir / "TwoLinkArm.fmu",
                                                PaperTwoLinkReference(), 4.0, controller_params=values))
        t = res.data["time"]
        e = res.column("q", 2) - res.column("q_ref", 2)
        runs[name] = np.sqrt(np.mean(e[t >= 1.0] ** 2))
    assert runs["identified"] < runs["nominal"]


def test_build_bakes_friction_into_the_start_values(identified, tmp_path):
    from fmpy import read_model_description

    from pcvg_fmu.fmi.build import build_all

    build_all(tmp_path, joints=(2,), kinds=("ppc_vgfeso",), plants=False, friction=str(identified), friction_joint=2)
    md = read_model_description(str(tmp_path / "PcvgPpcVgfeso2.fmu"))
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    fit = FrictionModel.load(identified).rows()[0]
    assert start["friction_g1[2]"] == pytest.approx(fit[0]) and start["friction_g6[2]"] == pytest.approx(fit[5])
    assert start["friction_g1[1]"] == pytest.approx(0.4)           # joint 1 keeps the nominal model


def test_one_joint_file_needs_its_joint(identified):
    with pytest.raises(ValueError, match="say which joint"):
        friction_start_values(identified, 2)


def test_cli_rejects_bad_data_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q\n0,0\n0.001,0\n")
    out = tmp_path / "params.json"
    assert main(["identify-friction", str(bad), "--out", str(out)]) == 2
    assert not out.exists() and not out.with_suffix(".png").exists()


def test_experiment_and_identification_on_the_six_joint_plant(fmu_dir, tmp_path):
    """The procedure on the Elfin3 plant FMU's joint 2 (gravity-loaded, the others holding)."""
    from pcvg_fmu.identification.friction_experiment import FrictionExperiment, run_friction_experiment
    from pcvg_fmu.identification import identify_friction

    csv = tmp_path / "elfin_j2.csv"
    exp = FrictionExperiment(velocities=tuple(np.geomspace(0.005, 1.0, 6)), hold=1.0, min_span=0.01)
    run_friction_experiment(fmu_dir / "Elfin3Arm.fmu", 2, exp, csv)
    result = identify_friction(csv, tmp_path / "p.json", png=tmp_path / "p.png")
    # the plant's true joint-2 friction (plant_models.elfin3 default: s, a, b, c, k, d)
    true = FrictionModel([[0.5, 150.0, 10.0, 2.5, 150.0, 2.0]])
    v = np.linspace(-1.0, 1.0, 2001)[:, None]
    v = v[np.abs(v[:, 0]) >= 0.005]
    rms = np.sqrt(np.mean((FrictionModel([result.gamma])(v) - true(v)) ** 2))
    assert rms < 0.05 * np.max(np.abs(true(v)))
