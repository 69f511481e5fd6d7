"""Figures like the paper's Figures 2-4 (matplotlib, Agg backend, PNG)."""
from __future__ import annotations

import numpy as np

__all__ = ["plot_errors_in_funnel", "plot_observer_errors", "plot_torques", "plot_joint_errors",
           "plot_cartesian_errors", "COLORS", "LABELS", "CAPTIONS"]

from .core.controllers import KINDS

#: Curve colour and legend label per controller, from the registry (plus the LESO of Figure 3).
COLORS = {**{k: kind.color for k, kind in KINDS.items()}, "leso": "tab:blue"}
LABELS = {k: kind.label for k, kind in KINDS.items()}
#: Split between the "transient" and "steady-state" panels (s).
TRANSIENT_END = 1.0
#: The steady-state panels of Figure 2 span this many times the funnel's final half-width either way.
STEADY_SPAN = 1.6
#: What each figure of the studies shows, by file name: the captions of a study's report.html.
CAPTIONS = {
    "fig2_errors_in_funnel.png": "Figure 2: the tracking error e = q \u2212 q_ref of each controller and joint against the "
                                 "prescribed bounds; left the transient (the first second), right the steady state "
                                 "at the scale of the funnel's end, with each controller's largest |e| there.",
    "fig3_observer_errors.png": "Figure 3: the estimation error f \u2212 x\u03023 of the lumped uncertainty, PPC-VGFESO's "
                                "variable-gain observer against a constant-gain LESO on the same run; left the "
                                "start-up, right the rest.",
    "fig4_torques.png": "Figure 4: the joint torques \u03c4 of each controller, with the torque limits.",
    "fig11_cartesian_errors.png": "Figure 11: the end-point error |p \u2212 p_d| (mm, log scale) of each controller in "
                                  "each Cartesian case, over the scoring window.",
}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path):
    from .io import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png", pil_kwargs={"optimize": True})   # the same pixels, ~5 % fewer bytes


