"""``pcvg identify-inertia``: torque pulses on a plant FMU at rest at a pose, and the mass matrix from them.

The plant is a black box with inputs ``tau[i]`` and outputs ``dq[i]`` (and parameters ``q0[i]``,
``dq0[i]`` for the pose, as the plants of this project have).  From the state at rest at the pose, each
joint gets three pulses of each sign (amplitudes a, 2a, 3a) for ``duration`` seconds while the other joints
get none; every pulse starts from that rest state, returned to the way :mod:`pcvg_fmu.fmi.rewind` decides
(setFMUstate where the FMU declares it and the first pulse repeated after it gives the same bits, else a
fresh instance per pulse: ``rewind`` in the result says which).  The estimation is
:func:`pcvg_fmu.identification.inertia.inertia_from_pulses`; where its pulses disagree with each other
beyond :data:`~pcvg_fmu.identification.inertia.PULSE_SPREAD_TOLERANCE` (the +-1, 2, 3 x pulses are a
linearity check), :class:`pcvg_fmu.io.InputError` refuses the estimate with the figures.

The default amplitude per joint is 20 % of the plant's ``effort_limit[i]`` (or ``torque_limit[i]``) when
it has one, else 20 N m: large against friction, so that its Coulomb part is the same in every pulse of a
sign, and short (2 ms) so that the arm barely leaves the pose and viscous friction stays small.
"""
from __future__ import annotations

import numpy as np

from ..fmi.master import Cosimulation
from ..fmi.rewind import Rewind
from .inertia import PULSE_SPREAD_TOLERANCE, inertia_from_pulses
from ..io import InputError

__all__ = ["identify_inertia", "inertia_report", "check_pulse_agreement", "DEFAULT_DURATION", "DEFAULT_STEP"]

DEFAULT_DURATION = 2e-3
DEFAULT_STEP = 1e-4
#: The pulse amplitudes, as multiples of the base amplitude.
MULTIPLES = (1.0, 2.0, 3.0, -1.0, -2.0, -3.0)


def _plant_layout(md):
    names = {v.name: v for v in md.modelVariables}
    n = sum(1 for v in md.modelVariables if v.causality == "output" and v.name.startswith("dq["))
    if n == 0 or not all(f"tau[{i}]" in names for i in range(1, n + 1)):
        raise ValueError(f"{md.modelName}: a plant FMU needs inputs tau[i] and outputs dq[i]")
    return n, names


def identify_inertia(plant_fmu, pose=None, pulse=None, duration: float = DEFAULT_DURATION,
                     step: float = DEFAULT_STEP, plant_values: dict | None = None, progress=None,
                     check: bool = True) -> dict:
    """Estimate M(pose) of ``plant_fmu`` from torque pulses; returns the estimate and the experiment's figures.

    ``pose``: joint angles (default: the plant's ``q0`` start values); ``pulse``: base amplitude per joint
    (N m; a number or n numbers; default 20 % of the effort limit, else 20).  ``rewind`` in the result:
    how the plant went back to rest between pulses (``"fmu-state"`` or ``"re-instantiate"``), and why.
    With ``check`` (default), pulses that disagree beyond the tolerance raise :class:`~pcvg_fmu.io.InputError`
    (:func:`check_pulse_agreement`).
    """
    from fmpy import read_model_description

    md = read_model_description(str(plant_fmu))
    n, names = _plant_layout(md)
    values = dict(plant_values or {})
    if pose is not None:
        pose = [float(x) for x in np.atleast_1d(pose)]
        if len(pose) != n:
            raise ValueError(f"--pose has {len(pose)} angles; the plant has {n} joints")
        if not all(f"q0[{i}]" in names for i in range(1, n + 1)):
            raise ValueError(f"{plant_fmu}: no parameters q0[i] to set the pose with")
        values.update({f"q0[{i + 1}]": v for i, v in enumerate(pose)})
    values.update({f"dq0[{i}]": 0.0 for i in range(1, n + 1) if f"dq0[{i}]" in names})
    if pulse is None:
        base = []
        for i in range(1, n + 1):
            var = names.get(f"effort_limit[{i}]") or names.get(f"torque_limit[{i}]")
            limit = values.get(var.name, var.start) if var is not None else None
            base.append(0.2 * float(limit) if limit is not None and np.isfinite(float(limit)) else 20.0)
    else:
        base = [float(x) for x in np.atleast_1d(pulse)] * (n if np.ndim(pulse) == 0 else 1)
        if len(base) != n or not all(np.isfinite(base)) or min(base) <= 0:
            raise ValueError(f"--pulse {pulse!r}: one positive amplitude, or one per joint ({n})")
    if not (0 < step <= duration):
        raise ValueError(f"step {step} and duration {duration}: need 0 < step <= duration")
    torque = [0.0] * n
    amplitudes = np.array([[m * base[j] for m in MULTIPLES] for j in range(n)])
    responses = np.empty((n, len(MULTIPLES), n))
    pose_used = []
    q_names = [f"q[{i}]" for i in range(1, n + 1)]
    dq_names = [f"dq[{i}]" for i in range(1, n + 1)]

    def open_loop():
        sim = Cosimulation(step)
        try:
            # the block first: in each macro step the plant then gets this step's torque (Gauss-Seidel order)
            sim.add_block("pulse", lambda t, _: list(torque), inputs=[], outputs=[f"tau[{i}]" for i in range(1, n + 1)])
            sim.add_fmu("plant", plant_fmu, values)
            for i in range(1, n + 1):
                sim.connect(f"pulse.tau[{i}]", f"plant.tau[{i}]")
            sim.initialize()
            if not pose_used:
                pose_used.extend(sim.get("plant", q_names))
        except BaseException:
            sim.close()
            raise
        return sim

    def pulse(sim):
        sim.run(sim.time + duration)
        return np.array(sim.get("plant", dq_names + q_names))

    total, done = n * len(MULTIPLES), 0
    with Rewind(open_loop) as rewind:
        for j in range(n):
            for m, amp in enumerate(amplitudes[j]):
                torque[:] = [0.0] * n
                torque[j] = amp
                responses[j, m] = rewind.run(pulse)[:n]
                done += 1
                if progress:
                    progress(done, total)
    est = {"pose": pose_used, "pulse": base, "duration": duration, "step": step,
           **inertia_from_pulses(amplitudes, responses, duration),
           "rewind": rewind.mode, "rewind_reason": rewind.reason, "instances": rewind.loads,
           "pulse_spread_tolerance": PULSE_SPREAD_TOLERANCE}
    if check:
        check_pulse_agreement(est, plant_fmu)
    return est


