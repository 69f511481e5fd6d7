"""``pcvg margin --check``: the delay margin of :mod:`pcvg_fmu.analysis.margins` against simulation of the paper's
two-link case (Section 4) with the loop delayed: the delay at which the case first leaves its funnel after its
settling time, by bisection, for five gain sets.  A study (it runs the paper's scenario), imported by the CLI."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..analysis.margins import MAX_DELAY_SAMPLES, margins
from .scenarios import PaperTwoLinkCase

__all__ = ["simulated_delay_limit", "check_against_simulation", "paper_gain_sets"]


class _LatePlant:
    """The plant gets the torque ``delay`` seconds late (zero-order hold; 0 before the first)."""

    def __init__(self, plant, delay: float, h: float, n: int):
        self.plant, self.h = plant, h
        self.d = int(math.floor(delay / h + 1e-12))
        self.phi = delay / h - self.d
        self.line = [[0.0] * n for _ in range(self.d + 1)]

    q = property(lambda self: self.plant.q)
    dq = property(lambda self: self.plant.dq)

    def step(self, tau, dt):
        self.line.insert(0, list(tau))             # line[k] = tau of k samples ago
        late, now = self.line[self.d + 1], self.line[self.d]
        if self.phi > 1e-12:
            self.plant.step(late, self.phi * dt)
            self.plant.step(now, (1.0 - self.phi) * dt)
        else:
            self.plant.step(now, dt)
        self.line.pop()


def _holds(kind, params, delay, duration, after: float = 0.0) -> bool:
    from ..core.controllers import make_controller
    from ..simulation import run_closed_loop

    case = PaperTwoLinkCase()
    plant = _LatePlant(case.make_plant(), delay, params.sample_period, params.n_joints)
    res = run_closed_loop(make_controller(kind, params), plant, case.reference(), duration)
    d, f = res.data, params                    # judged by the gain set's own funnel
    t = d["time"]
    for j in range(params.n_joints):
        mu = (f.mu0[j] - f.mu_inf[j]) * np.exp(-f.l[j] * t) + f.mu_inf[j]
        e = d[f"q[{j + 1}]"] - d[f"q_ref[{j + 1}]"]
        inside = (e < f.rho2[j] * mu) & (e > -f.rho1[j] * mu)
        if not np.all(inside[t >= after]):
            return False
    return True


def simulated_delay_limit(kind, params, duration: float = 4.0, resolution: float = 0.02,
                          after: float | None = None) -> float:
    """The smallest loop delay (s) at which the paper's two-link case (its payload step at 3 s included)
    leaves its funnel after ``after`` seconds (default: the funnel's settling time, where the linearisation
    holds), by bisection to ``resolution`` samples; inf if it holds at MAX_DELAY_SAMPLES."""
    h = params.sample_period
    if after is None:
        after = max(math.log(20.0) / l for l in params.l)
    if not _holds(kind, params, 0.0, duration, after):
        return 0.0
    lo, hi = 0.0, h / 4
    while _holds(kind, params, hi, duration, after):
        lo, hi = hi, hi * 2
        if hi > MAX_DELAY_SAMPLES * h:
            return math.inf
    while hi - lo > resolution * h:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _holds(kind, params, mid, duration, after) else (lo, mid)
    return hi


def check_against_simulation(gain_sets: dict, duration: float = 4.0) -> list[dict]:
    """``{label: PPCParams}`` -> rows: predicted delay margin (worst joint) and the simulated delay limit."""
    rows = []
    for label, params in gain_sets.items():
        ms = margins("ppc_vgfeso", params)
        pred = min(m.delay_margin_s for m in ms)
        small = min(m.small_signal_delay_margin_s for m in ms)
        sim = simulated_delay_limit("ppc_vgfeso", params, duration)
        ratio = pred / sim if sim > 0 and math.isfinite(sim) and math.isfinite(pred) else math.nan
        rows.append({"gain_set": label, "predicted_ms": pred * 1e3, "small_signal_ms": small * 1e3,
                     "simulated_ms": sim * 1e3, "ratio": ratio})
    return rows


def paper_gain_sets() -> dict:
    """The gain sets of the check: the paper's, three stiffer or softer ones, and loop_delay = 1."""
    p = replace(PaperTwoLinkCase().controller_params()["ppc_vgfeso"], observer_start=1.0)
    return {"paper (Section 4)": p,
            "zr_weight 0.1, k1 0.002": replace(p, zr_weight=0.1, k1=(0.002, 0.002)),
            "k1 0.003": replace(p, k1=(0.003, 0.003)),
            "mu_inf 0.02": replace(p, mu_inf=(0.02, 0.02)),
            "loop_delay 1": replace(p, loop_delay=1.0)}
