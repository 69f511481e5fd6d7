"""``pcvg tune``: b0, friction model and gains of a controller FMU for a user's plant FMU, on a process pool or
a dask cluster.

:func:`tune` is the whole job; :class:`Executor` and :func:`loaded_loop` (module ``executor``) are the
parallel map and the per-process loaded FMU pairs that later sweeps reuse; :mod:`.space` holds the search
spaces and :mod:`.objective` the objective and admissibility.
"""
from .executor import Executor, LoadedLoop, LoopRun, LoopSpec, loaded_loop, run_loop
from .objective import CHATTER_BOUND, B0_FACTORS, Criteria, Evaluation, Funnel, Problem
from .space import SearchSpace, search_space
from .tuner import TuneResult, de_settings, parse_funnel, tune

__all__ = ["tune", "TuneResult", "Executor", "LoopSpec", "LoopRun", "LoadedLoop", "loaded_loop", "run_loop",
           "Problem", "Criteria", "Evaluation", "Funnel", "SearchSpace", "search_space", "de_settings", "parse_funnel",
           "CHATTER_BOUND", "B0_FACTORS"]
