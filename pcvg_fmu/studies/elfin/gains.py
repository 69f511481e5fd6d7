"""The gains of the three controllers for the simulated Elfin3, their fixed parts and how they were found.

The plant-derived figures (:func:`plant_inertia_b0`, :func:`nominal_friction_model`,
:func:`plant_torque_limits`), the builders that fill the fixed parts in
(:func:`ppc_params_from_gains`, :func:`adrc_params_from_gains`,
:func:`pid_params_from_gains`), the chosen gains (:data:`PPC_GAINS`,
:data:`ADRC_GAINS`, :data:`PID_GAINS`) and :func:`elfin_controller_params`,
the parameter sets of every case of :mod:`pcvg_fmu.studies.elfin.cases`.

Fixed parts of every controller
-------------------------------
* b0 = 1 / M_ii at ``HOME_POSE`` without payload (:data:`ELFIN_B0`):
  M_ii = 0.506, 0.739, 0.366, 0.0644, 0.0583, 0.0513 kg m^2 (0.153 / 0.051 kg
  m^2 of it is the rotor inertia reflected through the gear).  Both ESO-based
  controllers use the same b0; the PID's gains are scaled by J_i = 1 / b0_i.
  (With 1/M_ii the eigenvalues of M^-1 diag(1/b0) over the cases' poses lie
  in 0.47-1.97: the decentralised design treats the 2-3 coupling as part of
  the lumped disturbance.)
* Funnel of the paper's Table 3 (:data:`ELFIN_FUNNEL`): mu0 = 0.025,
  mu_inf = 0.005 rad, l = 10 1/s, rho1 = rho2 = 1, on every joint; e(0) =
  0.0175 < 0.025 in Cases 1-2, 0 in Cases 3-5.  The same funnel scores every
  controller.
* Friction model of the PPC-VGFESO: 0.8 x the plant's true friction,
  g1..g6 = (s, a, b, c, k, d) of ``plant_models.elfin3.default_true_friction``
  (e.g. joint 2: 0.4, 150, 10, 2.0, 150, 1.6).  ADRC and PID have none.
* Observer ramp (14), PPC-VGFESO and ADRC alike, as the paper does "for
  safety": omega0 = 0, tL = 0.3 s (Table 3).
* Torque limits: the plant's effort limits, 200, 200, 200, 104, 34, 34 N m.

The gains and how they were found
---------------------------------
:func:`pcvg_fmu.studies.elfin.tuning.tune_on_case1` (coordinate search, about 2 CPU minutes in one process)
tuned each controller on Case 1's trajectory and nothing else:

* objective: RMS of the tracking error of joints 2 and 3 over [1, 4] s of a
  4 s run of Case 1 (the project's RMS window starts at 1 s; the start-up is
  judged by the constraints);
* admissible: no torque saturation on any joint over the whole run (start-up
  included) and no oscillation (RMS of the sample-to-sample torque change
  <= 1e-3 of the limit after 0.5 s: a sound loop has ~2e-4, an unstable one
  0.1-1.5), both without load and, as a robustness check, with the Elfin3's
  rated 3 kg payload on the same trajectory;
* search: from a seed, each gain in turn over its grid (the others held), the
  best admissible candidate replaces the incumbent if it is at least 1 %
  better; passes until one changes nothing.  Grids (``tuning.TUNING_SPACES``):

  - PPC-VGFESO: k1 in {2.5e-3, 5e-3, 1e-2, 2e-2, 3e-2, 4e-2}, k2 in
    {25, 50, 100, 150, 200, 300, 400}, omegaT in {200, 300, 400, 500, 600, 800},
    R in {2e3, 2e4, 2e5};
  - ADRC (kp = wc^2, kv = 2 zeta wc): wc in {50, 75, 100, 150, 200, 250, 300},
    zeta in {0.7, 1, 1.4}, omegaT in {200, ..., 800} as above;
  - PID (kp = 3 J w^2, kd = 3 J w kd_factor, ki = J w^3 ki_factor: a triple
    pole at -w for factors 1): w in {30, 40, 50, 60, 70, 80}, kd_factor in
    {0.25, 0.5, 1, 2, 3}, ki_factor in {0.25, 0.5, 1, 2, 4}.

Result (the constants :data:`PPC_GAINS`, :data:`ADRC_GAINS`, :data:`PID_GAINS`):

* PPC-VGFESO (:data:`PPC_GAINS`): k1 = 0.01, k2 = 200, omegaT = 500 rad/s,
  R = 2e4 on every joint (+ the fixed parts above).  Linearised at mu_inf
  (z r ~ e / mu_inf^2 = 4e4 e) the error loop is
  s^2 + (k1 / mu_inf^2 + k2) s + (1 + k1 k2) / mu_inf^2 = s^2 + 600 s + 1.2e5:
  poles at -300 +- 173i rad/s.
* ADRC (:data:`ADRC_GAINS`): wc = 150 rad/s, zeta = 1, i.e. kp = 22500,
  kv = 300 on every joint; omegaT = 600 rad/s.
* PID (:data:`PID_GAINS`): w = 70 rad/s, kd_factor = 0.5, ki_factor = 1:
  kp = 7432, 10857, 5381, 947, 858, 754 N m/rad; ki = 1.734e5, 2.533e5,
  1.255e5, 2.21e4, 2.00e4, 1.76e4 N m/(rad s); kd = 53.1, 77.5, 38.4, 6.77,
  6.13, 5.38 N m s/rad (joints 1-6).

Case 1 objective (RMS e of joints 2-3 over [1, 4] s): PPC-VGFESO 1.52e-6 rad,
ADRC 1.88e-5 rad, PID 9.77e-5 rad (34, 29 and 23 runs; 49, 41 and 30 s).
What bounds each: the PPC-VGFESO by torque chatter from the quantised encoder
(k1 = 0.02 at k2 = 100: roughness 2.3e-3; k2 = 300: 2.9e-3 and saturated)
and by instability (omegaT = 600; k1 = 0.02 at k2 = 200); the ADRC by chatter
(wc = 300 at omegaT = 400) and instability (wc = 200 at omegaT = 600;
omegaT = 800); the PID by the start-up torque (w = 80 saturates joint 2 on
the 1 deg initial error; the chosen gains use 194 of 200 N m there), by
chatter (kd_factor = 3) and by instability (ki_factor = 4).  Without the
quantised encoder the PPC-VGFESO search would end at k1 = 0.02, k2 = 100,
omegaT = 400.  Each chosen gain lies inside its grid.

Measured on this plant (pure Python at 1 kHz: :func:`pcvg_fmu.studies.elfin.loop.run_cases_python`, then
:func:`pcvg_fmu.studies.elfin.scoring.score_case`).  Joints 2 and 3: max |e| over 0.5-3 s and RMS e over 1-10 s (rad), share
of samples inside the funnel; max |tau| over joints 2-3 (N m); Me / Ae (mm):

====  ==========  =================  =================  ===========  =====  ================
case  controller  joint 2 max, RMS   joint 3 max, RMS   inside 2/3   |tau|  Me / Ae (mm)
====  ==========  =================  =================  ===========  =====  ================
1     PPC-VGFESO  9.0e-6, 1.2e-6     1.4e-5, 1.8e-6     100 / 100 %  171
1     ADRC        1.0e-4, 1.5e-5     1.5e-4, 2.2e-5     99.0 / 97.9  36
1     PID         4.2e-4, 7.5e-5     6.1e-4, 1.2e-4     100 / 100    194
2     PPC-VGFESO  1.8e-5, 3.1e-6     2.6e-5, 4.0e-6     100 / 100 %  171
2     ADRC        1.5e-4, 3.1e-5     2.1e-4, 4.3e-5     98.8 / 97.7  57
2     PID         5.4e-4, 1.3e-4     7.4e-4, 1.8e-4     100 / 100    194
3     PPC-VGFESO  3.3e-6, 1.2e-6     5.1e-6, 1.4e-6     100 / 100    16     0.0018 / 0.00046
3     ADRC        4.8e-5, 1.1e-5     7.1e-5, 1.6e-5     98.6 / 98.4  31     0.0285 / 0.0046
3     PID         2.2e-4, 5.1e-5     3.4e-4, 7.4e-5     100 / 100    14     0.156 / 0.0203
4     PPC-VGFESO  5.1e-6, 1.9e-6     6.0e-6, 2.2e-6     100 / 100    16     0.0024 / 0.00072
4     ADRC        5.6e-5, 1.7e-5     8.8e-5, 2.3e-5     98.3 / 98.1  31     0.0376 / 0.0069
4     PID         2.6e-4, 6.7e-5     3.8e-4, 9.0e-5     100 / 100    15     0.162 / 0.0291
5     PPC-VGFESO  5.1e-6, 1.9e-6     6.3e-6, 2.2e-6     100 / 100    21     0.0029 / 0.00076
5     ADRC        5.7e-5, 1.8e-5     9.2e-5, 2.3e-5     97.9 / 97.7  48     0.0405 / 0.0070
5     PID         2.6e-4, 7.0e-5     3.9e-4, 9.2e-5     100 / 100    19     0.174 / 0.0368
====  ==========  =================  =================  ===========  =====  ================

* The PPC-VGFESO stays inside its funnel on 100 % of the samples of every
  joint in every case and never saturates (its largest torque, 171 N m on
  joint 2, is the start-up of Cases 1-2 removing the 1 deg initial error).
  The ADRC leaves the funnel only during start-up: while its observer gain
  ramps up (tL = 0.3 s) nothing holds the arm against gravity, which sags by
  up to 0.044 rad; after that it stays inside.  The PID stays inside.
* Cartesian ordering PPC-VGFESO < ADRC < PID holds for Me and Ae in Cases
  3, 4 and 5.  PPC-VGFESO / PID: Me 0.011, 0.015, 0.016 (paper 0.39, 0.50,
  0.59); Ae 0.023, 0.025, 0.021 (paper 0.31, 0.29, 0.31).  The ranking is
  the paper's; the ratios and the absolute errors are not: the simulated arm
  has no sensor noise beyond quantisation, no joint compliance, torque
  ripple or delay, and the PPC-VGFESO's friction model has exactly the
  shape of the true friction, so all three controllers track far better
  than on the robot (Me 8-10x smaller than Table 4 for the PID, 36-38x
  for the ADRC, 290-350x for the PPC-VGFESO), and the model-based one
  gains the most.
* The joint maxima of Cases 3-5 (not in the table: 5-9e-3 rad PPC-VGFESO,
  2-4e-2 rad ADRC, 0.8-1.8e-3 rad PID) are start-up sag during the lead-in,
  outside the Me / Ae window.
* Without encoder quantisation the fixed gains give the same figures within
  3 %.
* Cost: about 2 s of CPU per controller and case (6 s of simulated time),
  32 s for all fifteen runs.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from ...core.friction import FrictionModel
from ...core.params import ADRCParams, PAPER_SAMPLE_PERIOD, PIDParams, PPCParams
from .cases import ELFIN_FUNNEL, HOME_POSE, N_JOINTS

__all__ = [
    "ELFIN_B0", "PPC_GAINS", "ADRC_GAINS", "PID_GAINS",
    "elfin_controller_params", "ppc_params_from_gains", "adrc_params_from_gains", "pid_params_from_gains",
    "plant_inertia_b0", "nominal_friction_model", "plant_torque_limits",
]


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


# ----------------------------------------------------------------- parameter builders
#: Observer ramp (14) of both ESO-based controllers, the paper's Table 3.
OBSERVER_OMEGA0 = 0.0
OBSERVER_RAMP_TIME = 0.3
#: b0 = 1 / M_ii at HOME_POSE without payload (1/(kg m^2)), 4 significant digits
#: of :func:`plant_inertia_b0`.
ELFIN_B0 = (1.978, 1.354, 2.732, 15.52, 17.14, 19.51)


def ppc_params_from_gains(k1, k2, omegaT, R, sample_period: float = PAPER_SAMPLE_PERIOD) -> PPCParams:
    """PPC-VGFESO for the Elfin3: the gains given, the fixed parts (funnel, b0, friction, ramp, limits) filled in."""
    return PPCParams(n_joints=N_JOINTS, **ELFIN_FUNNEL, k1=k1, k2=k2, omegaT=omegaT, b0=ELFIN_B0, R=R,
                     omega0=OBSERVER_OMEGA0, tL=OBSERVER_RAMP_TIME, friction=nominal_friction_model(),
                     torque_limit=plant_torque_limits(), sample_period=sample_period, observer_start=1.0)


def adrc_params_from_gains(wc, zeta, omegaT, sample_period: float = PAPER_SAMPLE_PERIOD) -> ADRCParams:
    """ADRC with kp = wc^2, kv = 2 zeta wc (bandwidth parametrisation), the PPC's b0 and observer ramp."""
    wc = np.broadcast_to(np.asarray(wc, dtype=float), (N_JOINTS,))
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), (N_JOINTS,))
    return ADRCParams(n_joints=N_JOINTS, kp=tuple((wc * wc).tolist()), kv=tuple((2.0 * zeta * wc).tolist()),
                      b0=ELFIN_B0, omegaT=omegaT, omega0=OBSERVER_OMEGA0, tL=OBSERVER_RAMP_TIME,
                      torque_limit=plant_torque_limits(), sample_period=sample_period, observer_start=1.0)


