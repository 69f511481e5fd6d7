"""The native (C) controller FMUs, FMI 2 and FMI 3, against their pythonfmu twins and the FMI rules.

The twins must be interchangeable: the same variables (names, units, descriptions, start values, bounds)
and, fed the same inputs, the same torques bit for bit (C compiled with -ffp-contract=off mirrors the
Python core operation for operation).  Unlike pythonfmu, a native FMU can refuse a call with fmi2Error
and stay usable, so every refusal here is an Error or a Discard, never a Fatal.
"""
import math
import shutil
import subprocess
import tempfile
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from pcvg_fmu.core.controllers.registry import default_params, get_kind, make_controller
from pcvg_fmu.fmi.ccompiler import find_compiler
from pcvg_fmu.fmi.loops import LoopConfig, cosimulate_closed_loop
from pcvg_fmu.fmi.master import CosimError, Cosimulation
from pcvg_fmu.references.trajectories import PaperTwoLinkReference
from tests.fmi._host import FmuHost

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler: the native FMUs are not built")

TWINS = [("ppc_vgfeso", 2), ("adrc", 2), ("pid", 2), ("ppc_vgfeso", 6), ("adrc", 6), ("pid", 6)]
OK, DISCARD, ERROR = 0, 2, 3


def _name(kind, n, fmi=None):
    base = get_kind(kind).model_identifier(n)
    return base + (f"_fmi{fmi}" if fmi else "")


class Fmu(FmuHost):
    """One controller instance (tests/fmi/_host.py), FMI 2 or 3, initialised at t = 0 with ``params`` set in
    initialisation (``init_status``: what exitInitializationMode returned)."""

    def __init__(self, path, params=None, token=None):
        super().__init__(path, name="t", token=token)
        self.enter_init()
        self.set(params or {})
        self.init_status = self.status(self.slave.exitInitializationMode)

    def close(self):
        # as the master: a failed initialisation is freed, not terminated (FMI)
        super().close(terminate=self.init_status == OK)


def _inputs(n, steps, seed=0, ts=1e-3):
    """A varied input record: sinusoid references, a measured q that wanders out of the funnel and back."""
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.5, 3.0, n)
    t = np.arange(steps)[:, None] * ts
    q_ref = 0.4 * np.sin(w * t)
    dq_ref = 0.4 * w * np.cos(w * t)
    ddq_ref = -0.4 * w * w * np.sin(w * t)
    q = q_ref + 0.3 * np.sin(5 * t + rng.uniform(0, 3, n)) * np.exp(-t) + 1e-3 * rng.standard_normal((steps, n))
    return q, q_ref, dq_ref, ddq_ref


def _torques(fmu, record, h=1e-3, signals=("tau",)):
    q, q_ref, dq_ref, ddq_ref = record
    out = []
    for k in range(len(q)):
        fmu.set_joint_inputs(q[k], q_ref[k], dq_ref[k], ddq_ref[k])
        assert fmu.try_step(k * h, h) == OK
        out.append(sum((fmu.joint(s) for s in signals), []))
    return np.array(out)


# ------------------------------------------------------------------ the same FMU, by its description
@pytest.mark.parametrize("kind, n", TWINS)
def test_fmi2_twin_has_the_pythonfmu_variables(fmu_dir, kind, n):
    py = read_model_description(str(fmu_dir / f"{_name(kind, n)}.fmu"))
    nat = read_model_description(str(fmu_dir / f"{_name(kind, n, 2)}.fmu"))
    assert [v.name for v in nat.modelVariables] == [v.name for v in py.modelVariables]
    for a, b in zip(py.modelVariables, nat.modelVariables):
        assert (a.valueReference, a.causality, a.variability, a.type, a.unit, a.description) == \
               (b.valueReference, b.causality, b.variability, b.type, b.unit, b.description), a.name
        assert (a.start is None) == (b.start is None), a.name
        if a.start is not None:
            assert float(a.start) == float(b.start), a.name
        for bound in ("min", "max"):
            assert (getattr(a, bound) is None) == (getattr(b, bound) is None), (a.name, bound)
            if getattr(a, bound) is not None:
                assert float(getattr(a, bound)) == float(getattr(b, bound)), (a.name, bound)
    de_a, de_b = py.defaultExperiment, nat.defaultExperiment
    assert (de_a.startTime, de_a.stopTime, de_a.stepSize) == (de_b.startTime, de_b.stopTime, de_b.stepSize)


