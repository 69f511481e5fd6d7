"""Parallel evaluations on an existing engine, and closed loops that each worker loads once.

Two things live here, for ``pcvg tune`` and for the sweeps that will reuse them:

:class:`Executor`
    An ordered ``map`` over a :class:`concurrent.futures.ProcessPoolExecutor` (default; ``workers``
    processes, started with ``spawn`` so that no FMU state or thread of the parent is forked), or
    over a ``dask.distributed`` cluster (``scheduler="tcp://host:8786"``, or a ``Client``).  It is
    also the ``workers=`` callable that :func:`scipy.optimize.differential_evolution` takes.  The
    functions and items it maps must be picklable (module-level functions, plain data).  On a
    cluster, the FMU paths in them must exist on every worker (a shared file system).

:func:`loaded_loop`
    A controller FMU and a plant FMU connected in our master (:class:`pcvg_fmu.fmi.master.Cosimulation`),
    loaded once per worker process and kept in a per-process pool keyed by the :class:`LoopSpec`
    (FMU paths, step, order).  Between runs the pair goes back to the state it had right after
    instantiation, by ``fmi2SetFMUstate``, and is then initialised with the new run's parameters.
    Whether an FMU can do that is checked once per loaded pair: the first run is repeated for
    :data:`RESET_PROBE_STEPS` steps after a rewind and must give the same rows bit for bit.  An FMU
    that cannot (no ``canGetAndSetFMUstate``, a pythonfmu FMU, whose restored state does not include
    its initialisation phase, or a failed probe) is freed and instantiated again for every run
    instead.  :attr:`LoadedLoop.reset_mode` says which.  All of this is
    :class:`pcvg_fmu.fmi.rewind.Rewind`, the one way every experiment on a user's plant returns it to its
    start (here: the instantiated pair, before initialisation).

Example
-------
>>> with Executor(workers=2) as ex:                        # doctest: +SKIP
...     squares = ex.map(pow2, [1, 2, 3])
"""
from __future__ import annotations

import atexit
import concurrent.futures.thread  # noqa: F401  (imported before exit: the master's folder remover needs it then)
import os
import threading
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ..fmi.master import Cosimulation, CosimError
from ..fmi.rewind import NO_PHASE_IN_STATE, Rewind, may_take_state, same_bits

__all__ = ["Executor", "LoopSpec", "LoadedLoop", "LoopRun", "loaded_loop", "run_loop", "close_loops",
           "loop_statistics", "RESET_PROBE_STEPS"]

#: Steps of the first run that are repeated after a rewind to check that the FMUs reset exactly.
RESET_PROBE_STEPS = 50
#: Loaded loops a process keeps (least recently used ones beyond this are closed).
MAX_LOADED_SPECS = 4
#: FMUs whose restored state does not include their initialisation phase (by ``generationTool``).
_NO_PHASE_IN_STATE = NO_PHASE_IN_STATE


