"""The native (C99) plant FMUs (plant_models.native) against the Python plant FMUs they mirror.

* built into a temporary folder by ``plant_models.native.build`` (skipped without a C compiler), they pass
  ``fmpy`` validation and carry the Python FMU's variables (names, value references, causality,
  variability, units, descriptions, start values, bounds, dependencies) and default experiment;
* driven by fmpy for 10 s at 1 ms with a rich torque signal, they give the Python FMUs' q and dq, with the
  default and with other parameters (payload step, disturbance, saturation, encoder quantisation);
* get/set and serialised FMU states roll back bit for bit, also into another instance; two instances
  interleaved agree with one each; a C host with no Python runs them;
* the rules of the Python plants: bad parameters (the same accept/refuse as the Python slave over a grid of
  probe values), non-finite inputs, bad steps, a wrong GUID, calls after terminate, unknown value
  references and writes to outputs, the functions they do not support;
* 10,000 instantiate/free cycles in one process do not grow the resident memory; the doStep time is printed;
* the FMI 3.0 twins (``_fmi3``, the per-joint variables as arrays) validate, give the FMI 2 results bit for
  bit, roll back their state and keep the same rules.
"""
from __future__ import annotations

import importlib
import math
import os
import re
import shutil
import subprocess
import tempfile
import time
import zipfile
from ctypes import byref
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2DoStepStatus, fmi2FMUstate,
                       fmi2LastSuccessfulTime, fmi2PendingStatus, fmi2Terminated)
from fmpy.validation import validate_fmu

from plant_models.fmi.specs import PLANTS
from tests.fmi._host import FmuHost
from plant_models.native.build import (NativeBuildUnavailable, build_native_plant, compile_c, find_compiler,
                                       fmi_headers, model_identifier, native_sources)

NAMES = ("two_link", "elfin3")
#: The same, with the six-joint arm's long runs (10-20 s each here) marked slow: the two-link arm checks the code
#: path in the fast suite, both arms run in `python -m pytest -m slow`.
NAMES_ELFIN_SLOW = ("two_link", pytest.param("elfin3", marks=pytest.mark.slow))
STEP = 1e-3
DURATION = 10.0
#: Nondefault parameters of each plant: a payload step inside a step, other friction and disturbance,
#: torques that saturate, encoder quantisation.
OTHER_PARAMETERS = {
    "two_link": {"m2": 2.5, "payload_step_time": 2.34567, "m2_after_step": 7.0, "friction_coulomb[1]": 1.5,
                 "friction_viscous[2]": 1.0, "disturbance_amplitude[2,1]": 0.3, "disturbance_frequency[2,1]": 7.0,
                 "disturbance_amplitude[1,2]": 0.1, "torque_limit[1]": 80.0, "q0[1]": 0.2, "dq0[2]": 0.5,
                 "max_substep": 1e-4, "gravity": 9.81},
    "elfin3": {"payload_mass": 0.5, "payload_step_time": 3.0005, "payload_mass_after": 2.5, "quantise_encoder": 1.0,
               "rotor_inertia[2]": 2e-5, "friction_viscous[1]": 3.0, "friction_stiction[3]": 0.8,
               "effort_limit[5]": 20.0, "dq0[1]": 0.3, "q0[4]": 0.4},
}
#: Torque amplitudes per joint of the test signal (N m), about a tenth of each joint's scale.
AMPLITUDE = {"two_link": (40.0, 15.0), "elfin3": (30.0, 30.0, 20.0, 6.0, 3.0, 2.0)}


def n_joints(name: str) -> int:
    return len(AMPLITUDE[name])


def torque_signal(name: str, duration: float = DURATION, seed: int = 0) -> np.ndarray:
    """A rich torque signal sampled every STEP: multi-sine, chirp, square wave and a saturating burst."""
    n = n_joints(name)
    t = np.arange(int(round(duration / STEP)) + 1) * STEP
    rng = np.random.default_rng(seed)
    cols = [("time", np.float64)] + [(f"tau[{i + 1}]", np.float64) for i in range(n)] + [
        (f"tau_ext[{i + 1}]", np.float64) for i in range(n)]
    signal = np.zeros(len(t), dtype=cols)
    signal["time"] = t
    for i, a in enumerate(AMPLITUDE[name]):
        w = rng.uniform(0.5, 3.0, 3)
        phase = rng.uniform(0, 2 * np.pi, 3)
        tau = a * (np.sin(w[0] * t + phase[0]) + 0.3 * np.sin(13 * w[1] * t + phase[1])
                   + 0.2 * np.sin(2 * np.pi * (0.2 + 0.5 * t) * t + phase[2]) + 0.3 * np.sign(np.sin(0.7 * t + i)))
        tau[(t > 6.0) & (t < 6.2)] += 12 * a           # beyond the torque limits: the plants saturate it
        signal[f"tau[{i + 1}]"] = tau
        signal[f"tau_ext[{i + 1}]"] = 0.05 * a * np.sin(3.0 * t + i)
    return signal


# ------------------------------------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def native(tmp_path_factory):
    """The native FMUs of both plants (the two-link one with a resource file), built once."""
    try:
        find_compiler()
        fmi_headers()
    except NativeBuildUnavailable as exc:
        pytest.skip(str(exc))
    out = tmp_path_factory.mktemp("native_fmus")
    started = time.perf_counter()
    fmus = {name: build_native_plant(name, out, resources={"pcvg_build.json": '{"digest": "test"}'}
                                     if name == "two_link" else None) for name in NAMES}
    print(f"\nnative build of {len(fmus)} FMUs: {time.perf_counter() - started:.2f} s")
    return fmus


@pytest.fixture(scope="module")
def python_fmus(tmp_path_factory):
    """The pythonfmu plant FMUs, built by the project's build."""
    from pcvg_fmu.fmi.build import PlantSpec

    out = tmp_path_factory.mktemp("python_fmus")
    return {name: PlantSpec(name).build(out) for name in NAMES}


