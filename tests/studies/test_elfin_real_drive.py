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
    from tests.cli._run import run_cli

    for args in (["reproduce", "paper-2link"], ["reproduce", "saturation"],
                 ["reproduce", "elfin-cartesian", "--engine", "python"]):
        r = run_cli([*args, "--drive", "real", "--out", str(tmp_path / "x")])
        assert r.returncode == 2 and "--drive real" in r.stderr, (args, r.stderr)
        assert "Traceback" not in r.stderr


# ----------------------------------------------------------------- issue 23: plant values on top of the preset
#: Link-side absolute encoders (19 bits: one count / sqrt 12 of noise) instead of the preset's motor-side ones.
LINK = {"encoder_side": 0.0, **{f"encoder_noise[{i}]": 3.5e-6 for i in range(1, 7)}}


def test_a_gains_file_is_found_by_the_plant_it_was_tuned_for():
    """``retune --set plant.NAME=VALUE`` records the preset and the values on top; the study finds the file by them,
    and by them only."""
    from pcvg_fmu.gains import find_gains_file, gains_variant

    assert find_gains_file("real") == GAINS_FILES["real"] and find_gains_file("ideal", {}) == GAINS_FILES["ideal"]
    link = find_gains_file("real", LINK)
    assert link is not None and link.name == "elfin3_gains_real_link.json"
    assert gains_variant(link) == ("real", LINK, "link-side encoders")
    assert gains_variant(GAINS_FILES["real"]) == ("real", {}, None)
    assert find_gains_file("real", {**LINK, "encoder_noise[1]": 1e-6}) is None
    assert find_gains_file("ideal", LINK) is None
    data = json.loads(link.read_text())
    for kind in CONTROLLER_ORDER:              # pcvg tune's results under that plant, admissible in every scenario
        rep = data[kind]["report"]
        assert rep["admissible"] and rep["drive"] == "real" and rep["plant"] == LINK
        assert all(r["admissible"] for r in rep["scenarios"]) and data[kind]["controller"]["loop_delay"] == 1.0
    sets = elfin_controller_params(drive="real", path=link)
    assert sets["ppc_vgfeso"] != elfin_controller_params(drive="real")["ppc_vgfeso"]


def test_a_variant_is_named_by_its_label_or_its_values():
    from pcvg_fmu.studies.elfin.study import variant_label

    assert variant_label("real", LINK, "link-side encoders") == "real drive, link-side encoders"
    assert variant_label("real", LINK) == "real drive, encoder_side=0, encoder_noise=3.5e-06"
    assert variant_label("ideal", {"encoder_noise[1]": 1e-6, "encoder_noise[2]": 2e-6}) == \
        "ideal drive, encoder_noise[1]=1e-06, encoder_noise[2]=2e-06"


def test_table4_has_a_row_per_plant_and_both_ratios_to_the_pid():
    from pcvg_fmu.studies.elfin.study import table4_markdown

    ideal = {f"case{n}": {"pid": {"Me_mm": 2.0, "Ae_mm": 1.0}, "adrc": {"Me_mm": 1.0, "Ae_mm": 1.0},
                          "ppc_vgfeso": {"Me_mm": 0.5, "Ae_mm": 0.25}} for n in (3, 4)}
    link = {c: {k: {"Me_mm": v["Me_mm"] / 2, "Ae_mm": v["Ae_mm"]} for k, v in row.items()} for c, row in ideal.items()}
    md = table4_markdown(ideal, ideal, [("real drive, link-side encoders", link)])
    lines = md.splitlines()
    assert "| Me (mm), real drive, link-side encoders | 1 | 0.5 | 0.25 | 1 | 0.5 | 0.25 |" in lines
    assert "| PPC-VGFESO / PID | Case 3 | Case 4 |" in lines and "| ADRC / PID | Case 3 | Case 4 |" in lines
    adrc = lines[lines.index("| ADRC / PID | Case 3 | Case 4 |"):]
    assert "| Me: real drive, link-side encoders (paper) | 0.500 (0.78) | 0.500 (0.88) |" in adrc
    assert "| Ae: ideal drive (paper) | 1.000 (0.81) | 1.000 (0.86) |" in adrc


