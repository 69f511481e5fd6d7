"""Per-joint tracking metrics of a closed-loop run (layout of ``metrics.json``)."""
from __future__ import annotations

import math

import numpy as np

from ..core.performance import performance_function

__all__ = ["Funnel", "run_summary", "joint_metrics", "ERROR_WINDOWS", "RMS_WINDOW", "X3_PEAK_WINDOW", "metrics_table",
           "windows_for"]

#: The paper's Section 4 windows (10 s run): (start, end) in seconds of the max-abs-error metrics,
#: of the RMS error, and of the observer's start-up peak.  Each metric's key names its window
#: (``max_abs_error_3_10``, ``rms_error_1_10``), so a study with other windows reports other keys.
ERROR_WINDOWS = ((0.0, 0.5), (0.5, 3.0), (3.0, 10.0))
RMS_WINDOW = (1.0, 10.0)
X3_PEAK_WINDOW = (0.0, 0.5)


def windows_for(duration: float) -> dict:
    """The paper's windows, ended at ``duration`` instead of 10 s (for shorter runs), as keyword arguments."""
    end = float(duration)
    errs = tuple((lo, min(hi, end)) for lo, hi in ERROR_WINDOWS if lo < end)
    return dict(error_windows=errs, rms_window=(RMS_WINDOW[0], min(RMS_WINDOW[1], end)), x3_window=X3_PEAK_WINDOW)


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


def joint_metrics(t, e, tau, torque_limit, funnel: Funnel, x3_hat=None, *, error_windows=ERROR_WINDOWS,
                  rms_window=RMS_WINDOW, x3_window=X3_PEAK_WINDOW) -> list[dict]:
    """Metrics for each joint.

    Parameters
    ----------
    t : (T,) ; e, tau : (T, n) ; torque_limit : (n,) ; x3_hat : (T, n) or None
    error_windows, rms_window, x3_window : (start, end) in seconds
        The windows of the max-abs-error, RMS-error and observer-peak
        metrics; the keys name them (``rms_error_1_6`` for ``(1, 6)``).
    """
    t, e, tau = np.asarray(t), np.asarray(e), np.asarray(tau)
    lower, upper = funnel.bounds(t)
    inside = (e > lower) & (e < upper)
    out = []
    for j in range(e.shape[1]):
        m = {}
        for lo, hi in error_windows:
            w = _window(t, lo, hi)
            m[f"max_abs_error_{_key(lo, hi)}"] = float(np.max(np.abs(e[w, j]))) if w.any() else None
        w = _window(t, *rms_window)
        m[f"rms_error_{_key(*rms_window)}"] = float(np.sqrt(np.mean(e[w, j] ** 2))) if w.any() else None
        m["fraction_inside_bounds"] = float(np.mean(inside[:, j]))
        bad = np.flatnonzero(~inside[:, j])
        m["first_violation_time"] = float(t[bad[0]]) if bad.size else None
        m["max_abs_torque"] = float(np.max(np.abs(tau[:, j])))
        lim = float(torque_limit[j])
        m["fraction_saturated"] = float(np.mean(np.abs(tau[:, j]) >= lim * (1 - 1e-12))) if math.isfinite(lim) else 0.0
        if x3_hat is not None:
            w = _window(t, *x3_window)
            m[f"peak_abs_x3_hat_{_key(*x3_window)}"] = float(np.max(np.abs(np.asarray(x3_hat)[w, j])))
        else:
            m[f"peak_abs_x3_hat_{_key(*x3_window)}"] = None
        out.append(m)
    return out


def metrics_table(metrics: dict) -> str:
    """A fixed-width text table of ``metrics["controllers"]`` (one row per controller and joint)."""
    first = next((e["joints"][0] for e in metrics["controllers"].values() if e["joints"]), {})
    windowed = []
    for prefix, label, fmt in (("max_abs_error_", "max|e| ", "{:.4g}"), ("rms_error_", "rms e ", "{:.3g}")):
        for key in first:
            if key.startswith(prefix):
                windowed.append((label + key[len(prefix):].replace("_", "-"), key, fmt))
    cols = windowed + [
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


def run_summary(data, n_joints: int) -> list[str]:
    """The lines ``pcvg simulate`` prints after a run of ``data`` (a result table with ``q[i]``, ``q_ref[i]``):
    per joint the largest and the final tracking error, and for a PPC-VGFESO controller whose joint started
    outside its funnel (``start_offset[i]`` non-zero at the first sample) how far, and over how long the
    start-up shift of the funnel (docs/equations.md, section 5b) brought it in."""
    lines = []
    names = set(data.dtype.names)
    t = data["time"]
    for j in range(1, n_joints + 1):
        e = data[f"q[{j}]"] - data[f"q_ref[{j}]"]
        lines.append(f"joint {j}: max |e| = {abs(e).max():.4g} rad, final e = {e[-1]:.3g} rad")
        offset = data[f"start_offset[{j}]"] if f"start_offset[{j}]" in names else None
        shifted = np.nonzero(offset)[0] if offset is not None else ()
        if len(shifted):
            first, last = shifted[0], shifted[-1]
            span = (f"over {t[last + 1] - t[first]:.3g} s" if last + 1 < len(t) else "until the end of the run")
            inside = (f"; inside the stated funnel {data[f'inside[{j}]'].mean():.1%} of the samples"
                      if f"inside[{j}]" in names else "")
            lines.append(f"  joint {j} started {offset[first]:+.4g} rad off its funnel's centre: the controller "
                         f"shifted its funnel back {span} (start_offset[{j}]; start_mode = 0 is the paper's "
                         f"start){inside}")
    return lines
