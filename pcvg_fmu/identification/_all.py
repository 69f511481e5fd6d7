"""Friction identification from constant-velocity joint runs (Section 5.2 of Chen et al., 2024).

The paper identifies the six parameters of the friction model, eq. (10),

    Ff(v) = g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v,

in two steps: (i) the joint is driven at several constant velocities, the velocity is
taken by backward difference and a second-order Butterworth low-pass, and the steady
torque of each run gives one point of a friction-velocity map; (ii) g1..g6 are fitted
to the map by Differential Evolution (DE).  This module does both, end to end:

``read_joint_log`` / ``read_friction_map``
    CSV input: ``t, q, tau`` (one joint) or ``t, q[N], tau[N]`` (several joints), or
    a prepared map ``velocity, friction``.
``estimate_velocity``
    backward difference, then a zero-phase second-order Butterworth low-pass.
``detect_segments``
    automatic detection of steady constant-velocity segments (rule below).
``friction_map``
    one map point per segment and direction, with the position-dependent (gravity)
    torque removed by forward/backward pairing (default), a user model, or not at all.
``fit_friction``
    DE fit of eq. (10) to a map; returns a frozen :class:`FitResult`.
``identify_friction``
    CSV in, parameter JSON (and optionally a Figure-6-like PNG) out; nothing is
    written unless every step succeeded.
``synthetic_friction_log``
    a noisy, quantised, gravity-loaded test log from a known parameter set.

Every problem with the data raises :class:`IdentificationError` (a ``ValueError``)
whose message names the problem.

Units: t in s, q in rad, velocity in rad/s, tau and friction in N m.
"""
from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import re
import tempfile
from dataclasses import dataclass, field
from os import PathLike
from typing import Callable, Mapping, Optional, Sequence

import numpy as np

from ..core.friction import PARAMETER_NAMES, FrictionModel, friction_value

__all__ = [
    "IdentificationError",
    "JointLog",
    "Segment",
    "FrictionMap",
    "ParameterBounds",
    "FitResult",
    "DEFAULT_BOUNDS",
    "read_joint_log",
    "read_friction_map",
    "estimate_velocity",
    "detect_segments",
    "friction_map",
    "fit_friction",
    "identify_friction",
    "plot_friction_fit",
    "synthetic_friction_log",
    "save_joint_log",
]

# --------------------------------------------------------------------------- constants
#: Velocity estimate: cut-off of the second-order Butterworth low-pass (Hz).  It sets
#: the settling time after a speed change (about 2 / cutoff with forward-backward
#: filtering), which the segment trimming below must cover.
DEFAULT_VELOCITY_CUTOFF_HZ = 10.0
#: Order of the Butterworth low-pass (the paper: second order).
BUTTERWORTH_ORDER = 2
#: Sampling must be uniform: every step within this fraction of the median step.
SAMPLING_RTOL = 0.05
#: Fewest samples accepted in a joint log (the zero-phase filter needs padding).
MIN_SAMPLES = 50

#: Segment rule, window: a sample is *steady* when every filtered velocity within a
#: centred window of this length (s) lies within the speed tolerance of the window's
#: median, and that median is at least ``SEGMENT_MIN_SPEED`` in magnitude.
SEGMENT_WINDOW_S = 0.1
#: Segment rule, speed tolerance: ``max(SEGMENT_SPEED_RTOL * |median|, SEGMENT_SPEED_ATOL)``.
SEGMENT_SPEED_RTOL = 0.05
SEGMENT_SPEED_ATOL = 2e-5  # rad/s
#: Segment rule, standstill: windows whose median speed is below this (rad/s) are not
#: constant-velocity runs.
SEGMENT_MIN_SPEED = 1e-4
#: Segment rule, transients: this much (s) is cut from both ends of each steady run.
SEGMENT_TRIM_S = 0.1
#: Segment rule, length: a trimmed segment must last at least this long (s).
SEGMENT_MIN_DURATION_S = 0.5

#: The fit needs at least this many distinct speeds (eq. (10) has six parameters); a
#: joint log needs one steady segment per speed and direction.
MIN_SPEEDS = 6

#: Pairing: a forward and a backward segment pair when their speeds differ by at most
#: this fraction of the larger ...
PAIR_SPEED_RTOL = 0.1
#: ... and their position ranges overlap by at least this fraction of the shorter range.
PAIR_MIN_OVERLAP = 0.5
#: Pairing: the overlap is cut into this many position bins; tau(q) of each direction is
#: the bin mean (robust to encoder quantisation and repeated q values).
PAIR_BINS = 16
#: Pairing: a bin is used only when both directions have this many samples in it.
PAIR_MIN_BIN_SAMPLES = 3

#: Differential Evolution settings (scipy.optimize.differential_evolution).
DE_POPSIZE = 20
DE_MAXITER = 600
DE_TOL = 1e-7
DE_STRATEGY = "best1bin"

GRAVITY_METHODS = ("pairing", "model", "none")

#: Columns of the two CSV layouts.
TIME_COLUMN = "t"
MAP_COLUMNS = ("velocity", "friction")
_JOINT_COLUMN = re.compile(r"^(q|tau)\[(\d+)\]$")

#: Defaults of :func:`synthetic_friction_log`.
SYNTH_INERTIA = 0.1  # kg m^2, multiplies ddq
SYNTH_ACCELERATION = 2.0  # rad/s^2 on the ramps between runs
SYNTH_HOLD_TIME = 2.0  # s at each constant velocity ...
SYNTH_MAX_SPAN = 1.0  # rad ... unless the run would travel further than this
SYNTH_DWELL_TIME = 0.2  # s at rest between runs


class IdentificationError(ValueError):
    """Bad or insufficient data for friction identification; the message says what."""


