"""The FMI Cross-Check tree (rules 4.1) of our native FMUs, with the test playing the importer.

Each FMU is run from its folder's files alone (``_ref.opt``, ``_in.csv``) in fmpy and judged by the rules'
criterion (``fmpy.cross_check.validate_result``: 1000 points, a band of +-20 samples and +-10 % of the
signal's range, fewer than 10 % outside); a wrong ``_ref.csv`` must fail it.
"""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from pcvg_fmu.fmi import cross_check as xc

MODELS = xc.cross_check_models()


@pytest.fixture(scope="module")
def tree(fmu_dir, tmp_path_factory):
    from pcvg_fmu.fmi.build import native_available

    if not native_available():
        pytest.skip("no C compiler: no native FMUs")
    root = tmp_path_factory.mktemp("xc")
    folders = xc.write_cross_check(root, fmu_dir)
    return root, {f.name: f for f in folders}


def test_layout(tree):
    root, folders = tree
    version = xc.tool_version()
    assert sorted(folders) == sorted(m.identifier for m in MODELS)
    for m in MODELS:
        folder = folders[m.identifier]
        assert folder == root / "fmus" / f"{m.fmi}.0" / "cs" / "linux64" / "pcvg-fmu" / version / m.identifier
        names = {p.name for p in folder.iterdir()}
        assert names == {f"{m.identifier}{s}" for s in (".fmu", "_ref.csv", "_ref.opt", "_in.csv", "_cc.log")} | {
            "README.md"}
        opt = (folder / f"{m.identifier}_ref.opt").read_text().splitlines()
        assert [line.split(", ")[0] for line in opt] == ["StartTime", "StopTime", "StepSize", "RelTol"]
        assert all(len(line.split(",")) == 2 and "#" not in line for line in opt)
        ref = xc.flatten(xc.read_table(folder / f"{m.identifier}_ref.csv"))
        assert len(ref.dtype.names) - 1 <= xc.MAX_SIGNALS
        header = (folder / f"{m.identifier}_ref.csv").read_text().splitlines()[0]
        assert header.startswith('"time",') and all(c.startswith('"') for c in header.split(","))
        for suffix in ("_ref.csv", "_in.csv"):
            assert (folder / f"{m.identifier}{suffix}").stat().st_size <= 1_000_000
        assert "Compliance Checker is not installable" in (folder / "README.md").read_text()
        log = (folder / f"{m.identifier}_cc.log").read_text()
        assert "PROBLEMS" not in log and "FAILED" not in log
        if m.fmi == 3:
            assert "no official cross-check folder" in (folder / "README.md").read_text()


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.identifier)
def test_importer_passes(tree, model):
    from fmpy.cross_check.validate_vendor_repo import validate_test_fmu

    folder = tree[1][model.identifier]
    assert validate_test_fmu(str(folder)) == []
    result = xc.run_in_fmpy(folder)
    assert len(result) == 1001
    assert xc.judge(folder, result) is None
    # far inside the band: the controllers bit for bit, the plants to rounding (fmpy and our master reach the
    # communication points by different time arithmetic, which the plants' integrators see)
    ref = xc.flatten(xc.read_table(folder / f"{model.identifier}_ref.csv"))
    flat = xc.flatten(np.asarray(result))
    for name in ref.dtype.names:
        if model.role == "controller":
            np.testing.assert_array_equal(flat[name], ref[name], err_msg=name)
        else:
            close = np.isclose(flat[name], ref[name], rtol=1e-11, atol=1e-12)
            # ddq feeds through from tau: at the step's first grid point fmpy records the output before it sets
            # the new input, our master after (the output at t for the input at t); one sample, inside the band
            allowed = {int(np.ceil(xc.STEP_TIME / xc.STEP_SIZE))} if name.startswith("ddq") else set()
            assert set(np.flatnonzero(~close)) <= allowed, name


def test_the_whole_tree_validates_as_a_vendor_repository(tree):
    """fmpy's validate_vendor_repo over the tree (it validates the FMI 1.0 / 2.0 folders; 3.0 has none)."""
    from fmpy.cross_check.validate_vendor_repo import validate_repo

    fmus, results, problems = validate_repo(str(tree[0]))
    assert (fmus, results, problems) == (10, 0, [])


def test_every_input_has_a_column(tree):
    from fmpy import read_model_description

    for m in MODELS:
        folder = tree[1][m.identifier]
        md = read_model_description(str(folder / f"{m.identifier}.fmu"))
        inputs = {v.name for v in md.modelVariables if v.causality == "input"}
        header = (folder / f"{m.identifier}_in.csv").read_text().splitlines()[0]
        assert {c.strip('"') for c in header.split(",")[1:]} == inputs


def test_default_experiment_step_gives_the_same_run(tree):
    """fmpy's cross-check runner communicates at the default-experiment step (doubled until <= 1000 steps):
    with StopTime 1 s that step is StepSize, so both conventions make the same run."""
    from fmpy import read_model_description

    for m in MODELS:
        folder = tree[1][m.identifier]
        d = read_model_description(str(folder / f"{m.identifier}.fmu")).defaultExperiment
        assert float(d.stepSize) == xc.STEP_SIZE
        assert xc.STOP_TIME / float(d.stepSize) <= 1000 + 1e-9
    # and a run that leaves the step to fmpy (the default experiment's) is the run of StepSize
    from fmpy import simulate_fmu

    m = xc.CrossCheckModel("controller", "ppc_vgfeso", 2)
    folder = tree[1][m.identifier]
    ref = xc.read_table(folder / f"{m.identifier}_ref.csv")
    res = simulate_fmu(str(folder / f"{m.identifier}.fmu"), stop_time=xc.STOP_TIME,
                       input=xc.read_table(folder / f"{m.identifier}_in.csv"), output=list(ref.dtype.names[1:]))
    assert len(res) == len(ref) and all(np.array_equal(res[n], ref[n]) for n in ref.dtype.names)


def test_wrong_reference_fails(tree, tmp_path):
    m = xc.CrossCheckModel("controller", "ppc_vgfeso", 2)
    src = tree[1][m.identifier]
    bad = tmp_path / "fmus" / src.relative_to(tree[0] / "fmus")
    shutil.copytree(src, bad)
    ref_path = bad / f"{m.identifier}_ref.csv"
    ref = xc.read_table(ref_path)
    ref["tau[1]"] = ref["tau[1]"][::-1]                 # the right values, in the wrong order
    xc.write_table(ref_path, ref)
    why = xc.judge(bad)
    assert why is not None and "tau[1]" in why and "outside epsilon band" in why
    # a small bias (2 % of the range) stays inside the band: the criterion is the rules', not equality
    ref = xc.read_table(src / f"{m.identifier}_ref.csv")
    ref["tau[1]"] = ref["tau[1]"] + 0.02 * np.ptp(ref["tau[1]"])
    xc.write_table(ref_path, ref)
    assert xc.judge(bad) is None


def test_cli_writes_the_tree(fmu_dir, tmp_path, monkeypatch):
    from pcvg_fmu import cli
    from pcvg_fmu.fmi import build

    monkeypatch.setattr(build, "build_all", lambda *a, **k: [])        # the FMUs are the fixture's
    assert cli.main(["build", "--out", str(fmu_dir), "--cross-check", str(tmp_path)]) == 0
    folder = xc.model_dir(tmp_path, xc.CrossCheckModel("plant", "two_link", 3))
    assert (folder / "TwoLinkArm_fmi3_ref.csv").is_file()
