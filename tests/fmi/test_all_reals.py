"""ROS-ready controller FMUs: the all-Reals FMI 2 twin, driven with every variable read and written as a Real
through fmpy's FMI 2 calls (as ROS 2 fmi_adapter does), gives the standard twin's values."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

DOC = Path(__file__).resolve().parents[2] / "docs" / "ros.md"


@pytest.fixture(scope="module")
def reals_dir(tmp_path_factory):
    from pcvg_fmu.fmi.build import native_available

    if not native_available():
        pytest.skip("no C compiler")
    return tmp_path_factory.mktemp("reals")


def _load(fmu, name):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
    slave.instantiate()
    return md, slave


@pytest.mark.parametrize("kind", ["ppc_vgfeso_as", "ppc_vgfeso", "adrc", "pid"])
def test_every_variable_as_a_real(fmu_dir, reals_dir, kind):
    from pcvg_fmu.fmi.build import default_start_values
    from pcvg_fmu.fmi.native_build import NativeControllerSpec
    from pcvg_fmu.fmi.naming import fmu_file
    from pcvg_fmu.fmi.rebuild import fixed_inputs

    values = tuple(sorted(default_start_values(kind, 2).items()))
    reals = NativeControllerSpec(kind, 2, 2, values, all_reals=True).build(reals_dir)
    assert reals.name.endswith("_fmi2_reals.fmu")
    standard = fmu_file(fmu_dir, kind, 2, native=2)
    md_r, fr = _load(reals, "reals")
    md_s, fs = _load(standard, "standard")
    try:
        assert {v.type for v in md_r.modelVariables} == {"Real"}
        assert [(v.name, v.valueReference, v.causality) for v in md_r.modelVariables] == \
               [(v.name, v.valueReference, v.causality) for v in md_s.modelVariables]
        every = [v.valueReference for v in md_r.modelVariables]
        writable = [v for v in md_r.modelVariables if v.causality in ("parameter", "input")]
        bools = [v.valueReference for v in md_s.modelVariables if v.type == "Boolean"]
        s_reals = [v.valueReference for v in md_s.modelVariables if v.type == "Real"]
        assert bools, "each controller has Boolean outputs in its standard twin"

        def read_standard():
            got = dict(zip(s_reals, fs.getReal(s_reals)))
            got.update({vr: float(b) for vr, b in zip(bools, fs.getBoolean(bools))})
            return [got[vr] for vr in every]

        for f in (fr, fs):
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
        # every parameter written as a Real, with its start value (what a bridge does with its ROS parameters)
        params = [v for v in writable if v.causality == "parameter"]
        fr.setReal([v.valueReference for v in params], [float(v.start) for v in params])
        for f in (fr, fs):
            f.exitInitializationMode()
        inputs = fixed_inputs(standard, 300)
        in_vars = [v for v in writable if v.causality == "input"]
        seen = set()
        for k in range(300):
            row = [float(inputs[v.name][k]) for v in in_vars]
            for f in (fr, fs):
                f.setReal([v.valueReference for v in in_vars], row)
                f.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
            a = fr.getReal(every)                 # every variable, parameters and inputs too, as Reals
            b = read_standard()
            assert np.array_equal(np.asarray(a), np.asarray(b)), k
            seen |= {a[every.index(vr)] for vr in bools}
        assert seen <= {0.0, 1.0}
        if kind.startswith("ppc"):
            assert seen == {0.0, 1.0}        # the flags switched over the run (inside[i] is false, then true)
    finally:
        for f in (fr, fs):
            f.terminate()
            f.freeInstance()


def test_the_docs_list_every_non_real_variable(fmu_dir):
    """docs/ros.md's table against the FMI 2 FMUs pcvg build makes (pythonfmu and native, all joint counts)."""
    from fmpy import read_model_description

    found = {}
    for fmu in sorted(fmu_dir.glob("*.fmu")):
        if fmu.name.endswith(("_fmi3.fmu", "_reals.fmu")):
            continue
        for v in read_model_description(str(fmu)).modelVariables:
            if v.type != "Real":
                found.setdefault(re.sub(r"\[\d+\]", "[i]", v.name), set()).add(v.type)
    text = DOC.read_text(encoding="utf-8")
    table = text.split("<!-- non-real-table")[1].split("<!-- end non-real-table")[0]
    listed = set(re.findall(r"^\| `([^`]+)` \|", table, re.M))
    assert listed == set(found)
    assert all(types == {"Boolean"} for types in found.values())


def test_all_reals_is_fmi2_only():
    from pcvg_fmu.fmi.native_build import NativeControllerSpec

    with pytest.raises(ValueError, match="FMI 2 twin only"):
        NativeControllerSpec("pid", 2, 3, all_reals=True)


def test_build_all_reals_option(monkeypatch, tmp_path):
    from pcvg_fmu.fmi.build import fmu_specs

    specs = fmu_specs(joints=(2,), kinds=("pid",), plants=(), reference=False, python=False, native=(2, 3),
                      all_reals=True)
    assert [s.model_identifier for s in specs] == ["PcvgPid2_fmi2", "PcvgPid2_fmi3", "PcvgPid2_fmi2_reals"]
    from pcvg_fmu import cli

    args = cli.build_parser().parse_args(["build", "--all-reals", "--out", str(tmp_path)])
    assert args.all_reals
