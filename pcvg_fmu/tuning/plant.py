"""What ``pcvg tune`` learns about the user's plant FMU before it searches: its layout, torque limits, b0
and friction.

The plant is a black box: any FMI 2.0 co-simulation FMU with inputs ``tau[i]`` and outputs ``q[i]``,
``dq[i]``, i = 1..n.  From it:

* torque limits: its ``torque_limit[i]`` or ``effort_limit[i]`` parameters (start values, or the
  user's plant values), else none (the controller FMU's start values then stay);
* b0 = 1/M_ii at the start pose (:func:`pcvg_fmu.identification.inertia_experiment.identify_inertia`: torque
  pulses from rest, the plant returned to rest as :mod:`pcvg_fmu.fmi.rewind` decides; pulses that disagree
  beyond their tolerance stop the tuning with :class:`~pcvg_fmu.io.InputError` before any search);
* the friction model (PPC-VGFESO only): the paper's Section 5.2 procedure joint by joint, the
  constant-velocity runs of :mod:`pcvg_fmu.identification.friction_experiment` (:func:`run_experiment`: its
  profile and loops, with a hold gain per joint) then :func:`pcvg_fmu.identification.identify_friction`,
  the joints in parallel on the executor.  The experiment's loop gains are scaled by the inertias the
  b0 step identified (:func:`friction_experiment_for`), so that the same experiment is stable on a
  0.0007 kg m^2 wrist and holds a 3 kg m^2 shoulder.
"""
from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass, replace

import numpy as np

from ..io import InputError

__all__ = ["PlantInfo", "inspect_plant", "identify_b0", "identify_friction_model", "friction_experiment_for",
           "run_experiment", "FRICTION_SPEEDS", "MIN_FRICTION_R2"]

#: Speeds of the friction experiment (rad/s), each run both ways (as the friction tests of this project).
FRICTION_SPEEDS = (0.003, 0.008, 0.02, 0.06, 0.15, 0.4, 1.0)
#: Seconds at each speed, and the smallest position span of a run (rad).
FRICTION_HOLD = 1.0
FRICTION_MIN_SPAN = 0.01
#: A joint's fit must explain at least this share of its friction map's variance (R^2) to be fed forward;
#: a worse fit (a disturbed or loaded experiment) gives that joint no friction model.
MIN_FRICTION_R2 = 0.9


@dataclass(frozen=True)
class PlantInfo:
    """Layout and limits of a plant FMU: ``n`` joints, parameter start values, torque limits (inf: none)."""

    path: str
    n_joints: int
    parameters: dict
    torque_limit: tuple
    limit_parameter: str | None

    def start_pose(self, plant_values: dict) -> list | None:
        names = [f"q0[{i}]" for i in range(1, self.n_joints + 1)]
        if not all(n in self.parameters for n in names):
            return None
        return [float(plant_values.get(n, self.parameters[n])) for n in names]


def inspect_plant(path, plant_values: dict | None = None) -> PlantInfo:
    """The plant FMU's layout; :class:`~pcvg_fmu.io.InputError` if it is not a plant of this contract."""
    from fmpy import read_model_description

    from ..io import check_fmu_file

    check_fmu_file(path)
    try:
        md = read_model_description(str(path))
    except Exception as exc:                     # fmpy's schema or consistency checks
        raise InputError(f"{path}: invalid modelDescription.xml: {exc}") from None
    if md.fmiVersion != "2.0" or md.coSimulation is None:
        raise InputError(f"{path}: the plant must be an FMI 2.0 co-simulation FMU (this is FMI {md.fmiVersion}"
                         f"{'' if md.coSimulation else ', no co-simulation'})")
    causality = {v.name: v.causality for v in md.modelVariables}
    n = sum(1 for name, c in causality.items() if c == "output" and name.startswith("q["))
    need = [f"{b}[{i}]" for i in range(1, n + 1) for b in ("tau", "q", "dq")]
    want = {"tau": "input", "q": "output", "dq": "output"}
    if n == 0 or any(causality.get(v) != want[v.partition("[")[0]] for v in need):
        missing = [v for v in need if causality.get(v) != want[v.partition("[")[0]]] if n else ["tau[1]", "q[1]"]
        raise InputError(f"{path}: a plant FMU needs inputs tau[i] and outputs q[i], dq[i] (i = 1..n); "
                         f"missing or of another causality: {', '.join(missing[:4])}")
    params = {v.name: float(v.start) for v in md.modelVariables
              if v.causality == "parameter" and v.type == "Real" and v.start is not None}
    values = dict(plant_values or {})
    unknown = sorted(k for k in values if k not in params)
    if unknown:
        raise InputError(f"{path}: the plant has no parameter {', '.join(map(repr, unknown[:3]))}")
    limit, which = [], None
    for name in ("torque_limit", "effort_limit"):
        if all(f"{name}[{i}]" in params for i in range(1, n + 1)):
            which = name
            limit = [float(values.get(f"{name}[{i}]", params[f"{name}[{i}]"])) for i in range(1, n + 1)]
            break
    return PlantInfo(str(path), n, params, tuple(limit) if limit else (math.inf,) * n, which)


