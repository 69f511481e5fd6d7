"""From a joint log to a friction-velocity map.

:func:`detect_segments` finds the steady constant-velocity segments (rule below);
:func:`friction_map` turns them into one map point per segment and direction, removing
the position-dependent (gravity) torque by forward/backward pairing, a user model, or
not at all.
"""
from __future__ import annotations

from typing import Callable, Optional, Sequence

import numpy as np

from .errors import IdentificationError
from .filtering import DEFAULT_VELOCITY_CUTOFF_HZ, estimate_velocity, sample_period
from .logs import MIN_SAMPLES, MIN_SPEEDS, PAIR_SPEED_RTOL, FrictionMap, JointLog, Segment, distinct_speeds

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
#: Commanded segments (a log with ``v_ref``): this much (s) is cut from the start of each stretch of
#: constant commanded speed (the loop settling on the new friction torque), ``SEGMENT_TRIM_S`` from its end.
SEGMENT_SETTLE_S = 0.25

#: Pairing: a forward and a backward segment pair when their speeds differ by at most
#: ``PAIR_SPEED_RTOL`` (see :mod:`.logs`) of the larger and their position ranges overlap
#: by at least this fraction of the shorter range.
PAIR_MIN_OVERLAP = 0.5
#: Pairing: the overlap is cut into position bins; tau(q) of each direction is the bin mean (robust to
#: encoder quantisation and repeated q values) and the friction the mean over the bins, an average over
#: *position*.  At least this many bins ...
PAIR_BINS = 16
#: ... and more where the segments have the samples, one bin per this many samples of the shorter one:
#: narrow bins keep a position-periodic torque (gear ripple) out of the friction.  Averaged over time
#: instead, a ripple biases it: the joint slows down where the ripple brakes it and lingers there, so the
#: time mean of the ripple opposes the motion in both directions and pairing cannot cancel it (+0.1 to
#: +0.3 N m at 0.3 rad/s on the Elfin3 under its real-drive preset with 16 bins).
PAIR_SAMPLES_PER_BIN = 10
#: Pairing: a bin is used only when both directions have this many samples in it.
PAIR_MIN_BIN_SAMPLES = 3

GRAVITY_METHODS = ("pairing", "model", "none")


# --------------------------------------------------------------------------- segments
def _runs(mask: np.ndarray) -> list:
    """(start, stop) of each run of True in a boolean array."""
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def _speed_tol(m, rtol, atol):
    return np.maximum(rtol * np.abs(m), atol)


def _segment(t, q, j0, j1, sign=None) -> Optional[Segment]:
    ts, qs = t[j0:j1], q[j0:j1]
    speed = float(np.polyfit(ts - ts[0], qs, 1)[0])
    if sign is not None and speed * sign <= 0:
        return None
    return Segment(int(j0), int(j1), float(ts[0]), float(ts[-1]), speed, float(qs.min()), float(qs.max()))


def commanded_segments(t, q, v_ref, *, min_speed: float = SEGMENT_MIN_SPEED, settle_s: float = SEGMENT_SETTLE_S,
                       trim_s: float = SEGMENT_TRIM_S, min_duration_s: float = SEGMENT_MIN_DURATION_S) -> tuple:
    """The constant-velocity segments of a log that carries its commanded speed ``v_ref``.

    Each stretch where ``v_ref`` is constant and at least ``min_speed`` in magnitude, less ``settle_s`` at its
    start and ``trim_s`` at its end, lasting ``min_duration_s`` at least.  The measured velocity is not
    asked to be steady: on a real drive a position-periodic torque ripple modulates it at any speed, while
    the loop holds the *mean* speed (the least-squares slope of q(t) over the segment, the segment's speed).
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    v_ref = np.asarray(v_ref, dtype=float)
    h = sample_period(t)
    same = np.abs(np.diff(v_ref)) <= 1e-12 * np.maximum(np.abs(v_ref[1:]), 1.0)
    steady = np.concatenate(([False], same)) & (np.abs(v_ref) >= min_speed)
    n0, n1 = int(round(settle_s / h)), int(round(trim_s / h))
    segments = []
    for i0, i1 in _runs(steady):
        j0, j1 = i0 + n0, i1 - n1
        if j1 - j0 < 2 or t[j1 - 1] - t[j0] < min_duration_s:
            continue
        seg = _segment(t, q, j0, j1, np.sign(v_ref[i0]))
        if seg is not None:
            segments.append(seg)
    return tuple(segments)


def detect_segments(t, q, velocity=None, *, window_s: float = SEGMENT_WINDOW_S,
                    speed_rtol: float = SEGMENT_SPEED_RTOL, speed_atol: float = SEGMENT_SPEED_ATOL,
                    min_speed: float = SEGMENT_MIN_SPEED, trim_s: float = SEGMENT_TRIM_S,
                    min_duration_s: float = SEGMENT_MIN_DURATION_S,
                    cutoff_hz: float = DEFAULT_VELOCITY_CUTOFF_HZ) -> tuple:
    """Steady constant-velocity segments of a joint log without a commanded speed (else
    :func:`commanded_segments`).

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
    h = sample_period(t)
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
            seg = _segment(t, q, j0, j1, sign)
            if seg is not None:
                segments.append(seg)
    segments.sort(key=lambda s: s.start)
    return tuple(segments)


# --------------------------------------------------------------------------- friction map
def _gravity_name(gravity) -> Optional[str]:
    if gravity is None:
        return None
    return getattr(gravity, "__qualname__", None) or getattr(gravity, "__name__", None) or repr(gravity)


def eval_gravity(gravity, q: np.ndarray) -> np.ndarray:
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
                 pair_bins: Optional[int] = None, **segment_options) -> FrictionMap:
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
    if segments is None and log.v_ref is not None:
        keep = {k: segment_options[k] for k in ("min_speed", "trim_s", "min_duration_s") if k in segment_options}
        segments = commanded_segments(t, q, log.v_ref, **keep)
    elif segments is None:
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
        speeds = distinct_speeds(np.array([s.speed for s in segments]))
        why = (f"; the segments run at {speeds} distinct speed(s) and eq. (10) has six parameters: run the "
               f"experiment at {min_speeds} speeds or more" if speeds < min_speeds else "")
        raise IdentificationError(
            f"too few steady segments: found {len(segments)} ({n_fwd} forward, {n_bwd} backward), "
            f"at least {needed} needed ({min_speeds} speeds in each direction){why}"
        )
    torque = tau if gravity is None else tau - eval_gravity(gravity, q)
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
        bins = pair_bins or max(PAIR_BINS, min(fwd[i].stop - fwd[i].start, bwd[j].stop - bwd[j].start)
                                // PAIR_SAMPLES_PER_BIN)
        fr = _pair_friction(fwd[i], bwd[j], q, torque, bins, PAIR_MIN_BIN_SAMPLES)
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
    n = distinct_speeds(v)
    if n < min_speeds:
        raise IdentificationError(
            f"too few distinct speeds: the {n_segments} steady segments run at {n} distinct speed(s), "
            f"at least {min_speeds} needed to fit the six parameters of eq. (10)"
        )
