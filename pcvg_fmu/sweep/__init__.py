"""Sweeps: many closed-loop runs over a design of plant and controller parameters, and robustness maps.

:func:`plan_sweep` checks a sweep and resolves its FMUs; :func:`run_sweep` runs it on the executor of
:mod:`pcvg_fmu.tuning.executor` (a process pool or a dask cluster) into a resumable table;
:mod:`pcvg_fmu.sweep.maps` draws where each controller holds its funnel.  ``pcvg sweep`` is
:mod:`pcvg_fmu.sweep.cli`.
"""
from .design import Axis, design_points, parse_axes, parse_axis
from .runner import Plan, SweepResult, plan_sweep, read_table, run_sweep

__all__ = ["Axis", "design_points", "parse_axes", "parse_axis", "Plan", "SweepResult", "plan_sweep", "read_table",
           "run_sweep"]
