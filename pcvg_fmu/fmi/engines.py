"""`pcvg simulate --engine`: the closed loop in three fixed-step masters -- ours, libcosim and Ecos -- with one CSV layout.

:func:`run` takes an SSP archive of the loop (:func:`pcvg_fmu.fmi.ssp.export_ssp`) or the FMUs themselves (then it
exports a temporary archive), runs it in

* ``"pcvg"``: our master (:func:`pcvg_fmu.fmi.loops.simulate`, fmpy), in this process, Gauss-Seidel or Jacobi;
* ``"libcosim"``: Open Simulation Platform's libcosim through libcosimpy
  (``CosimExecution.from_ssp_file(ssp, step_size)``), in its own Python process (libcosim and fmpy are not
  loaded into one process in this project), Jacobi only;
* ``"ecos"``: Ecos through ecospy (``EcosSimulation(ssp_path=..., step_size=...)``), in its own process, Jacobi
  only.  Its library ``libecosc.so`` needs ``libtbb.so.12``, which the ``tbb`` wheel installs into
  ``<venv>/lib`` -- not on the loader's path -- so the process is started with that folder on
  ``LD_LIBRARY_PATH``; and in a folder holding an executable copy of the wheel's ``proxyfmu`` (the wheel ships
  it without the executable bit; Ecos starts ``./proxyfmu`` from its working folder for out-of-process models),

and returns (and writes, with ``out_csv``) the rows of ``pcvg simulate``: ``time``, ``q_ref[i]``, ``dq_ref[i]``,
``ddq_ref[i]``, then every Real and Boolean output of the plant and then of the controller, in the order of
their model descriptions (:func:`csv_columns`).  Row k is the communication point t_k = k h; it holds each
*sampled* FMU's outputs (one with a ``sample_period`` parameter: the controller) as computed by its doStep
from t_k and each other FMU's outputs at t_k, before its doStep -- our master's recording rule; libcosim's and
Ecos's observations after step k are mapped onto it.

What the engines' stepping gives
--------------------------------
* All three step in **Jacobi** order when asked to: every FMU steps [t_k, t_k + h] with the inputs of t_k, so
  the plant integrates with the torque sampled at t_{k-1} (one communication step of extra loop delay).
  libcosim's fixed-step algorithm and Ecos's fixed-step simulation step all models in parallel and have no
  other order; **Gauss-Seidel** (controller, then plant with the torque of t_k: a zero-delay sample and hold,
  the paper's loop) is our master's alone, and :func:`run` refuses it for the others
  (:class:`OrderNotSupported`).
* Communication points: our master hands the FMUs t_k = k h (doubles); libcosim counts integer nanoseconds,
  ``k * round(h / 1 ns)``; Ecos adds h at every step (a running sum: 3.3e-13 s off k h after 4000 steps of
  1 ms).  The controller and plant FMUs of this project keep their own clock and give the same rows in all
  three; a reference FMU evaluates its trajectory at the time it is handed, so its outputs differ in the
  last bits (9e-14 rad in q_ref after 4 s in Ecos).
* Feedthrough outputs (an output that depends on an input at the same communication point: the plant's
  ``ddq[i]`` on ``tau[i]``): our master and Ecos read them after the inputs of t_k are set, libcosim right
  after the doStep that ended at t_k, before the new inputs are set.  libcosim's ``ddq[i]`` at row k is
  therefore the acceleration at t_k under the torque of the step before (the left limit); every other column
  is the same in the three engines.
"""
from __future__ import annotations

import importlib.util
import json
import math
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from .joints import JointCountError
from .ssp import COMPONENTS, REFERENCE_SIGNALS, export_ssp, read_ssp

__all__ = ["ENGINES", "ORDERS", "run", "EngineRun", "EngineError", "EngineUnavailable", "OrderNotSupported",
           "csv_columns", "feedthrough_columns", "ecos_environment", "unavailable", "ConstantReference"]