def pid_params_from_gains(w, kd_factor=1.0, ki_factor=1.0, sample_period: float = PAPER_SAMPLE_PERIOD) -> PIDParams:
    """PID scaled by each joint's inertia J_i = 1 / b0_i.

    kp = 3 J w^2, kd = 3 J w kd_factor, ki = J w^3 ki_factor; with both factors
    1 the nominal loop ``J s^3 + kd s^2 + kp s + ki`` has a triple pole at -w.
    """
    inertia = 1.0 / np.asarray(ELFIN_B0)
    return PIDParams(n_joints=N_JOINTS, kp=tuple((3.0 * inertia * w * w).tolist()),
                     ki=tuple((inertia * w ** 3 * ki_factor).tolist()),
                     kd=tuple((3.0 * inertia * w * kd_factor).tolist()), torque_limit=plant_torque_limits(),
                     sample_period=sample_period)


#: The chosen gains (found by :func:`tune_on_case1`; see the module docstring).
PPC_GAINS = {"k1": 0.01, "k2": 200.0, "omegaT": 500.0, "R": 2e4}
ADRC_GAINS = {"wc": 150.0, "zeta": 1.0, "omegaT": 600.0}
PID_GAINS = {"w": 70.0, "kd_factor": 0.5, "ki_factor": 1.0}


def elfin_controller_params(sample_period: float = PAPER_SAMPLE_PERIOD) -> dict:
    """The fixed gains of every Elfin3 case: ``{"ppc_vgfeso": PPCParams, "adrc": ADRCParams, "pid": PIDParams}``.

    Parameters
    ----------
    sample_period : float
        Control period (s).

    Returns
    -------
    dict
        Six-joint parameter sets (see the module docstring for the values and
        how they were chosen).  ``pcvg_fmu.core.params.flat_params`` turns each into
        FMU start values.
    """
    return {"ppc_vgfeso": ppc_params_from_gains(**PPC_GAINS, sample_period=sample_period),
            "adrc": adrc_params_from_gains(**ADRC_GAINS, sample_period=sample_period),
            "pid": pid_params_from_gains(**PID_GAINS, sample_period=sample_period)}