@pytest.fixture(scope="module")
def unzipped(native, tmp_path_factory):
    """name -> (folder of the extracted native FMU, its model description)."""
    root = tmp_path_factory.mktemp("native_unzipped")
    return {name: (extract(str(path), unzipdir=str(root / name)), read_model_description(str(path)))
            for name, path in native.items()}


def Host(folder, md, name="instance", guid=None) -> FmuHost:
    """One instance of an extracted FMU (FMI 2 or 3) through the one test host, its log messages captured."""
    return FmuHost(folder=folder, md=md, name=name, token=guid, logging=False)


Host3 = Host


def status(call, *args) -> int:
    """The FMI status of ``call(*args)`` (fmpy raises above fmi2Warning)."""
    try:
        call(*args)
    except FMICallException as exc:
        return exc.status
    return 0


def joint_outputs(name):
    n = n_joints(name)
    return [f"q[{i + 1}]" for i in range(n)] + [f"dq[{i + 1}]" for i in range(n)]


# ------------------------------------------------------------------------------------------ the FMU itself
@pytest.mark.parametrize("name", NAMES)
def test_native_fmu_validates_and_holds_its_sources_and_documentation(name, native):
    path = native[name]
    assert path.name == f"{model_identifier(name)}.fmu" == f"{PLANTS[name].model_identifier}_fmi2.fmu"
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    identifier = md.coSimulation.modelIdentifier
    with zipfile.ZipFile(path) as zf:
        files = set(zf.namelist())
    assert f"binaries/linux64/{identifier}.so" in files and "documentation/index.html" in files
    listed = [f for config in md.buildConfigurations for fs in config.sourceFileSets for f in fs.sourceFiles]
    assert listed and {f"sources/{f}" for f in listed} <= files
    assert "sources/plant_config.h" in files
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and not cs.needsExecutionTool
    assert not list(path.parent.glob("*.part"))                 # written atomically, nothing left over
    if name == "two_link":
        with zipfile.ZipFile(path) as zf:
            assert zf.read("resources/pcvg_build.json") == b'{"digest": "test"}'


@pytest.mark.parametrize("name", NAMES)
def test_variables_are_the_python_fmus(name, native, python_fmus):
    nat, py = (read_model_description(str(f[name])) for f in (native, python_fmus))
    assert len(nat.modelVariables) == len(py.modelVariables)
    for a, b in zip(nat.modelVariables, py.modelVariables):
        assert (a.name, a.valueReference, a.causality, a.variability, a.unit, a.description, a.min, a.max) == (
            b.name, b.valueReference, b.causality, b.variability, b.unit, b.description, b.min, b.max)
        if b.start is None:
            assert a.start is None
        else:       # pythonfmu writes 16 digits ("9.800000000000001"); ours is the repr of the slave's value
            assert float(a.start) == pytest.approx(float(b.start), rel=1e-15, abs=0.0)
    deps = lambda md: [(u.variable.name, sorted(d.name for d in (u.dependencies or [])))
                       for u in (*md.outputs, *md.initialUnknowns)]
    assert deps(nat) == deps(py)
    assert (nat.defaultExperiment.startTime, nat.defaultExperiment.stopTime, nat.defaultExperiment.stepSize) == (
        py.defaultExperiment.startTime, py.defaultExperiment.stopTime, py.defaultExperiment.stepSize)
    exponents = lambda md: {u.name: tuple(getattr(u.baseUnit, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd",
                                                                            "rad", "factor", "offset"))
                            for u in md.unitDefinitions}
    assert exponents(nat) == exponents(py)


@pytest.mark.parametrize("name", NAMES)
def test_start_values_are_the_python_slaves_exactly(name, native):
    from plant_models.native.generate import plant_table

    table = {v.name: v for v in plant_table(name).variables}
    md = read_model_description(str(native[name]))
    for v in md.modelVariables:
        if v.start is not None:
            assert float(v.start) == table[v.name].value, v.name


def declared_functions(header: str) -> set[str]:
    """The functions an FMI header declares (``FMI2_Export fmi2DoStepTYPE fmi2DoStep;``)."""
    text = (fmi_headers(3) / header).read_text()
    return set(re.findall(r"FMI[23]_Export\s+fmi[23]\w+TYPE\s+(fmi[23]\w+)\s*;", text))


def test_only_the_fmi2_functions_are_exported(native):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("no nm")
    for name, path in native.items():
        with tempfile.TemporaryDirectory() as tmp:
            folder = extract(str(path), unzipdir=tmp)
            so = next(Path(folder, "binaries", "linux64").glob("*.so"))
            out = subprocess.run([nm, "-D", "--defined-only", str(so)], capture_output=True, text=True).stdout
        symbols = {line.split()[-1] for line in out.splitlines() if line.strip()}
        assert symbols and all(s.startswith("fmi2") for s in symbols), sorted(symbols)
        assert symbols == declared_functions("fmi2Functions.h")       # every function of the standard, no other


def test_native_sources_name_everything_the_fmu_is_made_of():
    for name in NAMES:
        files = native_sources(name)
        assert all(f.is_file() for f in files) and len(set(files)) == len(files)
        names = {f.name for f in files}
        assert {"plant_core.c", "plant_fmi2.c", "plant_rk4.c", "plant.h", "generate.py", "build.py", "limits.py",
                "base.py", "specs.py", "integrators.py", "friction.py"} <= names
    assert {"two_link.c", "two_link.py"} <= {f.name for f in native_sources("two_link")}
    assert {"arm.c", "arm.h", "kernels.py", "params.py", "elfin3.json", "description.py"} <= {f.name for f in native_sources("elfin3")}