ENGINES = ("pcvg", "libcosim", "ecos")
ORDERS = ("gauss-seidel", "jacobi")
#: The engines that step every FMU in parallel and nothing else.
JACOBI_ONLY = {"libcosim": "libcosim's fixed-step algorithm", "ecos": "Ecos's fixed-step simulation"}
#: The Python distribution each engine needs (the ``engines`` extra of pyproject.toml).
ENGINE_PACKAGES = {"libcosim": "libcosimpy", "ecos": "ecospy"}
#: Nanoseconds per second: libcosim's clock.
NANOSECONDS = 1_000_000_000
#: How long an engine's own process may take, per simulated second, beyond a fixed allowance.
TIMEOUT_PER_STEP_S, TIMEOUT_BASE_S = 2e-3, 120.0


class EngineError(RuntimeError):
    """An engine's process failed; the message carries the end of what it printed."""


class EngineUnavailable(EngineError):
    """The engine's Python package (or a library it needs) is not installed."""


class OrderNotSupported(ValueError):
    """The engine cannot step in the requested order."""


@dataclass
class EngineRun:
    """What :func:`run` returns."""

    engine: str
    data: object                       # numpy structured array: the CSV's columns
    wall_s: float                      # the whole run, setup and the engine's own process included
    stepping_s: float | None = None    # the stepping loop alone, as the engine's process measured it
    step_size: float = 1e-3
    order: str = "jacobi"
    notes: list = field(default_factory=list)

    def columns(self) -> list[str]:
        return list(self.data.dtype.names)


@dataclass(frozen=True)
class ConstantReference:
    """A constant q_ref, dq_ref, ddq_ref (what an undriven controller input holds: its start value)."""

    q: tuple
    dq: tuple
    ddq: tuple

    @property
    def n_joints(self) -> int:
        return len(self.q)

    def evaluate(self, t):
        return list(self.q), list(self.dq), list(self.ddq)


# ------------------------------------------------------------------ the loop's columns
def _models(loop) -> dict:
    from fmpy import read_model_description

    return {comp: read_model_description(str(path), validate=False) for comp, path in loop.fmus.items()}


