"""The closed loop as an SSP 1.0 archive (pcvg_fmu.fmi.ssp) and in three engines (pcvg_fmu.fmi.engines).

* The exported SSP of the two-link loop (native controller + native plant, the paper's start values) validates
  against fmpy's SSP XSDs, and validate_ssp reports every problem of a broken archive at once.
* libcosim (libcosimpy, ``CosimExecution.from_ssp_file``) and Ecos (ecospy, ``EcosSimulation(ssp_path=...)``)
  run that archive unchanged and agree with our master in Jacobi order to 1e-9 over 10 s, every column of the
  CSV layout, for the three controllers -- except, in libcosim, the plant's feedthrough output ddq[i], which
  libcosim reads before the step's new torque is set (reported, not compared).  Also with the pythonfmu FMUs
  and with the reference FMU in the loop.
* fmpy's SSP reader (``fmpy.ssp.simulation.simulate_ssp``): see the two fmpy tests.
* engines.run writes the CSV layout of ``pcvg simulate`` with every engine; Gauss-Seidel is refused for libcosim
  and Ecos with a message.

The controllers see a constant reference here (q_ref = 0: no reference FMU) unless the reference FMU is in the
loop: the paper's two-link reference exists only as a Python reference of our master.  Run with ``-s`` for the
figures (max differences, wall times).
"""
import inspect
import json
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest

from pcvg_fmu.studies.scenarios import paper_start_values
from pcvg_fmu.fmi import engines
from pcvg_fmu.fmi.naming import fmu_file
from pcvg_fmu.fmi.ssp import NS, SSD_NAME, export_ssp, read_ssp, validate_ssp

KINDS = ("ppc_vgfeso", "adrc", "pid")
TOL = 1e-9
#: The loop's length in libcosim and Ecos (s); fmpy's SSP reader, which makes one Python FMI call per connector
#: and step, gets FMPY_STOP.
STOP = 10.0
FMPY_STOP = 2.0
EXTERNAL = ("libcosim", "ecos")


def _native(fmu_dir, kind):
    ctrl, plant = fmu_file(fmu_dir, kind, 2, native=2), Path(fmu_dir) / "TwoLinkArm_fmi2.fmu"
    if not (ctrl.exists() and plant.exists()):
        pytest.skip(f"no native FMUs in {fmu_dir} (no C compiler when they were built)")
    return ctrl, plant


def _paper_values(kind):
    cparams, pparams = paper_start_values(kind)
    return {"controller": cparams, "plant": pparams}


@pytest.fixture(scope="module")
def loops(fmu_dir, tmp_path_factory):
    """kind -> the exported SSP of the native two-link loop with the paper case's start values."""
    root = tmp_path_factory.mktemp("ssp")
    out = {}
    for kind in KINDS:
        ctrl, plant = _native(fmu_dir, kind)
        out[kind] = export_ssp(ctrl, plant, root / f"{kind}.ssp", start_values=_paper_values(kind),
                               stop_time=STOP)
    return out


@pytest.fixture(scope="module")
def ours(loops):
    """Our master on each archive, Jacobi (cached per kind)."""
    cache = {}

    def get(kind):
        if kind not in cache:
            cache[kind] = engines.run("pcvg", loops[kind], order="jacobi")
        return cache[kind]

    return get


def _engine(name):
    """Skip unless ``name`` can run here (its package, and for Ecos libtbb)."""
    why = engines.unavailable(name)
    if why:
        pytest.skip(why)


def _compare(run, ref, skip=()):
    """Max |difference| per column (every column of the layout, ``skip`` aside); asserts the same layout."""
    assert run.columns() == ref.columns()
    assert len(run.data) == len(ref.data)
    return {c: float(np.max(np.abs(run.data[c] - ref.data[c]))) for c in ref.columns() if c not in skip}


