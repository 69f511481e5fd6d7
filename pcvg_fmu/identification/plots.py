"""Figure 6 of the paper: the friction-velocity map and the fitted eq. (10).

matplotlib is imported only when a figure is drawn.
"""
from __future__ import annotations

from os import PathLike
from typing import Optional

import numpy as np

from ..core.friction import PARAMETER_NAMES
from .fitting import FitResult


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
