"""`pcvg bench --native`: what the native (C) FMUs cost, measured against their aims (prints figures, asserts nothing).

In one run, :func:`bench_native` measures

* the native controllers' doStep alone, in the C host ``pcvg_fmu/native/native_host.c`` (no Python in the process),
  2 and 6 joints -- aim: PPC-VGFESO <= 2 us per doStep with 6 joints;
* setReal + doStep + getReal through fmpy on the native controller against the same three calls on an
  EMPTY native FMI 2 FMU (``pcvg_fmu/native/empty_fmi2.c``: the FMI call floor of a Python master);
* the wall time of the paper's 10 s two-link closed loop with the native controller and plant in our master
  (:func:`pcvg_fmu.fmi.loops.cosimulate_closed_loop`), in libcosim (libcosimpy) and in the C host, and with
  the pythonfmu FMUs in our master -- aim: <= 0.5 s per 10 s in our master;
* the Elfin3 Case 3 loop with native FMUs, wall s per simulated s (if the native Elfin3 plant can be built)
  -- aim: <= 0.1;
* our master's per-step cost on two empty FMUs (controller- and plant-shaped) against the FMI call floor
  (the 7 fmpy calls it makes per step) and against libcosim on the same two empty FMUs -- aim: <= 2x the
  floor and faster than libcosim.

The C host and the empty FMU themselves are :mod:`pcvg_fmu.fmi.native_host`'s (the tests of the native FMUs in
other hosts use them too); libcosim runs through the project's one libcosim driver, :mod:`pcvg_fmu.fmi.engines`.
"""
from __future__ import annotations

import json
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["run_libcosim", "fmpy_set_step_get_us", "fmpy_floor_per_step_us", "bench_native", "AIMS"]

from ..fmi.native_host import Extracted, build_empty_fmu, compile_host, extract_fmu, host_config, run_host
from ..studies.scenarios import paper_start_values


#: The aims the figures are printed next to.
AIMS = {"ppc_dostep_us_6": 2.0, "two_link_native_master_s": 0.5, "elfin_case3_wall_per_sim_s": 0.1,
        "master_over_floor": 2.0}

# ------------------------------------------------------------------ measurements
def _fmpy_slave(fmu: Extracted, params=None):
    from fmpy.fmi2 import FMU2Slave

    s = FMU2Slave(guid=fmu.guid, unzipDirectory=str(fmu.folder), modelIdentifier=fmu.model_identifier,
                  instanceName="bench")
    s.instantiate(loggingOn=False)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    if params:
        s.setReal([fmu.vr[k] for k in params], [float(v) for v in params.values()])
    s.exitInitializationMode()
    return s


def fmpy_set_step_get_us(fmu: Extracted, n: int, steps: int = 20000, repeat: int = 5) -> float:
    """Best-of-``repeat`` microseconds of setReal(4n inputs) + doStep + getReal(n tau) through fmpy."""
    s = _fmpy_slave(fmu)
    in_vrs = [fmu.vr[f"{b}[{i}]"] for b in ("q", "q_ref", "dq_ref", "ddq_ref") for i in range(1, n + 1)]
    out_vrs = [fmu.vr[f"tau[{i}]"] for i in range(1, n + 1)]
    values = [0.1] * n + [0.1] * n + [0.0] * (2 * n)
    h, k, best = 1e-3, 0, math.inf
    set_real, do_step, get_real = s.setReal, s.doStep, s.getReal
    try:
        for _ in range(repeat):
            t0 = time.perf_counter()
            for _ in range(steps):
                set_real(in_vrs, values)
                do_step(k * h, h)
                get_real(out_vrs)
                k += 1
            best = min(best, (time.perf_counter() - t0) / steps)
    finally:
        s.terminate()
        s.freeInstance()
    return best * 1e6