@pytest.mark.parametrize("args, needles", [
    (["reproduce", "paper-2link", "--set", "plant.encoder_side=0"], ["--set plant.NAME=VALUE: only the Elfin3"]),
    (["reproduce", "elfin-cartesian", "--set", "controller.k2[1]=3"], ["expected plant.NAME=VALUE"]),
    (["reproduce", "elfin-cartesian", "--engine", "python", "--set", "plant.encoder_side=0"],
     ["use --engine fmu or native"]),
    (["reproduce", "elfin-cartesian", "--native", "--set", "plant.no_such=1"], ["has no variable 'no_such'"]),
    (["reproduce", "elfin-cartesian", "--native", "--drive", "real", "--set", "plant.encoder_side=0"],
     ["no gains tuned for the real drive with --set plant.encoder_side=0", "retune --drive real"]),
    (["reproduce", "elfin-cartesian", "--native", "--gains", "g.json"], ["--gains", "give --set too"]),
])
def test_plant_values_the_study_cannot_run_are_refused_before_it_runs(args, needles, fmu_dir, tmp_path, capsys):
    from pcvg_fmu.cli import main

    out = tmp_path / "out"
    assert main([*args, "--fmu-dir", str(fmu_dir), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pcvg: error: "), err
    assert all(n in err[0] for n in needles), err[0]
    assert not out.exists()


def test_retune_with_plant_values_needs_a_file_to_write_them_to(capsys):
    from pcvg_fmu.studies.elfin.retune import main

    with pytest.raises(SystemExit) as exc:
        main(["--drive", "real", "--set", "plant.encoder_side=0"])
    assert exc.value.code == 2 and "name the gains file with --out" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--label", "link-side encoders"])
    assert "give --set too" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("encoders", ["motor-side", "link-side"])
def test_the_stored_real_drive_gains_are_admissible_when_scored_again(fmu_dir, encoders):
    """Issue 23, item 4, the real drive's counterpart of test_elfin.py's
    test_the_stored_ppc_gains_are_admissible_when_scored_again: not only the stored flag, pcvg tune's objective
    scores each controller's stored set again on the Elfin3 FMU under the real preset (with the motor-side encoders
    of the preset, and with link-side ones), every scenario (nominal, b0 x 0.7, b0 x 1.4, 3 kg): admissible, with
    the objective the file records."""
    from pcvg_fmu.gains import find_gains_file, tuned_values
    from pcvg_fmu.studies.elfin.cases import ELFIN_FUNNEL
    from pcvg_fmu.studies.elfin.gains import nominal_friction_model
    from pcvg_fmu.studies.elfin.retune import DURATION, PAYLOAD_KG, case1_plant, fixed_values
    from pcvg_fmu.tuning import Executor
    from pcvg_fmu.tuning.tuner import prepare

    plant = _plant(fmu_dir)
    extra = LINK if encoders == "link-side" else {}
    path = find_gains_file("real", extra)
    data = json.loads(path.read_text())
    preset = drive_preset(plant, "real")
    funnel = [ELFIN_FUNNEL[k] for k in ("mu0", "mu_inf", "l", "rho1", "rho2")]
    with Executor(workers=1) as ex:
        for kind in CONTROLLER_ORDER:
            setup = prepare(kind, plant, "elfin-case-1", executor=ex, payloads=(PAYLOAD_KG,), funnel=funnel,
                            friction=nominal_friction_model() if kind == "ppc_vgfeso" else None, duration=DURATION,
                            fmu_dir=fmu_dir, controller_values={**fixed_values(kind), "loop_delay": 1.0},
                            plant_values={**case1_plant(), **preset, **extra})
            ev = setup.problem.evaluate({**dict(setup.problem.base), **tuned_values(kind, "real", path)}, full=True)
            assert [r.label for r in ev.runs] == ["nominal", "b0 x 0.7", "b0 x 1.4", "payload 3 kg"]
            assert ev.admissible, (kind, [(r.label, r.checks) for r in ev.runs])
            assert ev.objective == pytest.approx(data[kind]["report"]["objective_rad"], rel=1e-9), kind


def test_the_scans_measurement_filters_pass_the_steady_angle_and_the_notch_removes_its_frequency():
    import math

    from pcvg_fmu.studies.elfin.adrc_scan import _MeasurementFilter

    for spec in (("lowpass", 2e-3), ("notch", 70.0, 0.7)):
        f = _MeasurementFilter(1, spec, 1e-3)
        assert all(f(k * 1e-3, [0.3])[0] == pytest.approx(0.3, abs=1e-15) for k in range(50))   # no start-up step
    f = _MeasurementFilter(1, ("notch", 70.0, 0.7), 1e-3)
    out = [f(k * 1e-3, [1.0 + 1e-3 * math.sin(2 * math.pi * 70.0 * k * 1e-3)])[0] for k in range(2000)]
    assert max(abs(v - 1.0) for v in out[1000:]) < 1e-6         # 70 Hz gone once the filter settled
    f = _MeasurementFilter(1, ("lowpass", 2e-3), 1e-3)
    out = [f(k * 1e-3, [1.0 if k else 0.0])[0] for k in range(20)]
    assert out[0] == 0.0 and out[1] == pytest.approx(1.0 / 3.0) and out[-1] == pytest.approx(1.0, abs=1e-3)


@pytest.mark.slow
def test_the_elastic_gears_cap_the_adrc_observer_under_the_real_drive(fmu_dir):
    """Issue 23, item 2: the cause of the ADRC's loss, as python -m pcvg_fmu.studies.elfin.adrc_scan finds it.  With
    the preset, no constant-gain LESO faster than 60 rad/s holds (omega_c = 60); rigid gears lift that to 400 rad/s and
    the error tenfold; latency, noise and friction do not move it; an unstable set oscillates at the arm's two-mass
    mode; the stored set holds in every scenario, far from the 120 rad/s wall of before."""
    from pcvg_fmu.studies.elfin.adrc_scan import scan

    _plant(fmu_dir)
    out = scan(fmu_dir, ("ablation", "mode", "tuned"), workers=1, log=lambda m: None)
    cap = {k: v["fastest_admissible_omega_o"] for k, v in out["ablation"].items()}
    assert cap["real preset"] == 60.0 and cap["rigid gears"] >= 400.0
    for name in ("no latency (loop_delay 0)", "no encoder noise", "no Stribeck friction"):
        assert cap[name] == cap["real preset"], name
    best = {k: v["best"]["objective_rad"] for k, v in out["ablation"].items()}
    assert best["rigid gears"] < best["real preset"] / 5
    assert all(60.0 <= f <= 80.0 for f in out["mode"]["peak_hz"])
    stored = out["tuned"]["stored"]
    assert stored["admissible"] and stored["omega_o"] < 100.0 and stored["objective_rad"] < 2.5e-3