def test_a_missing_compiler_is_named(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.raises(NativeBuildUnavailable, match="no-such-cc"):
        build_native_plant("two_link", tmp_path)
    assert not list(tmp_path.glob("*.fmu*"))


# --------------------------------------------------------------------------------------------- the results
def _simulate(path, name, params):
    return simulate_fmu(str(path), start_time=0.0, stop_time=DURATION, output_interval=STEP,
                        input=torque_signal(name), start_values=params, output=joint_outputs(name))


@pytest.mark.parametrize("case", ["default", "other"])
@pytest.mark.parametrize("name", NAMES_ELFIN_SLOW)
def test_native_and_python_fmus_agree_over_ten_seconds(name, case, native, python_fmus):
    params = OTHER_PARAMETERS[name] if case == "other" else {}
    started = time.perf_counter()
    nat = _simulate(native[name], name, params)
    t_native = time.perf_counter() - started
    started = time.perf_counter()
    py = _simulate(python_fmus[name], name, params)
    t_python = time.perf_counter() - started
    assert len(nat) == len(py) == int(round(DURATION / STEP)) + 1
    assert np.array_equal(nat["time"], py["time"])
    n = n_joints(name)
    dq = max(np.max(np.abs(nat[f"q[{i + 1}]"] - py[f"q[{i + 1}]"])) for i in range(n))
    ddq = max(np.max(np.abs(nat[f"dq[{i + 1}]"] - py[f"dq[{i + 1}]"])) for i in range(n))
    moved = max(np.ptp(py[f"q[{i + 1}]"]) for i in range(n))
    print(f"\n{name} ({case}): max |q_native - q_python| = {dq:.3g} rad, max |dq diff| = {ddq:.3g} rad/s over "
          f"{DURATION:g} s (q ranges over {moved:.3g} rad); simulate_fmu {t_native:.2f} s native, "
          f"{t_python:.2f} s Python")
    assert moved > 0.5                      # the arm really moves
    assert dq <= 1e-9 and ddq <= 1e-7


def test_two_link_ddq_feedthrough_is_the_pythons(unzipped, python_fmus, tmp_path):
    """ddq is computed when read, from the current inputs, before and after initialisation."""
    names = ["ddq[1]", "ddq[2]"]
    hosts = [Host(*unzipped["two_link"]),
             Host(extract(str(python_fmus["two_link"]), unzipdir=str(tmp_path / "py")),
                  read_model_description(str(python_fmus["two_link"])))]
    seen = []
    for h in hosts:
        before = h.get(names)
        h.init({"q0[1]": 0.3})
        rows = []
        for k in range(50):
            h.set({"tau[1]": 10.0 * math.sin(0.1 * k), "tau[2]": 400.0 if k % 7 == 0 else -3.0, "tau_ext[1]": 0.5})
            rows.append(h.get(names))
            h.step()
            rows.append(h.get(names))
        seen.append((before, rows))
    assert seen[0][0] == [0.0, 0.0] == seen[1][0]
    # the native plant runs the rigid-body engine, the Python one the closed-form M, C, G: equal to rounding
    native, python = np.array(seen[0][1]), np.array(seen[1][1])
    assert np.abs(native - python).max() <= 1e-10 * max(1.0, np.abs(python).max())
    assert np.abs(python).max() > 10.0          # the torques really accelerate the arm
    hosts[0].free()


# -------------------------------------------------------------------------------------------------- state
def _all_values(host):
    names = [v.name for v in host.md.modelVariables]
    return host.get(names)


@pytest.mark.parametrize("name", NAMES)
def test_fmu_state_rolls_back_bit_for_bit_and_serialises_into_another_instance(name, unzipped):
    folder, md = unzipped[name]
    signal = torque_signal(name, duration=1.2)
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    a = Host(folder, md, "a").init(OTHER_PARAMETERS[name])
    a.record(signal, range(0, 400), outputs)
    state = a.slave.getFMUstate()
    saved_values, saved_time = _all_values(a), a.slave.getRealStatus(fmi2LastSuccessfulTime)
    blob = a.slave.serializeFMUstate(state)
    first = a.record(signal, range(400, 1000), outputs)
    a.slave.setFMUstate(state)
    assert _all_values(a) == saved_values and a.slave.getRealStatus(fmi2LastSuccessfulTime) == saved_time
    a.t = saved_time
    again = a.record(signal, range(400, 1000), outputs)
    assert np.array_equal(first, again)             # bit for bit
    a.slave.freeFMUstate(state)

    b = Host(folder, md, "b")                       # a fresh instance, with the defaults, not initialised
    restored = b.slave.deSerializeFMUstate(blob)
    b.slave.setFMUstate(restored)
    b.slave.freeFMUstate(restored)
    assert _all_values(b) == saved_values          # parameters, inputs, outputs
    b.t = saved_time
    assert np.array_equal(b.record(signal, range(400, 1000), outputs), first)
    assert status(b.slave.deSerializeFMUstate, blob[:-1]) == 3 and "not a serialized state" in b.last()
    assert status(b.slave.deSerializeFMUstate, b"x" * len(blob)) == 3
    for h in (a, b):
        h.free()


@pytest.mark.parametrize("name", NAMES)
def test_two_instances_interleaved_agree_with_one_each(name, unzipped):
    folder, md = unzipped[name]
    outputs = joint_outputs(name)
    signals = torque_signal(name, 1.0, seed=1), torque_signal(name, 1.0, seed=2)
    params = {}, OTHER_PARAMETERS[name]
    alone = []
    for sig, par in zip(signals, params):
        h = Host(folder, md).init(par)
        alone.append(h.record(sig, range(1000), outputs))
        h.free()
    a, b = Host(folder, md, "a").init(params[0]), Host(folder, md, "b").init(params[1])
    together = [np.empty_like(alone[0]), np.empty_like(alone[1])]
    for k in range(1000):
        for h, sig, rec in zip((a, b), signals, together):
            rec[k] = h.record(sig, [k], outputs)[0]
    assert np.array_equal(together[0], alone[0]) and np.array_equal(together[1], alone[1])
    assert not np.array_equal(alone[0], alone[1])
    a.free()
    b.free()


HOST_C = r"""
#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...)
{ (void)e; (void)n; (void)c; printf("log %d %s\n", (int)s, m); }
/* dlsym's object pointer copied into a function pointer (ISO C has no cast between the two) */
#define LOAD(type, name) type *name; { void *sym = dlsym(lib, #name); memcpy(&name, &sym, sizeof sym); }
int main(int argc, char **argv)
{
    if (argc != 5) { printf("usage: host library guid vr_tau vr_q\n"); return 1; }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { printf("dlopen: %s\n", dlerror()); return 2; }
    LOAD(fmi2InstantiateTYPE, fmi2Instantiate);
    LOAD(fmi2SetupExperimentTYPE, fmi2SetupExperiment);
    LOAD(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode);
    LOAD(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode);
    LOAD(fmi2SetRealTYPE, fmi2SetReal);
    LOAD(fmi2GetRealTYPE, fmi2GetReal);
    LOAD(fmi2DoStepTYPE, fmi2DoStep);
    LOAD(fmi2FreeInstanceTYPE, fmi2FreeInstance);
    fmi2CallbackFunctions cb = {logger, NULL, NULL, NULL, NULL};
    fmi2Component c = fmi2Instantiate("host", fmi2CoSimulation, argv[2], "", &cb, fmi2False, fmi2False);
    fmi2ValueReference tau = (fmi2ValueReference)atoi(argv[3]), q = (fmi2ValueReference)atoi(argv[4]);
    double value = 5.0, out = 0.0, t = 0.0;
    struct timespec a, b;
    int k, n = 10000;
    if (!c) return 3;
    fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2EnterInitializationMode(c);
    if (fmi2ExitInitializationMode(c) != fmi2OK) return 4;
    fmi2SetReal(c, &tau, 1, &value);
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (k = 0; k < n; k++) {
        if (fmi2DoStep(c, t, 1e-3, fmi2True) != fmi2OK) return 5;
        t = (k + 1) * 1e-3;
    }
    clock_gettime(CLOCK_MONOTONIC, &b);
    fmi2GetReal(c, &q, 1, &out);
    printf("us %.3f\n", ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / n / 1e3);
    printf("q %.17g\n", out);
    fmi2FreeInstance(c);
    return 0;
}
"""


@pytest.mark.parametrize("name", NAMES)
def test_a_c_host_with_no_python_runs_the_native_plant(name, unzipped, tmp_path):
    """10,000 doSteps from a C program (no libpython anywhere), the same q as through fmpy."""
    folder, md = unzipped[name]
    source = tmp_path / "host.c"
    source.write_text(HOST_C)
    exe = tmp_path / "host"
    compile_c([source], exe, shared=False, include_dirs=[fmi_headers()], libs=("-lm", "-ldl"), strict=True)
    so = next(Path(folder, "binaries", "linux64").glob("*.so"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    run = subprocess.run([str(exe), str(so), md.guid, str(vr["tau[1]"]), str(vr["q[1]"])], capture_output=True,
                         text=True, env=env, timeout=60)
    assert run.returncode == 0, run.stdout + run.stderr
    result = dict(line.split() for line in run.stdout.splitlines())
    print(f"\n{name}: doStep in a C host {float(result['us']):.2f} us")
    h = Host(folder, md).init()
    h.set({"tau[1]": 5.0})
    t = 0.0
    for k in range(10_000):
        h.slave.doStep(t, 1e-3)
        t = (k + 1) * 1e-3
    assert h.get(["q[1]"])[0] == float(result["q"])
    h.free()


@pytest.mark.parametrize("name", NAMES)
def test_the_shipped_sources_compile_on_their_own_without_warnings(name, unzipped, tmp_path):
    folder, md = unzipped[name]
    sources = Path(folder, "sources")
    listed = [sources / f for config in md.buildConfigurations for fs in config.sourceFileSets for f in fs.sourceFiles]
    # the builder's own flags, its warnings as errors (NativeCompileError carries the messages)
    compile_c(listed, tmp_path / "again.so", include_dirs=[sources, fmi_headers()], strict=True)


# --------------------------------------------------------------------------------------------------- rules
BAD_PARAMETERS = [("two_link", "m1", -1.0, "m1 = -1.0: must be > 0 and <= 1000"),
                  ("two_link", "max_substep", 0.0, "max_substep = 0.0: must be >= 1e-06"),
                  ("two_link", "payload_step_time", -1.0, "payload_step_time = -1.0: must be >= 0"),
                  ("two_link", "friction_viscous[2]", math.nan, "friction_viscous[2] = nan"),
                  ("elfin3", "quantise_encoder", 0.5, "quantise_encoder = 0.5: must be 0 or 1"),
                  ("elfin3", "effort_limit[3]", math.inf, "effort_limit[3] = inf: must be finite"),
                  ("elfin3", "friction_stribeck_fast[2]", 5.0, "friction_stribeck_fast[2] = 5.0: must be >= "
                                                               "friction_stribeck_slow[2]"),
                  ("elfin3", "gravity", -9.81, "gravity = -9.81: must be >= 0 and <= 100")]


@pytest.mark.parametrize("name, key, value, message", BAD_PARAMETERS)
def test_a_bad_parameter_fails_exit_initialization_naming_it_and_its_rule(name, key, value, message, unzipped):
    h = Host(*unzipped[name])
    h.slave.setupExperiment(startTime=0.0)
    h.slave.enterInitializationMode()
    h.set({key: value})
    assert status(h.slave.exitInitializationMode) == 3
    assert h.messages[-1][0] == 3 and "invalid parameter" in h.last() and message in h.last()
    assert status(h.slave.doStep, 0.0, STEP) == 3 and "before a successful initialisation" in h.last()
    h.set({key: float(h.md.modelVariables[h.vr[key]].start)})
    assert status(h.slave.exitInitializationMode) == 0          # fixed: the instance goes on
    h.free()


def _probe_values(var):
    lo, hi = (float(x) if x is not None else None for x in (var.min, var.max))
    start = float(var.start)
    values = {start, 0.0, -1.0, 0.5, 1.0, 2.0, -1e-300, 1e9, math.inf, -math.inf, math.nan}
    for b in (lo, hi):
        if b is not None:
            values |= {b, b - 1e-9 * max(1.0, abs(b)), b + 1e-9 * max(1.0, abs(b))}
    return sorted(values, key=lambda v: (math.isnan(v), v))


@pytest.mark.parametrize("name", NAMES_ELFIN_SLOW)
def test_parameter_rules_accept_and_refuse_what_the_python_slave_does(name, unzipped, tmp_path):
    spec = PLANTS[name]
    module, _, cls_name = spec.slave.partition(":")
    cls = getattr(importlib.import_module(f"plant_models.{module}"), cls_name)
    folder, md = unzipped[name]
    h = Host(folder, md)
    checked = refused = 0
    for var in md.modelVariables:
        if var.causality != "parameter":
            continue
        for value in _probe_values(var):
            slave = cls(instance_name="probe", resources=str(tmp_path))
            slave.p[var.name] = value
            try:
                slave.exit_initialization_mode()
                python_ok = True
            except ValueError:
                python_ok = False
            h.slave.fmi2Reset(h.slave.component)
            h.slave.setupExperiment(startTime=0.0)
            h.slave.enterInitializationMode()
            h.set({var.name: value})
            native_ok = status(h.slave.exitInitializationMode) == 0
            assert native_ok == python_ok, (var.name, value, h.last())
            if not native_ok:
                assert var.name in h.last() or var.name.partition("[")[0] in h.last(), h.last()
            checked += 1
            refused += not native_ok
    print(f"\n{name}: {checked} parameter probes, {refused} refused by both")
    assert refused > 0.3 * checked
    h.free()


@pytest.mark.parametrize("name", NAMES)
def test_a_non_finite_input_is_discarded_and_the_outputs_keep_their_values(name, unzipped):
    h = Host(*unzipped[name]).init()
    for _ in range(10):
        h.step()
    # the published outputs (ddq, the two-link's direct feedthrough, follows the inputs, as in the Python plant)
    outputs = [v.name for v in h.md.modelVariables if v.causality == "output" and not v.name.startswith("ddq")]
    before = h.get(outputs)
    for bad in (math.nan, math.inf, -math.inf):
        h.set({"tau_ext[2]": bad})
        assert status(h.slave.doStep, h.t, STEP) == 2
        assert h.messages[-1][0] == 2 and f"input tau_ext[2] = {bad!r}" in h.last() and "must be finite" in h.last()
        assert h.get(outputs) == before
        # fmi2DoStepStatus is for an asynchronous step (fmi2Pending), which this FMU never has: Discard
        assert status(h.slave.getStatus, fmi2DoStepStatus) == 2
    h.set({"tau_ext[2]": 0.0})
    h.step()                                        # the instance goes on from where it was
    assert h.get(outputs) != before
    h.free()


@pytest.mark.parametrize("name", NAMES)
def test_a_diverging_step_is_discarded_like_the_python_plants(name, unzipped, python_fmus, tmp_path):
    """A step far too large for a stiff joint: both plants refuse it and keep their outputs."""
    params = {"max_substep": 0.1, "friction_viscous[1]": 1e4, "dq0[1]": 1.0}     # RK4 at 0.1 s against 1e4 / s
    seen = []
    for folder, md in (unzipped[name], (extract(str(python_fmus[name]), unzipdir=str(tmp_path / "py")),
                                        read_model_description(str(python_fmus[name])))):
        h = Host(folder, md).init(params)
        h.set({"tau[1]": 50.0})
        outputs = joint_outputs(name)
        before = h.get(outputs)
        codes = []
        for _ in range(20):
            codes.append(status(h.slave.doStep, h.t, 1.0))
            if codes[-1]:
                break
            h.t += 1.0
            before = h.get(outputs)
        assert codes[-1] == 2 and h.get(outputs) == before
        seen.append(codes)
        if len(seen) == 1:
            assert "non-finite" in h.last()
            h.set({"tau[1]": 0.0})
            assert status(h.slave.doStep, h.t, 1e-3) == 0       # a smaller step goes on from the kept state
    assert seen[0] == seen[1] == [2]


BAD_STEPS = [(0.0, 0.0, "the step must be > 0"), (0.0, -1e-3, "the step must be > 0"),
             (0.0, 2.0, "<= 1 s"), (0.0, math.nan, "must be finite"), (math.inf, 1e-3, "must be finite"),
             (0.5, 1e-3, "a step must start where the last one ended")]


@pytest.mark.parametrize("t, h, message", BAD_STEPS)
def test_a_bad_step_is_an_error_with_a_message(t, h, message, unzipped):
    host = Host(*unzipped["two_link"]).init()
    before = host.get(joint_outputs("two_link"))
    assert status(host.slave.doStep, t, h) == 3
    assert host.messages[-1][0] == 3 and message in host.last()
    assert host.get(joint_outputs("two_link")) == before
    host.step()                                     # refused calls leave the instance usable
    host.free()


def test_a_wrong_guid_is_refused_at_instantiate(unzipped):
    folder, md = unzipped["elfin3"]
    with pytest.raises(Exception, match="Failed to instantiate"):
        Host(folder, md, guid="{00000000-0000-0000-0000-000000000000}")
    messages = []
    logger = fmi2CallbackLoggerTYPE(lambda env, name, st, cat, msg: messages.append((st, msg.decode())))
    cb = fmi2CallbackFunctions()
    cb.logger = logger
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier)
    assert fmu.fmi2Instantiate(b"x", 1, b"not-the-guid", b"", cb, 0, 0) is None
    assert messages[-1][0] == 3 and "not-the-guid" in messages[-1][1] and md.guid in messages[-1][1]
    assert fmu.fmi2Instantiate(b"x", 0, md.guid.encode(), b"", cb, 0, 0) is None       # model exchange
    assert "co-simulation FMU only" in messages[-1][1]
    assert fmu.fmi2Instantiate(b"", 1, md.guid.encode(), b"", cb, 0, 0) is None
    assert "instance name" in messages[-1][1]
    fmu.freeLibrary()


def test_calls_after_terminate_fail(unzipped):
    h = Host(*unzipped["two_link"]).init()
    h.step()
    h.slave.terminate()
    q = h.get(["q[1]"])                             # reading the final values is allowed
    assert status(h.slave.doStep, h.t, STEP) == 3 and "after terminate" in h.last()
    assert status(h.slave.setReal, [h.vr["tau[1]"]], [1.0]) == 3 and "after terminate" in h.last()
    for call in (h.slave.terminate, h.slave.exitInitializationMode, h.slave.enterInitializationMode):
        assert status(call) == 3 and "after terminate" in h.last()
    assert status(h.slave.setupExperiment, None, 0.0) == 3
    assert h.get(["q[1]"]) == q
    h.slave.reset()                                   # reset starts over
    h.t = 0.0
    h.init()
    h.step()
    h.free()


def test_unknown_value_references_and_writes_to_outputs_fail_naming_them(unzipped):
    h = Host(*unzipped["elfin3"])
    n = len(h.md.modelVariables)
    assert status(h.slave.getReal, [n + 5]) == 3 and f"valueReference {n + 5} is not a variable" in h.last()
    assert status(h.slave.setReal, [h.vr["tau[1]"], n], [1.0, 2.0]) == 3 and f"valueReference {n}" in h.last()
    assert h.get(["tau[1]"]) == [0.0]              # all or nothing
    assert status(h.slave.setReal, [h.vr["x"]], [1.0]) == 3
    assert "x (valueReference" in h.last() and "is an output" in h.last()
    h.init()
    assert status(h.slave.setReal, [h.vr["gravity"]], [1.0]) == 3
    assert "gravity (valueReference" in h.last() and "fixed parameter" in h.last()
    assert status(h.slave.getInteger, [h.vr["q[1]"]]) == 3 and "q[1]" in h.last() and "Integer" in h.last()
    assert status(h.slave.setBoolean, [n + 1], [True]) == 3 and "not a variable" in h.last()
    assert h.slave.getInteger([]) == []
    h.set({"tau[1]": 1.0})                          # inputs may be set after initialisation
    h.step()
    h.free()


def test_what_the_fmu_does_not_do_fails_with_a_message(unzipped):
    h = Host(*unzipped["two_link"]).init()
    vr = [h.vr["q[1]"]]
    assert status(h.slave.getRealOutputDerivatives, vr, [1]) == 3 and "maxOutputDerivativeOrder" in h.last()
    assert status(h.slave.setRealInputDerivatives, [h.vr["tau[1]"]], [1], [0.0]) == 3
    assert "canInterpolateInputs" in h.last()
    assert status(h.slave.cancelStep) == 3 and "fmi2Pending" in h.last()
    assert status(h.slave.getDirectionalDerivative, vr, [h.vr["tau[1]"]], [1.0]) == 3
    assert "providesDirectionalDerivative" in h.last()
    assert status(h.slave.getStatus, fmi2PendingStatus) == 2
    assert status(h.slave.getIntegerStatus, fmi2DoStepStatus) == 2
    assert status(h.slave.getStringStatus, fmi2PendingStatus) == 2
    assert h.slave.getBooleanStatus(fmi2Terminated) is False
    h.step()
    h.step()
    assert h.slave.getRealStatus(fmi2LastSuccessfulTime) == h.t
    assert status(h.slave.getStatus, fmi2DoStepStatus) == 2 and "fmi2Pending" in h.last()
    assert h.slave.getTypesPlatform() == "default" and h.slave.getVersion() == "2.0"
    assert status(h.slave.setDebugLogging, True, ["logAll", "logStatusError"]) == 0
    assert status(h.slave.setDebugLogging, True, ["noSuchCategory"]) == 3 and "noSuchCategory" in h.last()
    h.free()


# --------------------------------------------------------------------------------------- memory and speed
def _rss_kib() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024


def test_ten_thousand_instantiate_free_cycles_do_not_grow(unzipped):
    folder, md = unzipped["elfin3"]
    h = Host(folder, md)                            # keeps the library loaded
    fmu, cb, guid = h.slave, h.callbacks, md.guid.encode()

    def cycle():
        c = fmu.fmi2Instantiate(b"cycle", 1, guid, b"", cb, 0, 0)
        fmu.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)
        fmu.fmi2EnterInitializationMode(c)
        fmu.fmi2ExitInitializationMode(c)
        fmu.fmi2DoStep(c, 0.0, STEP, 1)
        state = fmi2FMUstate()
        fmu.fmi2GetFMUstate(c, byref(state))
        fmu.fmi2FreeFMUstate(c, byref(state))
        fmu.fmi2FreeInstance(c)

    for _ in range(1000):
        cycle()
    before = _rss_kib()
    started = time.perf_counter()
    for _ in range(10_000):
        cycle()
    elapsed = time.perf_counter() - started
    after = _rss_kib()
    print(f"\n10,000 instantiate/init/step/state/free cycles of Elfin3Arm_fmi2: {elapsed:.2f} s; RSS {before} KiB "
          f"-> {after} KiB ({after - before:+d} KiB)")
    assert after - before < 1024
    h.free()


def test_native_dostep_time_against_the_python_fmu(unzipped, python_fmus, tmp_path):
    lines = []
    for name in NAMES:
        per_step = {}
        for label, (folder, md), count in (
                ("native", unzipped[name], 10_000),
                ("python", (extract(str(python_fmus[name]), unzipdir=str(tmp_path / name)),
                            read_model_description(str(python_fmus[name]))), 1_000)):
            h = Host(folder, md).init()
            h.set({"tau[1]": 1.0})
            t = 0.0
            started = time.perf_counter()
            for k in range(count):
                h.slave.doStep(t, STEP)
                t = (k + 1) * STEP
            per_step[label] = (time.perf_counter() - started) / count * 1e6
            if label == "native":
                h.free()
        lines.append(f"{name}: doStep through fmpy {per_step['native']:.1f} us native, {per_step['python']:.0f} us "
                     f"Python FMU ({per_step['python'] / per_step['native']:.0f}x)")
        assert per_step["native"] < per_step["python"]
    print("\n" + "\n".join(lines))


# ------------------------------------------------------------------------------------------ FMI 3.0 twins
@pytest.fixture(scope="module")
def native3(native, tmp_path_factory):
    """The FMI 3.0 twins (``<identifier>_fmi3.fmu``), extracted: name -> (path, folder, model description)."""
    out = tmp_path_factory.mktemp("native_fmus3")
    built = {}
    for name in NAMES:
        path = build_native_plant(name, out, fmi_version=3)
        built[name] = (path, extract(str(path), unzipdir=str(out / name)), read_model_description(str(path)))
    return built


@pytest.mark.parametrize("name", NAMES)
def test_fmi3_twin_validates_with_arrays_and_a_build_description(name, native3):
    path, folder, md = native3[name]
    assert path.name == f"{PLANTS[name].model_identifier}_fmi3.fmu"
    assert validate_fmu(str(path)) == []
    assert md.fmiVersion == "3.0" and md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    variables = {v.name: v for v in md.modelVariables}
    n = n_joints(name)
    assert variables["time"].causality == "independent" and variables["time"].valueReference == 0
    for array in ("q", "dq", "tau", "tau_ext", "q0"):
        assert [int(d.start) for d in variables[array].dimensions] == [n], array
    with zipfile.ZipFile(path) as zf:
        files = set(zf.namelist())
    identifier = md.coSimulation.modelIdentifier
    assert f"binaries/x86_64-linux/{identifier}.so" in files and "sources/buildDescription.xml" in files
    listed = [f for config in md.buildConfigurations for fs in config.sourceFileSets for f in fs.sourceFiles]
    assert "plant_fmi3.c" in listed and {f"sources/{f}" for f in listed} <= files
    nm = shutil.which("nm")
    if nm is not None:
        so = Path(folder, "binaries", "x86_64-linux", f"{identifier}.so")
        out = subprocess.run([nm, "-D", "--defined-only", str(so)], capture_output=True, text=True).stdout
        symbols = {line.split()[-1] for line in out.splitlines() if line.strip()}
        assert symbols and all(s.startswith("fmi3") for s in symbols), sorted(symbols)
        assert symbols == declared_functions("fmi3Functions.h")       # every function of the standard, no other


@pytest.mark.parametrize("name", NAMES)
def test_fmi3_twin_gives_the_fmi2_plants_results_bit_for_bit(name, native3, unzipped):
    _, folder3, md3 = native3[name]
    signal = torque_signal(name)
    params = OTHER_PARAMETERS[name]
    two = Host(*unzipped[name]).init(params).record(signal, range(len(signal) - 1), joint_outputs(name))
    h = Host3(folder3, md3).init(params)
    n = n_joints(name)
    three = np.empty_like(two)
    tau = [signal[f"tau[{i + 1}]"] for i in range(n)]
    ext = [signal[f"tau_ext[{i + 1}]"] for i in range(n)]
    for k in range(len(signal) - 1):
        h.slave.setFloat64([h.vr["tau"], h.vr["tau_ext"]], [float(c[k]) for c in (*tau, *ext)])
        h.step()
        three[k] = h.get(["q", "dq"])
    assert np.array_equal(two, three)
    assert h.get(["time"]) == [h.t]
    h.slave.freeInstance()


@pytest.mark.parametrize("name", NAMES)
def test_fmi3_state_rolls_back_bit_for_bit(name, native3):
    _, folder, md = native3[name]
    a = Host3(folder, md, "a").init(OTHER_PARAMETERS[name])
    for _ in range(300):
        a.slave.setFloat64([a.vr["tau"]], [3.0] * n_joints(name))
        a.step()
    state, t_saved = a.slave.getFMUState(), a.t
    blob = a.slave.serializeFMUState(state)

    def run(h):
        rows = []
        for k in range(300):
            h.slave.setFloat64([h.vr["tau"]], [math.sin(0.01 * k)] * n_joints(name))
            h.step()
            rows.append(h.get(["q", "dq"]))
        return rows

    first = run(a)
    a.slave.setFMUState(state)
    a.t = t_saved
    assert run(a) == first
    b = Host3(folder, md, "b")
    b.slave.setFMUState(b.slave.deserializeFMUState(blob))
    b.t = t_saved
    assert run(b) == first
    a.slave.freeFMUState(state)


def test_fmi3_twin_keeps_the_rules(native3):
    from fmpy.fmi3 import FMU3Slave

    _, folder, md = native3["elfin3"]
    h = Host3(folder, md)
    h.slave.enterInitializationMode(startTime=0.0)
    h.slave.setFloat64([h.vr["quantise_encoder"]], [0.5])
    assert status(h.slave.exitInitializationMode) == 3 and "quantise_encoder = 0.5: must be 0 or 1" in h.last()
    h.slave.setFloat64([h.vr["quantise_encoder"]], [1.0])
    h.slave.exitInitializationMode()
    before = h.get(["q", "dq", "x", "y", "z"])
    tau = [0.0] * 6
    tau[3] = math.nan
    h.slave.setFloat64([h.vr["tau"]], tau)
    assert status(h.slave.doStep, 0.0, STEP) == 2 and "input tau[4] = nan" in h.last()
    assert h.get(["q", "dq", "x", "y", "z"]) == before
    h.slave.setFloat64([h.vr["tau"]], [0.0] * 6)
    assert status(h.slave.doStep, 0.0, 0.0) == 3 and "the step must be > 0" in h.last()
    assert status(h.slave.doStep, 0.5, STEP) == 3 and "a step must start where the last one ended" in h.last()
    assert status(h.slave.setFloat64, [h.vr["q"]], [0.0] * 6) == 3 and "is an output" in h.last()
    assert status(h.slave.setFloat64, [h.vr["time"]], [1.0]) == 3 and "independent variable" in h.last()
    assert status(h.slave.setFloat64, [h.vr["tau"]], [0.0] * 5) == 3 and "5 values given for 6 elements" in h.last()
    assert status(h.slave.getFloat64, [999], 1) == 3 and "valueReference 999 is not a variable" in h.last()
    assert status(h.slave.getInt32, [h.vr["q"]]) == 3 and "Int32" in h.last()
    assert status(h.slave.enterEventMode) == 3 and "hasEventMode = false" in h.last()
    h.step()
    h.slave.terminate()
    assert status(h.slave.doStep, h.t, STEP) == 3 and "after terminate" in h.last()
    h.slave.freeInstance()
    from fmpy.fmi3 import fmi3IntermediateUpdateCallback, fmi3LogMessageCallback, fmi3ValueReference

    messages = []
    logger = fmi3LogMessageCallback(lambda env, st, cat, m: messages.append((st, m.decode())))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier)
    assert not fmu.fmi3InstantiateCoSimulation(b"x", b"{not-the-token}", b"", False, False, False, False,
                                               (fmi3ValueReference * 0)(), 0, None, logger,
                                               fmi3IntermediateUpdateCallback())
    assert messages[-1][0] == 3 and "{not-the-token}" in messages[-1][1] and md.guid in messages[-1][1]
    assert not fmu.fmi3InstantiateModelExchange(b"x", md.guid.encode(), b"", False, False, None, logger)
    assert "co-simulation FMU only" in messages[-1][1]
    fmu.freeLibrary()