def fmpy_floor_per_step_us(ctrl: Extracted, plant: Extracted, n: int, steps: int = 10000, repeat: int = 3) -> float:
    """The 7 fmpy calls our master makes per step of a controller + plant loop, on ``ctrl`` and ``plant``:
    controller setReal, doStep, getReal; plant setReal, getReal, doStep, getReal (best of ``repeat``)."""
    c, p = _fmpy_slave(ctrl), _fmpy_slave(plant)
    c_in = [ctrl.vr[f"{b}[{i}]"] for b in ("q", "q_ref", "dq_ref", "ddq_ref") for i in range(1, n + 1)]
    c_out = [v for name, v in ctrl.vr.items() if ctrl.causality[name] == "output"]
    p_in = [plant.vr[f"tau[{i}]"] for i in range(1, n + 1)]
    p_out = [v for name, v in plant.vr.items() if plant.causality[name] == "output"]
    values = [0.0] * len(c_in)
    h, k, best = 1e-3, 0, math.inf
    try:
        for _ in range(repeat):
            t0 = time.perf_counter()
            for _ in range(steps):
                t = k * h
                c.setReal(c_in, values)
                c.doStep(t, h)
                tau = c.getReal(c_out)
                p.setReal(p_in, tau[:n])
                p.getReal(p_out)
                p.doStep(t, h)
                p.getReal(p_out)
                k += 1
            best = min(best, (time.perf_counter() - t0) / steps)
    finally:
        for s in (c, p):
            s.terminate()
            s.freeInstance()
    return best * 1e6


def ctypes_floor_per_step_us(ctrl: Extracted, plant: Extracted, n: int, steps: int = 10000,
                             repeat: int = 3) -> float:
    """The same 7 calls per step as :func:`fmpy_floor_per_step_us`, straight through the ctypes function
    pointers with arrays built once (what a Python master can reach without fmpy's per-call conversions)."""
    import ctypes

    c, p = _fmpy_slave(ctrl), _fmpy_slave(plant)
    u32, f64 = ctypes.c_uint32, ctypes.c_double

    def arr(kind, values):
        return (kind * len(values))(*values)

    c_in = arr(u32, [ctrl.vr[f"{b}[{i}]"] for b in ("q", "q_ref", "dq_ref", "ddq_ref") for i in range(1, n + 1)])
    c_out = arr(u32, [v for name, v in ctrl.vr.items() if ctrl.causality[name] == "output"])
    p_in = arr(u32, [plant.vr[f"tau[{i}]"] for i in range(1, n + 1)])
    p_out = arr(u32, [v for name, v in plant.vr.items() if plant.causality[name] == "output"])
    c_in_v, c_out_v = (f64 * len(c_in))(), (f64 * len(c_out))()
    p_in_v, p_out_v = (f64 * len(p_in))(), (f64 * len(p_out))()
    def functions(fmu):
        lib = ctypes.CDLL(str(fmu.so))          # the library fmpy loaded (dlopen counts references)
        setr, step, getr = lib.fmi2SetReal, lib.fmi2DoStep, lib.fmi2GetReal
        for f in (setr, getr):
            f.argtypes = [ctypes.c_void_p, ctypes.POINTER(u32), ctypes.c_size_t, ctypes.POINTER(f64)]
            f.restype = ctypes.c_int
        step.argtypes = [ctypes.c_void_p, f64, f64, ctypes.c_int]
        step.restype = ctypes.c_int
        return setr, step, getr

    cset, cstep, cget = functions(ctrl)
    pset, pstep, pget = functions(plant)
    cc, pc = c.component, p.component
    nci, nco, npi, npo = len(c_in), len(c_out), len(p_in), len(p_out)
    h, k, best = 1e-3, 0, math.inf
    try:
        for _ in range(repeat):
            t0 = time.perf_counter()
            for _ in range(steps):
                t = k * h
                status = cset(cc, c_in, nci, c_in_v) | cstep(cc, t, h, 1) | cget(cc, c_out, nco, c_out_v)
                for i in range(n):
                    p_in_v[i] = c_out_v[i]
                status |= pset(pc, p_in, npi, p_in_v) | pget(pc, p_out, npo, p_out_v)
                status |= pstep(pc, t, h, 1) | pget(pc, p_out, npo, p_out_v)
                if status:
                    raise RuntimeError(f"an FMI call returned {status}")
                k += 1
            best = min(best, (time.perf_counter() - t0) / steps)
    finally:
        for s in (c, p):
            s.terminate()
            s.freeInstance()
    return best * 1e6


