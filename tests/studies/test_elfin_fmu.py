"""The Elfin3 studies through FMUs: equal to the pure-Python loop; the reference FMU equals the Python references."""
import dataclasses

import numpy as np
import pytest

from pcvg_fmu.fmi.master import Cosimulation
from pcvg_fmu.studies.elfin import elfin_case, elfin_controller_params, run_case_python
from pcvg_fmu.studies.elfin.study import cosimulate_elfin_case, table4_markdown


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
    from pcvg_fmu.references.cartesian import DEFAULT_START_POSE, CartesianSquareReference
    from pcvg_fmu.references.trajectories import CosineReference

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


@pytest.fixture(scope="module")
def cartesian_scores():
    """Cases 3-5 for the three controllers (pure-Python loop, the FMU one is equal: see above)."""
    from pcvg_fmu.studies.elfin import run_cases_python, score_case

    runs = run_cases_python((3, 4, 5))
    return {n: score_case(runs[n], elfin_case(n)) for n in (3, 4, 5)}


@pytest.mark.slow
@pytest.mark.parametrize("number", [3, 4, 5])
def test_cartesian_errors_are_ordered_as_in_table4(cartesian_scores, number):
    c = cartesian_scores[number]["controllers"]
    for key in ("Me_mm", "Ae_mm"):
        assert c["ppc_vgfeso"][key] < c["adrc"][key] < c["pid"][key], key


@pytest.mark.slow
def test_ppc_inside_the_funnel_in_case2_with_its_payload(fmu_dir):
    case = elfin_case(2)
    res = cosimulate_elfin_case(case, "ppc_vgfeso", fmu_dir=fmu_dir)
    from pcvg_fmu.studies.elfin import score_case

    scored = score_case({"ppc_vgfeso": res}, case)["controllers"]["ppc_vgfeso"]["joints"]
    for j in (1, 2):                      # joints 2 and 3 (0-based here)
        assert scored[j]["fraction_inside_bounds"] == 1.0 and scored[j]["fraction_saturated"] == 0.0
