"""Scoring of the Elfin3 cases: funnel metrics and the paper's Me / Ae.

:func:`score_case` scores the results of one case (every controller with the
same funnel and the plant's torque limits).
"""
from __future__ import annotations

import numpy as np

from ...references.cartesian import cartesian_errors
from ...analysis.metrics import windows_for, joint_metrics
from .cases import PAPER_TABLE4_MM, ElfinCase
from .gains import plant_torque_limits

__all__ = ["score_case"]


# ----------------------------------------------------------------- scoring
#: Sample times are k Ts in floats; windows are closed and widened by this (s).
TIME_TOLERANCE = 1e-9


def _window_mask(t, window):
    lo, hi = window
    return (t >= lo - TIME_TOLERANCE) & (t <= hi + TIME_TOLERANCE)


def score_case(results_by_controller: dict, case: ElfinCase) -> dict:
    """Metrics of one case: per-joint funnel metrics and, for Cases 3-5, the paper's Me / Ae.

    Parameters
    ----------
    results_by_controller : dict
        Controller name -> ClosedLoopResult (from :func:`run_case_python`, or
        any result with ``time``, ``q[i]``, ``q_ref[i]``, ``tau[i]`` and, for
        Cartesian cases, ``x, y, z, x_d, y_d, z_d``).
    case : ElfinCase

    Returns
    -------
    dict
        ``{"case", "title", "payload_mass", "funnel", "controllers": {name:
        {"joints": [pcvg_fmu.analysis.metrics.joint_metrics per joint], "Me_mm",
        "Ae_mm"}}}``.  Cartesian cases add ``"score_window"`` and, when
        PPC-VGFESO and PID are both present, ``"ratios_ppc_vgfeso_over_pid"``
        and ``"paper_ratios_ppc_vgfeso_over_pid"`` (``{"Me", "Ae"}``, the latter
        from Table 4).  Every controller is judged with the same funnel and the
        plant's torque limits.
    """
    funnel = case.funnel()
    limits = plant_torque_limits()
    out = {"case": case.number, "title": case.title, "payload_mass": case.payload_mass,
           "funnel": {k: list(v) for k, v in case.funnel_params.items()}, "controllers": {}}
    if case.cartesian:
        out["score_window"] = list(case.score_window)
    for name, res in results_by_controller.items():
        t = res.data["time"]
        e = res.column("q") - res.column("q_ref")
        x3 = res.column("x3_hat") if "x3_hat[1]" in res.names() else None
        entry = {"joints": joint_metrics(t, e, res.column("tau"), limits, funnel, x3, **windows_for(case.duration))}
        if case.cartesian:
            w = _window_mask(t, case.score_window)
            p = np.column_stack([res.data[c][w] for c in ("x", "y", "z")])
            p_d = np.column_stack([res.data[c][w] for c in ("x_d", "y_d", "z_d")])
            err = cartesian_errors(p, p_d)
            entry["Me_mm"], entry["Ae_mm"] = err.max_mm, err.mean_mm
        out["controllers"][name] = entry
    ctrl = out["controllers"]
    if case.cartesian and "ppc_vgfeso" in ctrl and "pid" in ctrl:
        ppc, pid = ctrl["ppc_vgfeso"], ctrl["pid"]
        paper = PAPER_TABLE4_MM[case.number]
        out["ratios_ppc_vgfeso_over_pid"] = {"Me": ppc["Me_mm"] / pid["Me_mm"], "Ae": ppc["Ae_mm"] / pid["Ae_mm"]}
        out["paper_ratios_ppc_vgfeso_over_pid"] = {"Me": paper["ppc_vgfeso"][0] / paper["pid"][0],
                                                   "Ae": paper["ppc_vgfeso"][1] / paper["pid"][1]}
    return out
