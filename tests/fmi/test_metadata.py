"""Honest metadata in every model description (pythonfmu and native, controller and plant), reproducible under
SOURCE_DATE_EPOCH, and default experiments that run."""
from __future__ import annotations

import zipfile

import pytest

from pcvg_fmu.fmi.metadata import package_version

SLOW_DEFAULT_RUNS = {"TwoLinkArm.fmu", "Elfin3Arm.fmu"}      # pythonfmu plants: seconds per 10 s run


def _fmus(fmu_dir):
    return sorted(p for p in fmu_dir.glob("*.fmu"))


def test_every_header_says_who_when_and_under_what_license(fmu_dir):
    from fmpy import read_model_description
    from fmpy.util import fmu_info
    from fmpy.validation import validate_fmu

    fmus = _fmus(fmu_dir)
    assert len(fmus) >= 20
    for fmu in fmus:
        md = read_model_description(str(fmu))
        assert md.generationDateAndTime and md.generationDateAndTime.endswith("Z"), fmu.name
        assert f"{package_version()}" in md.generationTool, (fmu.name, md.generationTool)
        assert md.author in ("pcvg-fmu", "plant_models"), fmu.name
        assert md.license == "MIT" and md.copyright.startswith("Copyright (c)") and md.author in md.copyright
        if fmu.name.endswith(("_fmi2.fmu", "_fmi3.fmu", "_fmi2_reals.fmu")):
            assert "native C build" in md.generationTool
        else:
            assert md.generationTool.startswith("PythonFMU")     # what rewind and io.check_fmu_file read
        assert validate_fmu(str(fmu)) == [], fmu.name
        assert "Generation Date   None" not in fmu_info(str(fmu))


def _md(fmu):
    with zipfile.ZipFile(fmu) as zf:
        return zf.read("modelDescription.xml")


@pytest.mark.parametrize("fmi", [2, 3])
def test_source_date_epoch_makes_the_native_headers_reproducible(tmp_path, monkeypatch, fmi):
    from pcvg_fmu.fmi.build import NativePlantSpec, native_available
    from pcvg_fmu.fmi.native_build import NativeControllerSpec

    if not native_available():
        pytest.skip("no C compiler")
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    for spec in (NativeControllerSpec("pid", 2, fmi), NativePlantSpec("two_link", fmi)):
        a, b = spec.build(tmp_path / "a"), spec.build(tmp_path / "b")
        assert _md(a) == _md(b)
        assert b'generationDateAndTime="2023-11-14T22:13:20Z"' in _md(a)


def test_the_date_is_not_part_of_the_build_digest(tmp_path, monkeypatch):
    """A rebuild at another time does not make an FMU stale: the digest is of the sources."""
    from pcvg_fmu.fmi.build import _is_current, native_available
    from pcvg_fmu.fmi.native_build import NativeControllerSpec

    if not native_available():
        pytest.skip("no C compiler")
    spec = NativeControllerSpec("pid", 2, 2)
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1")
    spec.build(tmp_path)
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1800000000")
    assert _is_current(spec, tmp_path)


def _default_run(fmu):
    from fmpy import read_model_description, simulate_fmu

    md = read_model_description(str(fmu))
    d = md.defaultExperiment
    res = simulate_fmu(str(fmu))          # the default experiment, no inputs: what a tool does on "run"
    assert res["time"][-1] == pytest.approx(float(d.stopTime))
    return md, d


def test_default_experiments_run(fmu_dir):
    for fmu in _fmus(fmu_dir):
        if fmu.name in SLOW_DEFAULT_RUNS:
            continue
        md, d = _default_run(fmu)
        if md.modelName.startswith("Pcvg") and "Reference" not in md.modelName:
            # the paper's case: 10 s at the 1 kHz sample rate
            assert (float(d.startTime), float(d.stopTime), float(d.stepSize)) == (0.0, 10.0, 1e-3), fmu.name


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SLOW_DEFAULT_RUNS))
def test_pythonfmu_plant_default_experiments_run(fmu_dir, name):
    _default_run(fmu_dir / name)