class StepTimer:
    """A ``progress`` for the master: it notes when the stepping loop starts and ends (setup excluded)."""

    def __init__(self):
        self.start = self.end = None

    def __call__(self, total, label=""):
        return self

    def __enter__(self):
        self.start = time.perf_counter()
        return self

    def update(self, done) -> None:
        pass

    def __exit__(self, *exc):
        self.end = time.perf_counter()
        return False

    @property
    def seconds(self) -> float:
        return self.end - self.start


def _paper_loop_config(ctrl_fmu, plant_fmu, kind: str, reference=None, order="gauss-seidel"):
    from ..core.params import flat_params
    from ..fmi.loops import LoopConfig
    from ..studies.scenarios import PaperTwoLinkCase

    case = PaperTwoLinkCase()
    plant = {"q0[1]": case.q0[0], "q0[2]": case.q0[1], "max_substep": case.plant_max_substep}
    return LoopConfig(ctrl_fmu, plant_fmu, reference or case.reference(), case.duration, case.sample_period,
                      controller_params=flat_params(case.controller_params()[kind]), plant_params=plant,
                      order=order, label=f"paper {kind}", controller_name=kind)


def run_libcosim(ctrl_fmu, plant_fmu, n: int, stop: float, params=None, reference_fmu=None,
                 timeout: float = 300.0) -> dict | None:
    """A controller + plant loop in libcosim through the project's one libcosim driver
    (:func:`pcvg_fmu.fmi.engines.run`: an SSP archive of the loop, run in its own process): the final q and tau,
    the stepping's wall time and the run itself.  ``reference_fmu``: the reference FMU in the loop, on the paper's
    trajectory (else q_ref, dq_ref, ddq_ref keep their start values).  None if libcosim cannot run here."""
    from ..fmi import engines

    if engines.unavailable("libcosim"):
        return None
    fmus = {"controller": ctrl_fmu, "plant": plant_fmu}
    values = {who: dict(v) for who, v in (params or {}).items()}
    if reference_fmu is not None:
        fmus["reference"] = reference_fmu
        values["reference"] = {"trajectory": 0.0}
    run = engines.run("libcosim", fmus, stop_time=float(stop), step_size=1e-3, start_values=values, timeout=timeout)
    d = run.data
    return {"time": float(d["time"][-1]) + run.step_size, "wall_s": run.stepping_s, "run": run,     # the end of the last step
            "q": [float(d[f"q[{i}]"][-1]) for i in range(1, n + 1)],
            "tau": [float(d[f"tau[{i}]"][-1]) for i in range(1, n + 1)]}


def _master_empty_per_step_us(ctrl_fmu, plant_fmu, n: int, steps: int = 10000, repeat: int = 5) -> float:
    """Our master (Cosimulation, Gauss-Seidel, the paper's reference, everything recorded, as
    cosimulate_closed_loop) on two empty FMUs: us per step of the stepping loop (best of ``repeat``)."""
    from ..fmi.master import Cosimulation
    from ..references.trajectories import PaperTwoLinkReference

    best = math.inf
    for _ in range(repeat):
        with Cosimulation(1e-3) as sim:
            sim.add_fmu("controller", ctrl_fmu, sampled=True)
            sim.add_fmu("plant", plant_fmu)
            for i in range(1, n + 1):
                sim.connect(f"plant.q[{i}]", f"controller.q[{i}]")
                sim.connect(f"controller.tau[{i}]", f"plant.tau[{i}]")
            sim.set_reference(PaperTwoLinkReference(n_joints=n), "controller")
            sim.record(["plant.*", "controller.*"])
            sim.initialize()
            t0 = time.perf_counter()
            sim.run(steps * 1e-3)
            best = min(best, (time.perf_counter() - t0) / steps)
    return best * 1e6


