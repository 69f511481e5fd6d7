"""Issue 19: the mistakes a new user makes end in one line and exit 2 before the run, or in a run that says
what it means -- never in exit 0 with a wrong result, or a traceback.

Each test runs the real command line in a process of its own (tests/cli/_run.py: a traceback or a crash would
show), on the FMUs of the session fixture ``fmu_dir``.
"""
import json
import os

import numpy as np
import pytest

from tests.cli._run import run_cli


def _pcvg(*args, cwd, env=None, timeout=300):
    return run_cli(args, cwd=cwd, timeout=timeout, env={**os.environ, **(env or {})})


def _refused(r, *needles):
    """Exit 2, one line on stderr starting 'pcvg: error: ' (or a tool's 'pcvg X: error: '), no traceback."""
    assert r.returncode == 2, (r.returncode, r.stdout[-1000:], r.stderr[-2000:])
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert lines[0].startswith("pcvg") and ": error: " in lines[0], lines[0]
    for needle in needles:
        assert str(needle) in lines[0], (needle, lines[0])
    return lines[0]


# ------------------------------------------------------------------------------------- 1. joint counts
@pytest.mark.parametrize("engine", ["pcvg", "libcosim"])
def test_a_two_joint_controller_on_the_six_joint_plant_is_refused_before_the_run(fmu_dir, tmp_path, engine):
    ctrl, plant = fmu_dir / "PcvgPid2_fmi2.fmu", fmu_dir / "Elfin3Arm_fmi2.fmu"
    out = tmp_path / "run.csv"
    r = _pcvg("simulate", "--engine", engine, "--controller", ctrl, "--plant", plant, "--stop-time", 0.2,
              "--out", out, "--quiet", cwd=tmp_path)
    _refused(r, "joint counts differ", f"controller {ctrl} has 2 joints", f"plant {plant} has 6")
    assert not out.exists()


def test_a_one_column_reference_on_a_two_joint_loop_is_refused_before_the_run(fmu_dir, tmp_path):
    t = np.linspace(0.0, 1.0, 11)
    csv = tmp_path / "ref.csv"
    csv.write_text("time,q_ref[1]\n" + "".join(f"{float(a)!r},{float(0.1 * np.sin(a))!r}\n" for a in t))
    out = tmp_path / "run.csv"
    r = _pcvg("simulate", "--controller", fmu_dir / "PcvgPpcVgfeso2.fmu", "--plant", fmu_dir / "TwoLinkArm.fmu",
              "--reference", csv, "--stop-time", 0.5, "--out", out, "--quiet", cwd=tmp_path)
    _refused(r, "has 2 joints", f"reference --reference {csv} has 1")
    assert not out.exists() and not out.with_suffix(".incomplete.csv").exists()


def test_export_ssp_refuses_a_loop_whose_joint_counts_differ(fmu_dir, tmp_path):
    out = tmp_path / "loop.ssp"
    r = _pcvg("export-ssp", "--controller", fmu_dir / "PcvgPid2.fmu", "--plant", fmu_dir / "Elfin3Arm.fmu",
              "--out", out, cwd=tmp_path)
    _refused(r, "has 2 joints", "has 6")
    assert not out.exists()


def test_tune_sweep_margin_and_identify_inertia_name_both_counts(fmu_dir, tmp_path):
    elfin, two = fmu_dir / "Elfin3Arm_fmi2.fmu", fmu_dir / "TwoLinkArm_fmi2.fmu"
    r = _pcvg("tune", "--controller", "pid", "--plant", elfin, "--reference", "0.1*sin(t);0.2", "--budget", 2,
              "--out", tmp_path / "t.json", cwd=tmp_path)
    _refused(r, f"plant {elfin} has 6 joints", "has 2")
    r = _pcvg("sweep", "--controllers", "pid", "--vary", "payload=0:1", "--samples", 2, "--plant", two,
              "--reference", "0.1;0.2;0.3", "--duration", 0.5, "--out", tmp_path / "sw", cwd=tmp_path)
    _refused(r, f"plant {two} has 2 joints", "has 3")
    r = _pcvg("margin", "--controller", fmu_dir / "PcvgPpcVgfeso2.fmu", "--plant-b0", "1,2,3", cwd=tmp_path)
    _refused(r, "has 2 joints", "--plant-b0 has 3")
    r = _pcvg("margin", "--joints", 2, "--set", "k2[6]=3", cwd=tmp_path)
    _refused(r, "has 2 joints", "k2[6]")
    r = _pcvg("identify-inertia", "--plant", two, "--pose", "0.1,0.2,0.3", "--out", tmp_path / "i.json", cwd=tmp_path)
    _refused(r, f"plant {two} has 2 joints", "--pose has 3")
    assert not (tmp_path / "i.json").exists()