# ------------------------------------------------------------------ the archive
def test_exported_ssp_of_the_two_link_loop_validates(loops, fmu_dir):
    path = loops["ppc_vgfeso"]
    assert validate_ssp(path) == []
    from fmpy.ssp.ssd import read_ssd                                 # fmpy's reader validates the .ssd too

    read_ssd(str(path))
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
    assert {SSD_NAME, "resources/PcvgPpcVgfeso2_fmi2.fmu", "resources/TwoLinkArm_fmi2.fmu",
            "resources/controller.ssv", "resources/plant.ssv"} <= names
    loop = read_ssp(path, Path(str(path) + ".x"))
    assert loop.n_joints == 2 and loop.step_size == 1e-3 and loop.stop_time == STOP
    assert sorted(loop.connections) == sorted([("plant", f"q[{i}]", "controller", f"q[{i}]") for i in (1, 2)]
                                              + [("controller", f"tau[{i}]", "plant", f"tau[{i}]") for i in (1, 2)])
    want = _paper_values("ppc_vgfeso")
    assert loop.start_values == {c: {k: float(v) for k, v in d.items()} for c, d in want.items()}   # exact doubles
    assert loop.parameter_sets == ["start_values"]


def test_exported_ssp_with_the_reference_fmu_validates(fmu_dir, tmp_path):
    from pcvg_fmu.fmi.joints import JointCountError

    ctrl, plant = Path(fmu_dir) / "PcvgAdrc6_fmi2.fmu", Path(fmu_dir) / "Elfin3Arm_fmi2.fmu"
    reference = Path(fmu_dir) / "PcvgElfinReference.fmu"
    path = export_ssp(ctrl, plant, tmp_path / "ref.ssp", reference_fmu=reference,
                      start_values={"reference": {"trajectory": 1.0}})
    assert validate_ssp(path) == []
    loop = read_ssp(path, tmp_path / "x")
    assert len(loop.connections) == 12 + 18 and set(loop.fmus) == {"controller", "plant", "reference"}
    # a reference FMU with fewer joints than the loop is refused (issue 19: joint counts compared before anything
    # runs); one with more feeds the loop from its first joints (test_engines_agree_with_the_reference_fmu_in_the_loop)
    two_ref = tmp_path / "TwoJointReference.fmu"
    _drop_outputs(reference, two_ref, keep=2)
    with pytest.raises(JointCountError, match=r"has 6 joints .* reference .* has 2 .*joints 3..6 would get no"):
        export_ssp(ctrl, plant, tmp_path / "bad.ssp", reference_fmu=two_ref)
    assert not (tmp_path / "bad.ssp").exists()


