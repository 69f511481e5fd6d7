"""The six-joint Elfin3 experiments of the paper's Section 5 (Cases 1-5).

Modules
-------
* :mod:`~pcvg_fmu.studies.elfin.cases`: the case table (:class:`ElfinCase`,
  :data:`ELFIN_CASES`, :func:`elfin_case`), the home pose, the funnel and the
  paper's Table 4;
* :mod:`~pcvg_fmu.studies.elfin.references`: the reference wrappers of the
  cases (:class:`ShiftedReference`, :class:`DelayedReference`);
* :mod:`~pcvg_fmu.studies.elfin.gains`: the fixed parts and the gains of the
  three controllers (:func:`elfin_controller_params`), read from the file that
  :mod:`~pcvg_fmu.studies.elfin.retune` (pcvg tune on Case 1) writes;
* :mod:`~pcvg_fmu.studies.elfin.loop`: the pure-Python closed loop of a case
  (:func:`run_case_python`, :func:`run_cases_python`);
* :mod:`~pcvg_fmu.studies.elfin.scoring`: funnel metrics and Me / Ae of a case
  (:func:`score_case`);
* :mod:`~pcvg_fmu.studies.elfin.retune`: the gains derived with pcvg tune (not
  imported here);
* :mod:`~pcvg_fmu.studies.elfin.study`: ``pcvg reproduce elfin-joint |
  elfin-cartesian``, the cases co-simulated through FMUs (not imported here).
"""
from .cases import (
    CONTROLLER_ORDER, ELFIN_CASES, ELFIN_FUNNEL, HOME_POSE, N_JOINTS, PAPER_TABLE4_MM, ElfinCase, elfin_case,
)
from .references import DelayedReference, ShiftedReference
from .gains import (
    ELFIN_B0, elfin_controller_params, nominal_friction_model, plant_inertia_b0, plant_torque_limits, tuned_values,
)
from .loop import run_case_python, run_cases_python
from .scoring import score_case

__all__ = [
    "N_JOINTS", "HOME_POSE", "CONTROLLER_ORDER", "ELFIN_FUNNEL", "ELFIN_B0", "PAPER_TABLE4_MM",
    "ElfinCase", "ELFIN_CASES", "elfin_case", "ShiftedReference", "DelayedReference",
    "elfin_controller_params", "tuned_values", "plant_inertia_b0", "nominal_friction_model", "plant_torque_limits",
    "run_case_python", "run_cases_python", "score_case",
]