@pytest.mark.parametrize("kind, n", TWINS)
def test_fmi3_twin_has_arrays_of_the_same_quantities(fmu_dir, kind, n):
    fmi2 = read_model_description(str(fmu_dir / f"{_name(kind, n, 2)}.fmu"))
    fmi3 = read_model_description(str(fmu_dir / f"{_name(kind, n, 3)}.fmu"))
    by3 = {v.name: v for v in fmi3.modelVariables}
    assert by3["time"].causality == "independent"
    for base in ("q", "q_ref", "dq_ref", "ddq_ref", "tau"):
        assert [int(d.start) for d in by3[base].dimensions] == [n], base
    for v in fmi2.modelVariables:
        base, _, idx = v.name.partition("[")
        a = by3[base]
        assert (a.causality, a.variability, a.unit) == (v.causality, v.variability, v.unit), v.name
        if v.start is not None:
            starts = [float(x) for x in str(a.start).split()] if isinstance(a.start, str) else list(
                np.atleast_1d(a.start))
            assert float(starts[int(idx[:-1]) - 1] if idx else starts[0]) == float(v.start), v.name


def test_every_native_fmu_is_valid_self_contained_and_documented(fmu_dir):
    from fmpy.validation import validate_fmu

    natives = sorted(fmu_dir.glob("*_fmi[23].fmu"))
    assert len(natives) >= 12
    for path in natives:
        assert validate_fmu(str(path)) == [], path.name
        with zipfile.ZipFile(path) as zf:
            names = set(zf.namelist())
        assert "documentation/index.html" in names and any(n.startswith("sources/") for n in names), path.name
        if path.stem.endswith("_fmi3"):
            assert "sources/buildDescription.xml" in names, path.name
        binary = next(n for n in names if n.startswith("binaries/") and n.endswith(".so"))
        with tempfile.TemporaryDirectory() as tmp:
            with zipfile.ZipFile(path) as zf:
                so = zf.extract(binary, tmp)
            if shutil.which("ldd"):
                libs = subprocess.run(["ldd", so], capture_output=True, text=True).stdout
                assert "libpython" not in libs, (path.name, libs)
            nm = subprocess.run(["nm", "-D", "--defined-only", so], capture_output=True, text=True).stdout
            exported = {line.split()[-1] for line in nm.splitlines() if line.strip()}
            assert all(s.startswith("fmi2") or s.startswith("fmi3") for s in exported), sorted(exported)


def test_sources_in_the_fmu_rebuild_it(fmu_dir, tmp_path):
    """A tool can rebuild the binary from sources/ alone (plus the standard FMI headers)."""
    from pcvg_fmu.fmi.ccompiler import compile_shared, fmi_headers

    for fmi in (2, 3):
        path = fmu_dir / f"{_name('ppc_vgfeso', 2, fmi)}.fmu"
        with zipfile.ZipFile(path) as zf:
            zf.extractall(tmp_path / str(fmi))
        src = tmp_path / str(fmi) / "sources"
        compile_shared(sorted(src.glob("*.c")), tmp_path / f"rebuilt{fmi}.so", include_dirs=[src, fmi_headers()])


# ------------------------------------------------------------------ the same torques
@pytest.mark.parametrize("kind, n", TWINS)
def test_native_torques_equal_the_pythonfmu_torques_on_recorded_inputs(fmu_dir, kind, n):
    record = _inputs(n, 1500, seed=n)
    signals = tuple(s.name for s in get_kind(kind).outputs)
    results = []
    for fmi in (None, 2, 3):
        f = Fmu(fmu_dir / f"{_name(kind, n, fmi)}.fmu")
        results.append(_torques(f, record, signals=signals))
        f.close()
    py, c2, c3 = results
    assert np.array_equal(py, c2) and np.array_equal(py, c3)
    assert np.abs(py).max() > 0