def _drop_outputs(src, dst, keep: int) -> None:
    """A copy of the reference FMU ``src`` whose outputs past its first ``keep`` joints are renamed away."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                for base in ("q_ref", "dq_ref", "ddq_ref"):
                    for i in range(keep + 1, 7):
                        text = text.replace(f'name="{base}[{i}]"', f'name="spare_{base}_{i}"')
                data = text.encode()
            zout.writestr(item, data)


def test_validate_ssp_reports_every_problem(loops, tmp_path):
    src, bad = loops["pid"], tmp_path / "bad.ssp"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == SSD_NAME:
                text = data.decode()
                text = text.replace('name="tau[2]" kind="output"', 'name="tau[2]" kind="input"')
                text = text.replace('<ssd:Connector name="q[1]" kind="input">\n            <ssc:Real/>\n'
                                    '          </ssd:Connector>\n', '')
                text = text.replace('baseStepSize="0.001"', 'baseStepSize="-1"')
                data = text.encode()
            elif item.filename == "resources/plant.ssv":
                data = data.decode().replace('name="q0[1]"', 'name="q0[9]"').replace(' version="1.0"', "").encode()
            zout.writestr(item, data)
    problems = validate_ssp(bad)
    text = "\n".join(problems)
    print(text)
    assert "controller.q[1] is not a declared connector" in text
    assert "connector 'tau[2]' is input, the variable is output" in text
    assert "tau[2] is input, expected output" in text
    assert "resources/plant.ssv (line" in text and "version" in text          # the XSD: version is required
    assert "parameter 'q0[9]' is not a variable" in text
    assert "baseStepSize = -1" in text
    assert validate_ssp(tmp_path / "missing.ssp")[0].endswith("not a readable zip archive: "
                                                              f"[Errno 2] No such file or directory: "
                                                              f"'{tmp_path / 'missing.ssp'}'")


def test_export_refuses_what_is_not_the_loop(fmu_dir, tmp_path):
    ctrl, plant = _native(fmu_dir, "pid")
    with pytest.raises(ValueError, match=r"has no variable 'kp\[3\]' \(did you mean kp\[1\], kp\[2\]\?\)"):
        export_ssp(ctrl, plant, tmp_path / "a.ssp", start_values={"controller": {"kp[3]": 1.0}})
    with pytest.raises(ValueError, match=r"controller.tau\[1\] is output/continuous: only parameters and inputs"):
        export_ssp(ctrl, plant, tmp_path / "a.ssp", start_values={"controller": {"tau[1]": 1.0}})
    with pytest.raises(ValueError, match="start values for 'reference', but the loop has no reference FMU"):
        export_ssp(ctrl, plant, tmp_path / "a.ssp", start_values={"reference": {"trajectory": 1.0}})
    with pytest.raises(ValueError, match=r"the plant FMU has no inputs tau\[i\] \(a plant of this contract has "
                                         r"inputs tau\[1..n\] and outputs q\[1..n\]\)"):
        export_ssp(ctrl, ctrl, tmp_path / "a.ssp")
    assert not (tmp_path / "a.ssp").exists()


# ------------------------------------------------------------------ libcosim and Ecos against our master
@pytest.mark.parametrize("engine", EXTERNAL)
@pytest.mark.parametrize("kind", KINDS)
def test_engine_runs_the_ssp_as_our_master_in_jacobi_order(loops, ours, engine, kind, tmp_path):
    _engine(engine)
    ref = ours(kind)
    run = engines.run(engine, loops[kind], order="jacobi", out_csv=tmp_path / f"{engine}.csv")
    fed = engines.feedthrough_columns(engines._models(read_ssp(loops[kind], tmp_path / "x")))
    skip = fed if engine == "libcosim" else ()
    diff = _compare(run, ref, skip)
    worst = max(diff, key=diff.get) if max(diff.values()) > 0 else "every column"
    diff.setdefault("every column", 0.0)
    extra = ""
    if skip:
        extra = "; not compared (feedthrough, read before the new inputs): " + ", ".join(
            f"{c} {float(np.max(np.abs(run.data[c] - ref.data[c]))):.3g}" for c in skip)
    print(f"{kind}: {engine} vs our master (Jacobi, {STOP:g} s, from the SSP): max |diff| {diff[worst]:.3g} "
          f"({worst}), bitwise {all(v == 0 for v in diff.values())}; wall {run.wall_s:.2f} s (stepping "
          f"{run.stepping_s:.2f} s), ours {ref.wall_s:.2f} s (stepping {ref.stepping_s:.2f} s){extra}")
    assert max(diff.values()) <= TOL
    assert abs(ref.data["q[1]"][-1] - ref.data["q[1]"][0]) > 0.1            # the arm really moved from q(0) = 0.5
    header = (tmp_path / f"{engine}.csv").read_text().splitlines()[0]
    assert header == ",".join(f'"{c}"' if "[" in c else c for c in ref.columns())


@pytest.mark.parametrize("engine", EXTERNAL)
def test_engine_runs_the_pythonfmu_loop(fmu_dir, engine, tmp_path):
    _engine(engine)
    ssp = export_ssp(fmu_file(fmu_dir, "adrc", 2), Path(fmu_dir) / "TwoLinkArm.fmu", tmp_path / "py.ssp",
                     start_values=_paper_values("adrc"), stop_time=FMPY_STOP)
    ref = engines.run("pcvg", ssp, order="jacobi")
    run = engines.run(engine, ssp, order="jacobi")
    diff = _compare(run, ref, ("ddq[1]", "ddq[2]") if engine == "libcosim" else ())
    print(f"pythonfmu ADRC + TwoLinkArm: {engine} vs our master (Jacobi, {FMPY_STOP:g} s): max |diff| "
          f"{max(diff.values()):.3g}; wall {run.wall_s:.2f} s, ours {ref.wall_s:.2f} s")
    assert max(diff.values()) <= TOL


def test_engines_agree_with_the_reference_fmu_in_the_loop(fmu_dir, tmp_path):
    """Native ADRC + native plant driven by PcvgElfinReference (pythonfmu; joint cosine on joints 1-2)."""
    ctrl, plant = _native(fmu_dir, "adrc")
    values = {**_paper_values("adrc"), "reference": {"trajectory": 1.0, "start[1]": 0.5, "start[2]": 0.5,
                                                     "amplitude[1]": 0.1, "amplitude[2]": -0.1}}
    ssp = export_ssp(ctrl, plant, tmp_path / "ref.ssp", reference_fmu=Path(fmu_dir) / "PcvgElfinReference.fmu",
                     start_values=values, stop_time=4.0)
    ref = engines.run("pcvg", ssp)
    assert np.ptp(ref.data["q_ref[2]"]) == pytest.approx(0.2, rel=1e-6)     # the reference FMU drove the loop
    for engine in EXTERNAL:
        if engines.unavailable(engine):
            continue
        run = engines.run(engine, ssp)
        diff = _compare(run, ref, ("ddq[1]", "ddq[2]") if engine == "libcosim" else ())
        print(f"with the reference FMU: {engine} vs our master (Jacobi, 4 s): max |diff| {max(diff.values()):.3g}; "
              f"wall {run.wall_s:.2f} s, ours {ref.wall_s:.2f} s")
        assert max(diff.values()) <= TOL


# ------------------------------------------------------------------ fmpy's SSP reader
def _fmpy_ssp(ssp, stop):
    """fmpy's simulate_ssp on ``ssp``.  It does not apply the .ssd's ParameterBindings (it reads them, but
    simulate_ssp takes its start values only from its ``parameter_set`` argument, named ``<component>.<name>``):
    the bound sets are handed over that way."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    ssd = read_ssd(str(ssp))
    values = ParameterSet(name="bound")
    for comp in ssd.system.elements:
        for binding in comp.parameterBindings:
            for pset in binding.parameterValues:
                values.parameters += [Parameter(name=f"{comp.name}.{p.name}", type=p.type, value=p.value)
                                      for p in pset.parameters]
    return simulate_ssp(str(ssp), stop_time=stop, step_size=1e-3, parameter_set=values)


