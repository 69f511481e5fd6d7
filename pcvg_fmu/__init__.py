"""pcvg-fmu: the PPC-VGFESO manipulator controller (Chen et al., Symmetry 2024, 16, 423) as FMI components.

The numerical core is importable without pythonfmu or fmpy::

    from pcvg_fmu import PPCVGFESO, paper_ppc_params
    ctrl = PPCVGFESO(paper_ppc_params())
    tau = ctrl.step(0.0, q=[0.5, 0.5], q_ref=[0.0, 0.0], dq_ref=[0.0, 0.0], ddq_ref=[0.0, 0.0])

FMU building (:mod:`pcvg_fmu.fmi.build`), co-simulation (:mod:`pcvg_fmu.fmi.master`),
the paper's studies (:mod:`pcvg_fmu.studies.paper_2link`, :mod:`pcvg_fmu.studies.elfin.study`) and friction
identification (:mod:`pcvg_fmu.identification`) import their heavier dependencies when used.
"""
from .core.controllers import ADRC, PID, PPCVGFESO, make_controller
from .core.friction import FrictionModel
from .core.observer import ExtendedStateObserver
from .core.params import (ADRCParams, ObserverParams, ParameterError, PIDParams, PPCParams, paper_adrc_params,
                     paper_pid_params, paper_ppc_params)

__version__ = "0.1.0"

__all__ = ["PPCVGFESO", "ADRC", "PID", "make_controller", "FrictionModel", "ExtendedStateObserver",
           "PPCParams", "ADRCParams", "PIDParams", "ObserverParams", "ParameterError",
           "paper_ppc_params", "paper_adrc_params", "paper_pid_params", "__version__"]