@pytest.mark.parametrize("kind", ["ppc_vgfeso", "adrc", "pid"])
def test_closed_loop_paper_case_is_bitwise_equal_with_the_native_controller(fmu_dir, kind):
    """The paper case through our master: pythonfmu controller vs native controller, the same plant."""
    from pcvg_fmu.core.params import flat_params
    from pcvg_fmu.studies.scenarios import PaperTwoLinkCase

    case = PaperTwoLinkCase()
    plant = {"q0[1]": case.q0[0], "q0[2]": case.q0[1], "max_substep": case.plant_max_substep}
    runs = [cosimulate_closed_loop(LoopConfig(fmu_dir / f"{_name(kind, 2, fmi)}.fmu", fmu_dir / "TwoLinkArm.fmu",
                                              case.reference(), 2.0, 1e-3,
                                              controller_params=flat_params(case.controller_params()[kind]),
                                              plant_params=plant)) for fmi in (None, 2)]
    for col in ("tau", "q"):
        assert np.array_equal(runs[0].column(col), runs[1].column(col)), col


# ------------------------------------------------------------------ the FMU-issue guarantees, natively
@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("h", [5e-4, 2.5e-4, 2e-3])
def test_torque_does_not_depend_on_the_communication_step(fmu_dir, fmi, h):
    """Inputs held over each 1 ms sample: the torque at every sample is the same whatever h is."""
    record = _inputs(2, 400)
    ref = Fmu(fmu_dir / f"{_name('ppc_vgfeso', 2, fmi)}.fmu")
    base = _torques(ref, record)
    ref.close()
    f = Fmu(fmu_dir / f"{_name('ppc_vgfeso', 2, fmi)}.fmu")
    q, q_ref, dq_ref, ddq_ref = record
    got, t = [], 0.0
    per = max(1, int(round(1e-3 / h)))
    samples = range(0, len(q), max(1, int(round(h / 1e-3))))
    for k in samples:
        f.set_joint_inputs(q[k], q_ref[k], dq_ref[k], ddq_ref[k])
        for _ in range(per if h < 1e-3 else 1):
            assert f.try_step(t, h) == OK
            t += h
        got.append(f.joint("tau"))
    f.close()
    if h >= 1e-3:       # a 2 ms step runs two samples on the same inputs: compare with that record
        every = int(round(h / 1e-3))
        held = tuple(np.repeat(x[::every], every, axis=0)[:len(q)] for x in record)
        ref = Fmu(fmu_dir / f"{_name('ppc_vgfeso', 2, fmi)}.fmu")
        base = _torques(ref, held)[every - 1::every]
        ref.close()
    assert np.array_equal(np.array(got), base[:len(got)])


@pytest.mark.parametrize("fmi", [2, 3])
def test_fmu_state_and_serialized_state_roll_back_everything(fmu_dir, fmi):
    record = _inputs(2, 600)
    f = Fmu(fmu_dir / f"{_name('ppc_vgfeso', 2, fmi)}.fmu")
    first = _torques(f, tuple(x[:300] for x in record), signals=("tau", "x3_hat", "z"))
    state = f.slave.getFMUState() if fmi == 3 else f.slave.getFMUstate()
    serial = (f.slave.serializeFMUState(state) if fmi == 3 else f.slave.serializeFMUstate(state))
    q, q_ref, dq_ref, ddq_ref = record

    def rest():
        out = []
        for k in range(300, 600):
            f.set_joint_inputs(q[k], q_ref[k], dq_ref[k], ddq_ref[k])
            assert f.try_step(k * 1e-3, 1e-3) == OK
            out.append(f.joint("tau") + f.joint("x3_hat"))
        return np.array(out)

    a = rest()
    (f.slave.setFMUState if fmi == 3 else f.slave.setFMUstate)(state)
    b = rest()
    restored = (f.slave.deserializeFMUState(serial) if fmi == 3 else f.slave.deSerializeFMUstate(serial))
    (f.slave.setFMUState if fmi == 3 else f.slave.setFMUstate)(restored)
    c = rest()
    (f.slave.freeFMUState if fmi == 3 else f.slave.freeFMUstate)(state)
    (f.slave.freeFMUState if fmi == 3 else f.slave.freeFMUstate)(restored)
    f.close()
    assert np.array_equal(a, b) and np.array_equal(a, c) and first.shape == (300, 6)


