"""Data records of the identification and their CSV input/output.

:class:`JointLog` (samples of one joint), :class:`Segment` (one steady constant-velocity
stretch of a log) and :class:`FrictionMap` (friction-velocity points), the checks of
their contents, :func:`read_joint_log` / :func:`read_friction_map` (CSV in, ``t, q, tau``,
``t, q[N], tau[N]`` or ``velocity, friction``) and :func:`save_joint_log` (CSV out).
"""
from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from os import PathLike
from typing import Mapping, Optional

import numpy as np

from .errors import IdentificationError

#: Fewest samples accepted in a joint log (the zero-phase filter needs padding).
MIN_SAMPLES = 50

#: The fit needs at least this many distinct speeds (eq. (10) has six parameters); a
#: joint log needs one steady segment per speed and direction.
MIN_SPEEDS = 6

#: Two speeds are distinct when they differ by more than this fraction (relative);
#: pairing (:mod:`.segmentation`) also pairs a forward and a backward segment when
#: their speeds differ by at most this fraction of the larger.
PAIR_SPEED_RTOL = 0.1

#: Columns of the two CSV layouts.
TIME_COLUMN = "t"
MAP_COLUMNS = ("velocity", "friction")
_JOINT_COLUMN = re.compile(r"^(q|tau)\[(\d+)\]$")
#: Optional column of a joint log: the commanded speed of the tested joint (rad/s), ``v_ref`` or ``v_ref[N]``.
#: Where present, the constant-velocity segments are the stretches where it is constant and not zero.
REFERENCE_COLUMN = "v_ref"