# ------------------------------------------------------------------------------------------ the executor
class Executor:
    """An ordered parallel ``map``: a local process pool, or a dask.distributed cluster.

    Parameters
    ----------
    workers : int, optional
        Processes of the local pool (default ``os.cpu_count()``).  Ignored with ``scheduler``.
    scheduler : str or dask.distributed.Client, optional
        Address of a running dask scheduler (``"tcp://10.0.0.5:8786"``) or a client.  Needs
        ``dask[distributed]``.

    Use it as a context manager, or call :meth:`close`.  ``executor(fn, items)`` is ``executor.map``,
    the signature scipy's ``workers=`` expects.
    """

    def __init__(self, workers: int | None = None, scheduler=None):
        self._pool = self._client = None
        self._own_client = False
        if scheduler is not None:
            try:
                from dask.distributed import Client
            except ImportError:
                raise ValueError("--scheduler needs dask.distributed: pip install 'dask[distributed]'") from None
            if isinstance(scheduler, str):
                try:
                    self._client = Client(scheduler, timeout=30)
                except (OSError, TimeoutError) as exc:
                    raise ValueError(f"--scheduler {scheduler}: cannot reach the dask scheduler ({exc})") from None
                self._own_client = True
            else:
                self._client = scheduler
            self.workers = max(1, sum(w.get("nthreads", 1) for w in
                                      self._client.scheduler_info().get("workers", {}).values()))
            self.description = f"dask.distributed at {self._client.scheduler.address}, {self.workers} worker threads"
        else:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            n = (os.cpu_count() or 1) if workers is None else int(workers)
            if n < 1:
                raise ValueError(f"--workers {workers}: must be >= 1")
            self.workers = n
            self._pool = ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"))
            self.description = f"process pool, {n} worker{'s' if n != 1 else ''}"

    def map(self, fn, items, on_result=None) -> list:
        """``[fn(x) for x in items]``, evaluated in parallel; ``on_result(index, value)`` as each arrives.

        The first exception raised by ``fn`` is raised here (after the others finished or were cancelled).
        """
        items = list(items)
        out = [None] * len(items)
        if not items:
            return out
        if self._client is not None:
            from dask.distributed import as_completed

            futures = self._client.map(fn, items, pure=False)
            where = {f.key: k for k, f in enumerate(futures)}
            try:
                for fut, value in as_completed(futures, with_results=True):
                    k = where[fut.key]
                    out[k] = value
                    if on_result:
                        on_result(k, value)
            except BaseException:
                self._client.cancel(futures)
                raise
            return out
        from concurrent.futures import as_completed

        futures = {self._pool.submit(fn, x): k for k, x in enumerate(items)}
        try:
            for fut in as_completed(futures):
                k = futures[fut]
                out[k] = fut.result()
                if on_result:
                    on_result(k, out[k])
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise
        return out

    __call__ = map

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._client is not None and self._own_client:
            self._client.close()
        self._client = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


# ------------------------------------------------------------------------------------------ loaded loops
@dataclass(frozen=True)
class LoopSpec:
    """What a worker loads once: a controller FMU and a plant FMU in a closed loop.

    Connections ``plant.q[i] -> controller.q[i]`` (absolute angles, no offset) and
    ``controller.tau[i] -> plant.tau[i]``, i = 1..n; the reference feeds the controller's
    ``q_ref``/``dq_ref``/``ddq_ref``.  ``order``: ``"gauss-seidel"`` (controller first, no loop delay)
    or ``"jacobi"`` (the plant gets the torque one step late).
    """

    controller_fmu: str
    plant_fmu: str
    n_joints: int
    step_size: float = 1e-3
    order: str = "gauss-seidel"


@dataclass
class LoopRun:
    """Rows of one run: time (T,), and (T, n) arrays ``q`` (plant), ``q_ref`` (reference), ``tau`` (controller).

    ``stopped_at`` is the time the run was stopped by its monitor (None: it ran to the end);
    ``error`` the FMU's message if the run failed (the rows then end before the failure).
    """

    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    duration: float
    stopped_at: float | None = None
    error: str | None = None
    reset_mode: str | None = None


