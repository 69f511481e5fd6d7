"""Reliability of the native (C) FMUs: long runs, many instances, hostile values.

* Soak: 10^6 steps of each native FMI 2 controller (2 and 6 joints) in the C host (pcvg_fmu/native/native_host.c,
  no Python in the process; through fmpy a million steps would take minutes): every status OK, every
  torque finite, and the host's VmRSS flat within 1 MiB between the end of a warm-up and the end.
* Cycles: 10,000 instantiate / initialise / 10 doSteps / terminate / free cycles of each native controller
  and native plant, in one C host process: VmRSS growth < 1 MiB.
* Fuzz (hypothesis): every parameter, input and the communication step of the native FMI 2 and FMI 3
  controllers, through fmpy, with non-finite, huge, negative, zero, tiny and ordinary values.  No crash, no
  call slower than HANG, never Fatal; exitInitializationMode fails (fmi2Error / fmi3Error, with a message
  naming a parameter that was set) exactly when the Python twin's rules refuse the parameters; a step that
  returns OK has finite outputs; a refused step (Discard or Error) leaves the outputs as they were.

Run with ``-s`` to see the figures.
"""
import math
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from pcvg_fmu.fmi.native_host import compile_host, extract_fmu, host_config, run_host
from pcvg_fmu.fmi.ccompiler import find_compiler
from pcvg_fmu.fmi.naming import fmu_file
from tests.fmi._host import FmuHost

pytestmark = [pytest.mark.slow,   # soaks, 10^4 cycles and fuzzing: long by design (python -m pytest -m slow)
              pytest.mark.skipif(find_compiler() is None, reason="no C compiler: the native FMUs and the C host "
                                 "cannot be built")]

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

KINDS = ("ppc_vgfeso", "adrc", "pid")
CONTROLLERS = [(k, n) for n in (2, 6) for k in KINDS]
RSS_BOUND_KIB = 1024
HANG = 0.5          # s: a native call that takes longer counts as a hang (they take microseconds)
SOAK_STEPS = 1_000_000
CYCLES = 10_000


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    from pcvg_fmu.fmi.build import NativePlantSpec
    from pcvg_fmu.fmi.native_build import NativeControllerSpec

    root = tmp_path_factory.mktemp("native_reliability")
    fmus = root / "fmus"
    for kind, n in CONTROLLERS:
        for fmi in (2, 3):
            NativeControllerSpec(kind, n, fmi).build(fmus)
    plants, why = {}, {}
    for name in ("two_link", "elfin3"):
        try:
            plants[name] = NativePlantSpec(name).build(fmus)
        except Exception as exc:             # the native plants are another engineer's work in progress
            why[name] = f"the native {name} plant does not build: {type(exc).__name__}: {exc}"
    return {"root": root, "fmus": fmus, "host": compile_host(root), "plants": plants, "no_plant": why}


# ------------------------------------------------------------------ soak and cycles (C host)
@pytest.mark.parametrize("kind,n", CONTROLLERS)
def test_soak_a_million_steps_with_flat_rss(env, kind, n, tmp_path):
    ctrl = extract_fmu(fmu_file(env["fmus"], kind, n, native=2), tmp_path / "x")
    cfg = host_config(tmp_path / "soak.cfg", ctrl, n, steps=SOAK_STEPS)
    r = run_host(env["host"], "soak", cfg, timeout=300)
    growth = r["rss_end_kib"] - r["rss_warm_kib"]
    print(f"{kind}{n}: {r['steps']} steps in {r['wall_s']:.2f} s ({1e6 * r['wall_s'] / r['steps']:.2f} us/step with "
          f"set+doStep+get); VmRSS {r['rss_warm_kib']} KiB after {r['warmup_steps']} steps, {r['rss_end_kib']} KiB "
          f"at the end (growth {growth} KiB); max |tau| {r['max_abs_tau']:.3g}")
    assert r["not_ok_or_not_finite"] == 0
    assert r["rss_warm_kib"] > 0
    assert growth < RSS_BOUND_KIB


def _cycle_targets():
    out = [(f"{k}{n}", (k, n)) for k, n in CONTROLLERS if n == 2] + [("ppc_vgfeso6", ("ppc_vgfeso", 6))]
    return out + [("two_link plant", "two_link"), ("elfin3 plant", "elfin3")]