def test_two_instances_and_two_fmus_keep_their_own_state(fmu_dir):
    """Interleaved instances (different gains) and two kinds in one process, each equal to its Python core."""
    ref = PaperTwoLinkReference()
    params = {"a": ("ppc_vgfeso", {}), "b": ("ppc_vgfeso", {"k2[1]": 10.0, "k2[2]": 10.0}), "c": ("adrc", {})}
    fmus = {k: Fmu(fmu_dir / f"{_name(kind, 2, 2)}.fmu", p) for k, (kind, p) in params.items()}
    from pcvg_fmu.core.controllers.registry import params_from_flat

    cores = {k: make_controller(kind, params_from_flat(kind, 2, {**p, "observer_start": 1.0}))
             for k, (kind, p) in params.items()}
    history = {k: [] for k in fmus}
    for k in range(200):
        t = k * 1e-3
        qk = [0.5 - 0.01 * k, 0.3 + 0.02 * k]
        qr, dqr, ddqr = ref.evaluate(t)
        for key, f in fmus.items():
            f.set_joint_inputs(qk, qr, dqr, ddqr)
            assert f.try_step(t, 1e-3) == OK
            assert f.joint("tau") == cores[key].step(t, qk, qr, dqr, ddqr), (key, k)
            history[key].append(f.joint("tau"))
    assert history["a"] != history["b"]
    for f in fmus.values():
        f.close()