def test_joint_counts_are_read_from_the_model_description(fmu_dir):
    from pcvg_fmu.fmi.joints import JointCountError, fmu_part, loop_joints
    from pcvg_fmu.references.trajectories import ExpressionReference

    assert fmu_part(fmu_dir / "PcvgPpcVgfeso6.fmu", "controller").n == 6
    assert fmu_part(fmu_dir / "Elfin3Arm_fmi3.fmu", "plant").n == 6
    assert fmu_part(fmu_dir / "PcvgElfinReference.fmu", "reference").n == 6
    assert loop_joints(fmu_dir / "PcvgAdrc2.fmu", fmu_dir / "TwoLinkArm.fmu", ExpressionReference(["t", "0"])) == 2
    # a reference FMU may feed a loop of fewer joints (its first ones), never one of more
    assert loop_joints(fmu_dir / "PcvgAdrc2.fmu", fmu_dir / "TwoLinkArm.fmu", str(fmu_dir / "PcvgElfinReference.fmu")) == 2
    with pytest.raises(JointCountError, match=r"has 6 joints .* has 2"):
        loop_joints(fmu_dir / "PcvgAdrc6.fmu", fmu_dir / "Elfin3Arm.fmu", ExpressionReference(["t", "0"]))
    with pytest.raises(JointCountError, match="no outputs tau"):
        fmu_part(fmu_dir / "TwoLinkArm.fmu", "controller")


