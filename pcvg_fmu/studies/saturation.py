"""`pcvg reproduce saturation`: PPC-VGFESO against PPC-VGFESO-AS (issue 11, saturation) on the two-link arm.

Cases (two-link arm of Section 4, 10 s at 1 kHz, payload step at 3 s, q(0) = (0.5, 0.5)):

* ``cosine-80-50``: q_d = 0.0873 (1 - cos pi t) from 0, so the arm starts 0.5 rad off, with torque limits of
  80 / 50 N m (plant and controller) and the weighted law (zr_weight 0.1, k1 0.002, which holds this
  trajectory at the paper's limits): a genuine saturation case, at start-up.  Run with the observer started
  from the measured q (``measured``) and from zero, the paper's start (``zero``), which saturates longer.
* ``cosine-300-200``: the same trajectory at the paper's limits with the paper's gains.  There the law is
  unstable without any torque limit (its funnel stiffness, see ``pcvg margin``): the saturation is a symptom,
  and no anti-saturation scheme can hold the funnel.
* ``paper``: Section 4 itself, where nothing saturates: PPC-VGFESO-AS is PPC-VGFESO bit for bit.

Per law and joint: the fraction of samples inside the paper's funnel and the time outside it, the saturated
fraction, the peak relaxation max |chi1|, the fraction inside the relaxed funnel, and the recovery: the time
from the last saturated sample until the error is inside the paper's funnel for good, measured, and the
bound stated from the auxiliary system (:func:`recovery_bound`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..core.controllers import default_params, make_controller
from ..core.params import PAPER_TORQUE_LIMIT
from ..references.trajectories import CosineReference, PaperTwoLinkReference
from ..simulation import run_closed_loop, write_csv

__all__ = ["SaturationCase", "CASES", "LAWS", "run_case", "joint_summary", "recovery_bound", "run_study",
           "format_table", "reproduce_saturation"]

#: The two laws compared: the paper's, and the saturation-aware variant with the same gains.
LAWS = ("ppc_vgfeso", "ppc_vgfeso_as")
#: The weighted law of issue 11 (Lyapunov function z^2/2 + eps^2/(2 gamma), gamma = 0.1, smaller k1).
WEIGHTED = {"zr_weight": 0.1, "k1": 0.002}
COSINE = CosineReference(start=(0.0, 0.0), amplitude=(0.0873, 0.0873))


@dataclass(frozen=True)
class SaturationCase:
    name: str
    title: str
    reference: object
    torque_limit: tuple = PAPER_TORQUE_LIMIT
    gains: dict = field(default_factory=dict)
    observer_start: float = 1.0
    duration: float = 10.0
    q0: tuple = (0.5, 0.5)

    def params(self, law: str):
        p = default_params(law, 2)
        return replace(p, torque_limit=self.torque_limit, observer_start=self.observer_start, **self.gains)

    def make_plant(self):
        from plant_models.two_link import TwoLinkArm, TwoLinkParams

        return TwoLinkArm(TwoLinkParams(max_substep=5e-5, torque_limit=self.torque_limit), q0=self.q0)


CASES = {c.name: c for c in (
    SaturationCase("cosine-80-50-measured", "cosine, 80 / 50 N m, weighted gains, observer from q(0)", COSINE,
                   (80.0, 50.0), WEIGHTED, 1.0),
    SaturationCase("cosine-80-50-zero", "cosine, 80 / 50 N m, weighted gains, observer from 0 (paper)", COSINE,
                   (80.0, 50.0), WEIGHTED, 0.0),
    SaturationCase("cosine-300-200", "cosine, 300 / 200 N m, paper gains", COSINE, PAPER_TORQUE_LIMIT, {}, 0.0),
    SaturationCase("paper", "Section 4 (paper reference, limits and gains)", PaperTwoLinkReference(),
                   PAPER_TORQUE_LIMIT, {}, 0.0),
)}


def run_case(case: SaturationCase, law: str, progress=None):
    """The pure-Python closed loop of ``law`` on ``case`` (a ClosedLoopResult)."""
    return run_closed_loop(make_controller(law, case.params(law)), case.make_plant(), case.reference,
                           case.duration, progress=progress, label=f"{case.name}: {law}")


def recovery_bound(chi1: float, chi2: float, c1: float, room: float, c2: float | None = None) -> float:
    """The time after saturation ends within which |chi1| <= ``room``, from chi1, chi2 when it ended.

    With no more saturation chi2(s) = chi2 exp(-c2 s) and chi1(s) = chi1 exp(-c1 s) + chi2 (exp(-c2 s) -
    exp(-c1 s)) / (c1 - c2) (-> exp(-c s)(chi1 + s chi2) for c1 = c2 = c); the bound is the first s at which
    |chi1| exp(-c1 s) + |chi2| |that second term's factor| <= room.  Once |chi1| is below the room e_m leaves
    inside the paper's funnel, e = e_m + chi1 is inside it.  0 if already; inf if room <= 0.
    """
    c2 = c1 if c2 is None else c2
    a, b = abs(chi1), abs(chi2)
    if a <= room:
        return 0.0
    if room <= 0:
        return math.inf

    def g(s):
        factor = s * math.exp(-c1 * s) if c1 == c2 else abs(math.exp(-c2 * s) - math.exp(-c1 * s)) / abs(c1 - c2)
        return a * math.exp(-c1 * s) + b * factor - room

    step = 0.05 / max(c1, c2)                  # scan for the first crossing (g may rise first), then bisect
    lo, hi = 0.0, step
    while g(hi) > 0:
        lo, hi = hi, hi + step
        if hi > 1e3 / min(c1, c2):
            return math.inf
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(mid) > 0 else (lo, mid)
    return hi


def joint_summary(res, case: SaturationCase, j: int) -> dict:
    """Metrics of joint ``j`` (1-based) of one run (module docstring)."""
    d = res.data
    t = d["time"]
    ts = float(t[1] - t[0])
    p = case.params("ppc_vgfeso")
    i = j - 1
    mu = (p.mu0[i] - p.mu_inf[i]) * np.exp(-p.l[i] * t) + p.mu_inf[i]
    e = d[f"q[{j}]"] - d[f"q_ref[{j}]"]
    inside = (e > -p.rho1[i] * mu) & (e < p.rho2[i] * mu)
    sat = d[f"saturated[{j}]"] > 0
    after = t >= 1.0
    out = {"inside": float(inside.mean()), "time_outside_s": float((~inside).sum() * ts),
           "saturated": float(sat.mean()), "rms_e_after_1s": float(np.sqrt(np.mean(e[after] ** 2))),
           "first_exit_s": float(t[np.argmin(inside)]) if not inside.all() else None}
    last_sat = int(np.nonzero(sat)[0][-1]) if sat.any() else None
    if last_sat is not None and last_sat < len(t) - 1:
        outside_after = np.nonzero(~inside[last_sat:])[0]
        back = last_sat + (int(outside_after[-1]) + 1 if outside_after.size else 0)
        out["saturation_ends_s"] = float(t[last_sat])
        out["recovery_s"] = float(max(0.0, (min(back, len(t) - 1) - last_sat) * ts)) if back < len(t) else None
    else:                                   # never saturated, or saturated to the end (no recovery)
        out["saturation_ends_s"] = None if last_sat is None else float(t[last_sat])
        out["recovery_s"] = None
    name = f"relaxation[{j}]"
    if name in d.dtype.names:
        chi = d[name]
        out["peak_relaxation_rad"] = float(np.abs(chi).max())
        out["inside_relaxed"] = float(d[f"inside_relaxed[{j}]"].mean())
        if out.get("recovery_s") is not None and last_sat is not None:
            pa = case.params("ppc_vgfeso_as")
            # chi at the sample after the last saturated one (the first with no more input), from the log
            k = last_sat + 1
            chi1 = float(chi[k])
            chi2 = float((chi[min(k + 1, len(t) - 1)] - chi[k]) / ts + pa.aux_c1[i] * chi[k])
            em = e - chi
            window = (t >= t[k]) & (t <= t[k] + 1.0)
            lam = float(np.max(np.abs(em[window] / (np.minimum(p.rho1[i], p.rho2[i]) * mu[window]))))
            room = (1.0 - lam) * min(p.rho1[i], p.rho2[i]) * p.mu_inf[i]
            out["relaxation_at_end_rad"] = chi1
            out["em_fill"] = lam
            out["recovery_bound_s"] = recovery_bound(chi1, chi2, pa.aux_c1[i], room, pa.aux_c2[i])
    return out


def run_study(cases=tuple(CASES), laws=LAWS, progress=None, keep=None) -> dict:
    """``{case: {law: [joint 1 metrics, joint 2 metrics]}}``; ``keep`` (a dict) receives the results."""
    out = {}
    for name in cases:
        case = CASES[name]
        out[name] = {}
        for law in laws:
            res = run_case(case, law, progress)
            if keep is not None:
                keep[(name, law)] = res
            out[name][law] = [joint_summary(res, case, j) for j in (1, 2)]
        a, b = out[name].get("ppc_vgfeso"), out[name].get("ppc_vgfeso_as")
        if keep is not None and a and b:
            ra, rb = keep[(name, "ppc_vgfeso")], keep[(name, "ppc_vgfeso_as")]
            out[name]["identical_torques"] = bool(all(np.array_equal(ra.data[f"tau[{j}]"], rb.data[f"tau[{j}]"])
                                                      for j in (1, 2)))
    return out


def _recovery(m) -> str:
    """The recovery cell: '-' without saturation, 'never' if the error did not come back for good."""
    if m["saturated"] == 0.0:
        return "-"
    return "never" if m.get("recovery_s") is None else _fmt(m["recovery_s"])


def _fmt(v, spec="{:.3g}"):
    if v is None:
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "inf"
    return spec.format(v)


def format_table(metrics: dict) -> str:
    """The study as a plain-text table (one row per case, law and joint)."""
    head = (f"{'case':<22} {'law':<14} {'j':>1} {'inside':>7} {'outside s':>9} {'sat %':>6} {'peak chi':>9} "
            f"{'in relaxed':>10} {'recovery s':>10} {'bound s':>8} {'RMS e 1-10 s':>12}")
    lines = [head, "-" * len(head)]
    for case, laws in metrics.items():
        for law in LAWS:
            for j, m in enumerate(laws.get(law, []), start=1):
                lines.append(f"{case:<22} {law:<14} {j:>1} {m['inside'] * 100:6.2f}% {m['time_outside_s']:9.3f} "
                             f"{m['saturated'] * 100:6.2f} {_fmt(m.get('peak_relaxation_rad')):>9} "
                             f"{_fmt(m.get('inside_relaxed') and m['inside_relaxed'] * 100, '{:.2f}%'):>10} "
                             f"{_recovery(m):>10} {_fmt(m.get('recovery_bound_s')):>8} "
                             f"{m['rms_e_after_1s']:12.3g}")
        if "identical_torques" in laws:
            lines.append(f"{'':<22} torques of the two laws identical bit for bit: {laws['identical_torques']}")
    return "\n".join(lines)


def plot_case(results: dict, case: SaturationCase, path, window: float = 1.0) -> None:
    """The error of both laws with the paper's funnel and PPC-VGFESO-AS's relaxed funnel, first ``window`` s."""
    from ..plots import COLORS, LABELS, _pyplot, _save

    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for j, ax in zip((1, 2), axes):
        for law in LAWS:
            res = results.get((case.name, law))
            if res is None:
                continue
            d = res.data
            w = d["time"] <= window
            t = d["time"][w]
            ax.plot(t, (d[f"q[{j}]"] - d[f"q_ref[{j}]"])[w], color=COLORS[law], lw=1.0, label=LABELS[law])
            if law == "ppc_vgfeso_as":
                ax.fill_between(t, d[f"e_lower_relaxed[{j}]"][w], d[f"e_upper_relaxed[{j}]"][w], color=COLORS[law],
                                alpha=0.12, lw=0, label="relaxed funnel (AS)")
            else:
                ax.plot(t, d[f"e_upper[{j}]"][w], "k--", lw=0.8, label="paper's funnel")
                ax.plot(t, d[f"e_lower[{j}]"][w], "k--", lw=0.8)
        ax.set_ylabel(f"e{j} (rad)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[0].set_title(f"Saturation: {case.title}")
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def plot_summary(metrics: dict, path) -> None:
    """Time outside the paper's funnel per case, law and joint (log scale)."""
    from ..plots import COLORS, LABELS, _pyplot, _save

    plt = _pyplot()
    cases = list(metrics)
    fig, ax = plt.subplots(figsize=(9, 4))
    width = 0.2
    for k, (law, j) in enumerate([(law, j) for law in LAWS for j in (1, 2)]):
        vals = [max(metrics[c][law][j - 1]["time_outside_s"], 1e-3) for c in cases]
        ax.bar(np.arange(len(cases)) + (k - 1.5) * width, vals, width, color=COLORS[law],
               alpha=1.0 if j == 1 else 0.55, label=f"{LABELS[law]}, joint {j}")
    ax.set_xticks(np.arange(len(cases)), cases, fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("time outside the paper's funnel (s; 1 ms shown for 0)")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def reproduce_saturation(out_dir="results/saturation", progress=None, cases=tuple(CASES)):
    """Run, tabulate, plot and write the study (metrics.json, table.txt, figures, report.html, the runs as CSV)."""
    from ..io import atomic_open, result_folder, write_json
    from ..report import write_report

    with result_folder(out_dir) as folder:
        results = {}
        metrics = {"study": "saturation", "cases": run_study(cases, progress=progress, keep=results)}
        root = Path(folder.path)
        paths = []
        table = format_table(metrics["cases"])
        with atomic_open(root / "table.txt") as fh:
            fh.write(table + "\n")
        paths.append(root / "table.txt")
        write_json(metrics, root / "metrics.json")
        paths.append(root / "metrics.json")
        figures = []
        for name in cases:
            fig = root / f"saturation_{name}.png"
            plot_case(results, CASES[name], fig)
            figures.append(fig)
            for law in LAWS:
                csv = root / f"{name}_{law}.csv"
                write_csv(results[(name, law)].data, csv)
                paths.append(csv)
        summary = root / "saturation_summary.png"
        plot_summary(metrics["cases"], summary)
        figures.insert(0, summary)
        paths += figures
        params = {f"{name}: {law}": CASES[name].params(law) for name in cases for law in LAWS}
        paths.append(write_report(folder.path, "PPC-VGFESO against PPC-VGFESO-AS under torque saturation", metrics,
                                  figures, params=params, command=folder.command))
        written = folder.final(paths)
    return metrics, table, written
