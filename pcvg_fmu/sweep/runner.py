"""``pcvg sweep``: many closed-loop runs over a design of plant and controller parameters, as a table.

A sweep is a :class:`Plan` (the controllers, the axes and design, the reference, the FMUs and their base
start values) and a folder:

``sweep.json``
    the plan (and, once done, a summary: wall time, runs per second, how many held the funnel);
``runs.csv``
    one row per run (sample x controller), appended as runs finish, so an interrupted sweep loses
    nothing: run the same command again and it resumes from the table (a half-written last line is
    dropped and run again).  At the end it is rewritten in run order.  ``runs.parquet`` beside it when
    pyarrow is installed;
``map_<controller>.png``, ``map_compare.png``
    the robustness maps (:mod:`pcvg_fmu.sweep.maps`).

The runs go to :class:`pcvg_fmu.tuning.executor.Executor` (a process pool, or a dask cluster) and each
worker keeps its FMUs loaded and rewinds them between runs (:func:`pcvg_fmu.tuning.executor.run_loop`).
The native FMI 2 FMUs are used when a C compiler is there.

Metrics of a run (columns), with e = q - q_ref and the funnel -rho1 mu(t) < e < rho2 mu(t) of the
PPC-VGFESO FMU's start values (or ``--funnel``), the same yardstick for every controller:

``inside``
    the fraction of samples inside the funnel, of the worst joint (1.0: the funnel held throughout);
``holds``
    1 if the funnel held at every sample of every joint and the run completed, else 0;
``max_error``, ``rms_error``
    max |e| and RMS e after the funnel's settling time t_s (the largest over the joints; the RMS over the
    moving joints), rad;
``max_error_over_bound``
    the largest e/bound (> 1: the funnel was left);
``saturated``
    the largest share of samples at a joint's torque limit;
``completed``, ``error``
    whether the run reached its end, and the FMU's message if not.
Per joint: ``inside[j]``, ``max_error[j]``.
"""
from __future__ import annotations

import csv
import hashlib
import io as _io
import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..io import InputError, atomic_open, write_json
from ..tuning.executor import Executor, LoopSpec, run_loop
from ..tuning.objective import CHATTER_BOUND, Funnel, run_metrics
from ..tuning.objective import _reference as cached_reference   # built once per worker from its text
from .design import apply_point, design_points
from ..core.controllers.registry import family

__all__ = ["Plan", "SweepResult", "plan_sweep", "run_sweep", "read_table", "TABLE", "PLAN", "metric_columns"]

TABLE = "runs.csv"
PLAN = "sweep.json"
PLAN_VERSION = 1
DEFAULT_DURATION = 10.0


def metric_columns(n: int) -> list[str]:
    """The metric columns of a table for ``n`` joints, in order."""
    return (["completed", "holds", "inside", "max_error", "rms_error", "max_error_over_bound", "saturated"]
            + [f"inside[{j}]" for j in range(1, n + 1)] + [f"max_error[{j}]" for j in range(1, n + 1)]
            + ["error"])


@dataclass(frozen=True)
class Plan:
    """Everything a sweep runs (plain data; what ``sweep.json`` records and a resume compares)."""

    controllers: tuple                 # controller kinds, in table order
    axes: tuple                        # Axis.text() of each axis
    design: str
    samples: int
    seed: int
    reference: str
    duration: float
    step_size: float
    n_joints: int
    plant_fmu: str
    controller_fmus: tuple             # one per controller
    fmu_sha256: dict                   # path -> sha256
    funnel: dict
    controller_values: dict            # the user's fixed controller start values (all kinds)
    plant_values: dict
    points: tuple = field(default=(), compare=False, repr=False)

    def header(self) -> list[str]:
        return (["run", "sample", "controller"] + [a.partition("=")[0] for a in self.axes] + ["order"]
                + metric_columns(self.n_joints))

    def record(self) -> dict:
        out = asdict(self)
        out.pop("points")
        out["version"] = PLAN_VERSION
        # the design's points themselves (an lhs from another scipy would differ): a resume compares them
        out["points_sha256"] = hashlib.sha256(json.dumps(list(self.points)).encode()).hexdigest()
        return out

    @property
    def runs(self) -> int:
        return len(self.points) * len(self.controllers)


