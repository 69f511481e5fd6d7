"""The FMUs through fmpy: equal to the pure-Python loop, sampling, instances, state, validation, bad input."""
import json
import math
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from pcvg_fmu.core.controllers import make_controller
from pcvg_fmu.fmi.master import Cosimulation, CosimError
from pcvg_fmu.fmi.loops import LoopConfig, cosimulate_closed_loop
from pcvg_fmu.core.params import paper_adrc_params, paper_ppc_params
from pcvg_fmu.studies.scenarios import PaperTwoLinkCase
from pcvg_fmu.references.trajectories import PaperTwoLinkReference

CASE = PaperTwoLinkCase()
ALL_FMUS = ["PcvgPpcVgfeso2", "PcvgAdrc2", "PcvgPid2", "PcvgPpcVgfeso6", "PcvgAdrc6", "PcvgPid6", "TwoLinkArm",
            "Elfin3Arm", "PcvgElfinReference"]


def _loop(fmu_dir, controller="PcvgPpcVgfeso2", duration=1.0, step=1e-3, **kw):
    progress = kw.pop("progress", None)
    return cosimulate_closed_loop(LoopConfig(fmu_dir / f"{controller}.fmu", fmu_dir / "TwoLinkArm.fmu",
                                             PaperTwoLinkReference(), duration, step, **kw), progress)


@pytest.fixture(scope="module")
def demo(fmu_dir, tmp_path_factory):
    """`pcvg demo` through the command line, into a temporary folder."""
    from pcvg_fmu.cli import main

    out = tmp_path_factory.mktemp("demo")
    assert main(["demo", "--out", str(out), "--fmu-dir", str(fmu_dir), "--quiet"]) == 0
    return out


@pytest.mark.slow
def test_demo_equals_the_pure_python_loop(demo, python_study):
    results, metrics = python_study
    fmu_metrics = json.loads((demo / "metrics.json").read_text())
    assert fmu_metrics["controllers"] == json.loads(json.dumps(metrics["controllers"]))
    for name, res in results.items():
        data = np.genfromtxt(demo / f"timeseries_{name}.csv", delimiter=",", names=True, deletechars="")
        for j in (1, 2):
            assert np.max(np.abs(data[f"q[{j}]"] - res.data[f"q[{j}]"])) < 1e-9
            assert np.max(np.abs(data[f"tau[{j}]"] - res.data[f"tau[{j}]"])) < 1e-9


@pytest.mark.slow
def test_demo_writes_figures_and_table(demo):
    for f in ("fig2_errors_in_funnel.png", "fig3_observer_errors.png", "fig4_torques.png", "table.txt"):
        assert (demo / f).stat().st_size > 1000 or f == "table.txt"
    assert "ppc_vgfeso" in (demo / "table.txt").read_text()


@pytest.mark.parametrize("step", [5e-4, 2.5e-4])
def test_torque_does_not_depend_on_the_communication_step(fmu_dir, step):
    ref = _loop(fmu_dir, duration=0.5)
    fine = _loop(fmu_dir, duration=0.5, step=step)
    every = int(round(1e-3 / step))
    tau_fine = fine.column("tau")[::every]
    assert tau_fine.shape == ref.column("tau").shape
    assert np.max(np.abs(tau_fine - ref.column("tau"))) < 1e-9
    assert np.max(np.abs(fine.column("q")[::every] - ref.column("q"))) < 1e-9


def test_jacobi_order_adds_one_step_of_delay(fmu_dir):
    gs = _loop(fmu_dir, duration=0.3)
    jac = _loop(fmu_dir, duration=0.3, order="jacobi")
    assert np.max(np.abs(jac.column("q") - gs.column("q"))) > 1e-6