def plot_errors_in_funnel(results: dict, funnel, path, transient_end: float = TRANSIENT_END) -> None:
    """Figure 2: tracking error of each controller and joint with the prescribed bounds.

    ``results`` maps controller name -> ClosedLoopResult.
    """
    plt = _pyplot()
    first = next(iter(results.values()))
    n = first.n_joints
    fig, axes = plt.subplots(n, 2, figsize=(11, 3.2 * n), squeeze=False)
    t = first.data["time"]
    lower, upper = funnel.bounds(t)
    for j in range(n):
        for col, (lo, hi) in enumerate(((0.0, transient_end), (transient_end, t[-1]))):
            ax = axes[j, col]
            w = (t >= lo) & (t <= hi)
            peaks = []
            for name, res in results.items():
                e = res.column("q", j + 1) - res.column("q_ref", j + 1)
                ax.plot(t[w], e[w], color=COLORS.get(name), lw=1.0, label=LABELS.get(name, name))
                peaks.append(f"{LABELS.get(name, name)} {float(np.max(np.abs(e[w]))):.2g}")
            ax.plot(t[w], upper[w, j], "k--", lw=0.9, label="prescribed bounds")
            ax.plot(t[w], lower[w, j], "k--", lw=0.9)
            if col == 1:
                # Scaled to the funnel's end, not to its start or to the worst curve: a law that keeps to
                # the funnel shows against it; a curve beyond the panel is clipped, its peak is in the text.
                span = STEADY_SPAN * max(float(upper[w, j][-1]), -float(lower[w, j][-1]))
                ax.set_ylim(-span, span)
                ax.text(0.99, 0.97, "max |e| (rad): " + ", ".join(peaks), transform=ax.transAxes, fontsize=7.5,
                        ha="right", va="top", bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none", "pad": 1.5})
            ax.set_title(f"joint {j + 1}: {'transient' if col == 0 else 'steady state'}")
            ax.set_xlabel("t (s)")
            ax.set_ylabel("e (rad)")
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def plot_observer_errors(result, path, other: str = "leso", startup_end: float = 0.6) -> None:
    """Figure 3: estimation error f - x3h of the VGFESO and of a constant-gain LESO on the same data."""
    plt = _pyplot()
    t = result.data["time"]
    n = result.n_joints
    fig, axes = plt.subplots(n, 2, figsize=(11, 3.2 * n), squeeze=False)
    for j in range(n):
        f = result.column("f", j + 1)
        vg = f - result.column("x3_hat", j + 1)
        le = f - result.column(f"{other}_x3_hat", j + 1)
        for col, (lo, hi) in enumerate(((0.0, startup_end), (startup_end, t[-1]))):
            ax = axes[j, col]
            w = (t >= lo) & (t <= hi)
            ax.plot(t[w], le[w], color=COLORS["leso"], lw=0.9, label="LESO (constant gain, no friction model)")
            ax.plot(t[w], vg[w], color=COLORS["ppc_vgfeso"], lw=0.9, label="VGFESO")
            if col == 0:
                ax.set_yscale("symlog", linthresh=10.0)
            ax.set_title(f"joint {j + 1}: {'start-up' if col == 0 else 'after start-up'}")
            ax.set_xlabel("t (s)")
            ax.set_ylabel("f - x3_hat (rad/s^2)")
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def plot_torques(results: dict, torque_limit, path) -> None:
    """Figure 4: control torques of each controller and joint, with the actuator limits."""
    plt = _pyplot()
    first = next(iter(results.values()))
    n = first.n_joints
    fig, axes = plt.subplots(n, 1, figsize=(11, 3.0 * n), squeeze=False)
    for j in range(n):
        ax = axes[j, 0]
        for name, res in results.items():
            ax.plot(res.data["time"], res.column("tau", j + 1), color=COLORS.get(name), lw=0.8,
                    label=LABELS.get(name, name))
        lim = torque_limit[j]
        if np.isfinite(lim):
            ax.axhline(lim, color="k", ls=":", lw=0.8)
            ax.axhline(-lim, color="k", ls=":", lw=0.8, label="torque limit")
        ax.set_title(f"joint {j + 1}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("tau (N m)")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, ncol=4)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def plot_joint_errors(results: dict, funnel, joints, window, path, title: str) -> None:
    """Tracking error of the given joints (1-based) over ``window`` (s) with the bounds; one panel per joint."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(joints), figsize=(5.5 * len(joints), 3.6), squeeze=False)
    first = next(iter(results.values()))
    t = first.data["time"]
    lower, upper = funnel.bounds(t)
    w = (t >= window[0]) & (t <= window[1])
    for k, j in enumerate(joints):
        ax = axes[0, k]
        for name, res in results.items():
            e = res.column("q", j) - res.column("q_ref", j)
            ax.plot(t[w], e[w], color=COLORS.get(name), lw=1.0, label=LABELS.get(name, name))
        ax.plot(t[w], upper[w, j - 1], "k--", lw=0.9, label="prescribed bounds")
        ax.plot(t[w], lower[w, j - 1], "k--", lw=0.9)
        if window[0] > 0:
            span = 1.5 * float(np.max(np.abs([res.column("q", j)[w] - res.column("q_ref", j)[w]
                                              for res in results.values()])))
            ax.set_ylim(-max(span, 1e-6), max(span, 1e-6))
        ax.set_title(f"joint {j}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("e (rad)")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def plot_cartesian_errors(results_by_case: dict, windows: dict, path) -> None:
    """Figure 11: end-point error |p - p_d| (mm) per Cartesian case and controller."""
    plt = _pyplot()
    cases = sorted(results_by_case)
    fig, axes = plt.subplots(len(cases), 1, figsize=(11, 3.0 * len(cases)), squeeze=False)
    for k, n in enumerate(cases):
        ax = axes[k, 0]
        for name, res in results_by_case[n].items():
            d = res.data
            t = d["time"]
            w = (t >= windows[n][0]) & (t <= windows[n][1])
            err = 1e3 * np.sqrt((d["x"] - d["x_d"]) ** 2 + (d["y"] - d["y_d"]) ** 2 + (d["z"] - d["z_d"]) ** 2)
            ax.plot(t[w], err[w], color=COLORS.get(name), lw=0.9, label=LABELS.get(name, name))
        ax.set_yscale("log")
        ax.set_title(f"Case {n}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("end-point error (mm)")
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