# ------------------------------------------------------------------ refusals: Error or Discard, with a message
@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("name, value", [("q[1]", math.nan), ("q_ref[2]", math.inf), ("ddq_ref[1]", 1e300)])
def test_a_non_finite_input_is_discarded_and_outputs_keep_their_values(fmu_dir, fmi, name, value):
    f = Fmu(fmu_dir / f"{_name('ppc_vgfeso', 2, fmi)}.fmu")
    f.set_joint_inputs([0.1, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    assert f.try_step(0.0, 1e-3) == OK
    before = f.joint("tau") + f.joint("x3_hat")
    f.set({name: value})
    assert f.try_step(1e-3, 1e-3) == DISCARD
    assert f.joint("tau") + f.joint("x3_hat") == before
    f.set({name: 0.0})
    assert f.try_step(1e-3, 1e-3) == OK            # still usable, at the same time
    f.close()
    assert f"input {name}" in f.log


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("params, message", [
    ({"mu_inf[2]": 0.9}, "mu_inf[2] = 0.9: must be < mu0[2] = 0.51"),
    ({"sample_period": 0.0}, "sample_period = 0.0: must be >= 1e-05 and <= 0.1 s"),
    ({"b0[1]": -1.0}, "b0[1] = -1.0: must be > 0 and <= 1e+06"),
    ({"b0[1]": 1e300}, "b0[1] = 1e+300: must be > 0 and <= 1e+06"),
    ({"omegaT[1]": math.nan}, "omegaT[1] = nan: must be > 0 and <= 100000"),
    ({"friction_g4[2]": 1e300}, "friction_g4[2] = 1e+300: must be >= 0 and <= 10000"),
    ({"k2[1]": 0.0}, "k2[1] = 0.0: must be > 0"),
])
def test_a_bad_parameter_fails_initialisation_naming_it(fmu_dir, fmi, params, message):
    f = Fmu(fmu_dir / f"{_name('ppc_vgfeso', 2, fmi)}.fmu", params)
    assert f.init_status == ERROR
    assert f.try_step(0.0, 1e-3) == ERROR          # and says why again
    f.close()
    assert message in f.log


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_do_step_contract(fmu_dir, fmi):
    f = Fmu(fmu_dir / f"{_name('pid', 2, fmi)}.fmu")
    for t, h in ((0.0, 0.0), (0.0, -1e-3), (0.0, math.inf), (0.0, math.nan), (0.0, 5.0), (math.nan, 1e-3),
                 (0.5, 1e-3), (-1e-3, 1e-3)):
        assert f.try_step(t, h) == ERROR, (t, h)
    assert f.try_step(0.0, 1e-3) == OK
    assert f.try_step(1e-3, 1.0) == OK                          # 1000 samples of 1 ms in one call is fine,
    f.close()
    g = Fmu(fmu_dir / f"{_name('pid', 2, fmi)}.fmu", {"sample_period": 1e-5})
    assert g.try_step(0.0, 0.5) == ERROR                        # 50000 samples in one call
    assert g.try_step(0.0, 0.05) == OK
    g.slave.terminate()
    assert g.status(g.slave.doStep, 0.05, 1e-3) == ERROR    # after terminate
    g.slave.freeInstance()
    out = f.log + g.log
    for text in ("the step must be > 0", "time and step must be finite", "a step must start where the last one",
                 "spans more than 10000 samples", "after terminate"):
        assert text in out, text


@pytest.mark.parametrize("fmi", [2, 3])
def test_bad_calls_are_errors_that_name_the_variable(fmu_dir, fmi):
    f = Fmu(fmu_dir / f"{_name('ppc_vgfeso', 2, fmi)}.fmu")
    if fmi == 2:
        calls = [(f.slave.getReal, [999999]), (f.slave.setReal, [f.vr["tau[1]"]], [1.0]),
                 (f.slave.setReal, [f.vr["k2[1]"]], [1.0]), (f.slave.getReal, [f.vr["inside[1]"]]),
                 (f.slave.getBoolean, [f.vr["tau[1]"]])]
    else:
        calls = [(lambda: f.slave.getFloat64([999999], nValues=1),), (lambda: f.slave.setFloat64([f.vr["tau"]],
                 [1.0, 1.0]),), (lambda: f.slave.setFloat64([f.vr["k2"]], [1.0, 1.0]),),
                 (lambda: f.slave.getFloat64([f.vr["q"]], nValues=3),),
                 (lambda: f.slave.setFloat64([f.vr["time"]], [1.0]),)]
    for call, *args in calls:
        assert f.status(call, *args) == ERROR, args
    assert f.try_step(0.0, 1e-3) == OK                          # an Error is not fatal: the FMU goes on
    f.close()
    out = f.log
    assert "valueReference 999999 is not a variable" in out
    assert ("tau[1] is an output" if fmi == 2 else "tau[1] is an output") in out
    assert "is a fixed parameter: set it before exitInitializationMode" in out


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_wrong_instantiation_token_is_refused(fmu_dir, fmi):
    with Cosimulation(1e-3) as sim:
        md = read_model_description(str(fmu_dir / f"{_name('adrc', 2, fmi)}.fmu"))
        folder = extract(str(fmu_dir / f"{_name('adrc', 2, fmi)}.fmu"))
        messages = []
        kw = dict(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=folder,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="t")
        with pytest.raises(Exception, match="[Ff]ailed to instantiate"):
            if fmi == 2:
                FMU2Slave(**kw).instantiate(loggingOn=True, callbacks=sim._logger_callbacks())
            else:
                FMU3Slave(**kw).instantiate(loggingOn=True, logMessage=lambda e, s, c, m: messages.append(m.decode()))
        messages += sim._orphan_messages
        shutil.rmtree(folder, ignore_errors=True)
    assert any("does not match this FMU's modelDescription.xml" in m for m in messages)


def test_our_master_reports_native_refusals_as_errors_with_the_message(fmu_dir):
    with Cosimulation(1e-3) as sim:
        sim.add_fmu("controller", fmu_dir / f"{_name('ppc_vgfeso', 2, 2)}.fmu", {"mu_inf[1]": 0.9})
        with pytest.raises(CosimError, match=r"mu_inf\[1\] = 0.9: must be < mu0\[1\]") as info:
            sim.initialize()
    assert info.value.status == ERROR and info.value.function == "exitInitializationMode"


def test_without_a_compiler_the_build_says_so_and_builds_the_python_fmus(tmp_path, monkeypatch):
    from pcvg_fmu.fmi import build

    monkeypatch.setenv("CC", "no-such-compiler-anywhere")
    notes = []
    built = build.build_all(tmp_path, joints=(2,), kinds=("pid",), plants=False, note=notes.append)
    assert [p.name for p in built] == ["PcvgPid2.fmu"]
    assert notes and "CC = 'no-such-compiler-anywhere': no such program" in notes[0]
    assert "building the Python (pythonfmu) FMUs only" in notes[0]