def _sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def plan_sweep(controllers, axes, *, samples: int, design: str = "lhs", seed: int = 0, reference: str = "paper",
               duration: float | None = None, step_size: float | None = None, plant_fmu=None, fmu_dir=None,
               funnel=None, controller_values: dict | None = None, plant_values: dict | None = None,
               log=None) -> Plan:
    """Check everything and resolve the FMUs (built in ``fmu_dir`` if missing): the :class:`Plan` to run.

    ``axes``: :class:`~pcvg_fmu.sweep.design.Axis` objects; ``funnel``: 5 numbers mu0, mu_inf, l, rho1,
    rho2 for every joint (default: the PPC-VGFESO FMU's start values).
    """
    from ..core.controllers.registry import get_kind
    from ..fmi.build import ensure_fmus, native_available
    from ..fmi.loops import DEFAULT_FMU_DIR, plant_path
    from ..tuning.plant import inspect_plant
    from ..fmi.start_values import check_fmu_values
    from ..references.text import make_reference
    from ..tuning.tuner import _controller_start_values, parse_funnel, resolve_controller_fmu

    kinds = tuple(get_kind(c).key for c in controllers)
    if not kinds:
        raise InputError("--controllers: give at least one controller kind")
    if len(set(kinds)) != len(kinds):
        raise InputError(f"--controllers: {', '.join(kinds)} names a controller twice")
    fmu_dir = Path(fmu_dir or DEFAULT_FMU_DIR)
    if plant_fmu is None:
        native = native_available()
        ensure_fmus(fmu_dir, kinds=(), plants=("two_link",), native=native, log=log)
        plant_fmu = plant_path(fmu_dir, "two_link", native)
    plant_values = {k: float(v) for k, v in (plant_values or {}).items()}
    plant = inspect_plant(plant_fmu, plant_values)
    n = plant.n_joints
    ref = make_reference(reference, n, plant_fmu)
    step = float(step_size) if step_size is not None else None
    duration = float(duration if duration is not None else getattr(ref, "t_end", None) or DEFAULT_DURATION)
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(f"--duration {duration!r}: must be a finite number > 0")

    given = {k: float(v) for k, v in (controller_values or {}).items()}
    cfmus, bases = [], {}
    for kind in kinds:
        path = resolve_controller_fmu(kind, n, None, fmu_dir, log=log)
        cfmus.append(str(path))
        bases[kind] = _controller_start_values(path, kind, n)
        check_fmu_values(path, "controller", given)          # the user's values, before any run
    check_fmu_values(plant_fmu, "plant", plant_values)
    if funnel is None:
        ppc = bases.get("ppc_vgfeso")
        if ppc is None:
            ppc = _controller_start_values(resolve_controller_fmu("ppc_vgfeso", n, None, fmu_dir, log=log),
                                           "ppc_vgfeso", n)
        fun = Funnel.from_flat({**ppc, **given}, n)
    else:
        fun = parse_funnel(funnel, n)
    ts = {float(b.get("sample_period", 1e-3)) for b in bases.values()}
    if step is None:
        if len(ts) != 1:
            raise InputError(f"the controllers' sample periods differ ({sorted(ts)}): give --step")
        step = ts.pop()
    if not (math.isfinite(step) and step > 0):
        raise InputError(f"--step {step_size!r}: must be a finite number > 0")
    if duration <= fun.settling_time + 10 * step:
        raise InputError(f"--duration {duration:g} s: the funnel settles at t_s = {fun.settling_time:.3g} s; "
                         "the runs must be longer to score the tracking after it")

    points = design_points(axes, samples, design, seed)
    for kind in kinds:                            # every axis applies (errors now, not in a worker)
        apply_point(points[0], kind, {**bases[kind], **given}, {**plant.parameters, **plant_values})
    for a in axes:
        if a.name.startswith("controller."):
            var = a.name.split(".", 1)[1]
            if not any(var in b or any(k.startswith(var + "[") for k in b) for b in bases.values()):
                raise InputError(f"--vary {a.name}: none of the controllers {', '.join(kinds)} has it")
    files = [str(plant_fmu)] + cfmus
    return Plan(kinds, tuple(a.text() for a in axes), design, int(samples), int(seed), str(reference), duration,
                step, n, str(plant_fmu), tuple(cfmus), {p: _sha256(p) for p in files}, fun.to_dict(),
                given, plant_values, tuple(points))


# ------------------------------------------------------------------------------------------ one run
def _task(plan: Plan, run: int, bases: dict, plant_params: dict, limit, moving) -> tuple:
    k_c = len(plan.controllers)
    sample, c = divmod(run, k_c)
    kind = plan.controllers[c]
    point = plan.points[sample]
    cbase = {**bases[kind], **plan.controller_values}
    if family(kind) == "ppc_vgfeso":
        cbase.update(Funnel(**{k: tuple(v) for k, v in plan.funnel.items()}).flat())
    pbase = {**plant_params, **plan.plant_values}
    c_over, p_over, order = apply_point(point, kind, cbase, pbase)
    cvals = {**cbase, **c_over}
    pvals = {**plan.plant_values, **p_over}
    spec = LoopSpec(plan.controller_fmus[c], plan.plant_fmu, plan.n_joints, plan.step_size, order)
    return (run, sample, kind, order, spec, plan.reference, plan.duration, cvals, pvals, plan.funnel,
            tuple(limit), tuple(moving))