def identify_b0(plant: PlantInfo, plant_values: dict) -> dict:
    """b0 = 1/M_ii at the plant's start pose, from torque pulses (returns the estimate's figures)."""
    from ..identification.inertia_experiment import identify_inertia

    try:
        est = identify_inertia(plant.path, None, plant_values=plant_values)
    except InputError:
        raise                         # the pulses disagree: the refusal names the plant, joint and figures
    except ValueError as exc:
        raise InputError(f"{plant.path}: inertia identification failed: {exc}") from None
    b0 = np.asarray(est["b0"], dtype=float)
    if not np.all(np.isfinite(b0)) or np.any(b0 <= 0):
        raise InputError(f"{plant.path}: inertia identification gave b0 = {b0.tolist()} (not finite and > 0): "
                         "give b0 with --set controller.b0[i]=VALUE")
    return {"b0": b0.tolist(), "M_diag": np.asarray(est["M_diag"]).tolist(), "pose": list(est["pose"]),
            "method": "identify_inertia: torque pulses from rest at the start pose",
            "rewind": est["rewind"], "rewind_reason": est["rewind_reason"],
            "pulse_spread": np.asarray(est["pulse_spread"]).tolist(),
            "pulse_spread_tolerance": est["pulse_spread_tolerance"]}


def friction_experiment_for(joint: int, m_diag, base=None):
    """The experiment for ``joint`` (1-based): a :class:`FrictionExperiment` whose loop gains are scaled by
    the inertias ``m_diag`` (every joint's own: one gain cannot keep a 0.7 kg m^2 shoulder up and a
    0.0007 kg m^2 wrist stable at the same time), so the experiment need not measure them again."""
    from ..identification.friction_experiment import FrictionExperiment

    base = base or FrictionExperiment(velocities=FRICTION_SPEEDS, hold=FRICTION_HOLD, min_span=FRICTION_MIN_SPAN)
    return replace(base, inertia=tuple(float(x) for x in m_diag))


def run_experiment(plant_fmu, joint: int, exp, out_csv, plant_values=None) -> None:
    """:func:`pcvg_fmu.identification.friction_experiment.run_friction_experiment` (same profile, same loops,
    same CSV ``t, q, tau, v_ref``)."""
    from ..identification.friction_experiment import run_friction_experiment

    run_friction_experiment(plant_fmu, joint, exp, out_csv, plant_values=plant_values)


def _friction_job(args) -> dict:
    """One joint's experiment and fit (runs in a worker): ``(plant, joint, plant_values, exp, seed)``."""
    from ..identification import identify_friction

    plant, joint, values, exp, seed = args
    with tempfile.TemporaryDirectory(prefix="pcvg_tune_friction_") as tmp:
        csv, out = os.path.join(tmp, f"joint{joint}.csv"), os.path.join(tmp, f"joint{joint}.json")
        try:
            run_experiment(plant, joint, exp, csv, plant_values=values)
            fit = identify_friction(csv, out, png=None, seed=seed)
        except Exception as exc:                 # a failed joint falls back to no friction model
            return {"joint": joint, "gamma": [0.0] * 6, "ok": False, "error": " ".join(str(exc).split())}
    return {"joint": joint, "gamma": [float(g) for g in fit.model.gamma[0]], "ok": True, "rms": float(fit.rms),
            "r2": float(fit.r2), "n_segments": int(fit.n_segments)}


def identify_friction_model(plant: PlantInfo, plant_values: dict, m_diag, executor, seed: int = 0) -> dict:
    """The friction model (10) of every joint, identified on the plant FMU (the joints in parallel).

    A joint whose experiment or fit fails, or whose fit explains less than :data:`MIN_FRICTION_R2` of its
    map, gets no friction model (zeros), and the report says why.
    """
    jobs = [(plant.path, j, dict(plant_values), friction_experiment_for(j, m_diag), seed)
            for j in range(1, plant.n_joints + 1)]
    fits = executor.map(_friction_job, jobs)
    gamma = []
    for f in fits:
        used = f["ok"] and f["r2"] >= MIN_FRICTION_R2
        if f["ok"] and not used:
            f["note"] = f"R^2 = {f['r2']:.3f} < {MIN_FRICTION_R2}: not fed forward (no friction model on this joint)"
        f["used"] = used
        gamma.append(f["gamma"] if used else [0.0] * 6)
    return {"source": "identified: pcvg experiment friction + identify-friction on each joint",
            "rewind": "none: one continuous run per joint, each on a fresh instance of the plant",
            "speeds_rad_s": list(FRICTION_SPEEDS), "min_r2": MIN_FRICTION_R2, "joints": fits, "gamma": gamma}