def _timed(fn):
    t0 = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - t0


def _aim(ok) -> str:
    return "" if ok is None else ("meets the aim" if ok else "MISSES the aim")


def bench_native(report=print, fmu_dir=None, kinds=("ppc_vgfeso", "adrc", "pid")) -> dict:
    """Every figure of the module docstring, printed as tables with the aims; returned as a dict.

    ``fmu_dir``: where the FMUs are (missing or stale ones are built there); None: a temporary folder.
    A part that cannot run here (no libcosimpy, no native Elfin3 plant, no C host source) is reported and
    its figures are None.
    """
    from ..core.controllers.registry import get_kind
    from ..fmi.build import ensure_fmus
    from ..fmi.ccompiler import find_compiler
    from ..fmi.loops import cosimulate_closed_loop, fmu_path, plant_path
    from ..fmi.naming import REFERENCE_MODEL_IDENTIFIER

    res: dict = {"aims": dict(AIMS), "notes": []}
    if find_compiler() is None:
        report("bench --native: no C compiler: the native FMUs cannot be built")
        res["notes"].append("no C compiler")
        return res
    tmp = Path(tempfile.mkdtemp(prefix="pcvg_bench_native_"))
    fmu_dir = Path(fmu_dir) if fmu_dir is not None else tmp / "fmus"
    try:
        report(f"bench --native: FMUs in {fmu_dir}")
        ensure_fmus(fmu_dir, kinds=kinds, joints=(2, 6), plants=(), native=True)
        ensure_fmus(fmu_dir, kinds=kinds, joints=(2,), plants=("two_link",), reference=True, native=False)
        native_plant = None
        try:
            ensure_fmus(fmu_dir, kinds=(), joints=(), plants=("two_link",), native=True)
            native_plant = plant_path(fmu_dir, "two_link", native=True)
        except Exception as exc:           # the native plant's build is not there (yet)
            res["notes"].append(f"no native two-link plant: {type(exc).__name__}: {exc}")
        ex = {}

        def extracted(path):
            path = Path(path)
            if path not in ex:
                ex[path] = extract_fmu(path, tmp / "x" / path.stem)
            return ex[path]

        # 1. doStep alone in the C host
        host = None
        try:
            host = compile_host(tmp)
        except FileNotFoundError as exc:
            res["notes"].append(str(exc))
        res["host_dostep_us"] = {}
        res["host_set_dostep_get_us"] = {}
        if host is not None:
            for n in (2, 6):
                for kind in kinds:
                    fmu = extracted(fmu_path(fmu_dir, kind, n, native=True))
                    cfg = host_config(tmp / f"time_{kind}{n}.cfg", fmu, n, steps=1_000_000,
                                      fixed=[0.1] * (2 * n) + [0.0] * (2 * n))
                    r = run_host(host, "time", cfg)
                    res["host_dostep_us"][f"{kind}{n}"] = r["us_per_dostep"]
                    res["host_set_dostep_get_us"][f"{kind}{n}"] = r["us_per_set_dostep_get"]
            empty_c = {n: extracted(build_empty_fmu(tmp / "empty", "controller", n)) for n in (2, 6)}
            for n in (2, 6):
                cfg = host_config(tmp / f"time_empty{n}.cfg", empty_c[n], n, steps=1_000_000)
                r = run_host(host, "time", cfg)
                res["host_dostep_us"][f"empty{n}"] = r["us_per_dostep"]
                res["host_set_dostep_get_us"][f"empty{n}"] = r["us_per_set_dostep_get"]
        else:
            empty_c = {n: extracted(build_empty_fmu(tmp / "empty", "controller", n)) for n in (2, 6)}
        empty_p = extracted(build_empty_fmu(tmp / "empty", "plant", 2))

        # 2. set + doStep + get through fmpy: native controller vs the empty FMU
        res["fmpy_set_dostep_get_us"] = {}
        probe = res["fmpy_probe"] = "ppc_vgfeso" if "ppc_vgfeso" in kinds else kinds[0]
        for n in (2, 6):                # interleaved rounds, best of each: the machine may be shared
            native = extracted(fmu_path(fmu_dir, probe, n, native=True))
            rounds = [(fmpy_set_step_get_us(native, n, repeat=2), fmpy_set_step_get_us(empty_c[n], n, repeat=2))
                      for _ in range(3)]
            res["fmpy_set_dostep_get_us"][f"{probe}{n}"] = min(r[0] for r in rounds)
            res["fmpy_set_dostep_get_us"][f"empty{n}"] = min(r[1] for r in rounds)

        # 3. the 10 s two-link loop
        loops = {}
        for kind in kinds:
            row = {}
            timer = StepTimer()
            _, row["python_fmus_master_s"] = _timed(lambda: cosimulate_closed_loop(_paper_loop_config(
                fmu_path(fmu_dir, kind, 2), plant_path(fmu_dir, "two_link"), kind), progress=timer))
            row["python_fmus_master_stepping_s"] = timer.seconds
            if native_plant is not None:
                best = None
                for _ in range(3):                  # best of 3: the machine may be shared
                    timer = StepTimer()
                    _, wall = _timed(lambda: cosimulate_closed_loop(_paper_loop_config(
                        fmu_path(fmu_dir, kind, 2, native=True), native_plant, kind), progress=timer))
                    if best is None or wall < best[0]:
                        best = (wall, timer.seconds)
                row["native_master_s"], row["native_master_stepping_s"] = best
                cparams, pparams = paper_start_values(kind)
                if host is not None:
                    cfg = host_config(tmp / f"loop_{kind}.cfg", extracted(fmu_path(fmu_dir, kind, 2, native=True)), 2,
                                      plant=extracted(native_plant), controller_params=cparams,
                                      plant_params=pparams, out=tmp / f"loop_{kind}.bin")
                    r = min((run_host(host, "loop", cfg) for _ in range(3)), key=lambda r: r["loop_s"])
                    row["native_c_host_s"] = r["loop_s"]
                    row["native_c_host_with_load_s"] = r["loop_s"] + r["init_s"]
                try:
                    params = {"controller": cparams, "plant": pparams}
                    ctrl = fmu_path(fmu_dir, kind, 2, native=True)
                    lc = run_libcosim(ctrl, native_plant, 2, 10.0, params)
                    row["native_libcosim_s"] = None if lc is None else lc["wall_s"]
                    lc = run_libcosim(ctrl, native_plant, 2, 10.0, params,
                                      reference_fmu=Path(fmu_dir) / f"{REFERENCE_MODEL_IDENTIFIER}.fmu")
                    row["native_libcosim_stepped_s"] = None if lc is None else lc["wall_s"]
                except Exception as exc:
                    res["notes"].append(f"libcosim {kind}: {exc}")
            loops[kind] = row
        res["two_link_loop_s"] = loops

        # 4. Elfin3 Case 3 with native FMUs
        res["elfin_case3"] = None
        try:
            from ..studies.elfin.cases import elfin_case
            from ..studies.elfin.study import cosimulate_elfin_case

            ensure_fmus(fmu_dir, kinds=kinds, joints=(6,), plants=("elfin3",), native=True)
            case = elfin_case(3)
            _, ensure_s = _timed(lambda: ensure_fmus(fmu_dir, kinds=(kinds[0],), joints=(6,), plants=("elfin3",),
                                                     native=True))
            reference = case.controller_reference()
            steps = int(round(case.duration / case.sample_period))
            _, ref_s = _timed(lambda: [reference.evaluate(k * case.sample_period) for k in range(steps)])
            grid = [k * case.sample_period for k in range(steps)]
            post_s = _timed(lambda: case.desired_points(grid))[1] if case.cartesian else 0.0
            res["elfin_case3"] = {"sim_s": case.duration, "reference_evaluation_s": ref_s,
                                  "ensure_fmus_s": ensure_s, "desired_points_s": post_s, "kinds": {}}
            for kind in kinds:
                timer = StepTimer()
                _, wall = _timed(lambda: cosimulate_elfin_case(case, kind, fmu_dir=fmu_dir, native=True,
                                                               progress=timer))
                res["elfin_case3"]["kinds"][kind] = {"wall_s": wall, "stepping_s": timer.seconds,
                                                     "wall_per_sim_s": wall / case.duration,
                                                     "stepping_per_sim_s": timer.seconds / case.duration}
        except Exception as exc:
            res["notes"].append(f"Elfin3 Case 3 native: {type(exc).__name__}: {exc}")
            res["elfin_case3"] = None

        # 5. our master's overhead vs the FMI call floor, and libcosim, on two empty FMUs
        rounds = [(fmpy_floor_per_step_us(empty_c[2], empty_p, 2, repeat=2),
                   _master_empty_per_step_us(empty_c[2].fmu, empty_p.fmu, 2, repeat=2)) for _ in range(3)]
        floor, master = min(r[0] for r in rounds), min(r[1] for r in rounds)      # interleaved, best of each
        raw = ctypes_floor_per_step_us(empty_c[2], empty_p, 2)
        try:
            lc = run_libcosim(empty_c[2].fmu, empty_p.fmu, 2, 10.0)
            libcosim_us = None if lc is None else lc["wall_s"] / 10000 * 1e6
        except Exception as exc:
            res["notes"].append(f"libcosim on the empty FMUs: {exc}")
            libcosim_us = None
        res["empty_loop_us_per_step"] = {"fmi_floor_fmpy": floor, "fmi_floor_ctypes": raw, "our_master": master,
                                         "master_overhead": master - floor, "master_over_floor": master / floor,
                                         "libcosim": libcosim_us}
        _print(report, res, kinds, get_kind)
        return res
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _fmt(x, unit="", digits=3) -> str:
    return "-" if x is None else f"{x:.{digits}g}{unit}"


