"""What the model descriptions say is true; one build path; the loop delay of a parallel master."""
import json
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from pcvg_fmu.fmi.build import ControllerSpec, ensure_fmus, fmu_specs
from pcvg_fmu.fmi.loops import LoopConfig, cosimulate_closed_loop
from pcvg_fmu.fmi.master import Cosimulation
from pcvg_fmu.references.trajectories import PaperTwoLinkReference

CONTROLLERS = ["PcvgPpcVgfeso2", "PcvgAdrc2", "PcvgPid2", "PcvgPpcVgfeso6"]


@pytest.mark.parametrize("name", CONTROLLERS)
def test_controller_outputs_have_no_direct_feedthrough(fmu_dir, name):
    """tau changes only in doStep, so no output depends on an input at the same communication point."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu_dir / f"{name}.fmu"))
    assert md.outputs
    for unknown in md.outputs:
        assert unknown.dependencies == [], (unknown.variable.name, [d.name for d in unknown.dependencies])


@pytest.mark.parametrize("name", CONTROLLERS)
def test_flags_are_booleans_and_rules_are_bounds(fmu_dir, name):
    from fmpy import read_model_description

    md = read_model_description(str(fmu_dir / f"{name}.fmu"))
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["saturated[1]"].type == "Boolean"
    if "PpcVgfeso" in name:
        assert by_name["inside[1]"].type == "Boolean"
        for p in ("mu0[1]", "rho1[1]", "k2[1]", "R[1]", "torque_limit[1]"):
            assert by_name[p].min is not None and float(by_name[p].min) == 0.0, p
        assert float(by_name["sample_period"].min) == 1e-5 and float(by_name["sample_period"].max) == 0.1
        assert float(by_name["b0[1]"].max) == 1e6
    with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as zf:
        assert "numpy" in zf.read("resources/requirements.txt").decode()
        doc = zf.read("documentation/index.html").decode()
    assert "Python 3" in doc and "numpy" in doc


def test_boolean_flags_reach_the_results(fmu_dir):
    res = cosimulate_closed_loop(LoopConfig(fmu_dir / "PcvgPpcVgfeso2.fmu", fmu_dir / "TwoLinkArm.fmu",
                                            PaperTwoLinkReference(), 0.2))
    inside = res.column("inside", 1)
    assert set(np.unique(inside)) <= {0.0, 1.0} and inside[50:].all()
    assert not res.column("saturated", 1).any()


def test_six_joint_fmus_start_with_the_elfin_gains_whichever_path_builds_them(tmp_path):
    from pcvg_fmu.studies.elfin.gains import elfin_controller_params

    built = ensure_fmus(tmp_path, kinds=("pid",), joints=(6,), plants=())
    assert [p.name for p in built] == ["PcvgPid6.fmu"]
    from fmpy import read_model_description

    starts = {v.name: float(v.start) for v in read_model_description(str(built[0])).modelVariables
              if v.causality == "parameter"}
    want = elfin_controller_params()["pid"]
    assert starts["kp[2]"] == pytest.approx(want.kp[1]) and starts["kd[3]"] == pytest.approx(want.kd[2])
    spec = [s for s in fmu_specs(joints=(6,), kinds=("pid",), plants=(), reference=False)]
    assert spec == [s for s in fmu_specs(joints=(6,), kinds=("pid",), plants=(), reference=False)]


def test_a_stale_fmu_is_rebuilt_and_a_current_one_is_not(tmp_path):
    assert len(ensure_fmus(tmp_path, kinds=("pid",), joints=(2,), plants=())) == 1
    assert ensure_fmus(tmp_path, kinds=("pid",), joints=(2,), plants=()) == []      # current: kept
    fmu = tmp_path / "PcvgPid2.fmu"
    with zipfile.ZipFile(fmu) as zf:                    # an FMU built from other sources
        items = [(i.filename, zf.read(i.filename)) for i in zf.infolist()]
    with zipfile.ZipFile(fmu, "w") as zf:
        for name, data in items:
            if name == "resources/pcvg_build.json":
                data = json.dumps({"digest": "00000000"}).encode()
            zf.writestr(name, data)
    assert [p.name for p in ensure_fmus(tmp_path, kinds=("pid",), joints=(2,), plants=())] == ["PcvgPid2.fmu"]
    fmu.write_bytes(b"not a zip")                       # a corrupt one too
    assert len(ensure_fmus(tmp_path, kinds=("pid",), joints=(2,), plants=())) == 1
    digest = ControllerSpec("pid", 2).digest
    with zipfile.ZipFile(fmu) as zf:
        assert json.loads(zf.read("resources/pcvg_build.json"))["digest"] == digest


def _plant_driven_by(fmu_dir, torques, duration):
    """The plant FMU alone, fed ``torques[k]`` at step k by a Python block; its q at every step."""
    n = len(torques)

    def feed(t, _inputs, k=[0]):
        value = torques[min(k[0], n - 1)]
        k[0] += 1
        return list(value)

    with Cosimulation(1e-3) as sim:
        sim.add_block("feed", feed, inputs=(), outputs=("tau[1]", "tau[2]"))     # steps before the plant
        sim.add_fmu("plant", fmu_dir / "TwoLinkArm.fmu")
        for i in (1, 2):
            sim.connect(f"feed.tau[{i}]", f"plant.tau[{i}]")
        sim.record(["plant.q[1]", "plant.q[2]"])
        data = sim.run(duration)
    return np.column_stack([data["plant.q[1]"], data["plant.q[2]"]])


def test_jacobi_order_delays_the_torque_by_exactly_one_step(fmu_dir):
    duration = 0.3
    jac = cosimulate_closed_loop(LoopConfig(fmu_dir / "PcvgPpcVgfeso2.fmu", fmu_dir / "TwoLinkArm.fmu",
                                            PaperTwoLinkReference(), duration, order="jacobi"))
    tau = jac.column("tau")                          # the torque the controller computed at each step
    q = jac.column("q")
    delayed = np.vstack([[0.0, 0.0], tau[:-1]])      # what a one-step delay hands the plant
    assert np.array_equal(_plant_driven_by(fmu_dir, delayed, duration), q)
    undelayed = _plant_driven_by(fmu_dir, tau, duration)
    assert np.max(np.abs(undelayed - q)) > 1e-7      # the same torques without the delay: another motion


@pytest.mark.slow
def test_every_fmu_instantiates_100_times_in_one_plain_fmpy_process(fmu_dir):
    """No help from our master: fmpy.simulate_fmu in a loop, in a fresh process that does what the docs ask of
    every Python host of pythonfmu FMUs (pcvg_fmu.fmi.pythonfmu_exit.install(): pythonfmu 0.7 releases its
    interpreter guard twice at exit, which aborts a host now and then, depending on the heap)."""
    names = ["PcvgPpcVgfeso2", "PcvgAdrc2", "PcvgPid2", "PcvgPpcVgfeso6", "TwoLinkArm", "Elfin3Arm",
             "PcvgElfinReference"]
    code = ("import os, sys, zipfile, fmpy\n"
            "from pcvg_fmu.fmi.pythonfmu_exit import install\n"
            "install()\n"
            "counts = []\n"
            "for path in sys.argv[1:]:\n"
            "    for k in range(100):\n"
            "        fmpy.simulate_fmu(path, stop_time=0.002, output_interval=1e-3)\n"
            "        if k in (0, 99):\n"
            "            with zipfile.ZipFile(path) as zf:\n"
            "                module = zf.read('resources/slavemodule.txt').decode().strip()\n"
            "            ns = sys.modules[module].__dict__\n"
            "            counts.append(sys.getrefcount(ns))\n"
            "print('done', counts[0::2] == counts[1::2])\n")
    run = subprocess.run([sys.executable, "-c", code, *(str(fmu_dir / f"{n}.fmu") for n in names)],
                         capture_output=True, text=True, timeout=900)
    # exit 0, and the entry module's namespace holds as many references after 100 runs as after 1:
    # the workaround balances pythonfmu's release exactly (neither a crash nor a leak)
    assert run.returncode == 0 and run.stdout.strip() == "done True", (run.stdout, run.stderr[-2000:])


def test_baked_start_values_survive_a_host_that_removes_each_extraction(fmu_dir):
    """fmpy reuses the imported bundle after it removes the folder the bundle first came from."""
    from pcvg_fmu.studies.elfin.gains import elfin_controller_params

    code = ("import shutil, sys, tempfile\n"
            "from fmpy import extract, read_model_description\n"
            "from fmpy.fmi2 import FMU2Slave\n"
            "path = sys.argv[1]\n"
            "md = read_model_description(path)\n"
            "vr = {v.name: v.valueReference for v in md.modelVariables}\n"
            "for k in range(3):\n"
            "    d = extract(path, unzipdir=tempfile.mkdtemp())\n"
            "    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,\n"
            "                  instanceName=f'i{k}')\n"
            "    s.instantiate()\n"
            "    print(repr(s.getReal([vr['kp[2]']])[0]))\n"
            "    s.freeInstance()\n"
            "    shutil.rmtree(d)\n")
    run = subprocess.run([sys.executable, "-c", code, str(fmu_dir / "PcvgPid6.fmu")], capture_output=True,
                         text=True, timeout=120)
    # The property is the three values.  (The exit code is not asserted: a process that ran pythonfmu FMUs
    # can still abort at interpreter exit after its work, the known defect of issue 8; see tests/conftest.py.)
    want = elfin_controller_params()["pid"].kp[1]
    assert [float(x) for x in run.stdout.split()] == [want] * 3, run.stderr[-2000:]