def check_pulse_agreement(est: dict, plant_fmu, tolerance: float = PULSE_SPREAD_TOLERANCE) -> None:
    """:class:`~pcvg_fmu.io.InputError` naming ``plant_fmu``, the joint and the figures where the pulses of
    :func:`identify_inertia`'s estimate ``est`` disagree beyond ``tolerance`` (their ``pulse_spread``)."""
    spread = np.asarray(est["pulse_spread"], dtype=float)
    bad = [j for j in range(len(spread)) if not spread[j] <= tolerance]
    if not bad:
        return
    j = max(bad, key=lambda k: spread[k] if np.isfinite(spread[k]) else np.inf)
    steps = ", ".join(f"{lab} {m:.4g}" for lab, m in zip(est["step_labels"][j], est["step_inertia"][j]))
    others = f" (also joint{'s' if len(bad) > 2 else ''} {', '.join(str(k + 1) for k in bad if k != j)})" \
        if len(bad) > 1 else ""
    jj = f"{j + 1}{j + 1}" if j < 9 else f"{j + 1},{j + 1}"
    raise InputError(
        f"the torque pulses on {plant_fmu}, joint {j + 1}, disagree: the apparent inertia 1/(M^-1)_{jj} "
        f"of the steps between pulses (x pulse) is {steps} kg m^2, a spread of {spread[j]:.1%} around the fit "
        f"M_{jj} = {est['M_diag'][j]:.4g} kg m^2 (+/- mismatch {est['sign_mismatch'][j]:.1%}), beyond "
        f"the tolerance {tolerance:.0%} of a rigid body's linear response{others}; plant returned to rest by "
        f"{est.get('rewind') or 'unknown'}: no b0 from this experiment (a non-linear drive, a joint held by "
        "stiction, or a plant that does not return to rest: pulses of another size, or give b0 yourself)")


def inertia_report(est: dict, plant_fmu) -> tuple[dict, list[str]]:
    """``pcvg identify-inertia``'s JSON (M, its diagonal, b0 = 1/M_ii also as a ``controller`` start-values
    section, how the plant was returned to rest, how well the pulses agree) and its table, from
    :func:`identify_inertia`'s estimate ``est``."""
    n = len(est["M_diag"])
    data = {"plant": str(plant_fmu), "pose": est["pose"], "pulse": est["pulse"], "duration": est["duration"],
            "M_diag": est["M_diag"].tolist(), "b0": est["b0"].tolist(), "M": est["M"].tolist(),
            "Minv": est["Minv"].tolist(), "sign_mismatch": est["sign_mismatch"].tolist(),
            "pulse_spread": est["pulse_spread"].tolist(), "pulse_spread_tolerance": est["pulse_spread_tolerance"],
            "rewind": est["rewind"], "rewind_reason": est["rewind_reason"], "instances": est["instances"],
            "method": "torque pulses of +-1, 2, 3 x pulse for duration s from rest at the pose, slope of dq(T) "
                      "over the amplitude (pcvg_fmu.identification.inertia)",
            "controller": {f"b0[{i + 1}]": float(est["b0"][i]) for i in range(n)}}
    lines = [" joint   M_ii (kg m2)   b0 = 1/M_ii   +/- mismatch"]
    lines += [f"{i + 1:6d}   {est['M_diag'][i]:12.5g}   {est['b0'][i]:11.5g}   {est['sign_mismatch'][i]:.2%}"
              for i in range(n)]
    lines.append(f"the plant returned to rest between pulses by {est['rewind']} ({est['rewind_reason']}); the pulses "
                 f"agree within {max(est['pulse_spread']):.2%} (tolerance {est['pulse_spread_tolerance']:.0%})")
    return data, lines
