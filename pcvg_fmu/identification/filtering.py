"""Joint velocity from sampled positions (Section 5.2): backward difference, then a
zero-phase (forward-backward) Butterworth low-pass; and the uniform sample period it needs."""
from __future__ import annotations

import numpy as np

from .errors import IdentificationError
from .logs import MIN_SAMPLES, check_finite, check_increasing

#: Velocity estimate: cut-off of the second-order Butterworth low-pass (Hz).  It sets
#: the settling time after a speed change (about 2 / cutoff with forward-backward
#: filtering), which the segment trimming below must cover.
DEFAULT_VELOCITY_CUTOFF_HZ = 10.0
#: Order of the Butterworth low-pass (the paper: second order).
BUTTERWORTH_ORDER = 2
#: Sampling must be uniform: every step within this fraction of the median step.
SAMPLING_RTOL = 0.05


# --------------------------------------------------------------------------- velocity
def sample_period(t: np.ndarray, rtol: float = SAMPLING_RTOL) -> float:
    dt = np.diff(t)
    if dt.size == 0:
        raise IdentificationError(f"data too short: {t.size} sample(s)")
    if np.any(dt <= 0):
        check_increasing(t)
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
    check_finite({"t": t, "q": q})
    h = sample_period(t, sampling_rtol)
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