def _fmpy_vs_ours(result, ref, n):
    """Max |dq| and |dtau| over our first ``n`` rows.  fmpy's row k holds every connector after step k: the
    controller's outputs of its doStep from t_k (our row k) and the plant's outputs at t_{k+1} (our row k + 1)."""
    assert len(result) >= n
    dtau = max(float(np.max(np.abs(result[f"controller.{c}"][:n] - ref.data[c][:n]))) for c in ("tau[1]", "tau[2]"))
    dq = max(float(np.max(np.abs(result[f"plant.{c}"][:n - 1] - ref.data[c][1:n])))
             for c in ("q[1]", "q[2]", "dq[1]", "dq[2]"))
    return dq, dtau


def test_fmpy_ssp_reader_on_the_exported_loop(loops, ours):
    from importlib.metadata import version

    import fmpy.ssp.simulation

    ref, n = ours("adrc"), int(round(FMPY_STOP / 1e-3))        # our 10 s Jacobi run, its first FMPY_STOP seconds
    result = _fmpy_ssp(loops["adrc"], FMPY_STOP)
    dq, dtau = _fmpy_vs_ours(result, ref, n)
    print(f"fmpy {version('fmpy')} simulate_ssp vs our master (Jacobi, {FMPY_STOP:g} s): max |dq| {dq:.3g}, max "
          f"|dtau| {dtau:.3g}; {len(result)} rows (ours {n})")
    if dq <= TOL and dtau <= TOL:
        return
    source = inspect.getsource(fmpy.ssp.simulation.simulate_ssp)
    assert "connector.value = 0.0" in source, "fmpy's SSP reader changed and still disagrees: look again"
    pytest.skip(
        f"fmpy {version('fmpy')}'s simulate_ssp cannot run this loop as a co-simulation master: it starts every "
        "connector at 0.0 instead of the FMUs' outputs after initialisation (simulate_ssp: 'connector.value = "
        "0.0'), so the controller's first doStep reads q = [0, 0] instead of the plant's q(0) = [0.5, 0.5] and the "
        f"loop runs from another first sample (max |dq| {dq:.3g} rad, rad/s, max |dtau| {dtau:.3g} N m against "
        f"our Jacobi master over {FMPY_STOP:g} s). It also ignores the .ssd's ParameterBindings (the start values "
        "were handed to it as parameter_set) and advances time by t += h (one row too many). With the plant "
        "starting at q(0) = 0 it agrees bit for bit: test_fmpy_ssp_reader_agrees_when_the_plant_starts_at_zero")


