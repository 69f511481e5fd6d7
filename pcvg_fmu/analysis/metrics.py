"""Per-joint tracking metrics of a closed-loop run (layout of ``metrics.json``)."""
from __future__ import annotations

import math

import numpy as np

from ..core.performance import performance_function

__all__ = ["Funnel", "joint_metrics", "ERROR_WINDOWS", "RMS_WINDOW", "X3_PEAK_WINDOW", "metrics_table"]

#: (start, end) windows in seconds for the max-abs-error metrics.
ERROR_WINDOWS = ((0.0, 0.5), (0.5, 3.0), (3.0, 10.0))
RMS_WINDOW = (1.0, 10.0)
X3_PEAK_WINDOW = (0.0, 0.5)


class Funnel:
    """The prescribed bounds (4)-(5), used to judge every controller alike."""

    def __init__(self, mu0, mu_inf, l, rho1, rho2):
        self.mu0, self.mu_inf, self.l = (np.asarray(a, dtype=float) for a in (mu0, mu_inf, l))
        self.rho1, self.rho2 = np.asarray(rho1, dtype=float), np.asarray(rho2, dtype=float)

    @classmethod
    def from_params(cls, p) -> "Funnel":
        return cls(p.mu0, p.mu_inf, p.l, p.rho1, p.rho2)

    def bounds(self, t):
        """Lower and upper bounds, arrays of shape (T, n)."""
        mu, _ = performance_function(np.asarray(t, dtype=float)[:, None], self.mu0, self.mu_inf, self.l)
        return -self.rho1 * mu, self.rho2 * mu


#: Sample times are k * Ts in floats; windows are closed intervals widened by this.
TIME_TOLERANCE = 1e-9


def _window(t, lo, hi):
    """Samples with lo <= t <= hi (closed: the paper's windows share their end points)."""
    return (t >= lo - TIME_TOLERANCE) & (t <= hi + TIME_TOLERANCE)


def _key(lo, hi):
    return f"{lo:g}_{hi:g}"


def joint_metrics(t, e, tau, torque_limit, funnel: Funnel, x3_hat=None) -> list[dict]:
    """Metrics for each joint.

    Parameters
    ----------
    t : (T,) ; e, tau : (T, n) ; torque_limit : (n,) ; x3_hat : (T, n) or None
    """
    t, e, tau = np.asarray(t), np.asarray(e), np.asarray(tau)
    lower, upper = funnel.bounds(t)
    inside = (e > lower) & (e < upper)
    out = []
    for j in range(e.shape[1]):
        m = {}
        for lo, hi in ERROR_WINDOWS:
            w = _window(t, lo, hi)
            m[f"max_abs_error_{_key(lo, hi)}"] = float(np.max(np.abs(e[w, j]))) if w.any() else None
        w = _window(t, *RMS_WINDOW)
        m[f"rms_error_{_key(*RMS_WINDOW)}"] = float(np.sqrt(np.mean(e[w, j] ** 2))) if w.any() else None
        m["fraction_inside_bounds"] = float(np.mean(inside[:, j]))
        bad = np.flatnonzero(~inside[:, j])
        m["first_violation_time"] = float(t[bad[0]]) if bad.size else None
        m["max_abs_torque"] = float(np.max(np.abs(tau[:, j])))
        lim = float(torque_limit[j])
        m["fraction_saturated"] = float(np.mean(np.abs(tau[:, j]) >= lim * (1 - 1e-12))) if math.isfinite(lim) else 0.0
        if x3_hat is not None:
            w = _window(t, *X3_PEAK_WINDOW)
            m[f"peak_abs_x3_hat_{_key(*X3_PEAK_WINDOW)}"] = float(np.max(np.abs(np.asarray(x3_hat)[w, j])))
        else:
            m[f"peak_abs_x3_hat_{_key(*X3_PEAK_WINDOW)}"] = None
        out.append(m)
    return out


def metrics_table(metrics: dict) -> str:
    """A fixed-width text table of ``metrics["controllers"]`` (one row per controller and joint)."""
    cols = [("max|e| 0-0.5", "max_abs_error_0_0.5", "{:.4g}"), ("max|e| 0.5-3", "max_abs_error_0.5_3", "{:.4g}"),
            ("max|e| 3-10", "max_abs_error_3_10", "{:.4g}"), ("rms e 1-10", "rms_error_1_10", "{:.3g}"),
            ("inside", "fraction_inside_bounds", "{:.1%}"), ("1st exit s", "first_violation_time", "{:.3f}"),
            ("max|tau|", "max_abs_torque", "{:.1f}"), ("sat", "fraction_saturated", "{:.1%}"),
            ("peak|x3h|", "peak_abs_x3_hat_0_0.5", "{:.4g}")]
    head = f"{'controller':<11}{'joint':>6}" + "".join(f"{c[0]:>14}" for c in cols)
    lines = [head, "-" * len(head)]
    for name, entry in metrics["controllers"].items():
        for j, m in enumerate(entry["joints"]):
            cells = []
            for _, key, fmt in cols:
                v = m.get(key)
                cells.append(f"{'-' if v is None else fmt.format(v):>14}")
            lines.append(f"{name:<11}{j + 1:>6}" + "".join(cells))
    return "\n".join(lines)