def test_two_instances_of_one_fmu_and_two_different_fmus(fmu_dir):
    """Each instance keeps its own state and each FMU runs its own code (checked against the Python cores)."""
    q = [[0.5 - 0.01 * k, 0.3 + 0.02 * k] for k in range(50)]
    with Cosimulation(1e-3) as sim:
        sim.add_fmu("a", fmu_dir / "PcvgPpcVgfeso2.fmu")
        sim.add_fmu("b", fmu_dir / "PcvgPpcVgfeso2.fmu", {"k2[1]": 10.0, "k2[2]": 10.0})
        sim.add_fmu("c", fmu_dir / "PcvgAdrc2.fmu")
        sim.add_fmu("plant", fmu_dir / "TwoLinkArm.fmu")
        sim.initialize()
        measured = dict(observer_start=1.0)         # the FMUs' start value: the observer starts at q(0)
        cores = {"a": make_controller("ppc_vgfeso", paper_ppc_params(**measured)),
                 "b": make_controller("ppc_vgfeso", paper_ppc_params(k2=10.0, **measured)),
                 "c": make_controller("adrc", paper_adrc_params(**measured))}
        ref = PaperTwoLinkReference()
        for k, qk in enumerate(q):
            t = k * 1e-3
            qr, dqr, ddqr = ref.evaluate(t)
            for name, core in cores.items():
                inst = sim.fmus[name]
                vrs = [inst.vr[f"{b}[{i}]"] for b in ("q", "q_ref", "dq_ref", "ddq_ref") for i in (1, 2)]
                inst.slave.setReal(vrs, qk + qr + dqr + ddqr)
                inst.slave.doStep(t, 1e-3)
                tau = inst.slave.getReal([inst.vr["tau[1]"], inst.vr["tau[2]"]])
                assert tau == pytest.approx(core.step(t, qk, qr, dqr, ddqr), abs=1e-12), (name, k)
            plant = sim.fmus["plant"]
            plant.slave.doStep(t, 1e-3)
        a, b = (sim.fmus[n].slave.getReal([sim.fmus[n].vr["tau[1]"]])[0] for n in ("a", "b"))
        assert a != b


def test_set_fmu_state_rolls_back(fmu_dir):
    with Cosimulation(1e-3) as sim:
        sim.add_fmu("controller", fmu_dir / "PcvgPpcVgfeso2.fmu")
        sim.add_fmu("plant", fmu_dir / "TwoLinkArm.fmu")
        for i in (1, 2):
            sim.connect(f"plant.q[{i}]", f"controller.q[{i}]")
            sim.connect(f"controller.tau[{i}]", f"plant.tau[{i}]")
        sim.set_reference(PaperTwoLinkReference(), "controller")
        sim.record(["plant.q[1]", "plant.q[2]", "controller.tau[1]", "controller.x3_hat[2]"])
        sim.run(2.0)
        saved = sim.get_state()
        first = sim.run(4.0)
        sim.set_state(saved)
        again = sim.run(4.0)
        sim.free_state(saved)
    assert first.dtype == again.dtype
    for name in first.dtype.names:
        assert np.array_equal(first[name], again[name]), name


def test_every_fmu_passes_fmpy_validate(fmu_dir):
    from fmpy.validation import validate_fmu

    for name in ALL_FMUS:
        assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == [], name


def zf_text(path, member):
    with zipfile.ZipFile(path) as zf:
        return zf.read(member).decode()


def test_units_descriptions_documentation_and_capabilities(fmu_dir):
    from fmpy import read_model_description

    for name in ALL_FMUS:
        path = fmu_dir / f"{name}.fmu"
        md = read_model_description(str(path))
        for v in md.modelVariables:
            assert v.description, (name, v.name)
            assert (v.unit is not None) == (v.type == "Real"), (name, v.name, v.type)
        flags = [v for v in md.modelVariables if v.name.partition("[")[0] in ("inside", "saturated")]
        assert name.startswith("Pcvg") == bool(flags) or name == "PcvgElfinReference", name
        assert all(v.type == "Boolean" for v in flags), name
        assert md.defaultExperiment is not None and float(md.defaultExperiment.stepSize) == 1e-3
        assert "Python 3" in zf_text(path, "documentation/index.html") and "numpy" in zf_text(path, "resources/requirements.txt")
        cs = md.coSimulation
        assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and cs.canHandleVariableCommunicationStepSize
        assert not cs.canInterpolateInputs
        with zipfile.ZipFile(path) as zf:
            doc = zf.read("documentation/index.html").decode()
        assert "Equations" in doc and all(v.name in doc for v in md.modelVariables[:5])


