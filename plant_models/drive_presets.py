"""Drive presets of the plant FMUs: ``ideal`` (every imperfection off) and ``real`` (harmonic-drive joints).

Format.  Each plant FMU carries ``resources/drive_presets.json``::

    {"ideal": {}, "real": {"<FMU parameter name>": <number>, ...}}

a JSON object whose keys are preset names and whose values map FMU parameter
names (FMI structured names, 1-based, e.g. ``"gear_stiffness[2]"``) to numbers
(floats; ``Infinity`` never appears: a rigid joint is simply not listed).  A
preset lists only what differs from the FMU's start values: applying one is
setting those parameters before ``exitInitializationMode``, nothing else.  An
importer needs no code of this package: read the JSON from the FMU's
``resources/`` folder (or the zip) and set the values.  :data:`PRESETS` holds
the same dicts, :func:`presets_json` writes the file.

Where the ``real`` figures come from.  No vendor datasheet of the Elfin3's
drives is public, and this package was written without web access: the values
are typical orders of magnitude for harmonic-drive joints of this size from the
sources below, chosen from memory of those publications, not measured figures of
either arm.

================================  ==========================================  ==========================================
imperfection                      value (two_link / elfin3)                   source, and how it is used
================================  ==========================================  ==========================================
gear stiffness K (N m/rad)        2.0e4, 1.1e4 / 2.5e4, 2.5e4, 1.8e4,         Harmonic Drive CSF/CSG catalogue: the
                                  6.7e3, 3.0e3, 3.0e3                         torsional stiffness K1..K3 of sizes 14-25
                                                                              spans about 3e3 to 4e4 N m/rad (sizes
                                                                              14, 17, 20, 25 taken for wrist, forearm,
                                                                              elbow, shoulder)
gear damping D (N m s/rad)        10, 5 / 5.1, 5.0, 3.4, 0.76, 0.40, 0.087    about 5 % of critical damping of each
                                                                              joint's two-mass mode (Taghirad &
                                                                              Belanger 1998 identify light structural
                                                                              damping of the flexspline)
motor inertia J (kg m^2, link)    0.5, 0.3 / gear^2 rotor_inertia             two_link: a 100:1 gear on a servo rotor
                                  (0.153 and 0.051)                           of 3e-5 to 5e-5 kg m^2; elfin3: its data
                                                                              file's assumed rotor inertias
torque ripple                     A = 3, 2 / 2, 2, 2, 1, 0.34, 0.34 N m,      Tuttle & Seering 1996, Taghirad &
                                  order 2 x gear (200 / 202),                 Belanger 1998: harmonic drives ripple at
                                  phases 0, 0.7 / 0, 0.7, 1.4, 2.1, 2.8, 3.5  twice the wave-generator frequency;
                                                                              amplitude 1 % of the peak torque (a few %
                                                                              of a rated torque of about half of it)
friction (friction_law = 1)       Fs = 1.2-1.3 Fc, Fc = the plant's           Armstrong-Helouvry, Dupont & Canudas de
                                  Coulomb figure, vs = 0.02 rad/s,            Wit 1994 (Stribeck curve; static 10-50 %
                                  sigma2 = the plant's viscous figure,        above Coulomb; Stribeck velocities of
                                  eps = 1e-3 / 5e-3 rad/s,                    1e-3 to 1e-1 rad/s), Hess & Soom 1990
                                  tau_h = 5 ms                                (frictional memory: lags of a few ms)
encoder                           motor side (encoder_side = 1), noise        17-bit encoder per motor revolution (the
                                  sigma = one count, 2 pi / (2^17 gear):      Elfin3's data file: 131072 counts, gear
                                  4.8e-7 / 4.75e-7 rad; elfin3 also           101), so one count is 4.75e-7 rad at the
                                  quantised to the count                      link
latency                           1 communication step                        one EtherCAT cycle of 1 ms at the default
                                                                              1 ms step
integration                       max_substep 5e-5 (default) / 2.5e-4         resolves every mode: RK4 needs
                                                                              max_substep |lambda| <= 2 (checked at
                                                                              initialisation); the Elfin3's wrist mode
                                                                              is the stiffest (about 550 Hz)
================================  ==========================================  ==========================================

References: Harmonic Drive AG / LLC, "CSF & CSG Series component sets and housed
units" catalogue (torsional stiffness, engineering data; the K1, K2, K3 of
three torque ranges, measured with the wave generator locked).  H. D. Taghirad
and P. R. Belanger, "Modeling and parameter identification of harmonic drive
systems", J. Dyn. Syst. Meas. Control 120(3), 1998.  T. D. Tuttle and W. P.
Seering, "A nonlinear model of a harmonic drive gear transmission", IEEE Trans.
Robot. Autom. 12(3), 1996.  B. Armstrong-Helouvry, P. Dupont and C. Canudas de
Wit, "A survey of models, analysis tools and compensation methods for the
control of machines with friction", Automatica 30(7), 1994.  D. P. Hess and A.
Soom, "Friction at a lubricated line contact operating at oscillating sliding
velocities", J. Tribology 112(1), 1990.

Resonance.  The two-mass mode of joint i, ``f = sqrt(K (1/J + (M^-1)_ii)) / 2 pi``
at the FMUs' start pose, is 36 and 38 Hz on the two-link arm and 79, 81, 91,
140, 119, 551 Hz on the Elfin3 (its wrist links are light): above 15 Hz
everywhere, so a joint controller of a few Hz of bandwidth still controls the
arm.  The encoder is on the motor side under the ``real`` preset because that is
where the Elfin3's encoder is (its counts are per motor revolution) and because
a collocated measurement keeps the loop passive with respect to the gear
compliance: the link then deviates from the measurement by the gear's
deflection (score true tracking with the ``q_link`` outputs).  For a link-side
absolute encoder (19-bit: 1.2e-5 rad per count) set ``encoder_side = 0`` and
``encoder_noise`` about 3.5e-6 rad (one count / sqrt 12).
"""
from __future__ import annotations

