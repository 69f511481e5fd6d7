"""The six-joint Han's Robot Elfin3 arm, a rigid-body plant for co-simulation.

* :mod:`.params`: the data file (``plant_models/data/elfin3.json``), the
  constants, :class:`Elfin3Params` and its validation;
* :mod:`.kernels`: pure kinematic and dynamic kernels (rotations, CRBA, RNEA,
  Cholesky solve) on plain floats;
* :mod:`.arm`: :class:`Elfin3Arm`, the state and the fixed-step ``step``.

This file only re-exports the public names for users of the package; the
modules import each other directly (the FMU bundles do not carry this file).
"""
from .arm import STATE_KEYS, Elfin3Arm
from .kernels import rpy_matrix
from .params import (DATA_FILE, DEFAULT_MAX_SUBSTEP, GRAVITY, INERTIA_KEYS, N_JOINTS, TRUE_FRICTION_RATE,
                     TRUE_STICTION_RATIO, TRUE_STRIBECK_SLOW_RATE, Elfin3Params, default_true_friction,
                     snap_quarter_turn)

__all__ = [
    "N_JOINTS",
    "GRAVITY",
    "DATA_FILE",
    "DEFAULT_MAX_SUBSTEP",
    "TRUE_STICTION_RATIO",
    "TRUE_FRICTION_RATE",
    "TRUE_STRIBECK_SLOW_RATE",
    "Elfin3Params",
    "Elfin3Arm",
    "default_true_friction",
    "rpy_matrix",
    "snap_quarter_turn",
    "INERTIA_KEYS",
    "STATE_KEYS",
]
