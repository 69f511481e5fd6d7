"""The Elfin3 drawing its Cartesian square, as an animated GIF for the study report.

:func:`elfin_animation` turns one closed-loop run of a Cartesian case (Cases
3-5) into a GIF of ``frames`` frames (matplotlib.animation with its Pillow
writer; Pillow comes with matplotlib): on the left the arm in 3-D (the link
frames' origins from the plant's own kinematics,
``plant_models.elfin3.Elfin3Arm.link_poses``), the desired square and the path
the tool point has drawn so far; on the right, against the same time cursor,
every joint's tracking error inside the prescribed funnel (4)-(5) and the
end-point error |p - p_d| in mm.  The frames span the case's score window
(the square and the rest after it; the lead-in hold is static), or the whole
run if it ends before the square starts.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["elfin_animation", "ANIMATION_FRAMES", "ANIMATION_FPS", "ANIMATION_DPI", "ANIMATION_FIGSIZE",
           "MAX_FRAMES"]

#: Default number of frames (a GIF of 5 s at :data:`ANIMATION_FPS`).
ANIMATION_FRAMES = 80
#: Frames per second of the GIF.
ANIMATION_FPS = 16
#: Resolution and size of a frame: 9 x 4.2 in at 96 dpi = 864 x 403 pixels (80 frames of a square: ~0.8 MB).
ANIMATION_DPI = 96
ANIMATION_FIGSIZE = (9.0, 4.2)
#: Most frames accepted (a GIF for a web page, not a video).
MAX_FRAMES = 1000
#: Error traces are drawn at most this many points per frame-to-frame span, so a long run stays light.
_TRACE_POINTS = 1500
#: The error axis turns symmetric-logarithmic when the funnel is this many times the largest error.
_SYMLOG_RATIO = 20.0
#: Colours of the six joints' error traces.
_JOINT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:cyan")


def _check_columns(result, n_joints: int) -> None:
    names = set(result.names())
    need = ["time", "x", "y", "z", "x_d", "y_d", "z_d"] + [f"{b}[{j + 1}]" for b in ("q", "q_ref")
                                                           for j in range(n_joints)]
    missing = [c for c in need if c not in names]
    if missing:
        raise ValueError(f"elfin_animation: the result lacks the columns {', '.join(missing)} (a Cartesian case's "
                         "run has time, q[i], q_ref[i], x, y, z, x_d, y_d, z_d)")


def _frame_indices(t: np.ndarray, start: float, frames: int) -> np.ndarray:
    """Sample indices of ``frames`` instants evenly spread over [start, t[-1]] (or the whole run)."""
    lo = start if start < t[-1] else t[0]
    times = np.linspace(lo, t[-1], frames)
    return np.clip(np.searchsorted(t, times - 1e-12), 0, len(t) - 1)


def elfin_animation(result, case, out_gif, frames: int = ANIMATION_FRAMES, *, fps: int = ANIMATION_FPS,
                    dpi: int = ANIMATION_DPI) -> Path:
    """Write an animated GIF of the arm drawing the square beside its error funnel; returns its path.

    Parameters
    ----------
    result : pcvg_fmu.simulation.ClosedLoopResult
        One run of a Cartesian case (``run_case_python`` or
        ``cosimulate_elfin_case``): columns ``time``, ``q[i]``, ``q_ref[i]``
        (absolute angles, rad), ``x, y, z`` (tool point) and ``x_d, y_d, z_d``
        (desired point, m).
    case : pcvg_fmu.studies.elfin.cases.ElfinCase
        The case of the run: its plant (for the link poses), funnel and
        score window.
    out_gif : path
        The GIF to write (atomically: it appears only once complete).
    frames : int
        Number of frames, 2 to :data:`MAX_FRAMES`.  Each shows another sample, as long as the window holds
        that many (Pillow's GIF writer merges identical consecutive frames).
    fps, dpi : int
        Playback speed and resolution of the GIF.

    Raises
    ------
    ValueError
        ``frames`` out of range, a joint-space case, or a result without the
        columns above (the message lists the missing ones).

    Examples
    --------
    >>> from pcvg_fmu.studies.elfin.cases import elfin_case
    >>> from pcvg_fmu.studies.elfin.loop import run_case_python
    >>> case = elfin_case(3)
    >>> res = run_case_python(case, "pid", duration=0.5)
    >>> elfin_animation(res, case, "arm.gif", frames=20).name        # doctest: +SKIP
    'arm.gif'
    """
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or not 2 <= frames <= MAX_FRAMES:
        raise ValueError(f"frames = {frames!r}: must be an integer from 2 to {MAX_FRAMES}")
    if not getattr(case, "cartesian", False):
        raise ValueError(f"case {getattr(case, 'number', case)!r} is a joint-space case: the animation draws the "
                         "Cartesian square of Cases 3-5")
    n = int(result.n_joints)
    _check_columns(result, n)
    frames = int(frames)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import PillowWriter
    from matplotlib.ticker import MaxNLocator

    from .io import atomic_path
    from .plots import COLORS, LABELS

    d = result.data
    t = np.asarray(d["time"], dtype=float)
    q = result.column("q")
    e = q - result.column("q_ref")
    p = np.column_stack([d[c] for c in ("x", "y", "z")]).astype(float)
    p_d = np.column_stack([d[c] for c in ("x_d", "y_d", "z_d")]).astype(float)
    err_mm = 1e3 * np.linalg.norm(p - p_d, axis=1)
    lower, upper = case.funnel().bounds(t)
    idx = _frame_indices(t, float(case.score_window[0]), frames)
    t_lo, t_hi = float(t[idx[0]]), float(t[idx[-1]])
    shown = (t >= t_lo) & (t <= t_hi)

    arm = case.make_plant()

    def chain(k):
        """Base, the six joint origins and the tool point at sample k (m), shape (8, 3)."""
        pts = [(0.0, 0.0, 0.0)] + [origin for _, origin in arm.link_poses(q[k])]
        pts.append(tuple(p[k]))
        return np.asarray(pts, dtype=float)

    chains = {int(k): chain(int(k)) for k in np.unique(idx)}
    every = np.vstack(list(chains.values()) + [p_d[shown], p[shown]])
    centre = 0.5 * (every.max(axis=0) + every.min(axis=0))
    half = 0.55 * float(np.max(every.max(axis=0) - every.min(axis=0)))

    color = COLORS.get(result.controller, "tab:red")
    label = LABELS.get(result.controller, result.controller)
    fig = plt.figure(figsize=ANIMATION_FIGSIZE)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 1.25), left=0.01, right=0.98, top=0.9, bottom=0.12,
                            hspace=0.55, wspace=0.2)
    ax3 = fig.add_subplot(grid[:, 0], projection="3d")
    ax_e = fig.add_subplot(grid[0, 1])
    ax_p = fig.add_subplot(grid[1, 1])

    ax3.plot(p_d[shown, 0], p_d[shown, 1], p_d[shown, 2], "k--", lw=0.8, label="desired square")
    (path_line,) = ax3.plot([], [], [], color=color, lw=1.4, label="tool path")
    (arm_line,) = ax3.plot([], [], [], "-o", color="0.35", lw=3.0, ms=3.5, mfc="0.15", mec="0.15")
    (tool_dot,) = ax3.plot([], [], [], "o", color=color, ms=5)
    for axis, c in zip("xyz", centre):
        getattr(ax3, f"set_{axis}lim")(c - half, c + half)
        getattr(ax3, f"set_{axis}label")(f"{axis} (m)", fontsize=7, labelpad=-6)
    ax3.set_box_aspect((1, 1, 1))
    ax3.view_init(elev=24, azim=-62)
    ax3.tick_params(labelsize=6, pad=-2)
    for axis in (ax3.xaxis, ax3.yaxis, ax3.zaxis):
        axis.set_major_locator(MaxNLocator(3))
    ax3.legend(loc="upper left", fontsize=7, frameon=False)

    stride = max(1, int(np.count_nonzero(shown)) // _TRACE_POINTS)
    ts, es, errs = t[shown][::stride], 1e3 * e[shown][::stride], err_mm[shown][::stride]
    lo_b, hi_b = 1e3 * lower[shown][::stride], 1e3 * upper[shown][::stride]
    ax_e.plot(ts, hi_b[:, 0], "k--", lw=0.9, label="prescribed bounds")
    ax_e.plot(ts, lo_b[:, 0], "k--", lw=0.9)
    for j in range(1, n):
        if not (np.allclose(hi_b[:, j], hi_b[:, 0]) and np.allclose(lo_b[:, j], lo_b[:, 0])):
            ax_e.plot(ts, hi_b[:, j], ":", color=_JOINT_COLORS[j % 6], lw=0.7)
            ax_e.plot(ts, lo_b[:, j], ":", color=_JOINT_COLORS[j % 6], lw=0.7)
    e_lines = [ax_e.plot([], [], color=_JOINT_COLORS[j % 6], lw=1.0, label=f"joint {j + 1}")[0] for j in range(n)]
    span = max(1.5 * float(np.max(np.abs(np.concatenate([lo_b.ravel(), hi_b.ravel()])))),
               1.2 * float(np.max(np.abs(es))), 1e-9)
    ax_e.set_ylim(-span, span)
    peak = float(np.max(np.abs(es)))
    if 0 < peak < span / _SYMLOG_RATIO:       # errors far inside the funnel: linear near 0, logarithmic beyond
        ax_e.set_yscale("symlog", linthresh=10.0 ** math.ceil(math.log10(peak)), linscale=1.5)
    ax_e.set_ylabel("e (mrad)", fontsize=8)
    ax_e.legend(fontsize=6, ncol=7, loc="lower left", bbox_to_anchor=(0.0, 1.0, 1.0, 0.3), frameon=False,
                handlelength=1.2, columnspacing=0.8, borderaxespad=0.0)
    (err_line,) = ax_p.plot([], [], color=color, lw=1.0)
    ax_p.set_ylim(0.0, max(1.15 * float(np.max(errs)), 1e-6))
    ax_p.set_ylabel("|p - p_d| (mm)", fontsize=8)
    ax_p.set_xlabel("t (s)", fontsize=8)
    ax_p.set_title("end-point error", fontsize=9)
    cursors = []
    for ax in (ax_e, ax_p):
        ax.set_xlim(t_lo, t_hi if t_hi > t_lo else t_lo + 1e-3)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        cursors.append(ax.axvline(t_lo, color="0.5", lw=0.8))
    heading = fig.suptitle("", fontsize=10)
    ax_p_text = ax_p.text(0.01, 0.92, "", transform=ax_p.transAxes, fontsize=7, va="top")
    first = int(np.argmax(shown))

    def draw(i):
        k = int(idx[i])
        pts = chains[k]
        arm_line.set_data(pts[:, 0], pts[:, 1])
        arm_line.set_3d_properties(pts[:, 2])
        tool_dot.set_data([pts[-1, 0]], [pts[-1, 1]])
        tool_dot.set_3d_properties([pts[-1, 2]])
        drawn = p[first:k + 1]
        path_line.set_data(drawn[:, 0], drawn[:, 1])
        path_line.set_3d_properties(drawn[:, 2])
        upto = ts <= t[k] + 1e-12
        for j, line in enumerate(e_lines):
            line.set_data(ts[upto], es[upto, j])
        err_line.set_data(ts[upto], errs[upto])
        for c in cursors:
            c.set_xdata([t[k], t[k]])
        ax_p_text.set_text(f"now {err_mm[k]:.3g} mm, max so far {float(np.max(err_mm[first:k + 1])):.3g} mm")
        heading.set_text(f"Case {case.number}, {label}: t = {t[k]:.2f} s")
        return [arm_line, tool_dot, path_line, err_line, heading, ax_p_text, *e_lines, *cursors]

    out = Path(out_gif)
    writer = PillowWriter(fps=max(1, int(fps)))
    try:
        with atomic_path(out) as tmp:
            with writer.saving(fig, tmp, dpi):     # one draw per frame (FuncAnimation.save draws each twice)
                for i in range(frames):
                    draw(i)
                    writer.grab_frame()
    finally:
        plt.close(fig)
    return out