@pytest.mark.parametrize("target", [t for _, t in _cycle_targets()], ids=[i for i, _ in _cycle_targets()])
def test_ten_thousand_instantiate_free_cycles_keep_rss_flat(env, target, tmp_path):
    if isinstance(target, str):
        if target not in env["plants"]:
            pytest.skip(env["no_plant"][target])
        fmu = extract_fmu(env["plants"][target], tmp_path / "x")
        cfg = host_config(tmp_path / "cycles.cfg", fmu, 2, steps=CYCLES, with_io=False)
        label = f"{target} plant"
    else:
        kind, n = target
        fmu = extract_fmu(fmu_file(env["fmus"], kind, n, native=2), tmp_path / "x")
        cfg = host_config(tmp_path / "cycles.cfg", fmu, n, steps=CYCLES, fixed=[0.1] * (2 * n) + [0.0] * (2 * n))
        label = f"{kind}{n}"
    r = run_host(env["host"], "cycles", cfg, timeout=300)
    growth = r["rss_end_kib"] - r["rss_warm_kib"]
    print(f"{label}: {r['cycles']} cycles, {r['us_per_cycle']:.1f} us each; VmRSS {r['rss_warm_kib']} KiB after "
          f"{r['warmup_cycles']} cycles, {r['rss_end_kib']} KiB at the end (growth {growth} KiB)")
    assert growth < RSS_BOUND_KIB


# ------------------------------------------------------------------ fuzz (fmpy)
#: Values a hostile user types: extremes, specials, signs, and ordinary numbers (as tests/fmi/test_fuzz_fmus.py).
VALUES = st.one_of(st.sampled_from([0.0, -0.0, 1.0, -1.0, 1e300, -1e300, math.inf, -math.inf, math.nan, 1e-300,
                                    5e-324, 1e-3, 0.5, 2.0, 100.0, 1e4, 1e6]),
                   st.floats(allow_nan=True, allow_infinity=True, width=64))
#: Parameters: a hostile value one time in three, else an ordinary positive one (most of which the rules accept).
PARAM_VALUES = st.integers(0, 2).flatmap(lambda k: VALUES if k == 0 else st.floats(1e-2, 1e2))
#: Inputs: a hostile value one time in six, else what a running arm gives (so that many steps run).
INPUT_VALUES = st.integers(0, 5).flatmap(lambda k: VALUES if k == 0 else st.floats(-3.0, 3.0))
STEPS_H = st.sampled_from([1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 5e-4, 2e-3, 0.0, -1e-3, 1e-9, 1.0, 1e300, math.nan, math.inf])

def _timed(call, *args, **kwargs):
    """(result, status): status None when the call returned OK, else the refusing status."""
    from fmpy.fmi1 import FMICallException

    t0 = time.perf_counter()
    try:
        return call(*args, **kwargs), None
    except FMICallException as exc:
        return None, exc.status
    finally:
        assert time.perf_counter() - t0 < HANG, f"{getattr(call, '__name__', call)} took longer than {HANG} s"


class Native:
    """One native controller FMU through fmpy: the FMI 2 and FMI 3 calls the fuzz needs, by flat name."""

    def __init__(self, path, folder):
        from fmpy import read_model_description

        self.path, self.folder = Path(path), str(folder)
        self.md = md = read_model_description(str(path))
        self.fmi = 3 if md.fmiVersion.startswith("3") else 2
        self.vars = {v.name: v for v in md.modelVariables}
        self.params, self.inputs, self.starts = [], [], {}
        self.outputs = []                   # (name, vr, count, boolean)
        for v in md.modelVariables:
            count = int(v.dimensions[0].start) if self.fmi == 3 and v.dimensions else 1
            names = [f"{v.name}[{i}]" for i in range(1, count + 1)] if self.fmi == 3 and v.dimensions else [v.name]
            if v.causality in ("parameter", "input"):
                starts = [float(x) for x in str(v.start).split()]
                for name, start in zip(names, starts):
                    (self.params if v.causality == "parameter" else self.inputs).append(name)
                    self.starts[name] = start
            elif v.causality == "output":
                self.outputs.append((v.name, v.valueReference, count, v.type == "Boolean"))

    def _array(self, flat_name):
        base, _, idx = flat_name.partition("[")
        return (base, int(idx[:-1]) - 1) if idx and self.fmi == 3 else (flat_name, None)

    def open(self):
        """A new instance (the one test host, tests/fmi/_host.py), in initialisation mode; its log is
        ``messages``."""
        self.host = FmuHost(folder=self.folder, md=self.md, name="fuzz", logging=False)
        self.s = self.host.slave
        if self.fmi == 2:
            _timed(self.s.setupExperiment, startTime=0.0)
            _timed(self.s.enterInitializationMode)
        else:
            _timed(self.s.enterInitializationMode, startTime=0.0)

    @property
    def messages(self):
        return self.host.messages

    def set(self, values: dict, current: dict):
        """Set flat-named values (FMI 3: the whole arrays, from ``current`` with these changed)."""
        if not values:
            return None
        current.update(values)
        if self.fmi == 2:
            return _timed(self.s.setReal, [self.vars[k].valueReference for k in values], list(values.values()))[1]
        bases = []
        for name in values:
            base = self._array(name)[0]
            if base not in bases:
                bases.append(base)
        vrs, flat = [], []
        for base in bases:
            var = self.vars[base]
            count = int(var.dimensions[0].start) if var.dimensions else 1
            vrs.append(var.valueReference)
            flat += [current[f"{base}[{i}]"] for i in range(1, count + 1)] if var.dimensions else [current[base]]
        return _timed(self.s.setFloat64, vrs, flat)[1]

    def exit_init(self):
        return _timed(self.s.exitInitializationMode)[1]

    def step(self, t, h):
        return _timed(self.s.doStep, t, h)[1]

    def outputs_now(self):
        values = []
        for name, vr, count, boolean in self.outputs:
            if self.fmi == 2:
                got, status = _timed(self.s.getBoolean if boolean else self.s.getReal, [vr])
            else:
                got, status = _timed(self.s.getBoolean if boolean else self.s.getFloat64, [vr], nValues=count)
            assert status is None, f"get {name} refused ({status})"
            values += [float(x) for x in got]
        return values

    def close(self):
        _timed(self.s.terminate)
        self.s.freeInstance()


