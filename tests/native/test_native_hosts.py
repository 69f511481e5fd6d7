"""The native FMUs in other hosts: a C master with no Python (pcvg_fmu/native/native_host.c), libcosim, Ecos and fmpy's FMI 3.

* The C host runs the paper's two-link loop (native controller + native plant, Gauss-Seidel, the paper's
  reference computed in C) and must give the q and tau of our master with the pythonfmu FMUs (asserted to
  1e-9, bitwise reported) and, bit for bit, of our master with the same native FMUs; neither the host nor
  any native binary needs libpython, and none is mapped while the loop runs.
* libcosim (libcosimpy, through the project's one libcosim driver, pcvg_fmu.fmi.engines) steps in Jacobi order
  with an integer-nanosecond clock: its communication step sizes are differences of rounded times, so the plant
  sees steps that differ from 1 ms in the last bit.
  ADRC and PID loops stay within 1e-9 of our master in Jacobi order over the 10 s; the PPC-VGFESO loop
  with one step of loop delay chatters (the torque jumps between the limits), so those last-bit
  differences grow to full scale after ~1.5 s and it is compared over its first second only.
* Ecos (ecospy) in-process and out of process (proxyfmu) against our master in Jacobi order.  Setup: the
  wheel installs libtbb.so.12 into <venv>/lib, which is not on the loader's path (so LD_LIBRARY_PATH), and
  ships binaries/proxyfmu without the executable bit; Ecos looks for ./proxyfmu in the working directory
  first, so the test copies it into a temporary folder, makes the copy executable and runs Ecos there (the
  installed wheel is not modified).  Ecos runs in its own process (the loader path must be set at start).
* fmpy's FMU3Slave: the FMI 3 controller's torques on recorded inputs equal the FMI 2 native and the
  pythonfmu ones bit for bit.

Run with ``-s`` to see the figures.
"""
import importlib.util
import json
import math
import os
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from pcvg_fmu.benchmarks.native import run_libcosim
from pcvg_fmu.fmi.native_host import compile_host, extract_fmu, host_config, read_rows, run_host
from pcvg_fmu.studies.scenarios import paper_start_values
from pcvg_fmu.fmi.ccompiler import find_compiler
from pcvg_fmu.fmi.loops import LoopConfig, cosimulate_closed_loop
from pcvg_fmu.fmi.naming import fmu_file

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler: the native FMUs and the C host "
                                "cannot be built")

KINDS = ("ppc_vgfeso", "adrc", "pid")
TOL = 1e-9
#: Macro steps of the 10 s loop at 1 ms.
STEPS = 10000


def _bitwise(a, b) -> bool:
    a, b = np.ascontiguousarray(a, dtype=np.float64), np.ascontiguousarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.fixture(scope="module")
def env(tmp_path_factory, build_fmu):
    """The FMUs this module needs (built here, not the whole session set: those of the session's that are the
    same, copied), the C host, extracted binaries."""
    from pcvg_fmu.fmi.build import ControllerSpec, NativePlantSpec, PlantSpec, ReferenceSpec
    from pcvg_fmu.fmi.native_build import NativeControllerSpec

    root = tmp_path_factory.mktemp("native_hosts")
    fmus = root / "fmus"
    for kind in KINDS:
        build_fmu(NativeControllerSpec(kind, 2, 2), fmus)
        build_fmu(NativeControllerSpec(kind, 2, 3), fmus)
        build_fmu(ControllerSpec(kind, 2), fmus)
    build_fmu(NativeControllerSpec("ppc_vgfeso", 6, 2), fmus)
    build_fmu(PlantSpec("two_link"), fmus)
    build_fmu(ReferenceSpec(), fmus)
    plant, why = None, None
    try:
        plant = build_fmu(NativePlantSpec("two_link"), fmus)
    except Exception as exc:                 # the native plant is another engineer's work in progress
        why = f"the native two-link plant does not build: {type(exc).__name__}: {exc}"
    host = compile_host(root)
    ex = {}

    def extracted(path):
        path = Path(path)
        if path not in ex:
            ex[path] = extract_fmu(path, root / "x" / path.stem)
        return ex[path]

    return {"root": root, "fmus": fmus, "plant": plant, "no_plant": why, "host": host, "extracted": extracted,
            "master": {}}


