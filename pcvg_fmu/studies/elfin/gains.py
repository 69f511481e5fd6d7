"""The gains of the three controllers for the simulated Elfin3: their fixed parts and where they come from.

The plant-derived figures (:func:`plant_inertia_b0`, :func:`nominal_friction_model`,
:func:`plant_torque_limits`), :data:`ELFIN_B0`, and :func:`elfin_controller_params`, the parameter sets of
every case of :mod:`pcvg_fmu.studies.elfin.cases`, read from ``pcvg_fmu/data/elfin3_gains.json``.

Fixed parts of every controller
-------------------------------
* b0 = 1 / M_ii at ``HOME_POSE`` without payload (:data:`ELFIN_B0`):
  M_ii = 0.506, 0.739, 0.366, 0.0644, 0.0583, 0.0513 kg m^2 (0.153 / 0.051 kg
  m^2 of it is the rotor inertia reflected through the gear).  Both ESO-based
  controllers use the same b0; the PID's gains are scaled by J_i = 1 / b0_i
  in the search.  (With 1/M_ii the eigenvalues of M^-1 diag(1/b0) over the
  cases' poses lie in 0.47-1.97: the decentralised design treats the 2-3
  coupling as part of the lumped disturbance.)
* Funnel of the paper's Table 3 (:data:`~.cases.ELFIN_FUNNEL`): mu0 = 0.025,
  mu_inf = 0.005 rad, l = 10 1/s, rho1 = rho2 = 1, on every joint; e(0) =
  0.0175 < 0.025 in Cases 1-2, 0 in Cases 3-5.  The same funnel scores every
  controller.
* Friction model of the PPC-VGFESO: 0.8 x the plant's true friction,
  g1..g6 = (s, a, b, c, k, d) of ``plant_models.elfin3.default_true_friction``
  (e.g. joint 2: 0.4, 150, 10, 2.0, 150, 1.6).  ADRC and PID have none.
* Torque limits: the plant's effort limits, 200, 200, 200, 104, 34, 34 N m.

The gains: pcvg tune
--------------------
``python -m pcvg_fmu.studies.elfin.retune`` (:mod:`pcvg_fmu.studies.elfin.retune`) ran ``pcvg tune``
(:func:`pcvg_fmu.tuning.tune`) once per controller on the native Elfin3 plant FMU: Case 1's trajectory and
start (1 degree off on joints 2 and 3), 4 s runs, admissible only if the funnel holds (PPC-VGFESO), nothing
saturates and nothing chatters, also with b0 x 0.7, b0 x 1.4 and the rated 3 kg payload; searched from the
paper's Section 4 gains, seeded (seed 0, budget 400: 378-396 evaluations, 23-28 s each on two cores).  One
set for all six joints (normalised by b0), the observer ramp omega0, tL included.  All three are admissible in
every scenario.  Objective (RMS e of the worst moving joint after t_s = 0.3 s, nominal): PPC-VGFESO 2.25e-6,
ADRC 4.77e-5, PID 9.25e-5 rad.  The search's coordinate search of earlier versions (about 2 CPU minutes,
hand-built grids) gave 1.52e-6, 1.88e-5, 9.77e-5 rad on a similar objective, and its PPC-VGFESO set failed
b0 x 0.7.  Without Case 1's initial error in the tuning runs the PID came out ten times stiffer (ki 1.4e7
N m/(rad s) on joint 2) and wound up to instability on the study's 1 degree start: the start-up belongs in
the tuning scenario.

Measured on this plant (``pcvg reproduce elfin-joint`` and ``elfin-cartesian``, through the FMUs).  Joints 2
and 3: max |e| over 0.5-3 s and RMS e over 1-6 s (rad; the Cartesian cases' RMS window ends with the run),
share of samples inside the funnel; max |tau| over joints 2-3 (N m); Me / Ae (mm):

====  ==========  =================  =================  ===========  =====  ================
case  controller  joint 2 max, RMS   joint 3 max, RMS   inside 2/3   |tau|  Me / Ae (mm)
====  ==========  =================  =================  ===========  =====  ================
1     PPC-VGFESO  1.2e-05, 1.7e-06     1.9e-05, 2.5e-06     100 / 100    139  
1     ADRC        2.3e-04, 3.4e-05     3.4e-04, 5.3e-05     100 / 100    126  
1     PID         3.6e-04, 6.5e-05     5.4e-04, 1.0e-04     100 / 100    137  
2     PPC-VGFESO  2.5e-05, 3.9e-06     3.9e-05, 5.3e-06     100 / 100    139  
2     ADRC        3.1e-04, 6.0e-05     4.3e-04, 9.2e-05     100 / 100    124  
2     PID         4.0e-04, 1.0e-04     6.2e-04, 1.6e-04     100 / 100    137  
3     PPC-VGFESO  4.3e-06, 1.4e-06     6.7e-06, 1.7e-06     100 / 100     16  0.0026 / 0.00057
3     ADRC        1.0e-04, 2.2e-05     1.7e-04, 3.5e-05     100 / 100     14  0.084 / 0.0085
3     PID         1.9e-04, 4.1e-05     2.8e-04, 6.3e-05     100 / 100     14  0.16 / 0.016
4     PPC-VGFESO  5.9e-06, 2.2e-06     7.7e-06, 2.7e-06     100 / 100     16  0.0035 / 0.00088
4     ADRC        1.4e-04, 2.8e-05     2.0e-04, 4.3e-05     100 / 100     15  0.1 / 0.012
4     PID         2.1e-04, 5.0e-05     3.1e-04, 7.2e-05     100 / 100     15  0.17 / 0.022
5     PPC-VGFESO  6.0e-06, 2.2e-06     8.4e-06, 2.6e-06     100 / 100     23  0.0042 / 0.00099
5     ADRC        1.4e-04, 2.8e-05     2.0e-04, 4.4e-05     100 / 100     20  0.11 / 0.013
5     PID         2.2e-04, 5.2e-05     3.3e-04, 7.4e-05     100 / 100     19  0.18 / 0.027
====  ==========  =================  =================  ===========  =====  ================

* Every controller stays inside the funnel on every sample of every joint in every case, and none saturates.
* Cartesian ordering PPC-VGFESO < ADRC < PID holds for Me and Ae in Cases 3, 4 and 5.  PPC-VGFESO / PID:
  Me 0.016, 0.021, 0.024 (paper 0.39, 0.50, 0.59); Ae 0.035, 0.040, 0.037 (paper 0.31, 0.29, 0.31).  The
  ranking is the paper's; the ratios and the absolute errors are not: the simulated arm has no sensor noise
  beyond quantisation, no joint compliance, torque ripple or delay, and the PPC-VGFESO's friction model has
  exactly the shape of the true friction, so all three controllers track far better than on the robot and
  the model-based one gains the most.
"""
from __future__ import annotations