def _outputs(md) -> list:
    return [v for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Boolean")]


def _sampled(md) -> bool:
    """Our master's rule: an FMU with a ``sample_period`` parameter is sampled."""
    return any(v.name == "sample_period" for v in md.modelVariables)


def csv_columns(models: dict, n: int) -> list[str]:
    """The columns of ``pcvg simulate``: time, the reference, the plant's outputs, the controller's outputs."""
    return (["time"] + [f"{base}[{i}]" for base in REFERENCE_SIGNALS for i in range(1, n + 1)]
            + [v.name for v in _outputs(models["plant"])] + [v.name for v in _outputs(models["controller"])])


def feedthrough_columns(models: dict) -> list[str]:
    """Outputs of the plant and the controller that depend on an input at the same communication point."""
    out = []
    for comp in ("plant", "controller"):
        for unknown in models[comp].outputs:
            if unknown.dependencies and any(d.causality == "input" for d in unknown.dependencies):
                out.append(unknown.variable.name)
    return out


def _start(md, values: dict, name: str) -> float:
    if name in values:
        return float(values[name])
    v = next((v for v in md.modelVariables if v.name == name), None)
    return float(v.start) if v is not None and v.start not in (None, "") else 0.0


def _constant_reference(models, loop, n) -> ConstantReference:
    md, values = models["controller"], loop.start_values.get("controller", {})
    q, dq, ddq = ([_start(md, values, f"{base}[{i}]") for i in range(1, n + 1)] for base in REFERENCE_SIGNALS)
    return ConstantReference(tuple(q), tuple(dq), tuple(ddq))


def _check_loop(loop, models) -> int:
    """The loop's connections must be those export_ssp writes; returns n."""
    from .joints import loop_joints
    from .ssp import _connections

    loop_joints(loop.fmus["controller"], loop.fmus["plant"], loop.fmus.get("reference"), models=models)
    n = loop.n_joints
    want = _connections(n, "reference" in loop.fmus)
    if n == 0 or sorted(loop.connections) != sorted(want):
        extra = sorted(set(loop.connections) - set(want))
        missing = sorted(set(want) - set(loop.connections))
        raise ValueError("the SSP is not the closed loop export_ssp writes (plant.q[i] -> controller.q[i], "
                         "controller.tau[i] -> plant.tau[i], reference -> controller): "
                         + "; ".join(filter(None, [f"extra {extra[:4]}" if extra else "",
                                                   f"missing {missing[:4]}" if missing else ""])))
    unknown = sorted(set(loop.fmus) - set(COMPONENTS))
    if unknown:
        raise ValueError(f"the SSP has components {unknown} besides controller, plant and reference")
    return n


# ------------------------------------------------------------------ run
def _check_request(engine: str, order: str) -> None:
    if engine not in ENGINES:
        raise ValueError(f"engine = {engine!r}: must be one of {', '.join(ENGINES)}")
    if order not in ORDERS:
        raise ValueError(f"order = {order!r}: must be 'gauss-seidel' or 'jacobi'")
    if order == "gauss-seidel" and engine in JACOBI_ONLY:
        raise OrderNotSupported(
            f"engine {engine!r} cannot step in Gauss-Seidel order: {JACOBI_ONLY[engine]} steps every FMU in "
            "parallel (Jacobi: the plant gets the torque one step late). Gauss-Seidel (controller, then plant: the "
            "paper's zero-delay loop) is our master's alone: use --engine pcvg, or --order jacobi")
    why = unavailable(engine)
    if why:
        raise EngineUnavailable(why)


def unavailable(engine: str) -> str | None:
    """Why ``engine`` cannot run on this machine (its Python package, or for Ecos libtbb, is missing), or None."""
    package = ENGINE_PACKAGES.get(engine)
    if package and importlib.util.find_spec(package) is None:
        return f"engine {engine!r} needs the Python package {package} (pip install -e \".[engines]\")"
    if engine == "ecos" and sys.platform.startswith("linux") and _tbb_folder() is None:
        return ("engine 'ecos': libtbb.so.12 not found (Ecos's libecosc.so needs it; the tbb wheel installs it "
                "into <venv>/lib): pip install tbb")
    return None


def _as_fmus(ssp_or_fmus):
    """None for an SSP path, else {"controller": ..., "plant": ..., ["reference": ...]}."""
    if isinstance(ssp_or_fmus, (str, os.PathLike)):
        p = Path(ssp_or_fmus)
        if p.suffix.lower() != ".ssp":
            raise ValueError(f"{p}: expected an SSP archive (.ssp), or the FMUs as "
                             "{'controller': C.fmu, 'plant': P.fmu[, 'reference': R.fmu]}")
        return None
    if isinstance(ssp_or_fmus, dict):
        fmus = dict(ssp_or_fmus)
    else:
        fmus = dict(zip(COMPONENTS, ssp_or_fmus))
    fmus = {k: v for k, v in fmus.items() if v is not None}
    unknown = sorted(set(fmus) - set(COMPONENTS))
    if unknown or not {"controller", "plant"} <= set(fmus):
        raise ValueError(f"FMUs {sorted(fmus)}: give 'controller' and 'plant' (and optionally 'reference')")
    return fmus


def _merged(loop_values: dict, start_values) -> dict:
    out = {comp: dict(values) for comp, values in loop_values.items()}
    for comp, values in dict(start_values or {}).items():
        out.setdefault(comp, {}).update(values)
    return out


def run(engine: str, ssp_or_fmus, stop_time: float | None = None, step_size: float | None = None,
        order: str = "jacobi", start_values: dict | None = None, out_csv=None, *, progress=None,
        timeout: float | None = None) -> EngineRun:
    """Run the loop in ``engine`` and return its rows (written to ``out_csv`` when given).

    Parameters
    ----------
    engine : {"pcvg", "libcosim", "ecos"}
    ssp_or_fmus : path of an SSP archive, or ``{"controller": C.fmu, "plant": P.fmu, "reference": R.fmu}``
        (or a ``(controller, plant[, reference])`` sequence): then a temporary archive is exported.
    stop_time, step_size : float, optional
        Default: the archive's DefaultExperiment (10 s and 1 ms for FMUs).
    order : {"jacobi", "gauss-seidel"}
        Gauss-Seidel only with ``engine="pcvg"`` (:class:`OrderNotSupported` otherwise).
    start_values : dict, optional
        ``{"controller": {...}, "plant": {...}, "reference": {...}}``; over an archive's own start values.
    out_csv : path-like, optional
        The CSV of ``pcvg simulate`` (same columns, same order, same number format), written atomically.

    Raises
    ------
    OrderNotSupported, EngineUnavailable, EngineError, ValueError, pcvg_fmu.fmi.master.CosimError (our master).

    Examples
    --------
    >>> r = run("libcosim", "loop.ssp", stop_time=2.0, out_csv="libcosim.csv")       # doctest: +SKIP
    >>> r.data["tau[1]"][:3], r.wall_s                                                 # doctest: +SKIP
    """
    t_start = time.perf_counter()
    _check_request(engine, order)
    for what, value in (("stop time", stop_time), ("step size", step_size)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                                  or not math.isfinite(value) or value <= 0):
            raise ValueError(f"{what} = {value!r}: must be a finite number > 0")
    fmus = _as_fmus(ssp_or_fmus)
    with tempfile.TemporaryDirectory(prefix=f"pcvg_engine_{engine}_") as tmp:
        tmp = Path(tmp)
        if fmus is not None:
            ssp = export_ssp(fmus["controller"], fmus["plant"], tmp / "loop.ssp", fmus.get("reference"),
                             start_values, step_size or 1e-3, stop_time or 10.0)
        else:
            ssp = Path(ssp_or_fmus)
        loop = read_ssp(ssp, tmp / "extracted")
        if fmus is None and start_values:
            # start values over the archive's: the same loop re-exported with the merged values
            ssp = export_ssp(loop.fmus["controller"], loop.fmus["plant"], tmp / "loop.ssp", loop.fmus.get("reference"),
                             _merged(loop.start_values, start_values), loop.step_size or 1e-3,
                             loop.stop_time or 10.0)
            loop = read_ssp(ssp, tmp / "merged")
        h = float(step_size or loop.step_size or 1e-3)
        stop = float(stop_time or loop.stop_time or 10.0)
        if h > stop:
            raise ValueError(f"step size {h:g} s is longer than the stop time {stop:g} s")
        models = _models(loop)
        try:
            n = _check_loop(loop, models)
        except JointCountError as exc:
            raise JointCountError(f"{ssp_or_fmus if fmus is None else 'the loop'}: {exc}") from None
        steps = int(round(stop / h))
        if engine == "pcvg":
            data, stepping = _run_pcvg(loop, models, n, stop, h, order, out_csv, progress)
        else:
            if out_csv is not None:             # as pcvg simulate: no older file there may look like this result
                _clear_target(out_csv)
            data, stepping = _run_external(engine, ssp, loop, models, n, steps, h, tmp, timeout)
            if out_csv is not None:
                from ..simulation import write_csv

                write_csv(data, out_csv)
    result = EngineRun(engine, data, time.perf_counter() - t_start, stepping, h, order)
    if engine == "ecos" and len(loop.parameter_sets) > 1:
        result.notes.append(f"Ecos applied the parameter set {loop.parameter_sets[0]!r} only (the archive binds "
                            f"{', '.join(map(repr, loop.parameter_sets))})")
    if engine == "libcosim":
        fed = feedthrough_columns(models)
        if fed:
            result.notes.append(f"libcosim reads {', '.join(fed)} before the step's new inputs are set (the left "
                                "limit at each communication point)")
    return result


def _clear_target(out_csv) -> None:
    from ..io import InputError, check_writable_folder

    out = Path(out_csv)
    check_writable_folder(out.parent)
    for old in (out, out.with_suffix(".incomplete.csv")):
        if old.is_dir():
            raise InputError(f"{old}: is a folder, cannot be the result CSV")
        old.unlink(missing_ok=True)


# ------------------------------------------------------------------ our master
def _run_pcvg(loop, models, n, stop, h, order, out_csv, progress):
    from .loops import simulate
    from ..progress import null_progress

    values = loop.start_values
    reference_fmu = loop.fmus.get("reference")
    reference = None if reference_fmu is not None else _constant_reference(models, loop, n)
    timer = _StepTimer(progress or null_progress)
    result = simulate(loop.fmus["controller"], loop.fmus["plant"], reference, stop, h,
                      controller_values=values.get("controller", {}), plant_values=values.get("plant", {}),
                      order=order, out=out_csv, progress=timer, reference_fmu=reference_fmu,
                      reference_values=values.get("reference", {}), n_joints=n)
    want = csv_columns(models, n)
    if list(result.data.dtype.names) != want:          # our master is the definition of the layout
        raise AssertionError(f"our master's columns {result.data.dtype.names} are not {want}")
    return result.data, timer.seconds


class _StepTimer:
    """A ``progress`` for the master that forwards to another and notes how long the stepping loop took."""

    def __init__(self, inner):
        self.inner, self.seconds = inner, None

    def __call__(self, total, label=""):
        timer = self

        class _Bar:
            def __enter__(self):
                self.bar = timer.inner(total, label).__enter__()
                self.t0 = time.perf_counter()
                return self

            def update(self, done):
                self.bar.update(done)

            def __exit__(self, *exc):
                timer.seconds = time.perf_counter() - self.t0
                return self.bar.__exit__(*exc)

        return _Bar()


# ------------------------------------------------------------------ libcosim and Ecos, each in its own process
#: argv[1]: a JSON job {ssp, h, steps, read: {component: {"real": [names], "bool": [names]}}, out}.  Writes to
#: ``out`` (npz) one array per component and type, shape (steps + 1, len(names)): row s is what the engine shows
#: after s steps (row 0: after initialisation; a Boolean's row 0 in libcosim: NaN, its time-series observer
#: records Reals and Integers only), and prints a JSON summary line.
LIBCOSIM_SCRIPT = r"""
import json, sys, time
from pcvg_fmu.fmi.pythonfmu_exit import install
install()      # pythonfmu's binary: its PyState released once before exit (issue 8)
import numpy as np
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
job = json.loads(sys.argv[1])
log_output_level(CosimLogLevel.ERROR)
steps = job["steps"]
ex = CosimExecution.from_ssp_file(job["ssp"], step_size=job["h_ns"])
index = {s.name.decode(): s.index for s in ex.slave_infos()}
refs = {c: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for c, i in index.items()}
last = CosimObserver.create_last_value()
ex.add_observer(last)
series = CosimObserver.create_time_series(buffer_size=steps + 16)
ex.add_observer(series)
reals = {c: [refs[c][v] for v in d["real"]] for c, d in job["read"].items()}
bools = {c: [refs[c][v] for v in d["bool"]] for c, d in job["read"].items()}
for c, vrs in reals.items():
    for vr in vrs:
        series.start_time_series(index[c], vr, CosimVariableType.REAL)
out = {f"{c}.bool": np.full((steps + 1, len(v)), np.nan) for c, v in bools.items()}
t0 = time.perf_counter()
for s in range(1, steps + 1):
    if not ex.step():
        print(json.dumps({"error": f"step {s} failed", "status": str(ex.status())}), flush=True)
        sys.exit(1)
    for c, vrs in bools.items():
        if vrs:
            out[f"{c}.bool"][s] = last.last_boolean_values(index[c], vrs)
wall = time.perf_counter() - t0
for c, vrs in reals.items():
    table = np.empty((steps + 1, len(vrs)))
    for j, vr in enumerate(vrs):
        # libcosimpy 0.0.6 trims a sample list by its count of step numbers equal to 0, so a list that starts at
        # step 0 loses its last sample: step 0 alone (asked as two), then steps 1..steps
        first = series.time_series_real_samples(index[c], vr, 0, 2)
        rest = series.time_series_real_samples(index[c], vr, 1, steps)
        values, numbers = list(first[2]) + list(rest[2]), list(first[1]) + list(rest[1])
        if list(numbers) != list(range(steps + 1)):
            print(json.dumps({"error": f"time series of {c} vr {vr}: steps {list(numbers)[:3]}..{list(numbers)[-3:]}"
                              f" ({len(numbers)} samples), expected 0..{steps}"}), flush=True)
            sys.exit(1)
        table[:, j] = values
    out[f"{c}.real"] = table
np.savez(job["out"], **out)
print(json.dumps({"stepping_s": wall, "time": ex.status().current_time / 1e9}), flush=True)
"""

ECOS_SCRIPT = r"""
import json, sys, time
from pcvg_fmu.fmi.pythonfmu_exit import install
install()      # pythonfmu's binary: its PyState released once before exit (issue 8)
import numpy as np
from ecospy import EcosLib, EcosSimulation
job = json.loads(sys.argv[1])
EcosLib.set_log_level("warn")
steps = job["steps"]
sim = EcosSimulation(ssp_path=job["ssp"], step_size=job["h"])
if not sim.init(parameter_set=job.get("parameter_set")):
    print(json.dumps({"error": "init failed: " + EcosLib.get_last_error()}), flush=True)
    sys.exit(1)
names = {c: ([f"{c}::{v}" for v in d["real"]], [f"{c}::{v}" for v in d["bool"]]) for c, d in job["read"].items()}
out = {f"{c}.{kind}": np.empty((steps + 1, len(d[kind]))) for c, d in job["read"].items() for kind in ("real", "bool")}
get_real, get_bool = sim.get_real, sim.get_bool
def observe(s):
    for c, (reals, bools) in names.items():
        out[f"{c}.real"][s] = [get_real(v) for v in reals]
        out[f"{c}.bool"][s] = [float(get_bool(v)) for v in bools]
observe(0)
t0 = time.perf_counter()
for s in range(1, steps + 1):
    sim.step()
    observe(s)
wall = time.perf_counter() - t0
t_end = sim.get_time()
sim.terminate()
sim.free()     # the instances and their libraries go while Python runs, not in the interpreter's teardown
np.savez(job["out"], **out)
print(json.dumps({"stepping_s": wall, "time": t_end}), flush=True)
"""


def _tbb_folder() -> Path | None:
    """The folder of ``libtbb.so.12`` as the ``tbb`` wheel installs it (``<venv>/lib``), if any."""
    try:
        from importlib.metadata import PackageNotFoundError, distribution

        dist = distribution("tbb")
        for f in dist.files or ():
            if f.name.startswith("libtbb.so"):
                return Path(dist.locate_file(f)).resolve().parent
    except (ImportError, PackageNotFoundError):
        pass
    folder = Path(sys.prefix) / "lib"
    return folder if (folder / "libtbb.so.12").exists() else None


def ecos_environment(work) -> dict:
    """The environment and working folder Ecos runs in: ``libtbb.so.12``'s folder on ``LD_LIBRARY_PATH`` and an
    executable copy of the wheel's ``proxyfmu`` in ``work`` (created).  The installed wheel is not modified."""
    spec = importlib.util.find_spec("ecospy")
    if spec is None:
        raise EngineUnavailable("engine 'ecos' needs the Python package ecospy (pip install -e \".[engines]\")")
    env = dict(os.environ)
    if sys.platform.startswith("linux"):
        tbb = _tbb_folder()
        if tbb is None:
            raise EngineUnavailable(unavailable("ecos"))
        env["LD_LIBRARY_PATH"] = os.pathsep.join(p for p in (str(tbb), os.environ.get("LD_LIBRARY_PATH", "")) if p)
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    proxy = Path(spec.origin).parent / "binaries" / ("proxyfmu.exe" if os.name == "nt" else "proxyfmu")
    if proxy.is_file():
        target = work / proxy.name
        shutil.copy2(proxy, target)
        target.chmod(target.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return env


def _run_external(engine, ssp, loop, models, n, steps, h, tmp, timeout):
    read = {comp: {"real": [v.name for v in _outputs(md) if v.type == "Real"],
                   "bool": [v.name for v in _outputs(md) if v.type == "Boolean"]} for comp, md in models.items()}
    out = tmp / f"{engine}_rows.npz"
    job = {"ssp": str(Path(ssp).resolve()), "h": h, "h_ns": int(round(h * NANOSECONDS)), "steps": steps,
           "read": read, "out": str(out)}
    if engine == "libcosim":
        if abs(job["h_ns"] / NANOSECONDS - h) > 1e-15 * max(1.0, h):
            raise ValueError(f"step size {h!r} s is not a whole number of nanoseconds (libcosim's clock)")
        script, env, cwd = LIBCOSIM_SCRIPT, None, None
    else:
        job["parameter_set"] = loop.parameter_sets[0] if loop.parameter_sets else None
        cwd = tmp / "ecos"
        env = ecos_environment(cwd)
        script = ECOS_SCRIPT
    limit = timeout or TIMEOUT_BASE_S + TIMEOUT_PER_STEP_S * steps
    try:
        proc = subprocess.run([sys.executable, "-c", script, json.dumps(job)], capture_output=True, text=True,
                              env=env, cwd=cwd, timeout=limit)
    except subprocess.TimeoutExpired:
        raise EngineError(f"engine {engine!r}: no result after {limit:g} s") from None
    lines = [line for line in proc.stdout.splitlines() if line.startswith("{")]
    summary = json.loads(lines[-1]) if lines else {}
    if proc.returncode != 0 or "error" in summary or not out.exists():
        why = summary.get("error") or f"exit status {proc.returncode}"
        if proc.returncode < 0:
            why += f" (killed by signal {-proc.returncode})"
        tail = (proc.stderr or proc.stdout)[-2000:].strip()
        raise EngineError(f"engine {engine!r} failed on {ssp}: {why}" + (f"\n{tail}" if tail else ""))
    import numpy as np

    with np.load(out) as npz:
        observed = {key: npz[key] for key in npz.files}
    return _rows(observed, read, models, loop, n, steps, h), summary.get("stepping_s")


def _rows(observed, read, models, loop, n, steps, h):
    """Map the engine's observations after s = 0..steps steps onto our master's rows k = 0..steps-1."""
    import numpy as np

    from ..simulation import _structured

    def column(comp, name):
        kind = "real" if name in read[comp]["real"] else "bool"
        values = observed[f"{comp}.{kind}"][:, read[comp][kind].index(name)]
        # sampled: the outputs of its doStep from t_k, seen after step k + 1; else the outputs at t_k (after k)
        return values[1:steps + 1] if _sampled(models[comp]) else values[0:steps]

    columns = csv_columns(models, n)
    table = np.empty((steps, len(columns)))
    table[:, 0] = np.arange(steps) * h
    j = 1
    if "reference" in models:
        for base in REFERENCE_SIGNALS:
            for i in range(1, n + 1):
                table[:, j] = column("reference", f"{base}[{i}]")
                j += 1
    else:
        ref = _constant_reference(models, loop, n)
        for values in (ref.q, ref.dq, ref.ddq):
            for v in values:
                table[:, j] = v
                j += 1
    for comp in ("plant", "controller"):
        for v in _outputs(models[comp]):
            table[:, j] = column(comp, v.name)
            j += 1
    return _structured(table, columns)
