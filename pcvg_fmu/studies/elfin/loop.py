"""Pure-Python closed loop of an Elfin3 case: a controller of :mod:`pcvg_fmu.core.controllers` on the plant.

:func:`run_case_python` runs one controller on one case of
:mod:`pcvg_fmu.studies.elfin.cases` (default gains:
:func:`pcvg_fmu.studies.elfin.gains.elfin_controller_params`), the controller
seeing joint angles from the home pose; :func:`run_cases_python` runs a table
of them.
"""
from __future__ import annotations

import numpy as np

from ...core.controllers import make_controller
from ...references.kinematics import forward_kinematics
from ...simulation import ClosedLoopResult, run_closed_loop, with_columns
from .cases import CONTROLLER_ORDER, ElfinCase, elfin_case
from .gains import elfin_controller_params

__all__ = ["run_case_python", "run_cases_python"]


# ----------------------------------------------------------------- closed loop
class _ControllerFrame:
    """The plant as a controller sees it: measured joint angles minus ``offset``.

    ``run_closed_loop`` reads ``q`` once per sample; each read also logs the
    arm's true angles (``true_q``) for the tool point.
    """

    def __init__(self, arm, offset):
        self.arm = arm
        self.offset = tuple(offset)
        self.true_q = []

    @property
    def q(self):
        self.true_q.append(self.arm.q)
        return [a - b for a, b in zip(self.arm.measured_q(), self.offset)]

    @property
    def dq(self):
        return self.arm.dq

    def step(self, tau, dt):
        self.arm.step(tau, dt)


#: Result columns holding joint positions (returned in absolute angles).
_POSITION_COLUMNS = ("q", "q_ref", "x1_hat")


def run_case_python(case: ElfinCase, controller_name: str, params=None, progress=None,
                    duration: float | None = None) -> ClosedLoopResult:
    """Pure-Python closed loop of one controller on the Elfin3 plant of ``case``.

    Parameters
    ----------
    case : ElfinCase
    controller_name : str
        ``"ppc_vgfeso"``, ``"adrc"`` or ``"pid"``.
    params : PPCParams, ADRCParams or PIDParams, optional
        Default: :func:`elfin_controller_params` at the case's sample period.
    progress : callable, optional
        Progress-bar factory of :func:`pcvg_fmu.simulation.run_closed_loop`.
    duration : float, optional
        Run length (s), default ``case.duration``.

    Returns
    -------
    ClosedLoopResult
        The columns of :func:`pcvg_fmu.simulation.run_closed_loop`, with
        ``q`` (as measured), ``q_ref`` and ``x1_hat`` in absolute angles; for
        Cartesian cases also the tool point ``x, y, z`` (forward kinematics of
        the true angles) and the desired point ``x_d, y_d, z_d`` (m).
        ``meta`` holds the case number, payload and the controllers' joint offset.
    """
    if params is None:
        params = elfin_controller_params(case.sample_period)[controller_name]
    controller = make_controller(controller_name, params)
    plant = _ControllerFrame(case.make_plant(), case.joint_offset)
    duration = case.duration if duration is None else float(duration)
    res = run_closed_loop(controller, plant, case.controller_reference(), duration, progress=progress,
                          label=f"elfin case {case.number} {controller_name}")
    data = res.data.copy()
    for base in _POSITION_COLUMNS:
        if f"{base}[1]" in data.dtype.names:
            for j, off in enumerate(case.joint_offset):
                data[f"{base}[{j + 1}]"] += off
    meta = dict(res.meta, engine="python", case=case.number, payload_mass=case.payload_mass,
                joint_offset=list(case.joint_offset))
    res = ClosedLoopResult(data, res.controller, res.n_joints, res.sample_period, meta)
    if case.cartesian:
        p = forward_kinematics(np.asarray(plant.true_q))
        p_d = case.desired_points(res.data["time"])
        res = with_columns(res, {"x": p[:, 0], "y": p[:, 1], "z": p[:, 2],
                                 "x_d": p_d[:, 0], "y_d": p_d[:, 1], "z_d": p_d[:, 2]})
    return res


def run_cases_python(numbers=(1, 2, 3, 4, 5), controllers=CONTROLLER_ORDER, params=None, progress=None) -> dict:
    """``{case number: {controller: ClosedLoopResult}}`` with the fixed gains (or ``params``)."""
    params = params or elfin_controller_params()
    return {n: {name: run_case_python(elfin_case(n), name, params[name], progress) for name in controllers}
            for n in numbers}
