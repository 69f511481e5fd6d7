"""``pcvg build --start-values tuned.json`` bakes a tuning into new FMUs; the file's report is not a value."""
import json

from fmpy import read_model_description

from pcvg_fmu.fmi.loops import load_start_values
from tests.cli._run import run_cli


def _pcvg(*args):
    return run_cli(args)


def test_build_bakes_the_tuned_values_into_the_fmus_of_that_controller(tmp_path):
    tuned = tmp_path / "tuned.json"
    tuned.write_text(json.dumps({"controller": {"k2[1]": 33.5, "b0[2]": 1.25},
                                 "report": {"controller": "ppc_vgfeso", "rms": [1e-5, 2e-5]}}))
    r = _pcvg("build", "--joints", "2", "--python-only", "--start-values", str(tuned), "--out", str(tmp_path / "f"))
    assert r.returncode == 0, r.stderr
    built = sorted(p.name for p in (tmp_path / "f").glob("Pcvg*.fmu"))
    assert built == ["PcvgElfinReference.fmu", "PcvgPpcVgfeso2.fmu"]          # only the tuned controller
    md = read_model_description(str(tmp_path / "f" / "PcvgPpcVgfeso2.fmu"))
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    assert start["k2[1]"] == 33.5 and start["b0[2]"] == 1.25 and start["k2[2]"] == 40.0
    assert load_start_values(tuned) == {"controller": {"k2[1]": 33.5, "b0[2]": 1.25}}


def test_start_values_that_fit_no_controller_are_an_input_error(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"controller": {"k9[1]": 1.0}}))
    r = _pcvg("build", "--joints", "2", "--python-only", "--start-values", str(bad), "--out", str(tmp_path / "f"))
    assert r.returncode == 2 and "fit no controller" in r.stderr and "Traceback" not in r.stderr
