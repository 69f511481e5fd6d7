"""Benchmark of ``pcvg tune``'s parallel map: the same small tuning on 1 and on 2 worker processes.

:func:`bench_tune` prints the wall time of the search (DE's evaluations, the pool already started) per worker
count, the wall time per evaluation and the speed-up.  The tuning is the paper's two-link case, PPC-VGFESO,
b0 = 1/M_ii given and the paper's friction model (so that only the search is timed), 3 s runs, the same seed
for both, so both evaluate exactly the same candidates.  1200 evaluations (90 per population): with a few
hundred, the per-population wait for the last result and the parent's share of the two cores cost 10-15 %
of the speed-up (budget 300: 1.72x where 1200 gives 1.90x, on the same quiet machine).  Run it with
``python -m pcvg_fmu.benchmarks.tuning [--fmu-dir DIR]``.  Ratios, not assertions: the machine is shared, and the
line of each count says how many cores of CPU its workers actually got.
"""
from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path

__all__ = ["bench_tune", "main"]

#: The benchmark tuning: budget (evaluations), run length (s), seed.
BENCH_BUDGET = 1200
BENCH_DURATION = 3.0
BENCH_SEED = 0
#: Runs per worker count (the fastest counts).
BENCH_REPEATS = 2


def _pid(_):
    return os.getpid()


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _idle_pool_cpu(n) -> float:
    """CPU seconds of starting, warming and closing a pool of ``n`` (what :func:`_one` spends besides the work)."""
    from ..tuning.executor import Executor

    c0 = _children_cpu()
    with Executor(workers=n) as ex:
        ex.map(_pid, range(4 * n))
    return _children_cpu() - c0


def _one(n, controller, plant, budget, duration, idle_cpu):
    from ..core.params import paper_friction_model
    from ..tuning.executor import Executor
    from ..tuning.tuner import tune

    c0 = _children_cpu()
    t0 = time.perf_counter()
    with Executor(workers=n) as ex:
        ex.map(_pid, range(4 * n))                 # start the processes before the clock runs
        startup = time.perf_counter() - t0
        result = tune("ppc_vgfeso", plant, "paper", executor=ex, budget=budget, duration=duration,
                      seed=BENCH_SEED, friction=paper_friction_model(2), controller_fmu=controller,
                      bisect=False, controller_values={"b0[1]": 0.3495, "b0[2]": 1.179})
    w = result.report["wall_time_s"]
    evals = result.report["search"]["evaluations"]
    work_cpu = _children_cpu() - c0 - idle_cpu     # the workers' CPU for the search and the 2 final evaluations
    busy = w["search"] + w["final_evaluations"]
    return {"search_s": w["search"], "per_evaluation_s": w["search"] / evals, "evaluations": evals,
            "startup_s": startup, "objective": result.report["winner"]["score"],
            "cores_used": work_cpu / busy if busy > 0 else float("nan")}


def bench_tune(report=print, fmu_dir=None, budget: int = BENCH_BUDGET, duration: float = BENCH_DURATION,
               workers=(1, 2), repeats: int = BENCH_REPEATS) -> dict:
    """Time the same tuning on each worker count of ``workers``; ``report`` gets one line each and the speed-up.

    Each count runs ``repeats`` times, the counts alternating, and keeps its fastest search (the machine is
    shared: the fastest run is the one least disturbed by other work).  Returns
    ``{n: {"search_s", "per_evaluation_s", "evaluations", "startup_s", "objective", "cores_used", "runs_s"}}``
    plus ``"speedup"`` (the first count's search time over the last's).  ``cores_used`` is the workers' CPU
    time over the wall time of their work: with two workers it says how many of the machine's cores they
    actually got (below 2: other work shared them, and the speed-up is bounded by it).
    """
    from ..fmi.build import ensure_fmus, native_available
    from ..fmi.loops import DEFAULT_FMU_DIR, fmu_path, plant_path

    fmu_dir = Path(fmu_dir or DEFAULT_FMU_DIR)
    native = native_available()
    ensure_fmus(fmu_dir, kinds=("ppc_vgfeso",), joints=(2,), plants=("two_link",), native=native)
    controller, plant = fmu_path(fmu_dir, "ppc_vgfeso", 2, native), plant_path(fmu_dir, "two_link", native)
    idle = {n: _idle_pool_cpu(n) for n in workers}
    runs = {n: [] for n in workers}
    for _ in range(repeats):
        for n in workers:
            runs[n].append(_one(n, controller, plant, budget, duration, idle[n]))
    out = {}
    for n in workers:
        best = min(runs[n], key=lambda r: r["search_s"])
        out[n] = dict(best, runs_s=[r["search_s"] for r in runs[n]])
        evals, search = best["evaluations"], best["search_s"]
        report(f"tune bench: {n} worker{'s' if n > 1 else ' '}: {evals} evaluations in {search:.2f} s (fastest of "
               f"{', '.join(f'{r:.2f}' for r in out[n]['runs_s'])}): {1e3 * search / evals:.1f} ms per evaluation, "
               f"{1e3 * search * n / evals:.1f} ms of worker time each; the workers got "
               f"{best['cores_used']:.2f} cores of CPU; pool start {best['startup_s']:.2f} s; "
               f"best score {best['objective']:.4g}")
    first, last = workers[0], workers[-1]
    out["speedup"] = out[first]["search_s"] / out[last]["search_s"]
    same = len({r["objective"] for n in workers for r in runs[n]}) == 1
    report(f"tune bench: speed-up {last} workers / {first}: {out['speedup']:.2f}x "
           f"(same result in every run: {'yes' if same else 'NO'}); {os.cpu_count()} cores, load average "
           f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m pcvg_fmu.benchmarks.tuning", description=__doc__.splitlines()[0])
    p.add_argument("--fmu-dir", help="folder of the FMUs (built there if missing; default dist/fmus)")
    p.add_argument("--budget", type=int, default=BENCH_BUDGET)
    p.add_argument("--repeats", type=int, default=BENCH_REPEATS)
    args = p.parse_args(argv)
    bench_tune(fmu_dir=args.fmu_dir, budget=args.budget, repeats=args.repeats)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