def run_task(task) -> dict:
    """One run of a sweep (a module-level function, for the executors): its table row without the axes."""
    run, sample, kind, order, spec, reference, duration, cvals, pvals, funnel_d, limit, moving = task
    fun = Funnel(**{k: tuple(v) for k, v in funnel_d.items()})
    row = {"run": run, "sample": sample, "controller": kind, "order": order}
    try:
        result = run_loop(spec, cached_reference(reference, spec.n_joints), cvals, pvals, duration)
        m = run_metrics(result, fun, limit, moving, fun.settling_time, CHATTER_BOUND, True, kind)
    except Exception as exc:                 # a run that cannot even start is a row with its reason
        row.update(_failed(spec.n_joints, f"{type(exc).__name__}: {' '.join(str(exc).split())}"))
        return row
    steps = max(1, int(round(duration / spec.step_size)))
    row.update(_metrics(m, moving, spec.n_joints, min(1.0, len(result.t) / steps)))
    return row


def _failed(n: int, why: str) -> dict:
    out = {k: math.nan for k in metric_columns(n)}
    out.update(completed=0, holds=0, inside=0.0, error=why)
    for j in range(1, n + 1):
        out[f"inside[{j}]"] = 0.0
    return out


def _metrics(m, moving, n: int, ran: float = 1.0) -> dict:
    """A row's metrics; ``ran``: the share of the run's samples that were run (the samples a failed run did
    not reach count as outside the funnel)."""
    if not m.joints:
        return _failed(n, m.error or "no finite samples")
    js = m.joints
    inside = [j["fraction_inside_funnel"] * ran for j in js]
    maxe = [j["max_abs_error_after_settling"] for j in js]
    rms = [js[j]["rms_error_after_settling"] for j in moving]
    out = {"completed": int(m.checks["completed"]),
           "holds": int(m.checks["completed"] and m.checks["funnel_held"]),
           "inside": min(inside),
           "max_error": max((x for x in maxe if x is not None), default=math.nan),
           "rms_error": max((x for x in rms if x is not None), default=math.nan),
           "max_error_over_bound": max(j["max_error_over_bound"] for j in js),
           "saturated": max(j["fraction_saturated"] for j in js),
           "error": " ".join((m.error or "").split())}
    for k in range(n):
        out[f"inside[{k + 1}]"] = inside[k]
        out[f"max_error[{k + 1}]"] = math.nan if maxe[k] is None else maxe[k]
    return out


# ------------------------------------------------------------------------------------------ the table
def _cell(v) -> str:
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    return str(v)


def _line(header, row) -> str:
    buf = _io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_cell(row.get(h, "")) for h in header])
    return buf.getvalue()


def read_table(path) -> tuple[list[str], list[dict]]:
    """``(header, rows)`` of a sweep table, values as text; a last line without its newline is dropped."""
    text = Path(path).read_text(encoding="utf-8")
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    lines = list(csv.reader(_io.StringIO(text)))
    if not lines:
        return [], []
    header = lines[0]
    rows = [dict(zip(header, r)) for r in lines[1:] if len(r) == len(header)]
    return header, rows


def _resume(out: Path, plan: Plan, restart: bool, say) -> dict:
    """The rows already in ``out`` for this plan (run -> row dict); InputError if ``out`` holds another sweep."""
    plan_file, table = out / PLAN, out / TABLE
    if restart:
        for p in [plan_file, table, out / "runs.parquet", *out.glob("map_*.png")]:
            if p.exists():
                p.unlink()
        return {}
    if not plan_file.exists():
        if table.exists():
            raise InputError(f"{table} exists without its {PLAN}: not a sweep folder of this tool (choose another "
                             "--out, or --restart to start over)")
        return {}
    try:
        old = json.loads(plan_file.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"{plan_file}: unreadable ({exc}); --restart starts the sweep over") from None
    new = plan.record()
    old_plan = old.get("plan", {})
    diff = sorted(k for k in new if old_plan.get(k) != json.loads(json.dumps(new[k])))
    if diff:
        raise InputError(f"{out} holds another sweep (it differs in {', '.join(diff)}): choose another --out, or "
                         "--restart to discard its table")
    if not table.exists():
        return {}
    header, rows = read_table(table)
    if header != plan.header():
        raise InputError(f"{table}: its columns are not this sweep's; --restart starts it over")
    done = {}
    for r in rows:
        try:
            done[int(r["run"])] = r
        except ValueError:
            continue
    if done:
        say(f"sweep: resuming: {len(done)} of {plan.runs} runs already in {table}")
    return done


@dataclass
class SweepResult:
    """What a sweep wrote: the folder, the table, the maps, the summary (``sweep.json``'s)."""

    out: Path
    table: Path
    rows: list
    maps: list
    summary: dict


