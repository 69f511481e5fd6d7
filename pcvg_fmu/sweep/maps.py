"""Robustness maps of a sweep: where each controller holds its funnel, over each pair of varied axes.

``map_<controller>.png``
    a corner plot with one panel per pair of varied axes: the fraction of samples inside the funnel (the
    worst joint's, averaged over the runs of each cell, so over the axes not shown).  A cell is a grid point
    (grid designs, listed values) or one of :data:`BINS` equal bins of a range.
``map_<controller>_error.png``
    the same panels for the largest max |e| after the funnel's settling time in each cell (log colours; grey:
    a run of the cell failed, so it has no such error).
    With one varied axis, ``map_<controller>.png`` shows both as curves instead.
``map_compare.png``
    the controllers side by side on the first pair of axes (``payload`` x ``fric_scale`` when both are
    varied): the fraction inside on top, the max error below, on one colour scale per row.
"""
from __future__ import annotations

import itertools
import math

import numpy as np

__all__ = ["plot_maps", "cells", "BINS"]

#: Bins per range axis of a non-grid design (fewer when there are fewer distinct values).
BINS = 8


def _floats(rows, key):
    return np.array([float(r[key]) if r[key] not in ("", None) else math.nan for r in rows])


def _edges(values: np.ndarray, design: str):
    """(centres, index of each value) for one axis."""
    distinct = np.unique(values)
    if design == "grid" or len(distinct) <= BINS:
        return distinct, np.searchsorted(distinct, values)
    edges = np.linspace(values.min(), values.max(), BINS + 1)
    idx = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, BINS - 1)
    return 0.5 * (edges[:-1] + edges[1:]), idx


def cells(rows, a: str, b: str, design: str):
    """``(centres_a, centres_b, mean inside, max of max_error, runs)`` arrays of shape (len_b, len_a)."""
    xa, xb = _floats(rows, a), _floats(rows, b)
    ca, ia = _edges(xa, design)
    cb, ib = _edges(xb, design)
    inside, maxe = _floats(rows, "inside"), _floats(rows, "max_error")
    shape = (len(cb), len(ca))
    sums, count, worst = np.zeros(shape), np.zeros(shape, dtype=int), np.full(shape, np.nan)
    failed = np.zeros(shape, dtype=bool)
    for i, j, v, e in zip(ib, ia, inside, maxe):
        sums[i, j] += 0.0 if math.isnan(v) else v
        count[i, j] += 1
        if math.isnan(e):
            failed[i, j] = True                   # a failed run: no error after t_s to show
        else:
            worst[i, j] = e if math.isnan(worst[i, j]) else max(worst[i, j], e)
    worst[failed] = math.inf                      # the cell's worst run failed (drawn grey)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, sums / np.maximum(count, 1), np.nan)
    return ca, cb, mean, worst, count


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _mesh(ax, ca, cb, values, **kw):
    def edges(c):
        if len(c) == 1:
            return np.array([c[0] - 0.5, c[0] + 0.5])
        mid = 0.5 * (c[:-1] + c[1:])
        return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])

    ax.set_facecolor("0.75")                           # cells without a finite value (a failed run): grey
    mesh = ax.pcolormesh(edges(ca), edges(cb), np.ma.masked_invalid(values), shading="flat", **kw)
    if len(ca) <= 4:                                   # listed values: ticks on them
        ax.set_xticks(ca)
    if len(cb) <= 4:
        ax.set_yticks(cb)
    return mesh


def _annotate(ax, ca, cb, values, fmt):
    if values.size > 64:
        return
    for i, y in enumerate(cb):
        for j, x in enumerate(ca):
            v = values[i, j]
            if np.isfinite(v):
                ax.text(x, y, fmt(v), ha="center", va="center", fontsize=7, color="black")


def _error_norm(values):
    from matplotlib.colors import LogNorm

    finite = values[np.isfinite(values) & (values > 0)]
    if not finite.size:
        return None
    lo, hi = float(finite.min()), float(finite.max())
    return LogNorm(vmin=lo, vmax=hi if hi > lo else lo * 10)


def _pairs(plan, rows):
    from .design import parse_axis

    varied = [a for a in (parse_axis(t) for t in plan.axes) if a.varied]
    names = [a.name for a in varied]
    pairs = list(itertools.combinations(names, 2))
    if ("payload", "fric_scale") in pairs:
        pairs.remove(("payload", "fric_scale"))
        pairs.insert(0, ("payload", "fric_scale"))
    return names, pairs


def _title(kind):
    from ..core.controllers.registry import get_kind

    return get_kind(kind).title


def _label(axis: str) -> str:
    """An axis name with its unit: ``payload (kg)``; a ``plant.``/``controller.`` name as given."""
    from .design import AXIS_UNITS

    return f"{axis} ({AXIS_UNITS[axis]})" if axis in AXIS_UNITS else axis


#: What a map's cells show, by metric: (the quantity, how a cell sums up its runs).
_SHOWN = {"inside": ("fraction of samples inside the funnel", "each cell the mean over the axes not shown"),
          "max_error": ("max |e| after the settling time", "each cell the worst run over the axes not shown")}


