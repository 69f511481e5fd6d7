"""From a URDF to a tuned controller FMU in three commands (issue 20), and `pcvg plant`'s refusals.

The road (slow): ``pcvg plant --urdf ur5_robot.urdf``, ``pcvg tune --plant Ur5_fmi2.fmu``, ``pcvg build
--start-values tuned.json``; then the built controller FMU on the UR5 plant FMU, absolute angles fed straight
from the plant, on a cosine reference: every joint within 0.01 rad after 1 s."""
import csv
import sysconfig
from pathlib import Path

import pytest

from tests.cli._run import run_cli

ROBOTS = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots"
UR5 = ROBOTS / "ur_description/urdf/ur5_robot.urdf"
REFERENCE = "0.2*(1-cos(pi*t))"        # a cosine that starts where the plant FMU does (q0 = 0), at rest


def _pcvg(*args, cwd, timeout=900):
    return run_cli(args, cwd=cwd, timeout=timeout)


def _refused(r, *needles):
    assert r.returncode == 2, r.stdout + r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pcvg: error: "), r.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]


@pytest.mark.slow
@pytest.mark.skipif(not UR5.is_file(), reason="example-robot-data is not installed (the test extra has it)")
def test_three_commands_take_a_urdf_to_a_tuned_controller_fmu(tmp_path):
    plants, tuned, ctrl = tmp_path / "plants", tmp_path / "tuned.json", tmp_path / "ctrl"
    r = _pcvg("plant", "--urdf", UR5, "--out", plants, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == [str(plants / "Ur5_fmi2.fmu"), str(plants / "Ur5_fmi3.fmu")]
    r = _pcvg("tune", "--controller", "ppc_vgfeso", "--plant", plants / "Ur5_fmi2.fmu", "--reference", REFERENCE,
              "--budget", 24, "--duration", 3, "--workers", 2, "--out", tuned, "--fmu-dir", tmp_path / "fmus",
              cwd=tmp_path)
    assert r.returncode == 0 and tuned.is_file(), r.stderr
    r = _pcvg("build", "--joints", 6, "--start-values", tuned, "--out", ctrl, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "run.csv"
    r = _pcvg("simulate", "--controller", ctrl / "PcvgPpcVgfeso6_fmi2.fmu", "--plant", plants / "Ur5_fmi2.fmu",
              "--reference", REFERENCE, "--stop-time", 3, "--out", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    with out.open() as f:
        rows = list(csv.DictReader(f))
    late = [row for row in rows if float(row["time"]) >= 1.0]
    assert late
    for i in range(1, 7):
        worst = max(abs(float(row[f"q[{i}]"]) - float(row[f"q_ref[{i}]"])) for row in late)
        assert worst < 0.01, f"joint {i}: max |e| after 1 s = {worst:.3g} rad"


def test_pcvg_plant_refuses_a_bad_file_in_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "out"
    _refused(_pcvg("plant", "--urdf", tmp_path / "missing.urdf", "--out", out, cwd=tmp_path), "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='floating'><parent link='a'/>"
                   "<child link='b'/></joint><link name='b'><inertial><mass value='1'/>"
                   "<inertia ixx='1' iyy='1' izz='1' ixy='0' ixz='0' iyz='0'/></inertial></link></robot>")
    _refused(_pcvg("plant", "--urdf", bad, "--out", out, cwd=tmp_path), "bad.urdf", "j")
    _refused(_pcvg("plant", "--urdf", bad, "--tool-point", "1,2", "--out", out, cwd=tmp_path), "--tool-point")
    assert not out.exists()