from typing import Sequence

from ...core.friction import FrictionModel
from .cases import HOME_POSE, N_JOINTS

__all__ = ["ELFIN_B0", "GAINS_FILE", "GAINS_FILES", "gains_file", "elfin_controller_params", "tuned_values",
           "find_gains_file", "gains_variant", "plant_inertia_b0", "nominal_friction_model",
           "plant_torque_limits"]


# ----------------------------------------------------------------- plant-derived constants
def plant_inertia_b0(payload_mass: float = 0.0, pose: Sequence[float] = HOME_POSE) -> tuple:
    """1 / M_ii of the plant at ``pose`` (reflected rotor inertia included), per joint (1/(kg m^2))."""
    from plant_models.elfin3 import Elfin3Arm, Elfin3Params

    arm = Elfin3Arm(Elfin3Params.from_json(payload_mass=payload_mass), q0=pose)
    m = arm.mass_matrix(arm.q)
    return tuple(1.0 / m[i][i] for i in range(N_JOINTS))


#: The controller's friction model is this fraction of the true friction (as in Section 4).
NOMINAL_FRICTION_SCALE = 0.8


def nominal_friction_model(scale: float = NOMINAL_FRICTION_SCALE) -> FrictionModel:
    """The PPC-VGFESO's friction model (10): ``scale`` x the plant's true friction.

    The plant's law ``s (tanh(a v) - tanh(b v)) + c tanh(k v) + d v`` is eq. (10)
    with g1..g6 = (s, a, b, c, k, d); the amplitudes g1, g4, g6 are scaled.
    """
    from plant_models.elfin3 import Elfin3Params

    return FrictionModel([f.as_tuple() for f in Elfin3Params.from_json().friction]).scaled(scale)


def plant_torque_limits() -> tuple:
    """The plant's effort limits (N m), the controllers' torque limits."""
    from plant_models.elfin3 import Elfin3Params

    return tuple(Elfin3Params.from_json().effort_limit)


# ----------------------------------------------------------------- the gains
# The stored gains themselves are data of the library (pcvg_fmu.gains: the FMUs' start values come from them);
# the study re-exports them here, beside the story of how they were found.
from ...gains import (ELFIN_B0, GAINS_FILE, GAINS_FILES, elfin_controller_params, find_gains_file,  # noqa: E402,F401
                      gains_file, gains_variant, tuned_values)