def run_sweep(plan: Plan, out, *, workers: int | None = None, scheduler=None, restart: bool = False,
              progress=None, log=None, maps: bool = True) -> SweepResult:
    """Run the runs of ``plan`` not yet in ``out``'s table; write the table, its maps and the summary."""
    from ..progress import null_progress
    from ..tuning.plant import inspect_plant
    from ..tuning.tuner import _controller_start_values, _moving_joints
    from ..references.text import make_reference

    say = log or (lambda msg: None)
    progress = progress or null_progress
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    done = _resume(out, plan, restart, say)
    header = plan.header()
    axis_names = [a.partition("=")[0] for a in plan.axes]

    plant = inspect_plant(plan.plant_fmu, plan.plant_values)
    bases = {k: _controller_start_values(p, k, plan.n_joints) for k, p in zip(plan.controllers, plan.controller_fmus)}
    moving = _moving_joints(make_reference(plan.reference, plan.n_joints), plan.n_joints, plan.duration)
    limit = plant.torque_limit
    todo = [r for r in range(plan.runs) if r not in done]
    # grouped by loop (controller, order): each worker keeps few FMU pairs loaded
    tasks = sorted((_task(plan, r, bases, plant.parameters, limit, moving) for r in todo),
                   key=lambda t: (t[2], t[3], t[0]))
    write_json({"plan": plan.record(), "status": "running"}, out / PLAN)
    table = out / TABLE
    with atomic_open(table) as fh:                # the complete rows so far, a clean file to append to
        fh.write(_line(header, {h: h for h in header}))
        for r in sorted(done):
            fh.write(_line(header, done[r]))

    rows = dict(done)
    t0 = time.perf_counter()
    executor = None
    if todo:
        executor = Executor(workers=workers, scheduler=scheduler)
        say(f"sweep: {len(todo)} runs of {plan.duration:g} s ({len(plan.points)} samples x {len(plan.controllers)} "
            f"controllers), {executor.description}")
    try:
        with open(table, "a", encoding="utf-8") as fh, progress(len(todo), "sweep") as bar:
            count = [0]

            def arrived(_k, row):
                point = plan.points[row["sample"]]
                row = {**row, **{a: point[a] for a in axis_names}}
                fh.write(_line(header, row))
                fh.flush()
                rows[row["run"]] = row
                count[0] += 1
                bar.update(count[0])

            if todo:
                executor.map(run_task, tasks, on_result=arrived)
    except KeyboardInterrupt:
        say(f"sweep: interrupted: {len(rows)} of {plan.runs} runs are in {table}; the same command resumes")
        raise
    finally:
        if executor is not None:
            executor.close()
    seconds = time.perf_counter() - t0

    ordered = [rows[r] for r in range(plan.runs)]
    with atomic_open(table) as fh:
        fh.write(_line(header, {h: h for h in header}))
        for row in ordered:
            fh.write(_line(header, row))
    _, typed = read_table(table)
    files = [table]
    parquet = _write_parquet(out / "runs.parquet", header, typed)
    if parquet:
        files.append(parquet)
    summary = _summary(plan, typed, seconds, len(todo), executor.description if executor else None)
    map_files = []
    if maps:
        from .maps import plot_maps

        map_files = plot_maps(typed, plan, out)
    summary["files"] = [p.name for p in files + map_files]
    write_json({"plan": plan.record(), "status": "done", "summary": summary}, out / PLAN)
    return SweepResult(out, table, typed, map_files, summary)


def _write_parquet(path: Path, header, rows) -> Path | None:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    cols = {}
    for h in header:
        values = [r[h] for r in rows]
        if h in ("controller", "order", "error"):
            cols[h] = pa.array(values, pa.string())
        elif h in ("run", "sample", "completed", "holds"):
            cols[h] = pa.array([int(v) for v in values], pa.int64())
        else:
            cols[h] = pa.array([float(v) if v != "" else math.nan for v in values], pa.float64())
    with atomic_open(path, "wb") as fh:
        pq.write_table(pa.table(cols), fh)
    return path


def _summary(plan: Plan, rows, seconds: float, ran: int, executor: str | None) -> dict:
    per = {}
    for kind in plan.controllers:
        mine = [r for r in rows if r["controller"] == kind]
        inside = np.array([float(r["inside"]) for r in mine])
        per[kind] = {"runs": len(mine), "held_funnel": int(sum(int(r["holds"]) for r in mine)),
                     "completed": int(sum(int(r["completed"]) for r in mine)),
                     "mean_fraction_inside": float(np.mean(inside)) if len(inside) else None}
    return {"runs": len(rows), "ran_now": ran, "wall_time_s": seconds,
            "seconds_per_run": seconds / ran if ran else None, "executor": executor, "controllers": per}
