"""Benchmark of ``pcvg sweep``: the same sweep on 1 and on 2 (or more) workers; wall time, runs per second and
the speed-up (it prints figures; nothing is asserted).

``python -m pcvg_fmu.benchmarks.sweep [--runs 300] [--duration 10] [--workers 1 2] [--fmu-dir dist/fmus]``

The sweep: the three controllers on the two-link arm over payload x fric_scale x b0_scale (a Latin
hypercube), native FMUs when a compiler is there.  Each worker count runs into a fresh folder; the tables
must be equal, and that is checked and printed.  The load of the machine (``os.getloadavg``) is printed
before each run: figures taken while other jobs run are not the machine's.
"""
from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path

__all__ = ["bench_sweep", "main"]

AXES = ("payload=0:8", "fric_scale=0.5:2", "b0_scale=0.7:1.4")


def bench_sweep(runs: int = 300, duration: float = 10.0, workers=(1, 2), fmu_dir="dist/fmus") -> list[dict]:
    from ..sweep.design import parse_axes
    from ..sweep.runner import TABLE, plan_sweep, run_sweep

    controllers = ("ppc_vgfeso", "adrc", "pid")
    samples = max(1, math.ceil(runs / len(controllers)))
    plan = plan_sweep(controllers, parse_axes(AXES), samples=samples, design="lhs", seed=0, duration=duration,
                      fmu_dir=fmu_dir, log=print)
    out, tables = [], []
    with tempfile.TemporaryDirectory(prefix="pcvg_sweep_bench_") as tmp:
        for w in workers:
            load = os.getloadavg()[0]
            folder = Path(tmp) / f"w{w}"
            t0 = time.perf_counter()
            res = run_sweep(plan, folder, workers=w, maps=False)
            wall = time.perf_counter() - t0
            tables.append((folder / TABLE).read_bytes())
            out.append({"workers": w, "runs": plan.runs, "wall_s": wall, "runs_per_s": plan.runs / wall,
                        "load_before": load, "executor": res.summary["executor"]})
    base = out[0]["wall_s"]
    for r in out:
        r["speed_up"] = base / r["wall_s"]
    same = all(t == tables[0] for t in tables)
    for r in out:
        r["tables_equal"] = same
    return out


def main(argv=None) -> None:
    p = argparse.ArgumentParser(prog="python -m pcvg_fmu.benchmarks.sweep", description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=300, help="runs of the sweep (default 300)")
    p.add_argument("--duration", type=float, default=10.0, help="seconds of each run (default 10)")
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="worker counts (default 1 2)")
    p.add_argument("--fmu-dir", default="dist/fmus", help="folder of the FMUs (built if missing)")
    a = p.parse_args(argv)
    rows = bench_sweep(a.runs, a.duration, tuple(a.workers), a.fmu_dir)
    print(f"{'workers':>7} {'runs':>6} {'wall s':>8} {'runs/s':>8} {'speed-up':>9} {'load':>6}")
    for r in rows:
        print(f"{r['workers']:>7} {r['runs']:>6} {r['wall_s']:>8.2f} {r['runs_per_s']:>8.1f} {r['speed_up']:>9.2f} "
              f"{r['load_before']:>6.2f}")
    print(f"tables equal across worker counts: {rows[0]['tables_equal']}; {os.cpu_count()} cores")


if __name__ == "__main__":  # pragma: no cover
    main()
