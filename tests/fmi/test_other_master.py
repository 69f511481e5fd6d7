"""The pythonfmu controller FMUs in another FMI master: Open Simulation Platform's libcosim (via libcosimpy).

libcosim's fixed-step algorithm steps all simulators over [t, t + h] with the inputs of t (a parallel,
Jacobi-type order), so it must give exactly the result of our master in Jacobi order.  Both run through the
project's one libcosim driver, :func:`pcvg_fmu.fmi.engines.run` (libcosim in its own process).
"""
from pathlib import Path

import numpy as np
import pytest

from pcvg_fmu.fmi import engines
from pcvg_fmu.fmi.naming import fmu_file

STOP = 0.5
#: libcosim's integer-nanosecond clock gives the plant steps that differ from 1 ms in the last bit.
TOL = 1e-9


@pytest.mark.parametrize("controller", ["pid", "ppc_vgfeso"])
def test_libcosim_equals_our_master_in_jacobi_order(fmu_dir, controller):
    why = engines.unavailable("libcosim")
    if why:
        pytest.skip(why)
    fmus = {"controller": fmu_file(fmu_dir, controller, 2), "plant": Path(fmu_dir) / "TwoLinkArm.fmu"}
    osp = engines.run("libcosim", fmus, stop_time=STOP)
    ours = engines.run("pcvg", fmus, stop_time=STOP, order="jacobi")
    assert osp.columns() == ours.columns() and len(osp.data) == len(ours.data) == round(STOP / 1e-3)
    skip = {"ddq[1]", "ddq[2]"}            # libcosim reads the plant's feedthrough before the step's new torque
    diff = {c: float(np.max(np.abs(osp.data[c] - ours.data[c]))) for c in ours.columns() if c not in skip}
    print(f"{controller}: libcosim vs our master (Jacobi, {STOP} s): max |diff| {max(diff.values()):.3g}")
    assert max(diff.values()) <= TOL
    assert abs(ours.data["q[1]"][-1] - ours.data["q[1]"][0]) > 0.1      # the loop really moved the arm from q(0)