def test_fmpy_ssp_reader_agrees_when_the_plant_starts_at_zero(fmu_dir, tmp_path):
    """fmpy's 0.0 start of every connector is then the plant's true initial output: the loops are the same."""
    ctrl, plant = _native(fmu_dir, "adrc")
    values = _paper_values("adrc")
    values["plant"].update({"q0[1]": 0.0, "q0[2]": 0.0})
    ssp = export_ssp(ctrl, plant, tmp_path / "zero.ssp", start_values=values, stop_time=FMPY_STOP)
    ref = engines.run("pcvg", ssp, order="jacobi")
    result = _fmpy_ssp(ssp, FMPY_STOP)
    dq, dtau = _fmpy_vs_ours(result, ref, len(ref.data))
    bitwise = dq == 0 and dtau == 0
    print(f"fmpy simulate_ssp, plant from q(0) = 0: max |dq| {dq:.3g}, max |dtau| {dtau:.3g}, bitwise {bitwise}")
    assert dq <= TOL and dtau <= TOL
    assert np.max(np.abs(ref.data["tau[1]"])) > 1.0                    # gravity and the disturbance load it


# ------------------------------------------------------------------ engines.run
def _header(path):
    return Path(path).read_text().splitlines()[0]


def test_every_engine_writes_the_csv_layout_of_pcvg_simulate(fmu_dir, tmp_path):
    from pcvg_fmu.cli import main

    ctrl, plant = _native(fmu_dir, "ppc_vgfeso")
    values = _paper_values("ppc_vgfeso")
    (tmp_path / "values.json").write_text(json.dumps(values))
    assert main(["simulate", "--controller", str(ctrl), "--plant", str(plant), "--reference", "0", "--order",
                 "jacobi", "--start-values", str(tmp_path / "values.json"), "--stop-time", "0.2",
                 "--out", str(tmp_path / "cli.csv"), "--quiet"]) == 0
    fmus = {"controller": ctrl, "plant": plant}
    headers = {}
    for engine in engines.ENGINES:
        if engines.unavailable(engine):
            continue
        out = tmp_path / f"{engine}.csv"
        run = engines.run(engine, fmus, stop_time=0.2, order="jacobi", start_values=values, out_csv=out)
        headers[engine] = _header(out)
        assert run.columns()[0] == "time" and len(run.data) == 200
    print("engines writing the layout of pcvg simulate:", ", ".join(headers))
    assert set(headers.values()) == {_header(tmp_path / "cli.csv")}
    # our engine through engines.run is pcvg simulate (a q_ref = 0 expression is the constant reference 0)
    assert (tmp_path / "pcvg.csv").read_text() == (tmp_path / "cli.csv").read_text()
    gs = engines.run("pcvg", fmus, stop_time=0.2, order="gauss-seidel", start_values=values)
    assert gs.columns() == run.columns() and gs.order == "gauss-seidel"


