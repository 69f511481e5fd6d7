"""The benchmarks: figures printed, never asserted (the machine may be shared: compare ratios from one run).

:func:`run` is what ``pcvg bench`` runs; each part is also a module of its own:

* :mod:`.loops` (``pcvg bench [--fmu] [--cycles N]``): the controllers' step cost in the pure-Python core, the
  paper's two-link case in the pure-Python loop and through the pythonfmu FMUs, the Elfin3 loop, and the
  resource cycles (instantiate / run / close: RSS and folders);
* :mod:`.native` (``--native``): the native FMUs' doStep in the C host, the FMI call floor, the closed loops in
  our master, libcosim and the C host;
* :mod:`.plant` (``--plant FMU ...``): a plant FMU's doStep and, over the engine, its dynamics calls;
* :mod:`.sweep` (``--sweep [RUNS]``): ``pcvg sweep`` on 1 and 2 workers;
* :mod:`.tuning` (``python -m pcvg_fmu.benchmarks.tuning``): ``pcvg tune``'s evaluations on 1 and 2 workers.

They may import the studies (the library never does); the FMU hosts they use are the library's
(:mod:`pcvg_fmu.fmi.native_host`, :mod:`pcvg_fmu.fmi.engines`).
"""
from __future__ import annotations

__all__ = ["run"]


def run(*, fmu: bool = False, fmu_dir="dist/fmus", cycles: int | None = None, native: bool = False, plant=None,
        sweep: int | None = None) -> int:
    """``pcvg bench``: ``plant`` (FMU paths), ``sweep`` (runs), ``native``, or else the loops (``fmu``: also
    through FMUs; ``cycles``: only the resource cycles).  Returns 0."""
    if plant:
        from ..fmi.loops import checked_fmu
        from .plant import bench_plant

        for path in plant:
            checked_fmu(path)
        bench_plant(plant)
    elif sweep is not None:
        from .sweep import main as bench_sweep

        bench_sweep(["--runs", str(sweep), "--fmu-dir", str(fmu_dir)])
    elif native:
        from .native import bench_native

        bench_native(fmu_dir=fmu_dir)
    else:
        from .loops import main as bench_loops

        bench_loops(fmu=fmu, fmu_dir=fmu_dir, cycles=cycles)
    return 0