# --------------------------------------------------------------------------- data types
def frozen_array(x) -> np.ndarray:
    a = np.array(x, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class JointLog:
    """Samples of one joint: time ``t`` (s), position ``q`` (rad), torque ``tau`` (N m), and optionally the
    commanded speed ``v_ref`` (rad/s) of the experiment that made it."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    joint: Optional[int] = None
    source: str = ""
    v_ref: Optional[np.ndarray] = None

    def __post_init__(self):
        names = ("t", "q", "tau") + (() if self.v_ref is None else ("v_ref",))
        for name in names:
            object.__setattr__(self, name, frozen_array(getattr(self, name)))
        shapes = {getattr(self, name).shape for name in names}
        if len(shapes) != 1 or self.t.ndim != 1:
            raise IdentificationError(
                f"joint log: {', '.join(names)} must be 1-D arrays of one length, got shapes "
                f"{', '.join(str(getattr(self, name).shape) for name in names)}"
            )
        check_finite({name: getattr(self, name) for name in names})
        check_increasing(self.t)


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
        object.__setattr__(self, "velocity", frozen_array(self.velocity))
        object.__setattr__(self, "friction", frozen_array(self.friction))


# --------------------------------------------------------------------------- validators
def check_finite(columns: Mapping[str, np.ndarray], first_line: Optional[Mapping[str, np.ndarray]] = None):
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


def check_increasing(t: np.ndarray, lines: Optional[np.ndarray] = None):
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
def read_csv(path) -> tuple:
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
    check_finite(out, lines)
    return out


def _missing(missing, header, path):
    return IdentificationError(
        f"{path}: missing columns: {', '.join(missing)}; present: {', '.join(header) or '(none)'}"
    )


def is_map_header(header) -> bool:
    return any(name in header for name in MAP_COLUMNS)


def joint_log_from_table(header, rows, lines, path, joint) -> JointLog:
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
        reference = f"{REFERENCE_COLUMN}[{joint}]"
    else:
        if joint not in (None, 1):
            raise IdentificationError(
                f"{path}: joint {joint} requested, but the file holds a single joint "
                f"(columns t, q, tau; present: {', '.join(header)})"
            )
        names = [TIME_COLUMN, "q", "tau"]
        reference = REFERENCE_COLUMN
    missing = [n for n in names if n not in header]
    if missing:
        raise _missing(missing, header, path)
    if len(rows) < MIN_SAMPLES:
        raise IdentificationError(
            f"{path}: data too short: {len(rows)} samples, at least {MIN_SAMPLES} needed"
        )
    if reference in header:
        names.append(reference)
    cols = _columns(header, rows, lines, names, path)
    check_increasing(cols[TIME_COLUMN], lines)
    return JointLog(cols[names[0]], cols[names[1]], cols[names[2]], joint=joint, source=str(path),
                    v_ref=cols.get(reference))


def read_joint_log(path: str | PathLike, joint: Optional[int] = None) -> JointLog:
    """Read a joint log CSV.

    Parameters
    ----------
    path : path-like
        CSV with a header line: ``t, q, tau`` for one joint, or ``t, q[1], tau[1], q[2],
        tau[2], ...`` for several, each optionally with the commanded speed ``v_ref`` (or
        ``v_ref[N]``) (other columns are ignored; '#' lines before the header are skipped).
    joint : int, optional
        1-based joint number; required when the file holds several joints.

    Raises
    ------
    IdentificationError
        Missing columns, non-numeric/NaN/inf values, time not strictly increasing, fewer
        than ``MIN_SAMPLES`` rows, or an ambiguous joint.
    """
    header, rows, lines = read_csv(path)
    if is_map_header(header):
        raise IdentificationError(
            f"{path}: this is a friction map (columns {', '.join(MAP_COLUMNS)}), not a joint log; "
            f"use read_friction_map"
        )
    return joint_log_from_table(header, rows, lines, path, joint)


def read_friction_map(path: str | PathLike) -> FrictionMap:
    """Read a prepared friction-velocity map CSV with columns ``velocity``, ``friction``."""
    header, rows, lines = read_csv(path)
    return map_from_table(header, rows, lines, path)


def map_from_table(header, rows, lines, path) -> FrictionMap:
    missing = [n for n in MAP_COLUMNS if n not in header]
    if missing:
        raise _missing(missing, header, path)
    cols = _columns(header, rows, lines, MAP_COLUMNS, path)
    v, f = cols["velocity"], cols["friction"]
    check_map(v, f)
    return FrictionMap(v, f, method="map", n_segments=int(v.size))


def distinct_speeds(v: np.ndarray, rtol: float = PAIR_SPEED_RTOL) -> int:
    """Number of clusters of |v| > 0 separated by more than ``rtol`` (relative)."""
    s = np.sort(np.abs(v[v != 0]))
    if s.size == 0:
        return 0
    return 1 + int(np.count_nonzero(s[1:] > s[:-1] * (1.0 + rtol)))


def check_map(v: np.ndarray, f: np.ndarray, min_speeds: int = MIN_SPEEDS):
    if v.ndim != 1 or v.shape != f.shape:
        raise IdentificationError(
            f"friction map: velocity and friction must be 1-D of one length, got {v.shape} and {f.shape}"
        )
    check_finite({"velocity": v, "friction": f})
    n = distinct_speeds(v)
    if n < min_speeds:
        raise IdentificationError(
            f"friction map: too few points: {n} distinct speed(s) in {v.size} point(s), at least "
            f"{min_speeds} needed to fit the six parameters of eq. (10)"
        )
    if not np.any(f != 0):
        raise IdentificationError("friction map: every friction value is zero")


# --------------------------------------------------------------------------- CSV output
def save_joint_log(path: str | PathLike, data: Mapping[str, np.ndarray]) -> None:
    """Write ``data['t']``, ``data['q']``, ``data['tau']`` as a joint-log CSV.

    ``q`` and ``tau`` of shape (N,) give columns ``t, q, tau`` (and ``v_ref`` where ``data`` has it); of
    shape (N, n) they give ``t, q[1], tau[1], ..., q[n], tau[n]``.  Values are written to full double
    precision.
    """
    t = np.asarray(data["t"], dtype=float)
    q = np.asarray(data["q"], dtype=float)
    tau = np.asarray(data["tau"], dtype=float)
    if q.ndim == 1:
        names = ["t", "q", "tau"]
        table = np.column_stack((t, q, tau))
        if data.get("v_ref") is not None:
            names.append(REFERENCE_COLUMN)
            table = np.column_stack((table, np.asarray(data["v_ref"], dtype=float)))
    else:
        names = ["t"] + [f"{kind}[{j + 1}]" for j in range(q.shape[1]) for kind in ("q", "tau")]
        table = np.column_stack([t] + [c for j in range(q.shape[1]) for c in (q[:, j], tau[:, j])])
    np.savetxt(path, table, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