# --------------------------------------------------------------------------- data types
def _frozen_array(x) -> np.ndarray:
    a = np.array(x, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class JointLog:
    """Samples of one joint: time ``t`` (s), position ``q`` (rad), torque ``tau`` (N m)."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    joint: Optional[int] = None
    source: str = ""

    def __post_init__(self):
        for name in ("t", "q", "tau"):
            object.__setattr__(self, name, _frozen_array(getattr(self, name)))
        shapes = {self.t.shape, self.q.shape, self.tau.shape}
        if len(shapes) != 1 or self.t.ndim != 1:
            raise IdentificationError(
                f"joint log: t, q, tau must be 1-D arrays of one length, got shapes "
                f"{self.t.shape}, {self.q.shape}, {self.tau.shape}"
            )
        _check_finite({"t": self.t, "q": self.q, "tau": self.tau})
        _check_increasing(self.t)


@dataclass(frozen=True)
class Segment:
    """One steady constant-velocity segment: samples ``start:stop`` of the log.

    ``speed`` is the least-squares slope of q(t) over the segment (signed, rad/s);
    ``q_min``/``q_max`` the position range it covers.
    """

    start: int
    stop: int
    t_start: float
    t_end: float
    speed: float
    q_min: float
    q_max: float

    @property
    def direction(self) -> int:
        return 1 if self.speed > 0 else -1

    @property
    def duration(self) -> float:
        return self.t_end - self.t_start


@dataclass(frozen=True)
class FrictionMap:
    """Friction-velocity map (Figure 6): one point per segment and direction.

    ``method`` says how the position-dependent torque was removed ("pairing", "model",
    "none", or "map" for a prepared map read from file); ``gravity`` names the gravity
    callable when one was subtracted.
    """

    velocity: np.ndarray
    friction: np.ndarray
    method: str
    n_segments: int
    gravity: Optional[str] = None
    segments: tuple = ()
    n_unpaired: int = 0

    def __post_init__(self):
        object.__setattr__(self, "velocity", _frozen_array(self.velocity))
        object.__setattr__(self, "friction", _frozen_array(self.friction))


@dataclass(frozen=True)
class ParameterBounds:
    """Search box of DE for g1..g6 of eq. (10).

    Parameters
    ----------
    lower, upper : sequence of 6 floats
        Bounds in the order g1..g6.  The rates g2, g3, g5 are searched on a log10 scale,
        so their lower bounds must be > 0.
    relative : bool
        If True the amplitude bounds are multiples of the data scale: g1 and g4 of
        max|F|, g6 of max|F| / max|v| (so one default serves joints of any size).
        :meth:`resolve` turns them into absolute bounds for a given map.
    """

    lower: tuple
    upper: tuple
    relative: bool = False

    def __post_init__(self):
        lo = tuple(float(x) for x in self.lower)
        hi = tuple(float(x) for x in self.upper)
        if len(lo) != 6 or len(hi) != 6:
            raise ValueError(f"bounds: expected 6 lower and 6 upper values for {PARAMETER_NAMES}")
        for name, a, b in zip(PARAMETER_NAMES, lo, hi):
            if not (math.isfinite(a) and math.isfinite(b)) or a < 0 or not a < b:
                raise ValueError(f"bounds of {name} = ({a}, {b}): need finite 0 <= lower < upper")
        for i in _RATE_INDEX:
            if lo[i] <= 0:
                raise ValueError(f"bounds of {PARAMETER_NAMES[i]}: a tanh rate's lower bound must be > 0 "
                                 f"(rates are searched on a log scale), got {lo[i]}")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)

    @classmethod
    def coerce(cls, bounds) -> "ParameterBounds":
        """Accept a ParameterBounds or a sequence of 6 absolute (lower, upper) pairs."""
        if isinstance(bounds, cls):
            return bounds
        pairs = [tuple(p) for p in bounds]
        if len(pairs) != 6 or any(len(p) != 2 for p in pairs):
            raise ValueError(f"bounds: expected 6 (lower, upper) pairs for {PARAMETER_NAMES}")
        return cls([p[0] for p in pairs], [p[1] for p in pairs])

    def resolve(self, friction_scale: float, velocity_scale: float) -> "ParameterBounds":
        """Absolute bounds for a map with max|F| = friction_scale, max|v| = velocity_scale."""
        if not self.relative:
            return self
        factor = np.ones(6)
        factor[list(_AMPLITUDE_INDEX)] = friction_scale
        factor[_VISCOUS_INDEX] = friction_scale / velocity_scale
        return ParameterBounds(tuple(np.multiply(self.lower, factor)), tuple(np.multiply(self.upper, factor)))

    def pairs(self) -> list:
        return [[a, b] for a, b in zip(self.lower, self.upper)]


_AMPLITUDE_INDEX = (0, 3)  # g1, g4
_VISCOUS_INDEX = 5  # g6
_RATE_INDEX = (1, 2, 4)  # g2, g3, g5

#: Default DE box (relative amplitudes, see :class:`ParameterBounds`):
#: g1, g4 in [0, 2] max|F|;  g2, g3, g5 in [0.1, 1e4] 1/(rad/s);  g6 in [0, 2] max|F|/max|v|.
#: Rates far above 1 / min|v| are not identifiable (every tanh is saturated at every
#: map point); the fitted curve is then still right over the tested speeds.
DEFAULT_BOUNDS = ParameterBounds(
    lower=(0.0, 0.1, 0.1, 0.0, 0.1, 0.0),
    upper=(2.0, 1e4, 1e4, 2.0, 1e4, 2.0),
    relative=True,
)


@dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`fit_friction`.

    Attributes
    ----------
    model : FrictionModel
        Eq. (10) with the fitted g1..g6 (one joint).
    rms : float
        Root-mean-square residual over the map points (N m).
    r2 : float
        Coefficient of determination over the map points.
    velocity, friction : ndarray
        The map that was fitted.
    n_segments : int
        Steady segments the map came from (map points for a prepared map).
    method : str
        Gravity handling of the map ("pairing", "model", "none" or "map").
    seed : int
        Seed of DE; the same seed and data give bit-identical parameters.
    bounds : ParameterBounds
        The absolute search box used.
    gravity : str or None
        Name of the gravity callable subtracted, if any.
    nfev, nit : int
        DE function evaluations and generations; ``message`` its final message.
    """

    model: FrictionModel
    rms: float
    r2: float
    velocity: np.ndarray
    friction: np.ndarray
    n_segments: int
    method: str
    seed: int
    bounds: ParameterBounds
    gravity: Optional[str] = None
    nfev: int = 0
    nit: int = 0
    message: str = ""
    joint: Optional[int] = None
    extra: dict = field(default_factory=dict)

    @property
    def gamma(self) -> np.ndarray:
        """The six fitted parameters g1..g6."""
        return self.model.gamma[0]

    @property
    def velocity_range(self) -> tuple:
        """(min, max) of |v| over the map points with v != 0."""
        s = np.abs(self.velocity[self.velocity != 0])
        return float(s.min()), float(s.max())

    @property
    def peak_friction(self) -> float:
        return float(np.max(np.abs(self.friction)))

    def predict(self, v) -> np.ndarray:
        """Fitted eq. (10) at velocities ``v`` (any shape)."""
        return friction_value(np.asarray(v, dtype=float), *self.gamma)

    def fit_dict(self) -> dict:
        """The "fit" section of the parameter JSON."""
        d = {
            "rms": self.rms,
            "rms_percent_of_peak": 100.0 * self.rms / self.peak_friction,
            "r2": self.r2,
            "seed": self.seed,
            "method": self.method,
            "gravity": self.gravity,
            "n_segments": self.n_segments,
            "n_points": int(self.velocity.size),
            "velocity_range": list(self.velocity_range),
            "bounds": dict(zip(PARAMETER_NAMES, self.bounds.pairs())),
            "optimizer": {"name": "scipy.optimize.differential_evolution", "strategy": DE_STRATEGY,
                          "nfev": self.nfev, "nit": self.nit, "message": self.message},
            "map": {"velocity": self.velocity.tolist(), "friction": self.friction.tolist()},
        }
        if self.joint is not None:
            d["joint"] = self.joint
        d.update(self.extra)
        return d

    def to_dict(self) -> dict:
        """FrictionModel.to_dict() plus the "fit" section."""
        d = self.model.to_dict()
        d["fit"] = self.fit_dict()
        return d


# --------------------------------------------------------------------------- validators
def _check_finite(columns: Mapping[str, np.ndarray], first_line: Optional[Mapping[str, np.ndarray]] = None):
    for name, x in columns.items():
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            k = int(bad[0])
            what = "a NaN" if np.isnan(x[k]) else "an infinite"
            where = f"data row {k + 1}"
            if first_line is not None:
                where += f" (line {int(first_line[k])} of the file)"
            raise IdentificationError(
                f"column '{name}' has {what} value at {where}; {bad.size} bad value(s) in total"
            )


def _check_increasing(t: np.ndarray, lines: Optional[np.ndarray] = None):
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        where = f"data row {k + 1}"
        if lines is not None:
            where += f" (line {int(lines[k])} of the file)"
        raise IdentificationError(
            f"time '{TIME_COLUMN}' is not strictly increasing at {where}: t = {t[k]!r} after {t[k - 1]!r}"
        )


# --------------------------------------------------------------------------- CSV input
def _read_csv(path) -> tuple:
    """Header (stripped names), rows (lists of str) and the file line of each row.

    Lines starting with '#' before the header and blank lines are skipped.
    """
    header = None
    rows, lines = [], []
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        for fields in reader:
            if not fields or all(not f.strip() for f in fields):
                continue
            if header is None:
                if fields[0].lstrip().startswith("#"):
                    continue
                header = [f.strip() for f in fields]
                continue
            rows.append(fields)
            lines.append(reader.line_num)
    if header is None:
        raise IdentificationError(f"{path}: empty file, no header line")
    return header, rows, np.asarray(lines)


def _columns(header, rows, lines, names, path) -> dict:
    """Parse the named columns as floats, with errors naming column and row."""
    index = {name: header.index(name) for name in names}
    width = max(index.values()) + 1
    out = {}
    for name, j in index.items():
        col = np.empty(len(rows))
        for k, fields in enumerate(rows):
            if len(fields) < width:
                raise IdentificationError(
                    f"{path}: data row {k + 1} (line {lines[k]}) has {len(fields)} fields, "
                    f"the header has {len(header)}"
                )
            text = fields[j].strip()
            try:
                col[k] = float(text)
            except ValueError:
                raise IdentificationError(
                    f"column '{name}' at data row {k + 1} (line {lines[k]}): "
                    f"{'empty value' if not text else repr(text) + ' is not a number'}"
                ) from None
        out[name] = col
    _check_finite(out, lines)
    return out


def _missing(missing, header, path):
    return IdentificationError(
        f"{path}: missing columns: {', '.join(missing)}; present: {', '.join(header) or '(none)'}"
    )


def _is_map_header(header) -> bool:
    return any(name in header for name in MAP_COLUMNS)


def _joint_log_from_table(header, rows, lines, path, joint) -> JointLog:
    numbered = {}
    for name in header:
        m = _JOINT_COLUMN.match(name)
        if m:
            numbered.setdefault(int(m.group(2)), set()).add(m.group(1))
    if numbered:
        available = sorted(j for j, kinds in numbered.items() if kinds == {"q", "tau"})
        if joint is None:
            if len(available) > 1:
                raise IdentificationError(
                    f"{path}: the file holds joints {', '.join(map(str, available))} "
                    f"(columns q[N], tau[N]); choose one with joint=N"
                )
            joint = available[0] if available else min(numbered)
        names = [TIME_COLUMN, f"q[{joint}]", f"tau[{joint}]"]
    else:
        if joint not in (None, 1):
            raise IdentificationError(
                f"{path}: joint {joint} requested, but the file holds a single joint "
                f"(columns t, q, tau; present: {', '.join(header)})"
            )
        names = [TIME_COLUMN, "q", "tau"]
    missing = [n for n in names if n not in header]
    if missing:
        raise _missing(missing, header, path)
    if len(rows) < MIN_SAMPLES:
        raise IdentificationError(
            f"{path}: data too short: {len(rows)} samples, at least {MIN_SAMPLES} needed"
        )
    cols = _columns(header, rows, lines, names, path)
    _check_increasing(cols[TIME_COLUMN], lines)
    return JointLog(cols[names[0]], cols[names[1]], cols[names[2]], joint=joint, source=str(path))


def read_joint_log(path: str | PathLike, joint: Optional[int] = None) -> JointLog:
    """Read a joint log CSV.

    Parameters
    ----------
    path : path-like
        CSV with a header line: ``t, q, tau`` for one joint, or ``t, q[1], tau[1], q[2],
        tau[2], ...`` for several (other columns are ignored; '#' lines before the header
        are skipped).
    joint : int, optional
        1-based joint number; required when the file holds several joints.

    Raises
    ------
    IdentificationError
        Missing columns, non-numeric/NaN/inf values, time not strictly increasing, fewer
        than ``MIN_SAMPLES`` rows, or an ambiguous joint.
    """
    header, rows, lines = _read_csv(path)
    if _is_map_header(header):
        raise IdentificationError(
            f"{path}: this is a friction map (columns {', '.join(MAP_COLUMNS)}), not a joint log; "
            f"use read_friction_map"
        )
    return _joint_log_from_table(header, rows, lines, path, joint)


def read_friction_map(path: str | PathLike) -> FrictionMap:
    """Read a prepared friction-velocity map CSV with columns ``velocity``, ``friction``."""
    header, rows, lines = _read_csv(path)
    return _map_from_table(header, rows, lines, path)


def _map_from_table(header, rows, lines, path) -> FrictionMap:
    missing = [n for n in MAP_COLUMNS if n not in header]
    if missing:
        raise _missing(missing, header, path)
    cols = _columns(header, rows, lines, MAP_COLUMNS, path)
    v, f = cols["velocity"], cols["friction"]
    _check_map(v, f)
    return FrictionMap(v, f, method="map", n_segments=int(v.size))


def _distinct_speeds(v: np.ndarray, rtol: float = PAIR_SPEED_RTOL) -> int:
    """Number of clusters of |v| > 0 separated by more than ``rtol`` (relative)."""
    s = np.sort(np.abs(v[v != 0]))
    if s.size == 0:
        return 0
    return 1 + int(np.count_nonzero(s[1:] > s[:-1] * (1.0 + rtol)))


def _check_map(v: np.ndarray, f: np.ndarray, min_speeds: int = MIN_SPEEDS):
    if v.ndim != 1 or v.shape != f.shape:
        raise IdentificationError(
            f"friction map: velocity and friction must be 1-D of one length, got {v.shape} and {f.shape}"
        )
    _check_finite({"velocity": v, "friction": f})
    n = _distinct_speeds(v)
    if n < min_speeds:
        raise IdentificationError(
            f"friction map: too few points: {n} distinct speed(s) in {v.size} point(s), at least "
            f"{min_speeds} needed to fit the six parameters of eq. (10)"
        )
    if not np.any(f != 0):
        raise IdentificationError("friction map: every friction value is zero")


# --------------------------------------------------------------------------- velocity
def _sample_period(t: np.ndarray, rtol: float = SAMPLING_RTOL) -> float:
    dt = np.diff(t)
    if dt.size == 0:
        raise IdentificationError(f"data too short: {t.size} sample(s)")
    if np.any(dt <= 0):
        _check_increasing(t)
    h = float(np.median(dt))
    dev = np.abs(dt - h)
    k = int(np.argmax(dev))
    if dev[k] > rtol * h:
        raise IdentificationError(
            f"sampling is not uniform: step {dt[k]:.6g} s at data row {k + 2} differs from the median "
            f"step {h:.6g} s by more than {100 * rtol:g} %; resample the log first"
        )
    return h


def estimate_velocity(t, q, cutoff_hz: float = DEFAULT_VELOCITY_CUTOFF_HZ, order: int = BUTTERWORTH_ORDER,
                      *, sampling_rtol: float = SAMPLING_RTOL) -> np.ndarray:
    """Joint velocity from positions, as in Section 5.2: backward difference, then low-pass.

    v_k = (q_k - q_{k-1}) / (t_k - t_{k-1})  (v_0 = v_1), filtered by a Butterworth
    low-pass of the given order run forward and backward (``scipy.signal.sosfiltfilt``:
    zero phase, so a constant-velocity plateau is not delayed).

    Parameters
    ----------
    t, q : array_like, shape (N,)
        Time (s, uniformly sampled within ``sampling_rtol``) and position (rad).
    cutoff_hz : float
        Cut-off frequency (Hz), below the Nyquist frequency 1 / (2 dt).
    order : int
        Filter order (the paper: 2).

    Returns
    -------
    ndarray, shape (N,)
        Filtered velocity (rad/s).

    Examples
    --------
    >>> t = np.arange(1000) * 1e-3
    >>> v = estimate_velocity(t, 0.5 * t)
    >>> bool(np.allclose(v, 0.5))
    True
    """
    from scipy.signal import butter, sosfiltfilt

    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if t.ndim != 1 or t.shape != q.shape:
        raise IdentificationError(f"estimate_velocity: t and q must be 1-D of one length, got {t.shape}, {q.shape}")
    if t.size < MIN_SAMPLES:
        raise IdentificationError(f"data too short: {t.size} samples, at least {MIN_SAMPLES} needed")
    _check_finite({"t": t, "q": q})
    h = _sample_period(t, sampling_rtol)
    nyquist = 0.5 / h
    if not 0 < cutoff_hz < nyquist:
        raise IdentificationError(
            f"velocity cut-off {cutoff_hz:g} Hz must lie in (0, {nyquist:.6g}) Hz, the Nyquist frequency "
            f"of the {1 / h:.6g} Hz sampling"
        )
    v = np.empty_like(q)
    v[1:] = np.diff(q) / np.diff(t)
    v[0] = v[1]
    sos = butter(order, cutoff_hz, btype="low", fs=1.0 / h, output="sos")
    return sosfiltfilt(sos, v)


# --------------------------------------------------------------------------- segments
def _runs(mask: np.ndarray) -> list:
    """(start, stop) of each run of True in a boolean array."""
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def _speed_tol(m, rtol, atol):
    return np.maximum(rtol * np.abs(m), atol)


def detect_segments(t, q, velocity=None, *, window_s: float = SEGMENT_WINDOW_S,
                    speed_rtol: float = SEGMENT_SPEED_RTOL, speed_atol: float = SEGMENT_SPEED_ATOL,
                    min_speed: float = SEGMENT_MIN_SPEED, trim_s: float = SEGMENT_TRIM_S,
                    min_duration_s: float = SEGMENT_MIN_DURATION_S,
                    cutoff_hz: float = DEFAULT_VELOCITY_CUTOFF_HZ) -> tuple:
    """Steady constant-velocity segments of a joint log.

    Rule (defaults are the ``SEGMENT_*`` module constants):

    1. velocity ``v`` = :func:`estimate_velocity` (unless given);
    2. a sample is steady when, over the centred window of ``window_s``, every v lies
       within ``tol = max(speed_rtol |m|, speed_atol)`` of the window median m, and
       ``|m| >= min_speed`` (standstill is not a run);
    3. each run of steady samples of one sign is reduced to its longest stretch within
       tol of the run's own median (so a slow drift cannot pass as one speed);
    4. ``trim_s`` is cut from both ends (filter and servo transients);
    5. what is left must last ``min_duration_s``.

    The segment speed is the least-squares slope of q(t) over the segment, which is
    exact for a constant velocity whatever the encoder quantisation.

    Returns
    -------
    tuple of Segment
        In time order.
    """
    from scipy.ndimage import maximum_filter1d, median_filter, minimum_filter1d

    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    v = estimate_velocity(t, q, cutoff_hz) if velocity is None else np.asarray(velocity, dtype=float)
    h = _sample_period(t)
    w = max(3, int(round(window_s / h)) | 1)
    m = median_filter(v, size=w, mode="nearest")
    tol = _speed_tol(m, speed_rtol, speed_atol)
    steady = ((np.abs(m) >= min_speed)
              & (maximum_filter1d(v, w, mode="nearest") - m <= tol)
              & (m - minimum_filter1d(v, w, mode="nearest") <= tol))
    n_trim = int(round(trim_s / h))
    segments = []
    for sign in (1, -1):
        for i0, i1 in _runs(steady & (np.sign(m) == sign)):
            vr = v[i0:i1]
            med = float(np.median(vr))
            inside = np.abs(vr - med) <= _speed_tol(med, speed_rtol, speed_atol)
            blocks = _runs(inside)
            if not blocks:
                continue
            b0, b1 = max(blocks, key=lambda b: b[1] - b[0])
            j0, j1 = i0 + b0 + n_trim, i0 + b1 - n_trim
            if j1 - j0 < 2 or t[j1 - 1] - t[j0] < min_duration_s:
                continue
            ts, qs = t[j0:j1], q[j0:j1]
            speed = float(np.polyfit(ts - ts[0], qs, 1)[0])
            if speed * sign <= 0:
                continue
            segments.append(Segment(int(j0), int(j1), float(ts[0]), float(ts[-1]), speed,
                                    float(qs.min()), float(qs.max())))
    segments.sort(key=lambda s: s.start)
    return tuple(segments)


# --------------------------------------------------------------------------- friction map
def _gravity_name(gravity) -> Optional[str]:
    if gravity is None:
        return None
    return getattr(gravity, "__qualname__", None) or getattr(gravity, "__name__", None) or repr(gravity)


def _eval_gravity(gravity, q: np.ndarray) -> np.ndarray:
    g = np.asarray(gravity(q), dtype=float)
    try:
        g = np.broadcast_to(g, q.shape)
    except ValueError:
        raise ValueError(f"gravity(q) must return an array of shape {q.shape} (or a scalar), got {g.shape}") from None
    if not np.all(np.isfinite(g)):
        raise IdentificationError("gravity(q) returned NaN or infinite values")
    return g


def _pair_friction(seg_f: Segment, seg_b: Segment, q, tau, n_bins: int, min_bin: int) -> Optional[float]:
    """(tau_fwd(q) - tau_bwd(q)) / 2 averaged over position bins of the overlap."""
    lo, hi = max(seg_f.q_min, seg_b.q_min), min(seg_f.q_max, seg_b.q_max)
    edges = np.linspace(lo, hi, n_bins + 1)

    def bin_means(seg):
        qs, ts = q[seg.start:seg.stop], tau[seg.start:seg.stop]
        k = np.searchsorted(edges, qs, side="right") - 1
        k[qs == hi] = n_bins - 1
        ok = (k >= 0) & (k < n_bins)
        count = np.bincount(k[ok], minlength=n_bins)
        total = np.bincount(k[ok], weights=ts[ok], minlength=n_bins)
        return count, total

    cf, sf = bin_means(seg_f)
    cb, sb = bin_means(seg_b)
    use = (cf >= min_bin) & (cb >= min_bin)
    if not np.any(use):
        return None
    return float(np.mean((sf[use] / cf[use] - sb[use] / cb[use]) / 2.0))


def friction_map(log: JointLog, method: str = "pairing", gravity: Optional[Callable] = None, *,
                 segments: Optional[Sequence[Segment]] = None, min_speeds: int = MIN_SPEEDS,
                 cutoff_hz: float = DEFAULT_VELOCITY_CUTOFF_HZ,
                 pair_speed_rtol: float = PAIR_SPEED_RTOL, pair_min_overlap: float = PAIR_MIN_OVERLAP,
                 pair_bins: int = PAIR_BINS, **segment_options) -> FrictionMap:
    """Friction-velocity map of a joint log (Section 5.2, Figure 6).

    At constant velocity eq. (1) of one joint reduces to tau = G(q) + F(v) (+ coupling
    and disturbance, assumed small), so the position-dependent torque G(q) must go:

    ``"pairing"`` (default)
        each forward segment (speed +v) is paired with a backward one (speed -v, within
        ``pair_speed_rtol``) covering the same positions; since F is odd,
        F(v) = (tau_fwd(q) - tau_bwd(q)) / 2 over the overlap cancels any G(q) exactly.
        Both points (+v, +F) and (-v, -F) enter the map (v = mean of the two speeds).
        Unpaired segments are dropped (counted in ``n_unpaired``).
    ``"model"``
        F = mean of tau - gravity(q) over each segment; needs ``gravity``.
    ``"none"``
        F = mean of tau over each segment (horizontal joints, G = 0).

    With ``"pairing"`` a ``gravity`` callable, if given, is subtracted first.  The
    callable takes an array of positions and returns the torques (vectorised).

    Raises
    ------
    IdentificationError
        No or too few steady segments (``2 * min_speeds`` needed: one per speed and
        direction), segments in one direction only, or too few forward/backward pairs.
    """
    if method not in GRAVITY_METHODS:
        raise ValueError(f"method = {method!r}: expected one of {GRAVITY_METHODS}")
    if method == "model" and gravity is None:
        raise ValueError("method 'model' subtracts a gravity model: pass gravity=callable(q)")
    if method == "none" and gravity is not None:
        raise ValueError("method 'none' removes no gravity; use method='model' to subtract the gravity callable")
    t, q, tau = log.t, log.q, log.tau
    if t.size < MIN_SAMPLES:
        raise IdentificationError(f"data too short: {t.size} samples, at least {MIN_SAMPLES} needed")
    if t[-1] - t[0] < SEGMENT_MIN_DURATION_S:
        raise IdentificationError(
            f"data too short: {t[-1] - t[0]:.6g} s long, one steady segment alone needs "
            f"{SEGMENT_MIN_DURATION_S} s"
        )
    if segments is None:
        segments = detect_segments(t, q, cutoff_hz=cutoff_hz, **segment_options)
    segments = tuple(segments)
    n_fwd = sum(s.direction > 0 for s in segments)
    n_bwd = len(segments) - n_fwd
    needed = 2 * min_speeds
    if not segments:
        raise IdentificationError(
            f"too few steady segments: found 0 constant-velocity segments, at least {needed} needed "
            f"({min_speeds} speeds in each direction)"
        )
    if n_fwd == 0 or n_bwd == 0:
        have, lack = ("forward (positive-velocity)", "backward (negative-velocity)")
        if n_fwd == 0:
            have, lack = lack, have
        raise IdentificationError(
            f"one direction only: found {len(segments)} {have} segment(s) and no {lack} segment; "
            f"run the joint in both directions"
        )
    if len(segments) < needed:
        raise IdentificationError(
            f"too few steady segments: found {len(segments)} ({n_fwd} forward, {n_bwd} backward), "
            f"at least {needed} needed ({min_speeds} speeds in each direction)"
        )
    torque = tau if gravity is None else tau - _eval_gravity(gravity, q)
    name = _gravity_name(gravity)

    if method != "pairing":
        v = np.array([s.speed for s in segments])
        f = np.array([torque[s.start:s.stop].mean() for s in segments])
        _check_speeds(v, min_speeds, len(segments))
        return FrictionMap(v, f, method, len(segments), name, segments)

    fwd = [s for s in segments if s.direction > 0]
    bwd = [s for s in segments if s.direction < 0]
    candidates = []
    for i, a in enumerate(fwd):
        for j, b in enumerate(bwd):
            sa, sb = a.speed, -b.speed
            dv = abs(sa - sb) / max(sa, sb)
            overlap = min(a.q_max, b.q_max) - max(a.q_min, b.q_min)
            shorter = min(a.q_max - a.q_min, b.q_max - b.q_min)
            if dv <= pair_speed_rtol and shorter > 0 and overlap >= pair_min_overlap * shorter:
                candidates.append((dv, -overlap, i, j))
    candidates.sort()
    used_f, used_b, pairs = set(), set(), []
    for _, _, i, j in candidates:
        if i in used_f or j in used_b:
            continue
        fr = _pair_friction(fwd[i], bwd[j], q, torque, pair_bins, PAIR_MIN_BIN_SAMPLES)
        if fr is None:
            continue
        used_f.add(i)
        used_b.add(j)
        pairs.append((0.5 * (fwd[i].speed - bwd[j].speed), fr, fwd[i], bwd[j]))
    pairs.sort(key=lambda p: p[0])
    if len(pairs) < min_speeds:
        raise IdentificationError(
            f"too few forward/backward segment pairs for gravity pairing: {len(pairs)} pair(s) at matching "
            f"speed (within {100 * pair_speed_rtol:g} %) over common positions from {n_fwd} forward and "
            f"{n_bwd} backward segments, at least {min_speeds} needed; or use method='none' "
            f"(horizontal joint) or method='model'"
        )
    speed = np.array([p[0] for p in pairs])
    fr = np.array([p[1] for p in pairs])
    v = np.concatenate((-speed[::-1], speed))
    f = np.concatenate((-fr[::-1], fr))
    _check_speeds(v, min_speeds, 2 * len(pairs))
    used = tuple(s for p in pairs for s in p[2:])
    return FrictionMap(v, f, "pairing", 2 * len(pairs), name, used,
                       n_unpaired=len(segments) - 2 * len(pairs))


def _check_speeds(v, min_speeds, n_segments):
    n = _distinct_speeds(v)
    if n < min_speeds:
        raise IdentificationError(
            f"too few distinct speeds: the {n_segments} steady segments run at {n} distinct speed(s), "
            f"at least {min_speeds} needed to fit the six parameters of eq. (10)"
        )


# --------------------------------------------------------------------------- fit
def _de_seed_kwarg(seed) -> dict:
    """scipy >= 1.15 takes ``rng``; older versions ``seed`` (both reproducible)."""
    import inspect

    from scipy.optimize import differential_evolution

    if "rng" in inspect.signature(differential_evolution).parameters:
        return {"rng": np.random.default_rng(seed)}
    return {"seed": seed}


def fit_friction(velocity, friction, bounds=DEFAULT_BOUNDS, seed: int = 0, *,
                 popsize: int = DE_POPSIZE, maxiter: int = DE_MAXITER, tol: float = DE_TOL,
                 method: str = "map", n_segments: Optional[int] = None, gravity: Optional[str] = None,
                 joint: Optional[int] = None, min_speeds: int = MIN_SPEEDS) -> FitResult:
    """Fit g1..g6 of eq. (10) to a friction-velocity map by Differential Evolution.

    Minimises the mean squared residual sum_k (Ff(v_k) - F_k)^2 / N with
    ``scipy.optimize.differential_evolution`` (strategy ``DE_STRATEGY``, Latin-hypercube
    start, L-BFGS-B polish, one worker, seeded: the same seed and map give bit-identical
    parameters).  Search variables are normalised: amplitudes by the data scale and the
    tanh rates g2, g3, g5 as log10, since a rate is only determined up to "saturated at
    every map point" (the curve, not the rate, is what the data fix).  The model uses
    g3 <= g2 (a Stribeck hump, not a dip): a candidate with g3 > g2 is evaluated and
    reported with g3 = g2, i.e. with no Stribeck term.

    Parameters
    ----------
    velocity, friction : array_like, shape (N,)
        The map (rad/s, N m); at least ``min_speeds`` distinct speeds.
    bounds : ParameterBounds or sequence of 6 (lower, upper) pairs
        Search box; default ``DEFAULT_BOUNDS`` (relative amplitudes).  Pairs are absolute.
    seed : int
        Seed of DE.
    popsize, maxiter, tol : int, int, float
        DE population multiplier, generation limit and relative convergence tolerance.
    method, n_segments, gravity, joint : optional
        Provenance recorded in the result (see :class:`FitResult`).

    Returns
    -------
    FitResult
    """
    from scipy.optimize import differential_evolution

    v = np.asarray(velocity, dtype=float)
    f = np.asarray(friction, dtype=float)
    _check_map(v, f, min_speeds)
    f_scale = float(np.max(np.abs(f)))
    v_scale = float(np.max(np.abs(v)))
    box = ParameterBounds.coerce(bounds).resolve(f_scale, v_scale)
    scale = np.array([f_scale, 1.0, 1.0, f_scale, 1.0, f_scale / v_scale])

    lo = np.array(box.lower) / scale
    hi = np.array(box.upper) / scale
    rates = list(_RATE_INDEX)
    lo[rates], hi[rates] = np.log10(lo[rates]), np.log10(hi[rates])
    vn = v[:, None]
    fn = f / f_scale

    def to_gamma(x):
        """Search vector(s) (6,) or (6, S) -> parameters g1..g6 of the same shape."""
        g = np.array(x, dtype=float) * (scale if x.ndim == 1 else scale[:, None])
        g[rates] = 10.0 ** np.asarray(x)[rates]
        g[2] = np.minimum(g[2], g[1])
        return g

    def objective(x):
        x = np.asarray(x)
        single = x.ndim == 1
        g = to_gamma(x.reshape(6, -1))
        r = friction_value(vn, *g) / f_scale - fn[:, None]
        cost = np.mean(r * r, axis=0)
        return float(cost[0]) if single else cost

    res = differential_evolution(
        objective, list(zip(lo, hi)), strategy=DE_STRATEGY, popsize=popsize, maxiter=maxiter, tol=tol,
        polish=True, workers=1, vectorized=True, updating="deferred", init="latinhypercube",
        **_de_seed_kwarg(seed),
    )
    gamma = to_gamma(np.asarray(res.x))
    model = FrictionModel(gamma)
    resid = friction_value(v, *gamma) - f
    rms = float(np.sqrt(np.mean(resid ** 2)))
    ss_tot = float(np.sum((f - f.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else float("nan")
    return FitResult(
        model=model, rms=rms, r2=r2, velocity=_frozen_array(v), friction=_frozen_array(f),
        n_segments=int(v.size if n_segments is None else n_segments), method=method, seed=int(seed),
        bounds=box, gravity=gravity, nfev=int(res.nfev), nit=int(res.nit), message=str(res.message),
        joint=joint,
    )


# --------------------------------------------------------------------------- end to end
def plot_friction_fit(result: FitResult, path: str | PathLike, *, title: Optional[str] = None,
                      image_format: str = "png") -> None:
    """Figure 6 of the paper: the friction-velocity map and the fitted eq. (10).

    Left: both directions on a linear velocity axis; right: |F| against |v| on a log
    axis, where the Stribeck region shows.  Uses matplotlib's Agg canvas (no display,
    no pyplot state).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    v, f = result.velocity, result.friction
    vmin, vmax = result.velocity_range
    fig = Figure(figsize=(10, 4), layout="constrained")
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    grid = np.linspace(-1.05 * vmax, 1.05 * vmax, 2001)
    ax1.plot(v, f, "o", ms=4, label="friction-velocity map")
    ax1.plot(grid, result.predict(grid), "-", label="fitted eq. (10)")
    ax1.set_xlabel("joint velocity (rad/s)")
    ax1.set_ylabel("friction torque (N m)")
    ax1.grid(True, alpha=0.3)
    ax1.legend(loc="upper left")
    sgrid = np.geomspace(vmin / 2.0, 1.05 * vmax, 800)
    pos, neg = v > 0, v < 0
    ax2.semilogx(v[pos], f[pos], "o", ms=4, label="forward")
    ax2.semilogx(-v[neg], -f[neg], "x", ms=5, label="backward (mirrored)")
    ax2.semilogx(sgrid, result.predict(sgrid), "-", label="fitted eq. (10)")
    ax2.set_xlabel("|joint velocity| (rad/s)")
    ax2.set_ylabel("|friction torque| (N m)")
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(loc="upper left")
    g = ", ".join(f"{n}={x:.4g}" for n, x in zip(PARAMETER_NAMES, result.gamma))
    head = title or ("Friction identification" + (f", joint {result.joint}" if result.joint else ""))
    fig.suptitle(f"{head}  (method {result.method}, rms {result.rms:.3g} N m, R$^2$ {result.r2:.4f})\n{g}",
                 fontsize=9)
    fig.savefig(path, format=image_format, dpi=120)


def _temp_beside(path: str, suffix: str) -> str:
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix="." + os.path.basename(path) + ".", suffix=suffix)
    os.close(fd)
    return tmp


def identify_friction(csv_path: str | PathLike, out_json: str | PathLike, joint: Optional[int] = None,
                      png: Optional[str | PathLike] = None, seed: int = 0, method: str = "pairing", *,
                      gravity: Optional[Callable] = None, cutoff_hz: float = DEFAULT_VELOCITY_CUTOFF_HZ,
                      bounds=DEFAULT_BOUNDS, min_speeds: int = MIN_SPEEDS, popsize: int = DE_POPSIZE,
                      maxiter: int = DE_MAXITER, **segment_options) -> FitResult:
    """Section 5.2 end to end: CSV in, friction parameters (JSON) and Figure 6 (PNG) out.

    A joint log (``t, q, tau`` or ``t, q[N], tau[N]``) goes through
    :func:`estimate_velocity`, :func:`detect_segments`, :func:`friction_map` (with
    ``method``) and :func:`fit_friction`; a prepared map (``velocity, friction``,
    detected by its header) goes straight to the fit (method "map").

    The JSON is ``FrictionModel.to_dict()`` of the fitted joint plus a ``"fit"`` section
    (rms, r2, seed, bounds, method, gravity, n_segments, velocity range, the map, DE
    statistics, source file, joint, velocity cut-off).  Both files are first written to
    temporary files beside their targets and moved into place only when everything
    succeeded, so bad data leaves nothing written.

    Parameters
    ----------
    csv_path : path-like
        Input CSV.
    out_json : path-like
        Where the parameters go (load them with ``FrictionModel.load``).
    joint : int, optional
        1-based joint of a multi-joint log.
    png : path-like, optional
        Where the figure goes.
    seed, method, gravity, cutoff_hz, bounds, min_speeds, popsize, maxiter, **segment_options
        Passed on to the steps above.

    Returns
    -------
    FitResult
    """
    csv_path, out_json = os.fspath(csv_path), os.fspath(out_json)
    png = None if png is None else os.fspath(png)
    for target in (out_json, png):
        if target is not None and not os.path.isdir(os.path.dirname(os.path.abspath(target))):
            raise FileNotFoundError(f"output folder of {target} does not exist")
    header, rows, lines = _read_csv(csv_path)
    extra = {"source": os.path.basename(csv_path)}
    if _is_map_header(header):
        fmap = _map_from_table(header, rows, lines, csv_path)
        if gravity is not None:
            raise ValueError("a prepared friction map has no positions: gravity cannot be subtracted")
    else:
        log = _joint_log_from_table(header, rows, lines, csv_path, joint)
        joint = log.joint
        fmap = friction_map(log, method, gravity, min_speeds=min_speeds, cutoff_hz=cutoff_hz, **segment_options)
        extra.update(velocity_cutoff_hz=cutoff_hz, n_unpaired_segments=fmap.n_unpaired)
    result = fit_friction(fmap.velocity, fmap.friction, bounds, seed, popsize=popsize, maxiter=maxiter,
                          method=fmap.method, n_segments=fmap.n_segments, gravity=fmap.gravity, joint=joint,
                          min_speeds=min_speeds)
    result = dataclasses.replace(result, extra=extra)

    temps = []
    try:
        tmp_json = _temp_beside(out_json, ".json")
        temps.append(tmp_json)
        with open(tmp_json, "w", encoding="utf-8") as fh:
            json.dump(result.to_dict(), fh, indent=2)
            fh.write("\n")
        if png is not None:
            tmp_png = _temp_beside(png, ".png")
            temps.append(tmp_png)
            plot_friction_fit(result, tmp_png)
        os.replace(tmp_json, out_json)
        if png is not None:
            os.replace(tmp_png, png)
    finally:
        for tmp in temps:
            if os.path.exists(tmp):
                os.remove(tmp)
    return result


# --------------------------------------------------------------------------- synthetic data
def synthetic_friction_log(gamma, velocities, gravity: Optional[Callable] = None, dt: float = 1e-3,
                           quantisation: Optional[float] = None, torque_noise_std: float = 0.0, seed: int = 0,
                           *, inertia: float = SYNTH_INERTIA, acceleration: float = SYNTH_ACCELERATION,
                           hold_time: float = SYNTH_HOLD_TIME, max_span: float = SYNTH_MAX_SPAN,
                           dwell_time: float = SYNTH_DWELL_TIME, q_start: float = 0.0,
                           directions: str = "both") -> dict:
    """A constant-velocity identification log of one joint with known friction.

    For each speed v in ``velocities``: rest, ramp (``acceleration``) to +v, hold for
    ``min(hold_time, max_span / v)``, ramp to rest, then the same at -v, which retraces
    the positions of the +v run (so gravity pairing applies).  The torque is

        tau = G(q) + Ff(dq) + inertia * ddq + noise,

    with Ff of eq. (10), G = ``gravity`` (vectorised callable, or none) and white
    Gaussian noise of ``torque_noise_std``.  The returned positions are rounded to
    multiples of ``quantisation`` (rad; an encoder of N counts through a gear of ratio
    r resolves 2 pi / (N r)).

    Parameters
    ----------
    gamma : sequence of 6 floats or FrictionModel (one joint)
    velocities : sequence of float
        Speeds (rad/s, > 0).
    directions : {"both", "positive", "negative"}
        Which directions are run.

    Returns
    -------
    dict
        ``t``, ``q``, ``tau`` arrays (write them with :func:`save_joint_log`).
    """
    g = FrictionModel(gamma.gamma if isinstance(gamma, FrictionModel) else gamma)
    if g.n_joints != 1:
        raise ValueError(f"synthetic_friction_log: one joint's parameters expected, got {g.n_joints}")
    speeds = np.asarray(velocities, dtype=float).ravel()
    if speeds.size == 0 or np.any(~np.isfinite(speeds)) or np.any(speeds <= 0):
        raise ValueError(f"velocities must be finite and > 0, got {velocities!r}")
    signs = {"both": (1.0, -1.0), "positive": (1.0,), "negative": (-1.0,)}.get(directions)
    if signs is None:
        raise ValueError(f"directions = {directions!r}: expected 'both', 'positive' or 'negative'")
    if not dt > 0:
        raise ValueError(f"dt = {dt}: must be > 0")

    def steps(duration):
        return max(1, int(math.ceil(duration / dt - 1e-9)))

    pieces = [(steps(dwell_time), 0.0, 0.0)]  # (samples, v_start, v_end), v linear over a piece
    for v in speeds:
        hold = steps(min(hold_time, max_span / v))
        ramp = steps(v / acceleration)
        for s in signs:
            pieces += [(ramp, 0.0, s * v), (hold, s * v, s * v), (ramp, s * v, 0.0), (steps(dwell_time), 0.0, 0.0)]
    vel, acc = [], []
    for n, v0, v1 in pieces:
        k = np.arange(n)
        vel.append(v0 + (v1 - v0) * k / n)
        acc.append(np.full(n, (v1 - v0) / (n * dt)))
    vel.append([0.0])
    acc.append([0.0])
    dq, ddq = np.concatenate(vel), np.concatenate(acc)
    t = np.arange(dq.size) * dt
    q = q_start + np.concatenate(([0.0], np.cumsum(0.5 * (dq[1:] + dq[:-1]) * dt)))  # exact: dq piecewise linear
    tau = g(dq[:, None])[:, 0] + inertia * ddq
    if gravity is not None:
        tau = tau + _eval_gravity(gravity, q)
    if torque_noise_std > 0:
        tau = tau + np.random.default_rng(seed).normal(0.0, torque_noise_std, tau.size)
    if quantisation is not None:
        if not quantisation > 0:
            raise ValueError(f"quantisation = {quantisation}: must be > 0 (rad) or None")
        q = np.round(q / quantisation) * quantisation
    return {"t": t, "q": q, "tau": tau}


def save_joint_log(path: str | PathLike, data: Mapping[str, np.ndarray]) -> None:
    """Write ``data['t']``, ``data['q']``, ``data['tau']`` as a joint-log CSV.

    ``q`` and ``tau`` of shape (N,) give columns ``t, q, tau``; of shape (N, n) they give
    ``t, q[1], tau[1], ..., q[n], tau[n]``.  Values are written to full double precision.
    """
    t = np.asarray(data["t"], dtype=float)
    q = np.asarray(data["q"], dtype=float)
    tau = np.asarray(data["tau"], dtype=float)
    if q.ndim == 1:
        names = ["t", "q", "tau"]
        table = np.column_stack((t, q, tau))
    else:
        names = ["t"] + [f"{kind}[{j + 1}]" for j in range(q.shape[1]) for kind in ("q", "tau")]
        table = np.column_stack([t] + [c for j in range(q.shape[1]) for c in (q[:, j], tau[:, j])])
    np.savetxt(path, table, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