def test_start_values_are_the_paper_case(fmu_dir):
    from fmpy import read_model_description

    md = read_model_description(str(fmu_dir / "PcvgPpcVgfeso2.fmu"))
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    assert start["mu0[1]"] == 0.51 and start["k2[2]"] == 40.0 and start["b0[1]"] == 0.5 and start["b0[2]"] == 1.0
    assert start["friction_g2[1]"] == 1000.0 and start["friction_g1[1]"] == pytest.approx(0.4)
    assert start["torque_limit[1]"] == 300.0 and start["sample_period"] == 1e-3
    assert start["observer_start"] == 1.0              # not the paper's start: absolute angles work
    from pcvg_fmu.studies.elfin.gains import elfin_controller_params
    from pcvg_fmu.core.params import flat_params

    for kind, name in (("ppc_vgfeso", "PcvgPpcVgfeso6"), ("adrc", "PcvgAdrc6"), ("pid", "PcvgPid6")):
        md = read_model_description(str(fmu_dir / f"{name}.fmu"))
        start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
        expected = flat_params(elfin_controller_params()[kind])
        if "observer_start" in expected:
            assert start["observer_start"] == 1.0, name      # every FMU starts its observer at q(0)
            expected["observer_start"] = 1.0
        assert start == pytest.approx(expected, rel=1e-15), name
    md = read_model_description(str(fmu_dir / "TwoLinkArm.fmu"))
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    assert start["m2"] == 2.0 and start["m2_after_step"] == 6.0 and start["q0[1]"] == 0.5