def _python_refusal(kind, n, flat):
    """The Python twin's verdict on the parameters: None (accepted) or its message.

    ValueError, not only ParameterError: a bad friction_g* makes FrictionModel raise a plain ValueError,
    which the pythonfmu FMU does not catch (it returns fmi2Fatal there); the native FMU refuses it with
    fmi2Error like any bad parameter.
    """
    from pcvg_fmu.core.controllers.registry import params_from_flat

    try:
        params_from_flat(kind, n, flat)
    except ValueError as exc:
        return str(exc)
    return None


FUZZ = [(k, n, fmi) for k in KINDS for n, fmi in ((2, 2), (2, 3), (6, 2))] + [("ppc_vgfeso", 6, 3)]


@pytest.mark.parametrize("kind,n,fmi", FUZZ, ids=[f"{k}{n}-fmi{f}" for k, n, f in FUZZ])
def test_fuzzed_parameters_inputs_and_steps(env, kind, n, fmi):
    path = fmu_file(env["fmus"], kind, n, native=fmi)
    folder = tempfile.mkdtemp(prefix="pcvg_native_fuzz_")
    from fmpy import extract

    extract(str(path), unzipdir=folder)
    fmu = Native(path, folder)
    stats = {"examples": 0, "refused_init": 0, "ok_steps": 0, "refused_steps": 0}

    @settings(max_examples=100, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(st.dictionaries(st.sampled_from(fmu.params), PARAM_VALUES, max_size=3),
           st.lists(st.tuples(st.dictionaries(st.sampled_from(fmu.inputs), INPUT_VALUES, max_size=4), STEPS_H),
                    min_size=1, max_size=8))
    def run(param_values, steps):
        stats["examples"] += 1
        current = dict(fmu.starts)
        fmu.open()
        try:
            set_status = fmu.set(param_values, current)
            assert set_status is None, f"setting parameters in initialisation mode refused: {fmu.messages}"
            status = fmu.exit_init()
            expected = _python_refusal(kind, n, {k: current[k] for k in fmu.params})
            if status is not None:
                stats["refused_init"] += 1
                assert status == 3, f"exitInitializationMode returned {status}, expected Error"
                assert expected is not None, f"refused parameters the Python twin accepts: {param_values}: {fmu.messages}"
                text = " ".join(m for _, m in fmu.messages)
                assert "invalid parameter" in text and any(name in text for name in param_values), \
                    (param_values, fmu.messages)
                return
            assert expected is None, f"accepted parameters the Python twin refuses ({expected}): {param_values}"
            before = fmu.outputs_now()
            assert all(math.isfinite(v) for v in before), before
            t = 0.0
            for inputs, h in steps:
                fmu.set(inputs, current)
                status = fmu.step(t, h)
                after = fmu.outputs_now()
                assert status != 4, f"doStep returned Fatal: {fmu.messages}"
                if status is None:
                    stats["ok_steps"] += 1
                    assert all(math.isfinite(v) for v in after), (param_values, inputs, h, after)
                    t += h
                else:
                    stats["refused_steps"] += 1
                    assert np.array_equal(np.asarray(after).view(np.uint64), np.asarray(before).view(np.uint64)), \
                        f"a refused step ({status}) changed the outputs: {before} -> {after}"
                before = after
        finally:
            fmu.close()

    try:
        run()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print(f"{kind}{n} FMI {fmi}: {stats['examples']} examples, {stats['refused_init']} refused initialisations, "
          f"{stats['ok_steps']} OK steps, {stats['refused_steps']} refused steps")