# ------------------------------------------------------------------------------------- 4. the communication step
def test_a_step_of_several_samples_is_explained_and_warned_before_the_run(fmu_dir, tmp_path):
    args = ("simulate", "--controller", fmu_dir / "PcvgPpcVgfeso2_fmi2.fmu", "--plant", fmu_dir / "TwoLinkArm_fmi2.fmu",
            "--stop-time", 0.2, "--quiet")
    r = _pcvg(*args, "--step", 0.01, "--out", tmp_path / "a.csv", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    err = r.stderr.splitlines()
    note = next(line for line in err if "note:" in line)
    assert "10 controller samples of 1 ms" in note and "9 ms old" in note
    warn = next(line for line in err if "warning:" in line)
    assert "delay margin" in warn and "joint" in warn
    # the note comes before the run's own output
    assert r.stdout.startswith("joint 1:")
    # at the sample period, and at a divisor of it, nothing to say
    for step in (0.001, 0.0005):
        r = _pcvg(*args, "--step", step, "--out", tmp_path / "b.csv", cwd=tmp_path)
        assert r.returncode == 0 and "note:" not in r.stderr and "warning" not in r.stderr, r.stderr


def test_step_report_keeps_quiet_when_the_margin_holds(fmu_dir):
    from pcvg_fmu.fmi.margins import step_report

    # PID's delay margin (~6.5 ms on the two-link arm) holds a step of 2 samples (1 ms old measurements)
    notes, warnings = step_report(fmu_dir / "PcvgPid2_fmi2.fmu", {}, 0.002)
    assert warnings == [] and any("within the loop's delay margin" in n for n in notes)
    notes, warnings = step_report(fmu_dir / "PcvgPpcVgfeso2_fmi2.fmu", {}, 0.002)
    assert len(warnings) == 1 and "1 ms old" in warnings[0]


def test_export_ssp_says_what_its_step_means(fmu_dir, tmp_path):
    r = _pcvg("export-ssp", "--controller", fmu_dir / "PcvgPpcVgfeso2_fmi2.fmu", "--plant",
              fmu_dir / "TwoLinkArm_fmi2.fmu", "--step", 0.005, "--out", tmp_path / "loop.ssp", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "5 controller samples" in r.stderr and "warning:" in r.stderr


# ------------------------------------------------------------------------------------- 5. tracebacks, exit codes
@pytest.mark.parametrize("cc, words", [("no-such-cc-here", "CC = 'no-such-cc-here': no such program"),
                                       ("false", "CC = 'false' does not run as a C compiler")])
def test_demo_native_without_a_usable_compiler_is_one_line_naming_cc(tmp_path, cc, words):
    r = _pcvg("demo", "--native", "--fmu-dir", tmp_path / "fmus", "--out", tmp_path / "demo", "--quiet",
              cwd=tmp_path, env={"CC": cc})
    _refused(r, words)
    assert not (tmp_path / "demo").exists()


@pytest.mark.parametrize("assignment, words", [
    ("controller.b0[1]=-1", "b0[1] = -1.0: must be > 0"),
    ("controller.b0[1]=0", "b0[1] = 0.0: must be > 0"),
    ("controller.mu_inf[2]=0.9", "mu_inf[2] = 0.9: must be < mu0[2]"),
    ("plant.q0[1]=1e9", "q0[1] = 1e+09: outside its declared range"),
    ("controller.tau[1]=1", "tau[1] is output"),
])
@pytest.mark.parametrize("native", [False, True])
def test_a_bad_start_value_is_an_input_error_before_the_run(fmu_dir, tmp_path, assignment, words, native):
    sfx = "_fmi2" if native else ""
    out = tmp_path / "run.csv"
    r = _pcvg("simulate", "--controller", fmu_dir / f"PcvgPpcVgfeso2{sfx}.fmu", "--plant",
              fmu_dir / f"TwoLinkArm{sfx}.fmu", "--stop-time", 0.1, "--set", assignment, "--out", out, "--quiet",
              cwd=tmp_path)
    _refused(r, words)
    assert not out.exists() and not out.with_suffix(".incomplete.csv").exists()


def test_a_bad_start_value_is_refused_by_the_other_engines_too(fmu_dir, tmp_path):
    r = _pcvg("simulate", "--engine", "libcosim", "--controller", fmu_dir / "PcvgPpcVgfeso2_fmi2.fmu", "--plant",
              fmu_dir / "TwoLinkArm_fmi2.fmu", "--stop-time", 0.1, "--set", "controller.b0[1]=-1",
              "--out", tmp_path / "x.csv", cwd=tmp_path)
    _refused(r, "b0[1] = -1.0: must be > 0")


# ------------------------------------------------------------------------------------- 6. pcvg build
@pytest.mark.slow
def test_pcvg_build_builds_the_saturation_aware_fmus_it_documents(tmp_path):
    r = _pcvg("build", "--joints", 2, "--out", tmp_path / "fmus", cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr
    built = {os.path.basename(line) for line in r.stdout.split()}
    for name in ("PcvgPpcVgfesoAs2.fmu", "PcvgPpcVgfesoAs2_fmi2.fmu", "PcvgPpcVgfesoAs2_fmi3.fmu",
                 "PcvgPpcVgfeso2.fmu", "PcvgAdrc2.fmu", "PcvgPid2.fmu", "TwoLinkArm.fmu"):
        assert name in built, (name, sorted(built))
        assert (tmp_path / "fmus" / name).is_file()


def test_an_ssp_archive_whose_fmus_differ_in_joints_is_refused(fmu_dir, tmp_path):
    """An archive edited by hand (its plant swapped for the six-joint arm) is checked as the FMUs are."""
    import zipfile

    from pcvg_fmu.fmi.ssp import export_ssp

    good = export_ssp(fmu_dir / "PcvgPid2_fmi2.fmu", fmu_dir / "TwoLinkArm_fmi2.fmu", tmp_path / "good.ssp")
    bad = tmp_path / "swapped.ssp"
    with zipfile.ZipFile(good) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "resources/TwoLinkArm_fmi2.fmu":
                data = (fmu_dir / "Elfin3Arm_fmi2.fmu").read_bytes()
            zout.writestr(item, data)
    r = _pcvg("simulate", "--ssp", bad, "--stop-time", 0.1, "--out", tmp_path / "x.csv", cwd=tmp_path)
    _refused(r, f"{bad}: joint counts differ", "has 2 joints", "has 6")


def test_tune_and_sweep_refuse_bad_start_values_before_any_run(fmu_dir, tmp_path):
    plant = fmu_dir / "TwoLinkArm_fmi2.fmu"
    r = _pcvg("tune", "--controller", "pid", "--plant", plant, "--reference", "paper", "--budget", 2, "--duration", 1,
              "--set", "controller.kp[1]=-1", "--out", tmp_path / "t.json", cwd=tmp_path)
    _refused(r, "kp[1] = -1.0: must be >= 0")
    r = _pcvg("tune", "--controller", "pid", "--plant", plant, "--reference", "paper", "--budget", 2, "--duration", 1,
              "--set", "plant.q0[1]=1e9", "--out", tmp_path / "t.json", cwd=tmp_path)
    _refused(r, f"{plant}: plant.q0[1] = 1e+09: outside its declared range")
    r = _pcvg("sweep", "--controllers", "pid", "--vary", "payload=0:1", "--samples", 2, "--plant", plant,
              "--duration", 1, "--fmu-dir", fmu_dir, "--set", "controller.kp[1]=-1", "--out", tmp_path / "sw",
              cwd=tmp_path)
    _refused(r, "kp[1] = -1.0: must be >= 0")
    assert not (tmp_path / "t.json").exists() and not (tmp_path / "sw" / "runs.csv").exists()


# ------------------------------------------------------------------------------------- 3. a start far from the reference
def test_a_far_start_runs_inside_its_stated_funnel_and_the_command_says_so(fmu_dir, tmp_path):
    """The issue's case through the command line: the run is good, and its summary says how it began."""
    out = tmp_path / "far.csv"
    r = _pcvg("simulate", "--controller", fmu_dir / "PcvgPpcVgfeso2_fmi2.fmu", "--plant", fmu_dir / "TwoLinkArm_fmi2.fmu",
              "--reference", "0.5+0.1*sin(pi*t)", "--set", "plant.q0[1]=-1", "--stop-time", 3, "--out", out, "--quiet",
              cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    line = next(x for x in r.stdout.splitlines() if "started" in x)
    assert "joint 1 started -1.5 rad off its funnel's centre" in line and "over 0.8 s" in line
    assert "inside the stated funnel 100.0% of the samples" in line
    assert not any("joint 2 started" in x for x in r.stdout.splitlines())
    d = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    late = d["time"] >= 1.0
    for j in (1, 2):
        e = d[f"q[{j}]"] - d[f"q_ref[{j}]"]
        assert (d[f"e_lower[{j}]"][1:] < e[1:]).all() and (e[1:] < d[f"e_upper[{j}]"][1:]).all()
        assert abs(e[late]).max() < 0.01
        assert d[f"saturated[{j}]"].sum() * 1e-3 <= 0.05