def plot_maps(rows, plan, out) -> list:
    """Write the maps of a sweep's ``rows`` (text values, as :func:`~pcvg_fmu.sweep.runner.read_table` gives)."""
    from pathlib import Path

    out = Path(out)
    names, pairs = _pairs(plan, rows)
    if not names:
        return []
    plt = _pyplot()
    written = []
    for kind in plan.controllers:
        mine = [r for r in rows if r["controller"] == kind]
        if not mine:
            continue
        runs = f"{len(mine)} runs, {plan.design} design"
        if pairs:
            for metric, name in (("inside", f"map_{kind}.png"), ("max_error", f"map_{kind}_error.png")):
                what, how = _SHOWN[metric]
                title = f"{_title(kind)}: {what}\n{runs}; {how}"
                written.append(_corner(plt, mine, names, plan.design, metric, title, out / name))
        else:
            written.append(_curves(plt, mine, names[0], plan.design, f"{_title(kind)}: {runs}",
                                   out / f"map_{kind}.png"))
    if pairs and len(plan.controllers) > 1:
        written.append(_compare(plt, rows, plan, pairs[0], out / "map_compare.png"))
    return written


def _save(plt, fig, path):
    from ..io import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def _corner(plt, rows, names, design, metric, title, path):
    """A corner plot: panel (r, c) shows axis ``names[c]`` across and ``names[r + 1]`` up (r >= c)."""
    d = len(names) - 1
    size = 3.0 if d > 1 else 4.2
    fig, axes = plt.subplots(d, d, figsize=(size * d + 1.6, size * d + 0.6), squeeze=False, layout="constrained")
    data = {(r, c): cells(rows, names[c], names[r + 1], design) for r in range(d) for c in range(r + 1)}
    if metric == "inside":
        kw, label = dict(cmap="RdYlGn", vmin=0.0, vmax=1.0), "fraction inside the funnel"
    else:
        norm = _error_norm(np.concatenate([v[3].ravel() for v in data.values()]))
        kw, label = dict(cmap="viridis", norm=norm), "max |e| after t_s (rad)"
    mesh = None
    for r in range(d):
        for c in range(d):
            ax = axes[r, c]
            if c > r:
                ax.set_visible(False)
                continue
            ca, cb, mean, worst, _ = data[(r, c)]
            values = mean if metric == "inside" else worst
            mesh = _mesh(ax, ca, cb, values, **kw)
            if metric == "inside" and d <= 3:
                _annotate(ax, ca, cb, values, lambda v: f"{v:.2f}")
            if r == d - 1:
                ax.set_xlabel(_label(names[c]))
            if c == 0:
                ax.set_ylabel(_label(names[r + 1]))
    fig.colorbar(mesh, ax=axes, label=label, shrink=0.6)
    fig.suptitle(title, fontsize=10 if d == 1 else 11)
    return _save(plt, fig, path)


def _curves(plt, rows, a, design, title, path):
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), squeeze=False, layout="constrained")
    x, idx = _edges(_floats(rows, a), design)
    inside, maxe = _floats(rows, "inside"), _floats(rows, "max_error")
    axes[0, 0].plot(x, [np.nanmean(inside[idx == k]) for k in range(len(x))], "o-")
    axes[0, 0].set_ylim(-0.02, 1.02)
    axes[0, 0].set_ylabel("fraction inside the funnel")
    axes[0, 1].semilogy(x, [np.nanmax(maxe[idx == k]) if np.any(np.isfinite(maxe[idx == k])) else np.nan
                            for k in range(len(x))], "o-")
    axes[0, 1].set_ylabel("max |e| after t_s (rad)")
    for ax in axes[0]:
        ax.set_xlabel(_label(a))
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return _save(plt, fig, path)


def _compare(plt, rows, plan, pair, path):
    a, b = pair
    kinds = [k for k in plan.controllers if any(r["controller"] == k for r in rows)]
    data = {k: cells([r for r in rows if r["controller"] == k], a, b, plan.design) for k in kinds}
    worst_all = np.concatenate([d[3].ravel() for d in data.values()])
    norm = _error_norm(worst_all)
    fig, axes = plt.subplots(2, len(kinds), figsize=(4.2 * len(kinds) + 1.5, 7), squeeze=False, layout="constrained")
    for c, k in enumerate(kinds):
        ca, cb, mean, worst, _ = data[k]
        m0 = _mesh(axes[0, c], ca, cb, mean, cmap="RdYlGn", vmin=0.0, vmax=1.0)
        _annotate(axes[0, c], ca, cb, mean, lambda v: f"{v:.2f}")
        m1 = _mesh(axes[1, c], ca, cb, worst, cmap="viridis", norm=norm)
        axes[0, c].set_title(_title(k))
        for ax in axes[:, c]:
            ax.set_xlabel(_label(a))
            if c == 0:
                ax.set_ylabel(_label(b))
    fig.colorbar(m0, ax=list(axes[0]), label="fraction inside the funnel")
    fig.colorbar(m1, ax=list(axes[1]), label="max |e| after t_s (rad)")
    fig.suptitle(f"where the funnel holds: {_label(a)} \u00d7 {_label(b)}\n({len(rows)} runs; top: the mean fraction "
                 "inside, bottom: the worst max |e| after the settling time)")
    return _save(plt, fig, path)
