"""Issue 11, item 5: the Elfin3 Cartesian study under the plant FMU's real-drive preset.

* The preset is read from the plant FMU (``resources/drive_presets.json``), as any tool could.
* The real drive's gains are pcvg tune results, admissible in every scenario, with the drive's measurement
  latency as every law's loop_delay, and the study uses exactly those values.
* Table 4 then has the real drive's rows and PPC-VGFESO / PID ratios beside the ideal drive's and the paper's.
* Case 3 under the preset: the encoders' errors stay inside the funnel, and the end point's error is of the
  paper's order (tenths of a mm to mm), dominated by what the motor-side encoders cannot see: the gears'
  deflection.
"""
import json
import zipfile

import numpy as np
import pytest

from pcvg_fmu.fmi.drive import PRESETS_FILE, drive_preset, drive_presets
from pcvg_fmu.io import InputError
from pcvg_fmu.studies.elfin import CONTROLLER_ORDER, elfin_case
from pcvg_fmu.studies.elfin.gains import GAINS_FILES, elfin_controller_params


def _plant(fmu_dir):
    plant = fmu_dir / "Elfin3Arm_fmi2.fmu"
    if not plant.exists():
        pytest.skip("no native FMUs (no C compiler when they were built)")
    return plant


def test_presets_are_read_from_the_plant_fmu(fmu_dir, tmp_path):
    for name in ("Elfin3Arm.fmu", "TwoLinkArm.fmu"):
        presets = drive_presets(fmu_dir / name)
        assert presets["ideal"] == {} and presets["real"]["measurement_latency"] == 1.0
    real = drive_preset(fmu_dir / "Elfin3Arm.fmu", "real")
    assert real["gear_stiffness[2]"] > 1e3 and real["encoder_noise[1]"] > 0
    with pytest.raises(InputError, match="no drive preset 'worn'; it has ideal, real"):
        drive_preset(fmu_dir / "Elfin3Arm.fmu", "worn")
    bare = tmp_path / "bare.fmu"                                # an FMU without presets: only "ideal"
    with zipfile.ZipFile(bare, "w") as zf:
        zf.writestr("modelDescription.xml", "<fmiModelDescription/>")
    assert drive_presets(bare) == {"ideal": {}}
    bad = tmp_path / "bad.fmu"
    with zipfile.ZipFile(bad, "w") as zf:
        zf.writestr(PRESETS_FILE, json.dumps({"real": {"gear_stiffness[1]": "stiff"}}))
    with pytest.raises(InputError, match="is not a number"):
        drive_presets(bad)


def test_the_real_drive_gains_are_what_pcvg_tune_wrote_under_the_preset():
    from pcvg_fmu.core.params import flat_params

    data = json.loads(GAINS_FILES["real"].read_text())
    sets = elfin_controller_params(drive="real")
    for kind in CONTROLLER_ORDER:
        rep = data[kind]["report"]
        assert rep["admissible"] and rep["drive"] == "real" and all(r["admissible"] for r in rep["scenarios"])
        assert data[kind]["controller"]["loop_delay"] == 1.0      # the drive's latency, told to the law
        flat = flat_params(sets[kind])
        assert all(flat[k] == v for k, v in data[kind]["controller"].items() if k != "sample_period")
    assert elfin_controller_params()["ppc_vgfeso"] != sets["ppc_vgfeso"]


def test_table4_has_the_real_drive_beside_the_ideal_and_the_paper():
    from pcvg_fmu.studies.elfin.study import table4_markdown

    ideal = {f"case{n}": {k: {"Me_mm": 1.0 + n, "Ae_mm": 0.5} for k in ("pid", "adrc", "ppc_vgfeso")} for n in (3, 4)}
    real = {c: {k: {"Me_mm": v["Me_mm"] * (2.0 if k == "pid" else 1.0), "Ae_mm": 0.25} for k, v in row.items()}
            for c, row in ideal.items()}
    md = table4_markdown(ideal, real)
    assert "| Me (mm), ideal drive |" in md and "| Me (mm), real drive |" in md and "| Ae (mm), paper |" in md
    assert "| Me: real drive (paper) | 0.500 (0.39) | 0.500 (0.50) |" in md
    assert "| Me: ideal drive (paper) | 1.000 (0.39) | 1.000 (0.50) |" in md
    assert "real drive" not in table4_markdown(ideal)


def test_case3_under_the_real_drive(fmu_dir):
    from pcvg_fmu.studies.elfin.scoring import score_case
    from pcvg_fmu.studies.elfin.study import run_elfin_cases

    _plant(fmu_dir)
    runs = run_elfin_cases((3,), "native", fmu_dir, controllers=("ppc_vgfeso", "pid"), drive="real")[3]
    case = elfin_case(3)
    scores = score_case(runs, case)["controllers"]
    ppc = scores["ppc_vgfeso"]
    assert min(j["fraction_inside_bounds"] for j in ppc["joints"]) == 1.0        # as the encoders measure it
    assert 0.1 < ppc["Me_mm"] < 3.0 and 0.1 < scores["pid"]["Me_mm"] < 5.0     # the paper's order, not 0.003
    d = runs["ppc_vgfeso"].data
    after = d["time"] >= 1.0
    deflection = max(np.max(np.abs(d[f"q_link[{j}]"] - d[f"q[{j}]"])[after]) for j in (2, 3))
    measured = max(np.max(np.abs(d[f"q[{j}]"] - d[f"q_ref[{j}]"])[after]) for j in (2, 3))
    assert deflection > measured                 # the gear's deflection, which the motor encoders do not see
    assert runs["ppc_vgfeso"].meta["drive_values"] == drive_preset(fmu_dir / "Elfin3Arm_fmi2.fmu", "real")


def test_the_drive_option_is_refused_where_there_is_no_preset(tmp_path):
    import subprocess
    import sys

    for args in (["reproduce", "paper-2link"], ["reproduce", "saturation"],
                 ["reproduce", "elfin-cartesian", "--engine", "python"]):
        r = subprocess.run([sys.executable, "-m", "pcvg_fmu.cli", *args, "--drive", "real", "--out",
                            str(tmp_path / "x")], capture_output=True, text=True)
        assert r.returncode == 2 and "--drive real" in r.stderr, (args, r.stderr)
        assert "Traceback" not in r.stderr