class _ReusableCosimulation(Cosimulation):
    """Our master, initialised again for every run with that run's start values.

    Its FMU state is taken before :meth:`initialize` (by :class:`~pcvg_fmu.fmi.rewind.Rewind`), so that a
    rewind puts the FMUs back into their instantiated phase; :meth:`set_parameters` then gives the new run's
    start values and :meth:`initialize` initialises them again.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._values = {}                    # get_state() before initialize() reads it

    def set_parameters(self, parameters: dict) -> None:
        """Start values for the next :meth:`initialize`: ``{fmu name: {variable: value}}``."""
        for name, values in parameters.items():
            inst = self.fmus[name]
            for key in values:
                inst.value_reference(key)
            self._pending_parameters[name] = dict(values)


def _restores_phase(md) -> bool:
    return may_take_state(md, before_initialisation=True)


class LoadedLoop:
    """One controller + plant pair of a :class:`LoopSpec`, loaded once and reset between runs.

    The reset is :class:`pcvg_fmu.fmi.rewind.Rewind`'s, with the start before initialisation (each run
    initialises the pair with its own start values) and a probe of :data:`RESET_PROBE_STEPS` steps.

    Attributes
    ----------
    reset_mode : str or None
        ``"fmu-state"`` (rewound with setFMUstate, checked by the probe), ``"re-instantiate"``, or None
        before the first reset.
    loads, runs : int
        Instantiations of the pair and runs so far.
    """

    def __init__(self, spec: LoopSpec):
        self.spec = spec
        self._rewind = Rewind(self._open, before_initialisation=True)
        self.runs = 0
        self._defaults = {}
        self._touched = {"controller": set(), "plant": set()}

    @property
    def reset_mode(self):
        return self._rewind.mode

    @property
    def loads(self) -> int:
        return self._rewind.loads

    # ------------------------------------------------------------------ loading
    def _open(self) -> _ReusableCosimulation:
        """The pair instantiated and connected, not initialised: the start every run comes back to."""
        spec, n = self.spec, self.spec.n_joints
        sim = _ReusableCosimulation(spec.step_size, order=spec.order)
        try:
            ctrl = sim.add_fmu("controller", spec.controller_fmu)
            plant = sim.add_fmu("plant", spec.plant_fmu)
            for i in range(1, n + 1):
                sim.connect(f"plant.q[{i}]", f"controller.q[{i}]")
                sim.connect(f"controller.tau[{i}]", f"plant.tau[{i}]")
            sim.record([f"plant.q[{i}]" for i in range(1, n + 1)] + [f"controller.tau[{i}]" for i in range(1, n + 1)])
        except BaseException:
            sim.close()
            raise
        self._defaults = {name: {v.name: float(v.start) for v in inst.model_description.modelVariables
                                 if v.causality == "parameter" and v.type == "Real" and v.start is not None}
                          for name, inst in (("controller", ctrl), ("plant", plant))}
        return sim

    def close(self) -> None:
        """Free the FMUs (the next run loads them again)."""
        self._rewind.close()

    def _parameters(self, controller_values, plant_values) -> dict:
        """The run's values, plus the start value of every variable an earlier run set and this one does not."""
        out = {}
        for name, given in (("controller", controller_values or {}), ("plant", plant_values or {})):
            values = {k: self._defaults[name][k] for k in self._touched[name] if k in self._defaults[name]}
            values.update({k: float(v) for k, v in given.items()})
            self._touched[name].update(given)
            out[name] = values
        return out

    @staticmethod
    def _begin(sim, reference, parameters) -> None:
        """From the start (instantiated, or rewound to it): the reference, the run's values, initialisation."""
        sim.set_reference(reference, "controller")
        sim.set_parameters(parameters)
        sim._initialised = False
        sim.initialize()

    # ------------------------------------------------------------------ running
    def run(self, reference, controller_values: dict | None, plant_values: dict | None, duration: float,
            monitor=None, chunk: float = 0.25) -> LoopRun:
        """One run from t = 0 to ``duration`` with these start values; the FMUs are reset first.

        ``monitor(t, q, q_ref, tau) -> bool`` sees the rows of each ``chunk`` seconds as they come (arrays
        of that chunk); True stops the run there.  An FMU error ends the run: the rows before it come
        back with ``error`` set, and the pair is instantiated again for the next run.
        """
        params = self._parameters(controller_values, plant_values)
        n = self.spec.n_joints
        h = self.spec.step_size
        steps = int(round(duration / h))
        per_chunk = max(1, int(round(chunk / h)))
        pieces, stopped = [], [None]

        def experiment(sim) -> LoopRun:
            pieces.clear()
            stopped[0] = None
            self._begin(sim, reference, params)
            done = 0
            while done < steps:
                k = min(steps, done + per_chunk)
                data = sim.run(k * h)
                rows = _columns(data, n)
                pieces.append(rows)
                done = k
                if monitor is not None and done < steps and monitor(*rows):
                    stopped[0] = float(data["time"][-1])
                    break
            return _join(pieces, n, duration, stopped[0], None)

        def probe(sim, first: LoopRun) -> bool:
            """The first :data:`RESET_PROBE_STEPS` steps again after the rewind: the same rows bit for bit."""
            k = min(RESET_PROBE_STEPS, len(first.t))
            self._begin(sim, reference, params)
            rows = _columns(sim.run(k * h), n)
            return same_bits(list(rows), [b[:k] for b in (first.t, first.q, first.q_ref, first.tau)])

        try:
            result = self._rewind.run(experiment, probe)
        except CosimError as exc:
            if exc.partial is not None and len(exc.partial):
                pieces.append(_columns(exc.partial, n))
            result = _join(pieces, n, duration, stopped[0], str(exc))
        self.runs += 1
        result.reset_mode = self.reset_mode
        return result