def _need_plant(env):
    if env["plant"] is None:
        pytest.skip(env["no_plant"])


def _loop_config(ctrl, plant, kind, order="gauss-seidel"):
    from pcvg_fmu.studies.scenarios import PaperTwoLinkCase

    case = PaperTwoLinkCase()
    cparams, pparams = paper_start_values(kind)
    return LoopConfig(ctrl, plant, case.reference(), case.duration, case.sample_period, controller_params=cparams,
                      plant_params=pparams, order=order, label=f"{kind} {order}", controller_name=kind)


def _qtau(data, n=2):
    return np.column_stack([data["time"]] + [data[f"q[{i}]"] for i in range(1, n + 1)]
                           + [data[f"tau[{i}]"] for i in range(1, n + 1)])


def _master_native(env, kind, order="gauss-seidel"):
    """Our master on the native controller + native plant (cached per kind and order)."""
    key = (kind, order)
    if key not in env["master"]:
        res = cosimulate_closed_loop(_loop_config(fmu_file(env["fmus"], kind, 2, native=2), env["plant"], kind,
                                                  order))
        env["master"][key] = res.data
    return env["master"][key]


# ------------------------------------------------------------------ the C host
def _needed_libraries(binary):
    proc = subprocess.run(["ldd", str(binary)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


@pytest.mark.skipif(shutil.which("ldd") is None, reason="no ldd on this machine")
def test_host_and_native_binaries_need_no_libpython(env):
    binaries = [env["host"]]
    for kind in KINDS:
        for fmi in (2, 3):
            binaries.append(env["extracted"](fmu_file(env["fmus"], kind, 2, native=fmi)).so)
    if env["plant"] is not None:
        binaries.append(env["extracted"](env["plant"]).so)
    allowed = ("linux-vdso", "libc.so", "libm.so", "ld-linux", "libdl.so")
    for binary in binaries:
        out = _needed_libraries(binary)
        needed = [os.path.basename(line.split()[0]) for line in out.splitlines() if line.strip()]
        print(f"ldd {binary.name}: {', '.join(needed)}")
        assert "libpython" not in out, f"{binary} links libpython:\n{out}"
        for lib in needed:
            assert lib.startswith(allowed), f"{binary} needs {lib}:\n{out}"


@pytest.mark.slow                     # 3-4 s per law: the pythonfmu FMUs in a C host
@pytest.mark.parametrize("kind", KINDS)
def test_c_host_loop_equals_our_master_with_the_pythonfmu_fmus(env, kind, tmp_path):
    _need_plant(env)
    cparams, pparams = paper_start_values(kind)
    ctrl = env["extracted"](fmu_file(env["fmus"], kind, 2, native=2))
    cfg = host_config(tmp_path / "loop.cfg", ctrl, 2, plant=env["extracted"](env["plant"]), controller_params=cparams,
                      plant_params=pparams, out=tmp_path / "rows.bin")
    summary = run_host(env["host"], "loop", cfg)
    rows = read_rows(tmp_path / "rows.bin", 2)
    assert summary["libpython_mapped"] == 0, "a libpython was mapped into the C host during the loop"
    assert rows.shape == (STEPS, 5) and np.all(np.isfinite(rows))

    python = _qtau(cosimulate_closed_loop(_loop_config(fmu_file(env["fmus"], kind, 2),
                                                       env["fmus"] / "TwoLinkArm.fmu", kind)).data)
    native = _qtau(_master_native(env, kind))
    diff = float(np.max(np.abs(rows - python)))
    print(f"{kind}: C host loop {summary['loop_s']:.3f} s ({summary['us_per_step']:.2f} us/step); "
          f"vs our master + pythonfmu FMUs: max |diff| {diff:.3g}, bitwise {_bitwise(rows, python)}; "
          f"vs our master + native FMUs: bitwise {_bitwise(rows, native)}")
    assert diff <= TOL
    assert _bitwise(rows, native), "same binaries, same calls: the host must reproduce our master exactly"
    assert abs(rows[-1, 1] - rows[0, 1]) > 0.1              # the arm really moved from q(0) = 0.5


@pytest.mark.parametrize("n", [2, 6])
def test_c_host_times_the_controller_do_step(env, n, tmp_path):
    ctrl = env["extracted"](fmu_file(env["fmus"], "ppc_vgfeso", n, native=2))
    cfg = host_config(tmp_path / "time.cfg", ctrl, n, steps=200_000, fixed=[0.1] * (2 * n) + [0.0] * (2 * n))
    r = run_host(env["host"], "time", cfg)
    print(f"PPC-VGFESO, {n} joints, C host: doStep {r['us_per_dostep']:.3f} us, setReal({4 * n}) + doStep + "
          f"getReal({n}) {r['us_per_set_dostep_get']:.3f} us (best of 5 blocks of {r['steps'] // 5})")
    # the figures are printed (a benchmark's, not asserted: timings depend on the load); the run is checked
    assert r["us_per_dostep"] > 0 and r["us_per_set_dostep_get"] > 0 and r["steps"] == 200_000
    assert math.isfinite(r["tau1"])


# ------------------------------------------------------------------ libcosim
@pytest.mark.skipif(importlib.util.find_spec("libcosimpy") is None, reason="libcosimpy is not installed")
@pytest.mark.parametrize("kind", KINDS)
def test_libcosim_runs_the_native_loop_as_our_master(env, kind):
    """The paper's loop (the reference FMU on the paper's trajectory) in libcosim through the one libcosim driver
    (pcvg_fmu.fmi.engines, as pcvg bench --native runs it) against our master in Jacobi order."""
    from pcvg_fmu.fmi import engines

    _need_plant(env)
    cparams, pparams = paper_start_values(kind)
    ctrl, reference = fmu_file(env["fmus"], kind, 2, native=2), env["fmus"] / "PcvgElfinReference.fmu"
    r = run_libcosim(ctrl, env["plant"], 2, 10.0, {"controller": cparams, "plant": pparams}, reference_fmu=reference)
    assert r["time"] == pytest.approx(10.0)
    osp = _qtau(r["run"].data)
    ours = _qtau(engines.run("pcvg", {"controller": ctrl, "plant": env["plant"], "reference": reference},
                             stop_time=10.0, order="jacobi", start_values={
                                 "controller": cparams, "plant": pparams, "reference": {"trajectory": 0.0}}).data)
    assert np.ptp(r["run"].data["q_ref[1]"]) > 0.5                 # the paper's reference drove the loop
    dq, dtau = np.abs(osp[:, 1:3] - ours[:, 1:3]).max(axis=1), np.abs(osp[:, 3:] - ours[:, 3:]).max(axis=1)
    first = int(np.argmax((dtau > 0) | (dq > 0))) if (dtau.any() or dq.any()) else None
    print(f"{kind}: libcosim (Jacobi) vs our master (Jacobi) over 10 s: max |dq| {dq.max():.3g}, max |dtau| "
          f"{dtau.max():.3g}, bitwise {not dtau.any() and not dq.any()}, first difference at row {first}; "
          f"libcosim stepping {r['wall_s']:.3f} s")
    assert np.all(np.isfinite(osp)) and len(osp) == len(ours) == STEPS
    if kind == "ppc_vgfeso":
        # one step of delay makes this loop chatter between the torque limits: last-bit differences grow
        assert np.max(np.abs(np.diff(ours[:, 3]))) > 100.0, "the Jacobi PPC loop no longer chatters: compare 10 s"
        span = 1000                                       # the first second
    else:
        span = STEPS
    scale = max(1.0, float(np.max(np.abs(ours[:, 3:]))))
    assert dq[:span].max() <= TOL
    assert dtau[:span].max() <= TOL * scale


# ------------------------------------------------------------------ Ecos
ECOS_SCRIPT = r"""
import json, math, sys, time
import numpy as np
from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure
job = json.loads(sys.argv[1])
EcosLib.set_log_level(job.get("log", "warn"))
n, h, stop = job["n"], job.get("h", 1e-3), job["stop"]
uri = (lambda p: "proxyfmu://localhost?file=" + p) if job.get("proxy") else (lambda p: p)
ss = EcosSimulationStructure()
ss.add_model("controller", uri(job["controller"]))
if job.get("plant"):
    ss.add_model("plant", uri(job["plant"]))
    for i in range(1, n + 1):
        ss.make_real_connection(f"plant::q[{i}]", f"controller::q[{i}]")
        ss.make_real_connection(f"controller::tau[{i}]", f"plant::tau[{i}]")
ss.add_parameter_set("init", {f"{who}::{k}": float(v) for who, d in job.get("params", {}).items()
                              for k, v in d.items()})
sim = EcosSimulation(structure=ss, step_size=h)
sim.init(parameter_set="init")
rows, t0 = [], time.perf_counter()
if job.get("reference"):
    a, w = job["reference"]
    for k in range(int(round(stop / h))):
        t = k * h
        ex = math.exp(-a * t)
        s, c = math.sin(w * t), math.cos(w * t)
        env, denv, ddenv = 1.0 - ex, a * ex, -a * a * ex
        ref = {"q_ref": env * s, "dq_ref": denv * s + env * w * c,
               "ddq_ref": ddenv * s + 2.0 * denv * w * c - env * w * w * s}
        for base, v in ref.items():
            for i in range(1, n + 1):
                sim.set_real(f"controller::{base}[{i}]", v)
        sim.step()
        rows.append([t] + [sim.get_real(f"plant::q[{i}]") for i in range(1, n + 1)]
                    + [sim.get_real(f"controller::tau[{i}]") for i in range(1, n + 1)])
else:                                   # open loop, constant inputs given by name
    for name, value in job.get("inputs", {}).items():
        sim.set_real("controller::" + name, float(value))
    for k in range(int(round(stop / h))):
        sim.step()
        rows.append([sim.get_real("controller::" + name) for name in job["read"]])
wall = time.perf_counter() - t0
sim.terminate()
np.asarray(rows, dtype=float).tofile(job["out"])
print(json.dumps({"wall_s": wall, "time": sim.get_time(), "rows": len(rows)}), flush=True)
"""


@pytest.fixture(scope="module")
def ecos(tmp_path_factory):
    """Where Ecos can run: the folder with an executable copy of proxyfmu, and the environment."""
    spec = importlib.util.find_spec("ecospy")
    if spec is None:
        pytest.skip("ecospy is not installed (pip install ecospy tbb)")
    lib = Path(sys.prefix) / "lib"
    if not (lib / "libtbb.so.12").exists():
        pytest.skip(f"libtbb.so.12 is not in {lib} (pip install tbb): Ecos's libecosc.so needs it")
    binaries = Path(spec.origin).parent / "binaries"
    work = tmp_path_factory.mktemp("ecos")
    # the wheel's binaries/proxyfmu has no executable bit; an executable copy in Ecos's working directory is the
    # one it starts (the ecos command-line program, also not executable in the wheel, is not used here)
    shutil.copy2(binaries / "proxyfmu", work / "proxyfmu")
    (work / "proxyfmu").chmod((work / "proxyfmu").stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    environ = dict(os.environ, LD_LIBRARY_PATH=os.pathsep.join(
        p for p in (str(lib), os.environ.get("LD_LIBRARY_PATH", "")) if p))
    return {"cwd": work, "env": environ}


def _run_ecos(ecos, job, timeout=180):
    proc = subprocess.run([sys.executable, "-c", ECOS_SCRIPT, json.dumps(job)], capture_output=True, text=True,
                          env=ecos["env"], cwd=ecos["cwd"], timeout=timeout)
    lines = [line for line in proc.stdout.splitlines() if line.startswith("{")]
    if proc.returncode != 0 or not lines:
        raise AssertionError(f"Ecos failed (exit {proc.returncode}):\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}")
    return json.loads(lines[-1]), proc.stdout + proc.stderr


@pytest.mark.parametrize("proxy", [False, True], ids=["in-process", "proxyfmu"])
@pytest.mark.parametrize("kind", KINDS)
def test_ecos_runs_the_native_fmi2_loop_as_our_master(env, ecos, kind, proxy, tmp_path):
    _need_plant(env)
    cparams, pparams = paper_start_values(kind)
    job = {"controller": str(fmu_file(env["fmus"], kind, 2, native=2)), "plant": str(env["plant"]), "n": 2,
           "stop": 10.0, "params": {"controller": cparams, "plant": pparams}, "reference": [0.05, math.pi],
           "proxy": proxy, "out": str(tmp_path / "ecos.bin")}
    r, _ = _run_ecos(ecos, job)
    rows = np.fromfile(tmp_path / "ecos.bin").reshape(-1, 5)
    ours = _qtau(_master_native(env, kind, "jacobi"))
    assert rows.shape == (STEPS, 5) and r["time"] == pytest.approx(10.0)
    # Ecos steps in parallel (Jacobi) like libcosim: row k is read after step k (tau at t_k, q at t_{k+1})
    dq, dtau = np.abs(rows[:-1, 1:3] - ours[1:, 1:3]).max(), np.abs(rows[:, 3:] - ours[:, 3:]).max()
    bitwise = _bitwise(rows[:-1, 1:3], ours[1:, 1:3]) and _bitwise(rows[:, 3:], ours[:, 3:])
    print(f"{kind}: Ecos {'proxyfmu' if proxy else 'in-process'} vs our master (Jacobi), 10 s: max |dq| {dq:.3g}, "
          f"max |dtau| {dtau:.3g}, bitwise {bitwise}; Ecos stepping (with Python set/get per step) {r['wall_s']:.3f} s")
    assert dq <= TOL and dtau <= TOL


def test_ecos_with_the_fmi3_controller(env, ecos, tmp_path):
    """FMI 3 controller in Ecos: open loop with constant inputs against fmpy (a mixed loop needs the arrays too)."""
    from fmpy import read_model_description

    path = fmu_file(env["fmus"], "pid", 2, native=3)
    md = read_model_description(str(path))
    assert md.fmiVersion.startswith("3")
    job = {"controller": str(path), "n": 2, "stop": 0.01, "inputs": {"q": 0.1}, "read": ["tau", "sample_period"],
           "log": "debug", "out": str(tmp_path / "ecos3.bin")}
    r, log = _run_ecos(ecos, job)
    rows = np.fromfile(tmp_path / "ecos3.bin").reshape(-1, 2)
    reference = _fmi3_open_loop(path, steps=10, q=[0.1, 0.1])
    if "nValues" in log:
        refused = sorted({line.split("Error", 1)[1].strip() for line in log.splitlines() if "nValues" in line})
        from importlib.metadata import version

        pytest.skip(f"Ecos {version('ecospy')} cannot drive this FMI 3 FMU: it reads and writes every FMI 3 variable as a scalar "
                    "(nValues = the number of value references), so the FMU refuses every call that touches its "
                    "array variables (q, tau, ...): " + "; ".join(refused) + ". Ecos ignores the refusals and "
                    f"reports tau[1] = {float(rows[-1, 0])!r}, sample_period = {float(rows[-1, 1])!r} after 10 steps (fmpy: tau = "
                    f"{reference[-1]!r}, sample_period = 0.001); a mixed FMI 3 controller + FMI 2 plant loop "
                    "cannot be connected either (its q and tau are arrays)")
    assert rows[:, 0].tolist() == [row[0] for row in reference]


# ------------------------------------------------------------------ fmpy, FMI 3
def _fmi3_open_loop(path, steps, q, params=None, inputs=None):
    """tau per step of an FMI 3 controller through fmpy's FMU3Slave; ``inputs``: (steps, 4n) rows, else fixed q."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    n = len(q)
    folder = extract(str(path), unzipdir=tempfile.mkdtemp(prefix="pcvg_fmi3_"))
    s = FMU3Slave(guid=md.instantiationToken, unzipDirectory=folder,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmi3")
    try:
        s.instantiate()
        s.enterInitializationMode(startTime=0.0)
        for name, values in (params or {}).items():
            s.setFloat64([vr[name]], list(values))
        s.exitInitializationMode()
        in_vrs = [vr[b] for b in ("q", "q_ref", "dq_ref", "ddq_ref")]
        out = []
        for k in range(steps):
            row = list(inputs[k]) if inputs is not None else list(q) + [0.0] * (3 * n)
            s.setFloat64(in_vrs, row)
            s.doStep(k * 1e-3, 1e-3)
            out.append(s.getFloat64([vr["tau"]], nValues=n))
        s.terminate()
        s.freeInstance()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return out


def _fmi2_open_loop(path, params, inputs, n=2):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    folder = extract(str(path), unzipdir=tempfile.mkdtemp(prefix="pcvg_fmi2_"))
    s = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="fmi2")
    try:
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal([vr[k] for k in params], [float(v) for v in params.values()])
        s.exitInitializationMode()
        in_vrs = [vr[f"{b}[{i}]"] for b in ("q", "q_ref", "dq_ref", "ddq_ref") for i in range(1, n + 1)]
        out_vrs = [vr[f"tau[{i}]"] for i in range(1, n + 1)]
        out = []
        for k, row in enumerate(inputs):
            s.setReal(in_vrs, list(row))
            s.doStep(k * 1e-3, 1e-3)
            out.append(s.getReal(out_vrs))
        s.terminate()
        s.freeInstance()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return np.asarray(out)


def _fmi3_params(flat: dict) -> dict:
    """``{"k2[1]": a, "k2[2]": b, "sample_period": ts}`` -> ``{"k2": [a, b], "sample_period": [ts]}``."""
    arrays: dict = {}
    for name, value in flat.items():
        base, _, idx = name.partition("[")
        arrays.setdefault(base, {})[int(idx[:-1]) if idx else 1] = float(value)
    return {base: [d[k] for k in sorted(d)] for base, d in arrays.items()}


@pytest.mark.parametrize("kind", KINDS)
def test_fmi3_torques_equal_fmi2_native_and_pythonfmu_on_recorded_inputs(env, kind):
    """The inputs the controller saw in the closed loop (the native loop in our master), replayed open loop."""
    if env["plant"] is not None:
        data = _master_native(env, kind)
    else:                                   # without the native plant: the pythonfmu loop records the inputs
        data = cosimulate_closed_loop(_loop_config(fmu_file(env["fmus"], kind, 2), env["fmus"] / "TwoLinkArm.fmu",
                                                   kind)).data
    inputs = np.column_stack([data[f"{b}[{i}]"] for b in ("q", "q_ref", "dq_ref", "ddq_ref") for i in (1, 2)])
    cparams, _ = paper_start_values(kind)
    fmi3 = np.asarray(_fmi3_open_loop(fmu_file(env["fmus"], kind, 2, native=3), len(inputs), [0.0, 0.0],
                                      _fmi3_params(cparams), inputs))
    fmi2 = _fmi2_open_loop(fmu_file(env["fmus"], kind, 2, native=2), cparams, inputs)
    python = _fmi2_open_loop(fmu_file(env["fmus"], kind, 2), cparams, inputs)
    loop = np.column_stack([data["tau[1]"], data["tau[2]"]])
    print(f"{kind}: {len(inputs)} recorded steps: FMI 3 == FMI 2 native {_bitwise(fmi3, fmi2)}, "
          f"== pythonfmu {_bitwise(fmi3, python)}, == the loop's tau {_bitwise(fmi3, loop)}")
    assert _bitwise(fmi3, fmi2)
    assert _bitwise(fmi3, python)
    assert _bitwise(fmi3, loop)