def test_plant_fmu_alone_falls_under_gravity(fmu_dir, tmp_path):
    """`fmpy simulate` on the plant FMU alone (in its own process, as a user would run it)."""
    out = tmp_path / "plant.csv"
    r = subprocess.run([sys.executable, "-m", "fmpy.cli", "simulate", str(fmu_dir / "TwoLinkArm.fmu"),
                        "--stop-time", "0.5", "--output-file", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    res = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    assert res["q[1]"][0] == 0.5 and res["q[1]"][-1] < 0.3          # the arm falls
    assert np.all(np.isfinite(res["q[2]"])) and res["time"][-1] == pytest.approx(0.5)


@pytest.mark.parametrize("params, match", [
    ({"mu_inf[2]": 0.9}, r"mu_inf\[2\] = 0.9: must be < mu0\[2\]"),
    ({"sample_period": 0.0}, r"sample_period = 0.0: must be >= 1e-05 and <= 0.1 s"),
    ({"b0[1]": 0.0}, r"b0\[1\] = 0.0: must be > 0"),
])
def test_invalid_parameter_fails_initialisation_with_its_name(fmu_dir, params, match):
    with Cosimulation(1e-3) as sim:
        sim.add_fmu("controller", fmu_dir / "PcvgPpcVgfeso2.fmu", params)
        with pytest.raises(CosimError, match=match) as info:
            sim.initialize()
    assert info.value.status > 1 and info.value.function == "exitInitializationMode"


def test_invalid_plant_parameter(fmu_dir):
    with Cosimulation(1e-3) as sim:
        sim.add_fmu("plant", fmu_dir / "TwoLinkArm.fmu", {"m1": -4.0})
        with pytest.raises(CosimError, match=r"m1 = -4.0: must be > 0 and <= 1000"):
            sim.initialize()


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_input_is_refused_without_nan_output(fmu_dir, bad):
    with Cosimulation(1e-3) as sim:
        c = sim.add_fmu("controller", fmu_dir / "PcvgPpcVgfeso2.fmu")
        sim.initialize()
        c.slave.setReal([c.vr["q[1]"]], [0.1])
        c.slave.doStep(0.0, 1e-3)
        before = c.slave.getReal([c.vr["tau[1]"], c.vr["tau[2]"]])
        c.slave.setReal([c.vr["q_ref[2]"]], [bad])
        with pytest.raises(CosimError, match=r"input q_ref\[2\] = (nan|inf) at t = 0.001 s: inputs must be finite"):
            sim._call(c, "doStep", 1e-3, 1e-3)
        after = c.slave.getReal([c.vr["tau[1]"], c.vr["tau[2]"]])
    assert after == before and all(math.isfinite(v) for v in after)


def _pcvg(*args, cwd):
    from tests.cli._run import run_cli

    return run_cli(args, cwd=cwd)


def test_cli_simulate_writes_a_result(fmu_dir, tmp_path):
    out = tmp_path / "run.csv"
    r = _pcvg("simulate", "--controller", str(fmu_dir / "PcvgPid2.fmu"), "--plant", str(fmu_dir / "TwoLinkArm.fmu"),
              "--stop-time", "0.2", "--set", "controller.kp[1]=4000", "--out", str(out), "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    assert len(data) == 200 and "tau[1]" in data.dtype.names


def test_cli_reports_an_invalid_parameter_and_exits_non_zero(fmu_dir, tmp_path):
    out = tmp_path / "run.csv"
    r = _pcvg("simulate", "--controller", str(fmu_dir / "PcvgPpcVgfeso2.fmu"), "--plant",
              str(fmu_dir / "TwoLinkArm.fmu"), "--set", "controller.rho1[1]=-1", "--out", str(out), "--quiet",
              cwd=tmp_path)
    assert r.returncode == 2                # an input error, refused before the run (issue 19)
    assert "rho1[1] = -1.0: must be > 0" in r.stderr
    assert not out.exists() and not list(tmp_path.glob("*.csv"))


def test_cli_keeps_the_rows_before_a_failure_and_says_so(fmu_dir, tmp_path):
    out = tmp_path / "run.csv"
    r = _pcvg("simulate", "--controller", str(fmu_dir / "PcvgPpcVgfeso2.fmu"), "--plant",
              str(fmu_dir / "TwoLinkArm.fmu"), "--reference", "0 if t < 0.2 else 1e309 - 1e309",
              "--stop-time", "1", "--out", str(out), "--quiet", cwd=tmp_path)
    assert r.returncode == 1
    assert "inputs must be finite" in r.stderr and "run.incomplete.csv" in r.stderr
    assert not out.exists()
    partial = np.genfromtxt(tmp_path / "run.incomplete.csv", delimiter=",", names=True, deletechars="")
    assert len(partial) == 200


def test_cli_simulate_with_a_reference_fmu(fmu_dir, tmp_path):
    """The six-joint PPC-VGFESO FMU on the Elfin3 plant FMU, driven by the reference FMU (Case 1's cosine)."""
    out = tmp_path / "elfin.csv"
    r = _pcvg("simulate", "--controller", str(fmu_dir / "PcvgPpcVgfeso6.fmu"), "--plant", str(fmu_dir / "Elfin3Arm.fmu"),
              "--reference", str(fmu_dir / "PcvgElfinReference.fmu"), "--set", "reference.trajectory=1",
              "--set", "controller.b0[2]=1.354", "--stop-time", "0.3", "--out", str(out), "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    assert len(data) == 300 and "q_ref[2]" in data.dtype.names
    assert data["q_ref[2]"][0] == pytest.approx(-math.pi / 12) and data["q_ref[2]"][-1] > data["q_ref[2]"][0]