def _columns(data, n):
    t = np.asarray(data["time"], dtype=float)
    q = np.column_stack([data[f"plant.q[{i}]"] for i in range(1, n + 1)])
    q_ref = np.column_stack([data[f"reference.q_ref[{i}]"] for i in range(1, n + 1)])
    tau = np.column_stack([data[f"controller.tau[{i}]"] for i in range(1, n + 1)])
    return t, q, q_ref, tau


def _join(pieces, n, duration, stopped, error) -> LoopRun:
    if not pieces:
        empty = np.empty((0, n))
        return LoopRun(np.empty(0), empty, empty.copy(), empty.copy(), duration, stopped, error)
    t, q, q_ref, tau = (np.concatenate([p[k] for p in pieces]) for k in range(4))
    return LoopRun(t, q, q_ref, tau, duration, stopped, error)


# ------------------------------------------------------------------------------------------ the per-process pool
_LOCK = threading.Lock()
#: spec -> idle LoadedLoop instances of this process (a thread takes one out while it runs it).
_IDLE: dict = {}
#: Every LoadedLoop of this process by spec (for statistics and closing).
_ALL: dict = {}


@contextmanager
def loaded_loop(spec: LoopSpec):
    """A :class:`LoadedLoop` of ``spec`` from this process's pool, for the duration of the ``with`` block.

    Loaded on first use and kept for the next call (one per concurrent thread); beyond
    :data:`MAX_LOADED_SPECS` specs, the least recently used one is closed.
    """
    with _LOCK:
        idle = _IDLE.setdefault(spec, [])
        loop = idle.pop() if idle else None
        if loop is None:
            loop = LoadedLoop(spec)
            _ALL.setdefault(spec, []).append(loop)
        _IDLE[spec] = _IDLE.pop(spec)                 # most recently used last
        evict = [s for s in list(_IDLE)[:-MAX_LOADED_SPECS] if s != spec]
        closing = []
        for s in evict:
            closing += _IDLE.pop(s)
            _ALL.pop(s, None)
    for old in closing:
        old.close()
    try:
        yield loop
    finally:
        with _LOCK:
            _IDLE.setdefault(spec, []).append(loop)


def run_loop(spec: LoopSpec, reference, controller_values=None, plant_values=None, duration: float = 1.0,
             monitor=None) -> LoopRun:
    """One run of ``spec`` on this process's loaded pair (see :meth:`LoadedLoop.run`)."""
    with loaded_loop(spec) as loop:
        return loop.run(reference, controller_values, plant_values, duration, monitor)


def loop_statistics() -> dict:
    """``{spec: {"loads", "runs", "reset_mode"}}`` summed over this process's loaded loops."""
    with _LOCK:
        out = {}
        for spec, loops in _ALL.items():
            modes = {lp.reset_mode for lp in loops} - {None}
            out[spec] = {"loads": sum(lp.loads for lp in loops), "runs": sum(lp.runs for lp in loops),
                         "reset_mode": modes.pop() if len(modes) == 1 else (sorted(modes) or None)}
        return out


@atexit.register
def close_loops() -> None:
    """Free every loaded FMU of this process (also at exit)."""
    with _LOCK:
        loops = [lp for group in _ALL.values() for lp in group]
        _ALL.clear()
        _IDLE.clear()
    for lp in loops:
        try:
            lp.close()
        except Exception:                     # at exit: free what can be freed, never raise
            pass
