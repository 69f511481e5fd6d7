"""Issue 13, section 4: corrupt or missing inputs give one line naming the file, and exit code 2.

Exit 1 stays for a simulation that failed (an FMU error).  Each test runs the
real command line in a process of its own (tests/cli/_run.py), so a traceback or a crash would show.
"""
import json
import zipfile

import pytest

from pcvg_fmu.io import InputError, check_fmu_file
from tests.cli._run import run_cli


def _pcvg(*args, cwd, timeout=300):
    return run_cli(args, cwd=cwd, timeout=timeout)


def _one_line_error(r, *needles):
    """Exit 2, exactly one line on stderr, no traceback, and every needle in it."""
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert lines[0].startswith("pcvg: error: ")
    for needle in needles:
        assert str(needle) in lines[0], (needle, lines[0])
    return lines[0]


@pytest.fixture(scope="module")
def fmus(fmu_dir):
    """The session's FMUs (tests/conftest.py), the two-joint controllers and the plants among them: only read
    here (a test that changes an FMU changes a copy)."""
    return fmu_dir


def _rewrite(src, dst, drop=(), replace=None):
    """A copy of the FMU ``src`` without the members starting with ``drop``, ``replace`` = {member: bytes}."""
    replace = replace or {}
    with zipfile.ZipFile(src) as zi, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zo:
        for info in zi.infolist():
            if not any(info.filename.startswith(d) for d in drop):
                zo.writestr(info, replace.get(info.filename, zi.read(info.filename)))
    return dst


