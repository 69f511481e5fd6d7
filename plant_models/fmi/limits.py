"""One validation table of the plant FMUs' parameters: physical ranges, written as min/max and checked at init.

The plant classes keep their own rules (a mass > 0, ...); this table adds the
physical bounds a value outside of which is a mistake, not an arm (a mass of
1e300 kg, gravity -1, a substep of 1e-300 s that would never finish), so an
FMU refuses it at exitInitializationMode with the parameter, its value and
the rule.  Names are the FMU parameter names without their index.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Limit", "LIMITS", "INFINITE_OK", "check_parameters"]


@dataclass(frozen=True)
class Limit:
    """``lo < v`` (``lo <= v`` when not ``lo_open``) and ``v <= hi``."""

    lo: float
    hi: float
    lo_open: bool = False
    integer: bool = False       # a whole number (a count, a seed, a switch)

    def ok(self, v: float) -> bool:
        return (not math.isnan(v) and (v > self.lo if self.lo_open else v >= self.lo) and v <= self.hi
                and (not self.integer or v == math.floor(v)))

    @property
    def rule(self) -> str:
        if math.isinf(self.lo) and math.isinf(self.hi):
            return "must be a number"
        low = f"must be {'a whole number ' if self.integer else ''}{'>' if self.lo_open else '>='} {self.lo:g}"
        return low if math.isinf(self.hi) else f"{low} and <= {self.hi:g}"

    @property
    def bounds(self) -> tuple:
        """(min, max) for the model description: None where unbounded."""
        return (None if math.isinf(self.lo) else self.lo, None if math.isinf(self.hi) else self.hi)


_MASS, _LENGTH, _INERTIA = Limit(0.0, 1e3, True), Limit(0.0, 10.0, True), Limit(0.0, 1e3, True)
_AMPLITUDE, _RATE = Limit(0.0, 1e4), Limit(0.0, 1e5)
LIMITS = {
    "m1": _MASS, "m2": _MASS, "m2_after_step": _MASS,
    "l1": _LENGTH, "l2": _LENGTH, "lc1": _LENGTH, "lc2": _LENGTH, "I1": _INERTIA, "I2": _INERTIA,
    "gravity": Limit(0.0, 100.0),
    "payload_step_time": Limit(-math.inf, math.inf),
    "payload_mass": Limit(0.0, 100.0), "payload_mass_after": Limit(0.0, 100.0),
    "quantise_encoder": Limit(0.0, 1.0),
    "max_substep": Limit(1e-6, 0.1),
    "torque_limit": Limit(0.0, math.inf, True), "effort_limit": Limit(0.0, math.inf, True),
    "rotor_inertia": Limit(0.0, 1.0),
    "q0": Limit(-1e3, 1e3), "dq0": Limit(-1e4, 1e4),
    "disturbance_amplitude": Limit(-1e4, 1e4), "disturbance_frequency": Limit(-1e6, 1e6),
    "friction_stiction": _AMPLITUDE, "friction_coulomb": _AMPLITUDE, "friction_viscous": _AMPLITUDE,
    "friction_stribeck_fast": _RATE, "friction_stribeck_slow": _RATE, "friction_coulomb_rate": _RATE,
    # the drive imperfections (plant_models.drive), all off at their defaults
    "encoder_noise": Limit(0.0, 1.0), "noise_seed": Limit(0.0, float(2 ** 53 - 1), integer=True),
    "measurement_latency": Limit(0.0, 8.0, integer=True),
    "ripple_amplitude": _AMPLITUDE, "ripple_order": Limit(0.0, 1e4), "ripple_phase": Limit(-100.0, 100.0),
    "gear_stiffness": Limit(0.0, math.inf, True), "gear_damping": Limit(0.0, 1e5), "motor_inertia": Limit(0.0, 1e3),
    "encoder_side": Limit(0.0, 1.0, integer=True), "friction_law": Limit(0.0, 1.0, integer=True),
    "stribeck_static": _AMPLITUDE, "stribeck_coulomb": _AMPLITUDE, "stribeck_viscous": _AMPLITUDE,
    "stribeck_velocity": Limit(0.0, 1e3, True), "stribeck_smoothing": Limit(0.0, 1e3, True),
    "friction_lag": Limit(0.0, 10.0),
}
#: Parameters whose value may be +inf (no limit, a rigid gear).
INFINITE_OK = ("torque_limit", "effort_limit", "gear_stiffness")


def check_parameters(values: dict) -> None:
    """Raise ValueError naming the first parameter outside its range (``payload_step_time`` may be inf)."""
    for key, value in values.items():
        limit = LIMITS.get(key.partition("[")[0])
        if limit is None:
            continue
        if key.startswith("payload_step_time") and value == math.inf:
            continue
        if not limit.ok(value) or (math.isinf(value) and not key.startswith(INFINITE_OK)):
            raise ValueError(f"{key} = {value}: {limit.rule}")