@pytest.mark.parametrize("engine", EXTERNAL)
def test_gauss_seidel_is_refused_for_the_parallel_engines(loops, engine):
    with pytest.raises(engines.OrderNotSupported, match=r"cannot step in Gauss-Seidel order: .* steps every FMU in "
                                                        r"parallel .* our master's alone: use --engine pcvg"):
        engines.run(engine, loops["pid"], order="gauss-seidel")
    assert issubclass(engines.OrderNotSupported, ValueError)


def test_run_names_bad_requests(loops):
    with pytest.raises(ValueError, match="engine = 'openmodelica': must be one of pcvg, libcosim, ecos"):
        engines.run("openmodelica", loops["pid"])
    with pytest.raises(ValueError, match="stop time = inf: must be a finite number > 0"):
        engines.run("pcvg", loops["pid"], stop_time=math.inf)
    with pytest.raises(ValueError, match=r"expected an SSP archive \(.ssp\)"):
        engines.run("pcvg", str(loops["pid"]).replace(".ssp", ".fmu"))


# ------------------------------------------------------------------ the command line
def _cli_has_engines() -> bool:
    from pcvg_fmu.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    return "export-ssp" in sub.choices


@pytest.mark.skipif(not _cli_has_engines(), reason="the CLI wiring of export-ssp and simulate --engine (a diff to "
                                                   "pcvg_fmu/cli.py) is not applied")
def test_cli_export_ssp_then_simulate_in_every_engine(fmu_dir, tmp_path, capsys):
    from pcvg_fmu.cli import main

    _native(fmu_dir, "adrc")
    (tmp_path / "values.json").write_text(json.dumps(_paper_values("adrc")))
    ssp = tmp_path / "loop.ssp"
    assert main(["export-ssp", "--controller", str(fmu_file(fmu_dir, "adrc", 2)), "--plant",
                 str(Path(fmu_dir) / "TwoLinkArm.fmu"), "--native", "--start-values", str(tmp_path / "values.json"),
                 "--set", "plant.q0[2]=0.4", "--stop-time", "0.5", "--out", str(ssp)]) == 0
    assert "valid against the SSP 1.0 XSDs" in capsys.readouterr().out
    assert validate_ssp(ssp) == []
    with zipfile.ZipFile(ssp) as zf:
        assert "resources/PcvgAdrc2_fmi2.fmu" in zf.namelist()               # --native: the twins are packed
    assert read_ssp(ssp, tmp_path / "x").start_values["plant"]["q0[2]"] == 0.4
    texts = {}
    for engine in engines.ENGINES:
        if engines.unavailable(engine):
            continue
        out = tmp_path / f"{engine}.csv"
        assert main(["simulate", "--engine", engine, "--ssp", str(ssp), "--order", "jacobi", "--out", str(out),
                     "--quiet"]) == 0
        assert f"engine {engine}, jacobi order, 500 steps" in capsys.readouterr().out
        texts[engine] = out.read_text()
    assert len({t.splitlines()[0] for t in texts.values()}) == 1
    if "ecos" in texts:
        assert texts["ecos"] == texts["pcvg"]                                # Ecos: bit for bit, ddq included
    assert main(["simulate", "--engine", "libcosim", "--ssp", str(ssp), "--order", "gauss-seidel",
                 "--out", str(tmp_path / "gs.csv")]) == 2
    assert "cannot step in Gauss-Seidel order" in capsys.readouterr().err
    assert main(["simulate", "--engine", "ecos", "--controller", str(fmu_file(fmu_dir, "adrc", 2, native=2)),
                 "--plant", str(Path(fmu_dir) / "TwoLinkArm_fmi2.fmu"), "--reference", "paper",
                 "--out", str(tmp_path / "p.csv")]) == 2
    assert "Python references of --engine pcvg" in capsys.readouterr().err
