"""The six-joint Elfin3 experiments of the paper's Section 5 (Cases 1-5).

Modules
-------
* :mod:`~pcvg_fmu.studies.elfin.cases`: the case table (:class:`ElfinCase`,
  :data:`ELFIN_CASES`, :func:`elfin_case`), the home pose, the funnel and the
  paper's Table 4;
* :mod:`~pcvg_fmu.studies.elfin.references`: the reference wrappers of the
  cases (:class:`ShiftedReference`, :class:`DelayedReference`);
* :mod:`~pcvg_fmu.studies.elfin.gains`: the fixed parts and the tuned gains of
  the three controllers (:func:`elfin_controller_params`), and how they were
  found;
* :mod:`~pcvg_fmu.studies.elfin.loop`: the pure-Python closed loop of a case
  (:func:`run_case_python`, :func:`run_cases_python`);
* :mod:`~pcvg_fmu.studies.elfin.scoring`: funnel metrics and Me / Ae of a case
  (:func:`score_case`) and the admissibility of a tuning candidate
  (:func:`evaluate_on_case1`);
* :mod:`~pcvg_fmu.studies.elfin.tuning`: the coordinate search that chose the
  gains (:func:`tune_on_case1`, :data:`TUNING_SPACES`);
* :mod:`~pcvg_fmu.studies.elfin.study`: ``pcvg reproduce elfin-joint |
  elfin-cartesian``, the cases co-simulated through FMUs (not imported here).
"""
from .cases import (
    CONTROLLER_ORDER, ELFIN_CASES, ELFIN_FUNNEL, HOME_POSE, N_JOINTS, PAPER_TABLE4_MM, ElfinCase, elfin_case,
)
from .references import DelayedReference, ShiftedReference
from .gains import (
    ADRC_GAINS, ELFIN_B0, PID_GAINS, PPC_GAINS, adrc_params_from_gains, elfin_controller_params,
    nominal_friction_model, pid_params_from_gains, plant_inertia_b0, plant_torque_limits, ppc_params_from_gains,
)
from .loop import run_case_python, run_cases_python
from .scoring import evaluate_on_case1, score_case
from .tuning import TUNING_SPACES, SearchSpace, tune_on_case1

__all__ = [
    "N_JOINTS", "HOME_POSE", "CONTROLLER_ORDER", "ELFIN_FUNNEL", "ELFIN_B0", "PAPER_TABLE4_MM",
    "PPC_GAINS", "ADRC_GAINS", "PID_GAINS", "TUNING_SPACES",
    "ElfinCase", "ELFIN_CASES", "elfin_case", "ShiftedReference", "DelayedReference",
    "elfin_controller_params", "ppc_params_from_gains", "adrc_params_from_gains", "pid_params_from_gains",
    "plant_inertia_b0", "nominal_friction_model", "plant_torque_limits",
    "run_case_python", "run_cases_python", "score_case", "evaluate_on_case1", "tune_on_case1", "SearchSpace",
]
