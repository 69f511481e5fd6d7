"""The Elfin3 studies through FMUs: equal to the pure-Python loop; the reference FMU equals the Python references."""
import dataclasses

import numpy as np
import pytest

from pcvg_fmu.cosim import Cosimulation
from pcvg_fmu.elfin import elfin_case, elfin_controller_params, run_case_python
from pcvg_fmu.elfin_study import cosimulate_elfin_case, table4_markdown


@pytest.mark.parametrize("number, kind", [(2, "ppc_vgfeso"), (3, "adrc")])
def test_fmu_run_equals_the_python_run(fmu_dir, number, kind):
    case = dataclasses.replace(elfin_case(number), duration=1.5)
    params = elfin_controller_params()[kind]
    fmu = cosimulate_elfin_case(case, kind, params, fmu_dir)
    py = run_case_python(case, kind, params)
    assert len(fmu.data) == len(py.data)
    for base in ("q", "q_ref", "tau"):
        assert np.max(np.abs(fmu.column(base) - py.column(base))) < 1e-9, base
    if case.cartesian:
        for c in ("x", "y", "z", "x_d"):
            assert np.max(np.abs(fmu.data[c] - py.data[c])) < 1e-9, c


@pytest.mark.parametrize("trajectory", [1, 3])
def test_reference_fmu_equals_the_python_reference(fmu_dir, trajectory):
    from pcvg_fmu.cartesian import DEFAULT_START_POSE, CartesianSquareReference
    from pcvg_fmu.trajectories import CosineReference

    amplitude = [0.0, 0.0873, 0.0873, 0.0, 0.0, 0.0]
    ref = (CosineReference(list(DEFAULT_START_POSE), amplitude) if trajectory == 1
           else CartesianSquareReference.case(3))
    with Cosimulation(1e-3) as sim:
        sim.add_fmu("ref", fmu_dir / "PcvgElfinReference.fmu", {"trajectory": float(trajectory)})
        sim.record(["ref.*"])
        data = sim.run(2.0)
    for k in range(0, len(data), 97):
        t = data["time"][k]
        q, dq, ddq = ref.evaluate(t)
        for i in range(6):
            assert data[f"ref.q_ref[{i + 1}]"][k] == pytest.approx(q[i], abs=1e-12)
            assert data[f"ref.dq_ref[{i + 1}]"][k] == pytest.approx(dq[i], abs=1e-9)
            assert data[f"ref.ddq_ref[{i + 1}]"][k] == pytest.approx(ddq[i], abs=1e-7)
        if trajectory == 3:
            assert [data[f"ref.{a}_d"][k] for a in "xyz"] == pytest.approx(ref.cartesian(t), abs=1e-12)


def test_table4_layout():
    cart = {f"case{n}": {c: {"Me_mm": 1.0 + i, "Ae_mm": 0.5 + i} for i, c in enumerate(("ppc_vgfeso", "adrc", "pid"))}
            for n in (3, 4, 5)}
    md = table4_markdown(cart)
    assert "| Me (mm), paper | 1.3109 | 1.0259 | 0.5168 |" in md
    assert "0.333 (0.39)" in md          # ppc 1.0 / pid 3.0, paper 0.5168 / 1.3109
