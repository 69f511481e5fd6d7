"""Scoring of the Elfin3 cases: funnel metrics and the paper's Me / Ae, and the admissibility of a tuning candidate.

:func:`score_case` scores the results of one case (every controller with the
same funnel and the plant's torque limits); :func:`evaluate_on_case1` is the
objective and the constraints (no torque saturation, no oscillation or
chatter) of the search in :mod:`pcvg_fmu.studies.elfin.tuning`.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ...references.cartesian import cartesian_errors
from ...analysis.metrics import windows_for, joint_metrics
from .cases import JOINT_CASE_JOINTS, PAPER_TABLE4_MM, ElfinCase, elfin_case
from .gains import plant_torque_limits
from .loop import run_case_python

__all__ = ["score_case", "evaluate_on_case1"]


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


# ----------------------------------------------------------------- admissibility on Case 1 (the tuning's objective)
#: RMS of the sample-to-sample torque change (after ``ROUGHNESS_START``, as a
#: fraction of the effort limit) above which a run counts as oscillating or
#: chattering.  A sound loop shows about 2e-4, an unstable one 0.1-1.5.
OSCILLATION_ROUGHNESS = 1e-3
#: Start of the tuning objective's window (s): the project's RMS window (1, 10) s.
TUNING_RMS_START = 1.0
#: Start-up excluded from the roughness (s).
ROUGHNESS_START = 0.5
#: A torque within this fraction of its limit counts as saturated.
SATURATION_TOL = 1e-12


def evaluate_on_case1(name: str, params, duration: float | None = None, payload_mass: float = 0.0) -> dict:
    """Score a candidate parameter set on Case 1's trajectory: the tuning objective and constraints.

    Parameters
    ----------
    name : str
        Controller name.
    params : PPCParams, ADRCParams or PIDParams
    duration : float, optional
        Run length (s), default Case 1's.
    payload_mass : float
        Payload at the tool (kg); Case 1 has none.

    Returns
    -------
    dict
        ``rms`` (RMS of e of joints 2-3 over [``TUNING_RMS_START``, end], rad),
        ``max_abs_error`` (rad, same window), ``max_torque_ratio`` (max |tau| /
        limit over all joints and the whole run), ``roughness`` (max over
        joints of RMS(delta tau) / limit after ``ROUGHNESS_START``),
        ``saturated``, ``oscillating`` and ``ok`` (neither).  A plant that
        diverges gives ``ok = False`` and infinite figures.
    """
    case = replace(elfin_case(1), payload_mass=payload_mass)
    try:
        res = run_case_python(case, name, params, duration=duration)
    except (FloatingPointError, ValueError) as exc:          # a diverged plant
        return {"rms": math.inf, "max_abs_error": math.inf, "max_torque_ratio": math.inf,
                "roughness": math.inf, "saturated": True, "oscillating": True, "ok": False, "error": str(exc)}
    t = res.data["time"]
    e = (res.column("q") - res.column("q_ref"))[:, list(JOINT_CASE_JOINTS)]
    tau = res.column("tau") / np.asarray(plant_torque_limits())
    late = t >= ROUGHNESS_START
    rough = float(np.max(np.sqrt(np.mean(np.diff(tau[late], axis=0) ** 2, axis=0))))
    ratio = float(np.max(np.abs(tau)))
    saturated = ratio >= 1.0 - SATURATION_TOL
    oscillating = rough > OSCILLATION_ROUGHNESS or not np.all(np.isfinite(e))
    w = _window_mask(t, (TUNING_RMS_START, t[-1]))
    return {"rms": float(np.sqrt(np.mean(e[w] ** 2))), "max_abs_error": float(np.max(np.abs(e[w]))),
            "max_torque_ratio": ratio, "roughness": rough, "saturated": bool(saturated),
            "oscillating": bool(oscillating), "ok": bool(not saturated and not oscillating)}
