"""The controller FMU in another FMI master: Open Simulation Platform's libcosim (via libcosimpy).

libcosim's fixed-step algorithm steps all simulators over [t, t + h] with the
inputs of t (a parallel, Jacobi-type order), so it must give exactly the
result of our master in Jacobi order.
"""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from pcvg_fmu.fmi.master import Cosimulation
from pcvg_fmu.references.trajectories import HoldReference

pytest.importorskip("libcosimpy")

STOP = 0.5


@pytest.mark.parametrize("controller", ["PcvgPid2", "PcvgPpcVgfeso2"])
def test_libcosim_equals_our_master_in_jacobi_order(fmu_dir, controller):
    r = subprocess.run([sys.executable, str(Path(__file__).with_name("osp_closed_loop.py")),
                        str(fmu_dir / f"{controller}.fmu"), str(fmu_dir / "TwoLinkArm.fmu"), "2", str(STOP)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    osp = json.loads([line for line in r.stdout.splitlines() if line.startswith("{")][-1])
    assert osp["time"] == pytest.approx(STOP)
    with Cosimulation(1e-3, order="jacobi") as sim:
        c = sim.add_fmu("controller", fmu_dir / f"{controller}.fmu")
        p = sim.add_fmu("plant", fmu_dir / "TwoLinkArm.fmu")
        for i in (1, 2):
            sim.connect(f"plant.q[{i}]", f"controller.q[{i}]")
            sim.connect(f"controller.tau[{i}]", f"plant.tau[{i}]")
        sim.set_reference(HoldReference([0.0, 0.0]), "controller")     # q_ref = 0, libcosim's start values
        sim.run(STOP)
        q = p.slave.getReal([p.vr["q[1]"], p.vr["q[2]"]])
        tau = c.slave.getReal([c.vr["tau[1]"], c.vr["tau[2]"]])
    assert q == pytest.approx(osp["q"], abs=1e-12)
    assert tau == pytest.approx(osp["tau"], abs=1e-9)
    assert abs(q[0] - 0.5) > 0.1                    # the loop really moved the arm from q(0) = 0.5
