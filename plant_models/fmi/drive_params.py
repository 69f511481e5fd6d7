"""The drive-imperfection parameters of the plant FMUs (:mod:`plant_models.drive`): names, units, descriptions.

Both plant slaves register these after their own variables (so the value
references of the older variables do not move), read them back into a
:class:`~plant_models.drive.DriveParams` with :func:`drive_from`, and take their
defaults (every imperfection off) from the plant's own default
:class:`~plant_models.drive.DriveParams` with :func:`drive_values`.
The ranges are those of :mod:`.limits`.
"""
from __future__ import annotations

from ..drive import DriveParams

__all__ = ["DRIVE_SCALARS", "DRIVE_PER_JOINT", "drive_parameters", "drive_values", "drive_from"]

#: Scalar parameters: name, unit, description, rule.
DRIVE_SCALARS = (
    ("noise_seed", "1", "seed of the encoder noise generator (splitmix64 + Box-Muller; a whole number)", ""),
    ("measurement_latency", "1", "latency of the q and dq outputs in whole communication steps: they are the "
                                 "measurement taken measurement_latency steps earlier", ""),
    ("encoder_side", "1", "0: q and dq are measured on the link; 1: on the motor (in link units) for an elastic "
                          "joint", ""),
    ("friction_law", "1", "0: the tanh friction law (friction_*); 1: Stribeck with frictional memory (stribeck_*, "
                          "friction_lag)", ""))
#: Per-joint parameters: name, unit, description template ({i}: joint), rule.
DRIVE_PER_JOINT = (
    ("encoder_noise", "rad", "standard deviation of the Gaussian encoder noise added to q, joint {i}", ""),
    ("ripple_amplitude", "N.m", "amplitude A of the torque ripple A sin(order theta + phase), joint {i}", ""),
    ("ripple_order", "1", "ripple periods per revolution of the motor-side position in link units, joint {i}", ""),
    ("ripple_phase", "rad", "phase of the torque ripple, joint {i}", ""),
    ("gear_stiffness", "N.m/rad", "torsional stiffness K of the gear (inf: rigid), joint {i}", ""),
    ("gear_damping", "N.m.s/rad", "damping D of the gear's torsion (elastic joints), joint {i}", ""),
    ("motor_inertia", "kg.m2", "motor inertia reflected to the link side, gear^2 J_rotor (elastic joints), "
                               "joint {i}", ""),
    ("stribeck_static", "N.m", "static (break-away) friction Fs of the Stribeck law, joint {i}", ""),
    ("stribeck_coulomb", "N.m", "Coulomb friction Fc of the Stribeck law, joint {i}", ""),
    ("stribeck_velocity", "rad/s", "Stribeck velocity vs, joint {i}", ""),
    ("stribeck_viscous", "N.m.s/rad", "viscous coefficient sigma2 of the Stribeck law, joint {i}", ""),
    ("stribeck_smoothing", "rad/s", "velocity eps of the smooth sign v / sqrt(v^2 + eps^2), joint {i}", ""),
    ("friction_lag", "s", "time constant tau_h of the frictional memory (0: none), joint {i}", ""))


def _names(motor_inertia: bool):
    return [row for row in DRIVE_PER_JOINT if motor_inertia or row[0] != "motor_inertia"]


def drive_parameters(n: int, motor_inertia: bool = True) -> dict:
    """name -> (unit, description, rule) of every drive parameter of an ``n``-joint plant FMU.

    ``motor_inertia``: whether the FMU has the ``motor_inertia[i]`` parameters
    (the Elfin3 uses its ``rotor_inertia`` instead).
    """
    table = {name: (unit, what, rule) for name, unit, what, rule in DRIVE_SCALARS}
    for name, unit, what, rule in _names(motor_inertia):
        for i in range(1, n + 1):
            table[f"{name}[{i}]"] = (unit, what.format(i=i), rule)
    return table


def drive_values(drive: DriveParams, motor_inertia: bool = True) -> dict:
    """The FMU parameter values (floats) of ``drive``, in the order of :func:`drive_parameters`."""
    values = {name: float(getattr(drive, name)) for name, _, _, _ in DRIVE_SCALARS}
    for name, _, _, _ in _names(motor_inertia):
        for i, v in enumerate(getattr(drive, name)):
            values[f"{name}[{i + 1}]"] = float(v)
    return values


def drive_from(p: dict, n: int, motor_inertia: bool = True) -> DriveParams:
    """The :class:`DriveParams` of an FMU's parameter values ``p`` (raises ValueError naming a bad one)."""
    kwargs = {name: p[name] for name, _, _, _ in DRIVE_SCALARS}
    for name, _, _, _ in _names(motor_inertia):
        kwargs[name] = tuple(p[f"{name}[{i}]"] for i in range(1, n + 1))
    return DriveParams(n, **kwargs)
