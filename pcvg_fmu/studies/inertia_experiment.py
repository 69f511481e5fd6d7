"""``pcvg identify-inertia``: torque pulses on a plant FMU at rest at a pose, and the mass matrix from them.

The plant is a black box with inputs ``tau[i]`` and outputs ``dq[i]`` (and parameters ``q0[i]``,
``dq0[i]`` for the pose, as the plants of this project have).  From the state at rest at the pose, each
joint gets three pulses of each sign (amplitudes a, 2a, 3a) for ``duration`` seconds while the other joints
get none; the FMU is rolled back to the rest state (setFMUstate) between pulses.  The estimation is
:func:`pcvg_fmu.identification.inertia.inertia_from_pulses`.

The default amplitude per joint is 20 % of the plant's ``effort_limit[i]`` (or ``torque_limit[i]``) when
it has one, else 20 N m: large against friction, so that its Coulomb part is the same in every pulse of a
sign, and short (2 ms) so that the arm barely leaves the pose and viscous friction stays small.
"""
from __future__ import annotations

import numpy as np

from ..fmi.master import Cosimulation
from ..identification.inertia import inertia_from_pulses

__all__ = ["identify_inertia", "DEFAULT_DURATION", "DEFAULT_STEP"]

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
                     step: float = DEFAULT_STEP, plant_values: dict | None = None, progress=None) -> dict:
    """Estimate M(pose) of ``plant_fmu`` from torque pulses; returns the estimate and the experiment's figures.

    ``pose``: joint angles (default: the plant's ``q0`` start values); ``pulse``: base amplitude per joint
    (N m; a number or n numbers; default 20 % of the effort limit, else 20).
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
    with Cosimulation(step) as sim:
        # the block first: in each macro step the plant then gets this step's torque (Gauss-Seidel order)
        sim.add_block("pulse", lambda t, _: list(torque), inputs=[], outputs=[f"tau[{i}]" for i in range(1, n + 1)])
        sim.add_fmu("plant", plant_fmu, values)
        for i in range(1, n + 1):
            sim.connect(f"pulse.tau[{i}]", f"plant.tau[{i}]")
        sim.initialize()
        rest = sim.get_state()
        pose_used = sim.get("plant", [f"q[{i}]" for i in range(1, n + 1)])
        total, done = n * len(MULTIPLES), 0
        for j in range(n):
            for m, amp in enumerate(amplitudes[j]):
                sim.set_state(rest)
                torque[:] = [0.0] * n
                torque[j] = amp
                sim.run(duration)
                responses[j, m] = sim.get("plant", [f"dq[{i}]" for i in range(1, n + 1)])
                done += 1
                if progress:
                    progress(done, total)
        sim.free_state(rest)
    est = inertia_from_pulses(amplitudes, responses, duration)
    return {"pose": pose_used, "pulse": base, "duration": duration, "step": step, **est}