import json
import math

__all__ = ["PRESETS", "presets_json", "preset_names", "FILE_NAME"]

#: Name of the presets file in the FMUs' resources/ folder.
FILE_NAME = "drive_presets.json"


def _per_joint(name: str, values) -> dict:
    return {f"{name}[{i + 1}]": float(v) for i, v in enumerate(values)}


def _count(gear: float, bits: int = 17) -> float:
    """One count of a ``bits``-bit encoder on the motor, in link radians."""
    return 2.0 * math.pi / (2 ** bits * gear)


def _real_two_link() -> dict:
    coulomb, viscous = (2.5, 2.5), (3.0, 3.0)
    return {"noise_seed": 1.0, "measurement_latency": 1.0, "encoder_side": 1.0, "friction_law": 1.0,
            **_per_joint("encoder_noise", (_count(100.0),) * 2),
            **_per_joint("ripple_amplitude", (3.0, 2.0)), **_per_joint("ripple_order", (200.0, 200.0)),
            **_per_joint("ripple_phase", (0.0, 0.7)),
            **_per_joint("gear_stiffness", (2.0e4, 1.1e4)), **_per_joint("gear_damping", (10.0, 5.0)),
            **_per_joint("motor_inertia", (0.5, 0.3)),
            **_per_joint("stribeck_static", (1.2 * c for c in coulomb)), **_per_joint("stribeck_coulomb", coulomb),
            **_per_joint("stribeck_velocity", (0.02, 0.02)), **_per_joint("stribeck_viscous", viscous),
            **_per_joint("stribeck_smoothing", (1e-3, 1e-3)), **_per_joint("friction_lag", (0.005, 0.005))}


def _real_elfin3() -> dict:
    coulomb = (2.5, 2.5, 2.0, 0.8, 0.8, 0.5)         # data/elfin3.json, not_from_vendor
    viscous = (2.0, 2.0, 1.5, 0.5, 0.5, 0.3)
    gear = 101.0
    return {"noise_seed": 1.0, "measurement_latency": 1.0, "encoder_side": 1.0, "friction_law": 1.0,
            "quantise_encoder": 1.0, "max_substep": 2.5e-4,
            **_per_joint("encoder_noise", (_count(gear),) * 6),
            **_per_joint("ripple_amplitude", (2.0, 2.0, 2.0, 1.0, 0.34, 0.34)),
            **_per_joint("ripple_order", (2.0 * gear,) * 6),
            **_per_joint("ripple_phase", (0.0, 0.7, 1.4, 2.1, 2.8, 3.5)),
            **_per_joint("gear_stiffness", (2.5e4, 2.5e4, 1.8e4, 6.7e3, 3.0e3, 3.0e3)),
            **_per_joint("gear_damping", (5.1, 5.0, 3.4, 0.76, 0.40, 0.087)),
            **_per_joint("stribeck_static", (1.3 * c for c in coulomb)), **_per_joint("stribeck_coulomb", coulomb),
            **_per_joint("stribeck_velocity", (0.02,) * 6), **_per_joint("stribeck_viscous", viscous),
            **_per_joint("stribeck_smoothing", (5e-3,) * 6), **_per_joint("friction_lag", (0.005,) * 6)}


#: plant name -> preset name -> {FMU parameter name: value}.
PRESETS = {"two_link": {"ideal": {}, "real": _real_two_link()},
           "elfin3": {"ideal": {}, "real": _real_elfin3()}}


def preset_names(plant: str) -> tuple[str, ...]:
    return tuple(PRESETS[plant])


#: What an arm without drive figures of its own carries (an arm from its URDF): the ideal preset only.
IDEAL_ONLY = {"ideal": {}}


def presets_json(plant: str | None) -> str:
    """The text of ``resources/drive_presets.json`` of the plant FMU ``plant`` (None: an arm without drive
    figures, :data:`IDEAL_ONLY`)."""
    if plant is None:
        presets = IDEAL_ONLY
    else:
        try:
            presets = PRESETS[plant]
        except KeyError:
            raise ValueError(f"unknown plant {plant!r}: choose from {sorted(PRESETS)}") from None
    return json.dumps(presets, indent=1, sort_keys=False, allow_nan=False) + "\n"