def _print(report, res, kinds, get_kind) -> None:
    report("")
    report("native controller, doStep alone in the C host (us; best of 5 blocks of 200,000)")
    report(f"  {'controller':14s} {'2 joints':>10s} {'6 joints':>10s} {'set+doStep+get (6)':>20s}")
    for kind in (*kinds, "empty"):
        d, c = res["host_dostep_us"], res["host_set_dostep_get_us"]
        report(f"  {kind:14s} {_fmt(d.get(kind + '2')):>10s} {_fmt(d.get(kind + '6')):>10s} "
               f"{_fmt(c.get(kind + '6')):>20s}")
    ppc6 = res["host_dostep_us"].get("ppc_vgfeso6")
    report(f"  aim: PPC-VGFESO doStep <= {AIMS['ppc_dostep_us_6']} us (6 joints): {_fmt(ppc6, ' us')} "
           f"{_aim(None if ppc6 is None else ppc6 <= AIMS['ppc_dostep_us_6'])}")
    report("")
    report("setReal + doStep + getReal through fmpy (us per step)")
    f = res["fmpy_set_dostep_get_us"]
    for n in (2, 6):
        native, empty = f[f"{res['fmpy_probe']}{n}"], f[f"empty{n}"]
        report(f"  {n} joints: native {get_kind(res['fmpy_probe']).title} {native:.3g} us, empty FMU (FMI floor) {empty:.3g} us, "
               f"ratio {native / empty:.2f}, the controller's own share {native - empty:.3g} us")
    report("")
    report("10 s two-link closed loop (paper case), wall s (in parentheses: the stepping loop alone)")
    report(f"  {'controller':12s} {'python FMUs':>16s} {'native, master':>16s} {'libcosim*':>10s} "
           f"{'libcosim**':>11s} {'C host':>8s}")
    for kind, row in res["two_link_loop_s"].items():
        py = f"{_fmt(row.get('python_fmus_master_s'))} ({_fmt(row.get('python_fmus_master_stepping_s'))})"
        nat = f"{_fmt(row.get('native_master_s'))} ({_fmt(row.get('native_master_stepping_s'))})"
        report(f"  {kind:12s} {py:>16s} {nat:>16s} {_fmt(row.get('native_libcosim_s')):>10s} "
               f"{_fmt(row.get('native_libcosim_stepped_s')):>11s} {_fmt(row.get('native_c_host_s')):>8s}")
    ppc = res["two_link_loop_s"].get("ppc_vgfeso", {}).get("native_master_s")
    report(f"  aim: native loop in our master <= {AIMS['two_link_native_master_s']} s per 10 s: {_fmt(ppc, ' s')} "
           f"{_aim(None if ppc is None else ppc <= AIMS['two_link_native_master_s'])} (PPC-VGFESO, setup included)")
    py = res["two_link_loop_s"].get("ppc_vgfeso", {}).get("python_fmus_master_s")
    if ppc and py:
        report(f"  native / python FMUs in our master: {py / ppc:.1f}x faster")
    report("  * libcosim (pcvg_fmu.fmi.engines, Jacobi order): q_ref held at its start value 0 (no Python in its loop)")
    report("  ** libcosim with the paper's reference from the reference FMU (pythonfmu) in the loop (Jacobi order)")
    report("")
    e = res.get("elfin_case3")
    if e:
        report(f"Elfin3 Case 3 with native FMUs in our master ({e['sim_s']:g} s simulated), wall s per simulated s")
        for kind, row in e["kinds"].items():
            report(f"  {kind:12s} {row['wall_per_sim_s']:.3g} (stepping alone {row['stepping_per_sim_s']:.3g}; "
                   f"{row['wall_s']:.3g} s) {_aim(row['wall_per_sim_s'] <= AIMS['elfin_case3_wall_per_sim_s'])}")
        report(f"  of which: the reference's evaluate() alone {e['reference_evaluation_s'] / e['sim_s']:.3g} s per "
               f"simulated s (in the stepping); after the run, the desired tool points (case.desired_points, one "
               f"Python call per sample) {e['desired_points_s']:.3g} s; the FMU freshness check (ensure_fmus) "
               f"{e['ensure_fmus_s']:.3g} s")
    else:
        report("Elfin3 Case 3 with native FMUs: not measured (see the notes)")
    report("")
    m = res["empty_loop_us_per_step"]
    report("per-step cost on two EMPTY FMUs (controller + plant shaped, 2 joints), us per step")
    report(f"  FMI call floor through fmpy (the master's 7 calls) {m['fmi_floor_fmpy']:.3g}; the same through ctypes "
           f"with arrays built once {m['fmi_floor_ctypes']:.3g}")
    report(f"  our master {m['our_master']:.3g} (overhead over the fmpy floor {m['master_overhead']:.3g}, "
           f"{m['master_over_floor']:.2f}x the floor); libcosim {_fmt(m['libcosim'])}")
    report(f"  aim: master <= {AIMS['master_over_floor']}x the floor: "
           f"{_aim(m['master_over_floor'] <= AIMS['master_over_floor'])}; faster than libcosim: "
           f"{_aim(None if m['libcosim'] is None else m['our_master'] < m['libcosim'])}")
    for note in res["notes"]:
        report(f"note: {note}")


def main(argv=None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog="python -m pcvg_fmu.benchmarks.native", description=__doc__.splitlines()[0])
    p.add_argument("--fmu-dir", default=None, help="FMU folder (built there if missing); default: a temporary one")
    p.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = p.parse_args(argv)
    res = bench_native(fmu_dir=args.fmu_dir)
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1, default=str), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