def _corrupt(kind, src, dst):
    """One corrupt FMU of ``kind`` made from ``src``; returns (path, words the error must contain)."""
    data = src.read_bytes()
    if kind == "truncated":
        dst.write_bytes(data[: len(data) // 2])
        return dst, "truncated"
    if kind == "empty":
        dst.write_bytes(b"")
        return dst, "empty"
    if kind == "not-zip":
        dst.write_text("this is not an FMU\n" * 20)
        return dst, "not a zip"
    if kind == "broken-xml":
        return _rewrite(src, dst, replace={"modelDescription.xml": b'<?xml version="1.0"?>\n<fmiModelDescription '
                                                                   b'fmiVersion="2.0" <oops'}), "malformed XML"
    if kind == "no-model-description":
        return _rewrite(src, dst, drop=("modelDescription.xml",)), "no modelDescription.xml"
    if kind == "no-binary":
        return _rewrite(src, dst, drop=("binaries/linux64/",)), "no binary for this platform"
    if kind == "no-resources":
        return _rewrite(src, dst, drop=("resources/",)), "Python resources"
    if kind == "no-slave-module":
        with zipfile.ZipFile(src) as zf:
            mid = zf.read("resources/slavemodule.txt").decode().strip()
        return _rewrite(src, dst, drop=(f"resources/{mid}.py",)), f"resources/{mid}.py is missing"
    if kind == "no-bundled-package":
        with zipfile.ZipFile(src) as zf:
            pkg = next(n.split("/")[1] for n in zf.namelist() if n.startswith("resources/pcvgcore_"))
        return _rewrite(src, dst, drop=(f"resources/{pkg}/",)), pkg
    raise AssertionError(kind)


ZIP_KINDS = ["truncated", "empty", "not-zip"]
RESOURCE_KINDS = ["no-binary", "no-resources", "no-slave-module", "no-bundled-package"]
ALL_KINDS = ZIP_KINDS + ["broken-xml", "no-model-description"] + RESOURCE_KINDS


def _simulate(fmus, tmp_path, *extra, controller=None, plant=None):
    return _pcvg("simulate", "--controller", controller or fmus / "PcvgPid2.fmu",
                 "--plant", plant or fmus / "TwoLinkArm.fmu", "--stop-time", "0.05", "--out", tmp_path / "run.csv",
                 "--quiet", *extra, cwd=tmp_path)


# --------------------------------------------------------------------------- issue 13.4, bullet by bullet
@pytest.mark.parametrize("kind", ZIP_KINDS)
def test_truncated_empty_or_non_zip_fmu_is_an_input_error(fmus, tmp_path, kind):
    bad, words = _corrupt(kind, fmus / "PcvgPid2.fmu", tmp_path / f"{kind}.fmu")
    r = _simulate(fmus, tmp_path, controller=bad)
    _one_line_error(r, bad, words)
    assert not (tmp_path / "run.csv").exists()


def test_broken_xml_is_reported_against_the_fmu_and_its_member(fmus, tmp_path):
    bad, words = _corrupt("broken-xml", fmus / "PcvgPid2.fmu", tmp_path / "broken.fmu")
    line = _one_line_error(_simulate(fmus, tmp_path, controller=bad), bad, "modelDescription.xml", words, "line")
    assert str(tmp_path / "modelDescription.xml") not in line        # not a path that never existed


def test_fmu_without_model_description_is_an_input_error(fmus, tmp_path):
    bad, words = _corrupt("no-model-description", fmus / "PcvgPid2.fmu", tmp_path / "nomd.fmu")
    _one_line_error(_simulate(fmus, tmp_path, controller=bad), bad, words)


@pytest.mark.parametrize("kind", RESOURCE_KINDS)
def test_fmu_without_binary_or_python_resources_is_an_input_error(fmus, tmp_path, kind):
    """Before: a traceback (no binary), a segfault (no slave module, no resources) or exit 1 (no package)."""
    bad, words = _corrupt(kind, fmus / "PcvgPid2.fmu", tmp_path / f"{kind}.fmu")
    _one_line_error(_simulate(fmus, tmp_path, controller=bad), bad, words)


@pytest.mark.parametrize("kind", ["truncated", "no-binary"])
def test_a_corrupt_plant_fmu_is_an_input_error_too(fmus, tmp_path, kind):
    bad, words = _corrupt(kind, fmus / "TwoLinkArm.fmu", tmp_path / f"plant-{kind}.fmu")
    _one_line_error(_simulate(fmus, tmp_path, plant=bad), bad, words)


@pytest.mark.parametrize("value", ["inf", "nan", "0", "-1", "-inf"])
def test_stop_time_must_be_finite_and_positive(fmus, tmp_path, value):
    r = _pcvg("simulate", "--controller", fmus / "PcvgPid2.fmu", "--plant", fmus / "TwoLinkArm.fmu",
              f"--stop-time={value}", "--out", tmp_path / "run.csv", "--quiet", cwd=tmp_path)
    _one_line_error(r, "--stop-time", "finite number > 0")


@pytest.mark.parametrize("kind", ["truncated", "broken-xml", "no-binary", "no-slave-module"])
def test_demo_with_a_corrupt_fmu_in_fmu_dir(fmus, tmp_path, kind):
    import shutil

    fmu_dir = tmp_path / "fmus"
    shutil.copytree(fmus, fmu_dir)
    target = fmu_dir / "PcvgAdrc2.fmu"
    bad, words = _corrupt(kind, fmus / "PcvgAdrc2.fmu", tmp_path / "bad.fmu")
    shutil.move(bad, target)
    r = _pcvg("demo", "--out", tmp_path / "demo", "--fmu-dir", fmu_dir, "--quiet", cwd=tmp_path)
    _one_line_error(r, target, words)
    assert not (tmp_path / "demo").exists()
    assert target.read_bytes()[:64] == (tmp_path / "fmus" / "PcvgAdrc2.fmu").read_bytes()[:64]   # not overwritten


# --------------------------------------------------------------------------- the JSON and CSV inputs
JSON_CASES = {
    "missing": (None, "no such"),
    "empty": ("", "empty"),
    "malformed": ('{"controller": {"kp[1]": 1,}', "malformed JSON"),
    "not-an-object": ("[1, 2]", "expected"),
}


@pytest.mark.parametrize("case", sorted(JSON_CASES))
def test_bad_start_values_file(fmus, tmp_path, case):
    text, words = JSON_CASES[case]
    path = tmp_path / "values.json"
    if text is not None:
        path.write_text(text)
    _one_line_error(_simulate(fmus, tmp_path, "--start-values", path), path, words)


def test_start_values_that_are_not_numbers(fmus, tmp_path):
    path = tmp_path / "values.json"
    path.write_text(json.dumps({"controller": {"kp[1]": "fast"}}))
    _one_line_error(_simulate(fmus, tmp_path, "--start-values", path), path, "kp[1]", "number")


@pytest.mark.parametrize("case", sorted(JSON_CASES))
def test_bad_friction_params_file(fmus, tmp_path, case):
    text, words = JSON_CASES[case]
    if case == "not-an-object":
        words = "friction parameters"
    path = tmp_path / "params.json"
    if text is not None:
        path.write_text(text)
    _one_line_error(_simulate(fmus, tmp_path, "--friction", path), path, words)


CSV_CASES = {
    "missing": (None, "no such"),
    "empty": ("", "empty"),
    "no-columns": ("a,b\n1,2\n3,4\n", "needs the columns"),
    "text-value": ("time,q_ref[1],q_ref[2]\n0,0,0\n0.1,abc,0\n", "q_ref[1]"),
    "ragged": ("time,q_ref[1]\n0,0,0\n1,2\n", "malformed"),
    "time-not-increasing": ("time,q_ref[1],q_ref[2]\n0,0,0\n0,1,1\n", "increase"),
}


@pytest.mark.parametrize("case", sorted(CSV_CASES))
def test_bad_reference_csv(fmus, tmp_path, case):
    text, words = CSV_CASES[case]
    path = tmp_path / "ref.csv"
    if text is not None:
        path.write_text(text)
    _one_line_error(_simulate(fmus, tmp_path, "--reference", path), path, words)


@pytest.mark.parametrize("case", ["missing", "empty", "not-utf8", "text-value"])
def test_bad_identify_friction_data(tmp_path, case):
    path = tmp_path / "runs.csv"
    if case == "empty":
        path.write_text("")
    elif case == "not-utf8":
        path.write_bytes(b"\xff\xfe\x00\x01t,q,tau\n")
    elif case == "text-value":
        path.write_text("t,q,tau\n" + "".join(f"{k * 1e-3},{'x' if k == 5 else k},0\n" for k in range(200)))
    r = _pcvg("identify-friction", path, "--out", tmp_path / "p.json", cwd=tmp_path)
    _one_line_error(r, path)
    assert not (tmp_path / "p.json").exists()


# --------------------------------------------------------------------------- what stays exit 1, and the helper
def test_a_failing_simulation_still_exits_1(fmus, tmp_path):
    # a reference beyond the controller's input contract (|q_ref| <= 1e3) from t = 0.02 s: the FMU refuses the
    # step mid-run (a bad start value is an input error now, refused before the run: tests/cli/test_user_mistakes.py)
    r = _simulate(fmus, tmp_path, "--reference", "0 if t < 0.02 else 2e3", controller=fmus / "PcvgPpcVgfeso2.fmu")
    assert r.returncode == 1, r.stderr
    assert "FMU error" in r.stderr and "Traceback" not in r.stderr


def test_check_fmu_file_accepts_the_built_fmus(fmus):
    for path in sorted(fmus.glob("*.fmu")):
        if path.stem.endswith("_fmi3"):
            with pytest.raises(InputError, match=r"fmiVersion '3.0': only FMI 2.0 FMUs are supported"):
                check_fmu_file(path)
            continue
        info = check_fmu_file(path)
        native = path.stem.endswith("_fmi2")
        assert info["model_identifier"] == path.stem and info["pythonfmu"] is not native


@pytest.mark.parametrize("kind", ALL_KINDS)
def test_check_fmu_file_raises_input_error(fmus, tmp_path, kind):
    bad, words = _corrupt(kind, fmus / "PcvgPid2.fmu", tmp_path / f"{kind}.fmu")
    with pytest.raises(InputError) as err:
        check_fmu_file(bad)
    assert isinstance(err.value, ValueError)
    assert str(err.value).startswith(str(bad)) and words in str(err.value) and "\n" not in str(err.value)