# ------------------------------------------------------------------------------------ drive imperfections
def _drive_presets(path):
    import json

    with zipfile.ZipFile(path) as zf:
        return json.loads(zf.read("resources/drive_presets.json"))


@pytest.mark.parametrize("name", NAMES)
def test_both_fmu_kinds_carry_the_drive_presets_and_document_them(name, native, python_fmus):
    from plant_models.drive_presets import PRESETS

    for path in (native[name], python_fmus[name]):
        presets = _drive_presets(path)
        assert presets == PRESETS[name] and presets["ideal"] == {}
        names = {v.name for v in read_model_description(str(path)).modelVariables}
        assert set(presets["real"]) <= names
        with zipfile.ZipFile(path) as zf:
            doc = zf.read("documentation/index.html").decode()
        assert "drive_presets.json" in doc and "gear_stiffness[1]" in doc


@pytest.mark.parametrize("name", NAMES_ELFIN_SLOW)
def test_native_and_python_fmus_agree_bit_for_bit_under_the_real_drive_preset(name, native, python_fmus):
    """Ten seconds with every imperfection on (the FMU's own preset): every output equal, bit for bit for the
    Elfin3 (the engine performs its Python model's operations); for the two-link, whose Python model is the
    closed form and whose native plant runs the engine, q within 1e-9 rad and every output to 1e-9 relative."""
    presets = _drive_presets(native[name])["real"]
    outputs = [v.name for v in read_model_description(str(native[name])).modelVariables if v.causality == "output"]
    runs = [simulate_fmu(str(path), start_time=0.0, stop_time=DURATION, output_interval=STEP,
                         input=torque_signal(name), start_values=presets, output=outputs)
            for path in (native[name], python_fmus[name])]
    nat, py = runs
    n = n_joints(name)
    if name == "two_link":
        for k in nat.dtype.names:
            scale = max(1.0, np.abs(py[k]).max())
            assert np.abs(nat[k] - py[k]).max() <= (1e-9 if k.startswith(("q[", "q_link[")) else 1e-9 * scale), k
    else:
        assert all(np.array_equal(nat[k], py[k]) for k in nat.dtype.names)
    assert max(np.ptp(py[f"q_link[{i + 1}]"]) for i in range(n)) > 0.5           # the arm really moves
    twist = max(np.max(np.abs(py[f"q[{i + 1}]"] - py[f"q_link[{i + 1}]"])) for i in range(n))
    assert twist > 1e-4                       # q is the motor angle, one step late: it differs from the link's


@pytest.mark.parametrize("name", NAMES)
def test_fmu_state_rolls_back_the_noise_generator_and_the_latency_ring(name, unzipped, python_fmus, tmp_path):
    presets = _drive_presets(python_fmus[name])["real"]
    signal = torque_signal(name, duration=0.5)
    outputs = [f"q[{i + 1}]" for i in range(n_joints(name))]
    python_folder = extract(str(python_fmus[name]), unzipdir=str(tmp_path / "py"))
    seen = []
    for folder, md in (unzipped[name], (python_folder, read_model_description(str(python_fmus[name])))):
        h = Host(folder, md).init(presets)
        h.record(signal, range(0, 100), outputs)
        state = h.slave.getFMUstate()
        first = h.record(signal, range(100, 300), outputs)
        h.slave.setFMUstate(state)
        h.t = 100 * STEP
        again = h.record(signal, range(100, 300), outputs)
        assert np.array_equal(first, again)
        seen.append(first)
        h.slave.freeFMUstate(state)
        if folder == unzipped[name][0]:
            h.free()
    assert np.array_equal(seen[0], seen[1])
