"""Reference wrappers of the Elfin3 cases (a constant joint offset, a delayed start): library classes of
:mod:`pcvg_fmu.references.trajectories`, named here for the study's readers."""
from __future__ import annotations

from ...references.trajectories import DelayedReference, ShiftedReference

__all__ = ["ShiftedReference", "DelayedReference"]
