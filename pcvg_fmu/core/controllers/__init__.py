"""The joint controllers: one module per law, and the registry that lists them.

>>> from pcvg_fmu.core.controllers import make_controller, default_params
>>> ctrl = make_controller("ppc_vgfeso", default_params("ppc_vgfeso", 2))
>>> len(ctrl.step(0.0, [0.5, 0.5], [0.5, 0.5], [0.0, 0.0], [0.0, 0.0]))
2
"""
from .adrc import ADRC
from .base import Controller
from .pid import PID
from .ppc_vgfeso import PPCVGFESO, PPCVGFESOAS
from .registry import (BUILD_ORDER, INPUTS, KIND_ORDER, KINDS, PARAMETERS, ControllerKind, Signal, default_params, get_kind,
                       make_controller, params_from_flat, parameter_info)

__all__ = ["Controller", "PPCVGFESO", "PPCVGFESOAS", "ADRC", "PID", "ControllerKind", "Signal", "KINDS", "KIND_ORDER",
           "BUILD_ORDER", "INPUTS",
           "PARAMETERS", "get_kind", "make_controller", "default_params", "params_from_flat", "parameter_info"]
