"""Imperfections of a real joint drive, shared by the plants: all off by default.

Each plant (:mod:`plant_models.two_link`, :mod:`plant_models.elfin3`) carries a
:class:`DriveParams`; with every field at its default the plant runs its rigid,
ideal-sensor code path unchanged (bit for bit).  Presets of realistic values and
their sources are in :mod:`plant_models.drive_presets`.

1. Encoder noise.  Gaussian white noise of standard deviation
   ``encoder_noise[i]`` (rad) is added to the measured position at every
   communication point, from a deterministic generator seeded by ``noise_seed``:
   splitmix64 on 64-bit unsigned integers (:func:`splitmix64`), Box-Muller on
   pairs (:func:`normal_pair`).  Per sample the plant draws ``ceil(n / 2)``
   pairs, joint ``2k`` taking ``r cos a`` and joint ``2k + 1`` ``r sin a``.  The
   generator state is part of the arm's state (get/set FMU state reproduce it).
   Order on the Elfin3: true angle -> noise -> encoder quantisation.
2. Measurement latency.  ``measurement_latency = L`` whole communication steps:
   the q and dq outputs at t are the measurement taken at t - L h (a ring of
   L + 1 measurements in the state; before L steps have passed, the initial one).
3. Torque ripple.  ``tau_ripple = A sin(order theta + phase)`` per joint, added
   to the saturated drive torque; theta is the motor-side position in link units
   for an elastic joint, else q.  A harmonic drive ripples at twice the wave
   generator frequency: order = 2 x gear ratio.
4. Joint elasticity (two-mass model).  A joint with a finite
   ``gear_stiffness[i] = K`` gains the motor states theta, dtheta:

       J theta'' = sat(tau) + tau_ripple - F(dtheta) - K (theta - q) - D (dtheta - dq)
       link side: the rigid equations with the drive torque replaced by
                  K (theta - q) + D (dtheta - dq)   (+ disturbance, tau_ext)

   ``J`` is the motor inertia reflected to the link side (``gear^2 J_rotor``).
   The arm starts at rest: theta0 = q0 + G(q0) / K, dtheta0 = dq0.
   ``encoder_side`` 0 measures the link angle, 1 the motor angle (in link units).
5. Friction law.  ``friction_law`` 0 is the plant's tanh law; 1 is a Stribeck
   law with frictional memory (Hess & Soom 1990, Armstrong-Helouvry et al. 1994):

       F = [Fc + (Fs - Fc) exp(-(v_f / vs)^2)] v / sqrt(v^2 + eps^2) + sigma2 v
       v_f' = (v - v_f) / tau_h                    (v_f = v when tau_h = 0)

   with v the velocity the friction acts on (motor side for an elastic joint).

Integration.  The plants integrate with RK4 on substeps of at most
``max_substep``.  The new modes are stiff: the elastic mode has eigenvalues of
magnitude up to ``sqrt(K w) + D w`` with ``w = 1/J + (M^-1)_ii``, the Stribeck
law's slope at rest gives ``(max(Fs, Fc)/eps + sigma2) / inertia`` and the memory
``1/tau_h``.  :func:`substep_problem` refuses ``max_substep`` times any of these
above :data:`RK4_STIFFNESS_LIMIT` (2.0; RK4 is stable to 2.78 on the real and
2.83 on the imaginary axis: the margin covers the pose dependence of ``M``,
evaluated at the initial pose).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

__all__ = ["DriveParams", "MASK64", "splitmix64", "normal_pair", "normals", "stribeck_torque", "ripple_torque",
           "MeasurementChannel", "substep_problem", "RK4_STIFFNESS_LIMIT", "MAX_LATENCY", "MAX_SEED",
           "drive_fields", "stribeck_defaults", "DEFAULT_FRICTION_LAG"]

MASK64 = (1 << 64) - 1
#: splitmix64's increment and multipliers (Steele, Lea & Flood 2014).
SPLITMIX_GAMMA = 0x9E3779B97F4A7C15
SPLITMIX_M1 = 0xBF58476D1CE4E5B9
SPLITMIX_M2 = 0x94D049BB133111EB
#: 2^-53: a 53-bit integer times this is a double in [0, 1).
UNIT_53 = 2.0 ** -53
TWO_PI = 2.0 * math.pi
#: Largest measurement latency (communication steps) and noise seed (2^53 - 1: the largest whole double whose successor is refused).
MAX_LATENCY = 8
MAX_SEED = 2 ** 53 - 1
#: max_substep x (largest eigenvalue magnitude of an elastic or friction mode) must not exceed this.
RK4_STIFFNESS_LIMIT = 2.0


def splitmix64(state: int) -> tuple[int, int]:
    """One step of splitmix64: (new state, 64-bit output), on Python ints masked to 64 bits."""
    state = (state + SPLITMIX_GAMMA) & MASK64
    z = state
    z = ((z ^ (z >> 30)) * SPLITMIX_M1) & MASK64
    z = ((z ^ (z >> 27)) * SPLITMIX_M2) & MASK64
    return state, z ^ (z >> 31)


def normal_pair(state: int) -> tuple[int, float, float]:
    """Two independent standard normals by Box-Muller: (new state, r cos a, r sin a).

    ``u1 = ((z1 >> 11) + 1) 2^-53`` lies in (0, 1] (log is finite), ``u2 = (z2 >> 11) 2^-53`` in [0, 1).
    """
    state, z1 = splitmix64(state)
    state, z2 = splitmix64(state)
    u1 = ((z1 >> 11) + 1) * UNIT_53
    u2 = (z2 >> 11) * UNIT_53
    r = math.sqrt(-2.0 * math.log(u1))
    a = TWO_PI * u2
    return state, r * math.cos(a), r * math.sin(a)


def normals(state: int, n: int) -> tuple[int, list[float]]:
    """``n`` standard normals from ``ceil(n / 2)`` Box-Muller pairs: (new state, values)."""
    out = []
    while len(out) < n:
        state, a, b = normal_pair(state)
        out.append(a)
        out.append(b)
    return state, out[:n]


def stribeck_torque(v, vf, fs, fc, vs, sigma2, eps, exp=math.exp, sqrt=math.sqrt):
    """Stribeck friction with memory: ``[Fc + (Fs - Fc) exp(-(vf/vs)^2)] v / sqrt(v^2 + eps^2) + sigma2 v``."""
    r = vf / vs
    return (fc + (fs - fc) * exp(-(r * r))) * (v / sqrt(v * v + eps * eps)) + sigma2 * v


def ripple_torque(theta, amplitude, order, phase, sin=math.sin):
    """Position-periodic torque ripple ``A sin(order theta + phase)`` (N m)."""
    return amplitude * sin(order * theta + phase)


def _tuple(name, values, n, rule):
    values = tuple(float(v) for v in values)
    if len(values) != n:
        raise ValueError(f"{name}: expected {n} values, got {len(values)}")
    for i, v in enumerate(values):
        if math.isnan(v) or not rule[1](v):
            raise ValueError(f"{name}[{i + 1}] = {v}: {rule[0]}")
    return values


_NONNEG = ("must be finite and >= 0", lambda v: math.isfinite(v) and v >= 0.0)
_POS = ("must be finite and > 0", lambda v: math.isfinite(v) and v > 0.0)
_FINITE = ("must be finite", math.isfinite)
_STIFF = ("must be > 0 (inf: rigid)", lambda v: v > 0.0)


@dataclass(frozen=True)
class DriveParams:
    """The drive imperfections of an ``n``-joint arm (defaults: an ideal drive, every feature off).

    Per-joint fields are tuples of ``n`` floats; ``None`` (the default) means the
    feature's neutral value for every joint.  The Stribeck defaults are given by
    the plant (a law comparable to its tanh law) and matter only with
    ``friction_law = 1``.
    """

    n: int
    encoder_noise: tuple | None = None          # rad, >= 0
    noise_seed: int = 0
    measurement_latency: int = 0                # communication steps, 0..MAX_LATENCY
    ripple_amplitude: tuple | None = None       # N m, >= 0
    ripple_order: tuple | None = None           # periods per revolution, >= 0
    ripple_phase: tuple | None = None           # rad
    gear_stiffness: tuple | None = None         # N m/rad, > 0, inf: rigid
    gear_damping: tuple | None = None           # N m s/rad, >= 0
    motor_inertia: tuple | None = None          # kg m^2 (link side), > 0 where elastic
    encoder_side: int = 0                       # 0 link, 1 motor
    friction_law: int = 0                       # 0 tanh, 1 Stribeck with memory
    stribeck_static: tuple | None = None        # Fs, N m
    stribeck_coulomb: tuple | None = None       # Fc, N m
    stribeck_velocity: tuple | None = None      # vs, rad/s, > 0
    stribeck_viscous: tuple | None = None       # sigma2, N m s/rad
    stribeck_smoothing: tuple | None = None     # eps, rad/s, > 0
    friction_lag: tuple | None = None           # tau_h, s, >= 0 (0: no memory)

    def __post_init__(self):
        n = self.n
        put = object.__setattr__
        defaults = {"encoder_noise": 0.0, "ripple_amplitude": 0.0, "ripple_order": 0.0, "ripple_phase": 0.0,
                    "gear_stiffness": math.inf, "gear_damping": 0.0, "motor_inertia": 0.0,
                    "stribeck_static": 0.0, "stribeck_coulomb": 0.0, "stribeck_velocity": 1.0,
                    "stribeck_viscous": 0.0, "stribeck_smoothing": 1.0, "friction_lag": 0.0}
        rules = {"ripple_phase": _FINITE, "gear_stiffness": _STIFF, "stribeck_velocity": _POS,
                 "stribeck_smoothing": _POS}
        for name, neutral in defaults.items():
            value = getattr(self, name)
            put(self, name, _tuple(name, (neutral,) * n if value is None else value, n, rules.get(name, _NONNEG)))
        for name, high in (("noise_seed", MAX_SEED), ("measurement_latency", MAX_LATENCY), ("encoder_side", 1),
                           ("friction_law", 1)):
            value = getattr(self, name)
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= high:
                raise ValueError(f"{name} = {value!r}: must be a whole number >= 0 and <= {high}")
            put(self, name, value)

    # -- which features are on -------------------------------------------------
    @property
    def elastic(self) -> tuple[bool, ...]:
        """Per joint: a finite gear stiffness."""
        return tuple(math.isfinite(k) for k in self.gear_stiffness)

    @property
    def any_elastic(self) -> bool:
        return any(self.elastic)

    @property
    def noisy(self) -> bool:
        return any(s > 0.0 for s in self.encoder_noise)

    @property
    def ripple(self) -> bool:
        return any(a != 0.0 for a in self.ripple_amplitude)

    @property
    def memory(self) -> bool:
        """The Stribeck law with a lag on some joint: a memory state v_f per joint."""
        return self.friction_law == 1 and any(t > 0.0 for t in self.friction_lag)

    @property
    def dynamics(self) -> bool:
        """Something changes the equations of motion (not only the measurement)."""
        return self.any_elastic or self.ripple or self.friction_law == 1

    def stribeck(self, i: int) -> tuple[float, float, float, float, float]:
        """(Fs, Fc, vs, sigma2, eps) of joint ``i`` (0-based), in the order of :func:`stribeck_torque`."""
        return (self.stribeck_static[i], self.stribeck_coulomb[i], self.stribeck_velocity[i],
                self.stribeck_viscous[i], self.stribeck_smoothing[i])


#: Frictional memory of the Stribeck law by default (s): Hess & Soom (1990) measured lags of a few ms.
DEFAULT_FRICTION_LAG = 0.005


def stribeck_defaults(frictions) -> dict:
    """Stribeck parameters comparable to the plant's tanh law, per joint (the fields of :class:`DriveParams`).

    From ``s (tanh a v - tanh b v) + c tanh k v + d v`` (``frictions``: its
    ``as_tuple()`` 6-tuples or :class:`~plant_models.friction.JointFriction`):
    ``Fs = c + s``, ``Fc = c``, ``vs = 1 / b``, ``sigma2 = d``, ``eps = 1 / k``
    (``vs = 1`` and ``eps = 1e-3`` where a rate is 0), ``tau_h`` =
    :data:`DEFAULT_FRICTION_LAG`.
    """
    rows = [f.as_tuple() if hasattr(f, "as_tuple") else tuple(f) for f in frictions]
    return {"stribeck_static": tuple(c + s for s, _, _, c, _, _ in rows),
            "stribeck_coulomb": tuple(c for _, _, _, c, _, _ in rows),
            "stribeck_velocity": tuple(1.0 / b if b > 0.0 else 1.0 for _, _, b, _, _, _ in rows),
            "stribeck_viscous": tuple(d for *_, d in rows),
            "stribeck_smoothing": tuple(1.0 / k if k > 0.0 else 1e-3 for _, _, _, _, k, _ in rows),
            "friction_lag": (DEFAULT_FRICTION_LAG,) * len(rows)}


def drive_fields() -> tuple[str, ...]:
    """Names of the fields of :class:`DriveParams` other than ``n``."""
    return tuple(f.name for f in fields(DriveParams) if f.name != "n")


class MeasurementChannel:
    """Encoder noise and latency: a generator state and a ring of the last ``L + 1`` measurements.

    ``sample(angle, velocity)`` adds the noise to the angles (then the plant's
    ``quantise`` callable, if any) and pushes the measurement; :attr:`output`
    is the measurement ``L`` samples old.
    """

    def __init__(self, drive: DriveParams, quantise=None):
        self.drive = drive
        self.quantise = quantise
        self.rng = drive.noise_seed
        self.ring: list[tuple[list[float], list[float]]] = []

    def measure(self, angle, velocity):
        d = self.drive
        angle = list(angle)
        if d.noisy:
            self.rng, z = normals(self.rng, d.n)
            angle = [a + s * w for a, s, w in zip(angle, d.encoder_noise, z)]
        if self.quantise is not None:
            angle = self.quantise(angle)
        return angle, list(velocity)

    def reset(self, angle, velocity) -> None:
        """The generator at the seed; the ring full of the initial measurement."""
        self.rng = self.drive.noise_seed
        first = self.measure(angle, velocity)
        self.ring = [first] * (self.drive.measurement_latency + 1)

    def sample(self, angle, velocity) -> None:
        self.ring = self.ring[1:] + [self.measure(angle, velocity)]

    @property
    def output(self) -> tuple[list[float], list[float]]:
        return self.ring[0]

    def get_state(self) -> dict:
        return {"rng": self.rng, "ring": [[list(a), list(v)] for a, v in self.ring]}

    def set_state(self, state) -> None:
        rng = int(state["rng"])
        if not 0 <= rng <= MASK64:
            raise ValueError(f"state rng = {rng}: must be a 64-bit unsigned integer")
        ring = [([float(x) for x in a], [float(x) for x in v]) for a, v in state["ring"]]
        if len(ring) != self.drive.measurement_latency + 1:
            raise ValueError(f"state ring: expected {self.drive.measurement_latency + 1} measurements, got {len(ring)}")
        self.rng, self.ring = rng, ring


def substep_problem(drive: DriveParams, max_substep: float, inverse_mass_diagonal, motor_inertia) -> str | None:
    """Why ``max_substep`` cannot resolve the drive's stiff modes, or None.

    ``inverse_mass_diagonal[i]`` is ``(M^-1)_ii`` of the link side at the initial
    pose; ``motor_inertia[i]`` the reflected motor inertia of an elastic joint.
    """
    h = max_substep
    limit = RK4_STIFFNESS_LIMIT
    for i in range(drive.n):
        elastic = drive.elastic[i]
        if elastic:
            k, dmp = drive.gear_stiffness[i], drive.gear_damping[i]
            w = 1.0 / motor_inertia[i] + inverse_mass_diagonal[i]
            rate = math.sqrt(k * w) + dmp * w
            if h * rate > limit:
                return (f"max_substep = {h!r} s is too large for gear_stiffness[{i + 1}] = {k!r}: the elastic mode "
                        f"(|lambda| = {rate:.6g} 1/s, {math.sqrt(k * w) / TWO_PI:.4g} Hz at the initial pose) needs "
                        f"max_substep <= {limit / rate:.4g} s")
        if drive.friction_law == 1:
            fs, fc, _, sigma2, eps = drive.stribeck(i)
            inv = 1.0 / motor_inertia[i] if elastic else inverse_mass_diagonal[i]
            rate = (max(fs, fc) / eps + sigma2) * inv
            if h * rate > limit:
                return (f"max_substep = {h!r} s is too large for the Stribeck friction of joint {i + 1} "
                        f"(slope at rest / inertia = {rate:.6g} 1/s): raise stribeck_smoothing[{i + 1}] or "
                        f"use max_substep <= {limit / rate:.4g} s")
            lag = drive.friction_lag[i]
            if lag > 0.0 and h > limit * lag:
                return (f"max_substep = {h!r} s is too large for friction_lag[{i + 1}] = {lag!r} s: needs "
                        f"max_substep <= {limit * lag:.4g} s")
    return None
