"""The search that chose the Elfin3 gains: a coordinate search on Case 1's trajectory (:func:`tune_on_case1`).

Each candidate is judged by :func:`pcvg_fmu.studies.elfin.scoring.evaluate_on_case1`;
the grids are :data:`TUNING_SPACES`, the result the constants of
:mod:`pcvg_fmu.studies.elfin.gains` (whose docstring tells the story).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

from .cases import CONTROLLER_ORDER
from .gains import adrc_params_from_gains, pid_params_from_gains, ppc_params_from_gains
from .scoring import evaluate_on_case1

__all__ = ["TUNING_SPACES", "SearchSpace", "tune_on_case1"]


# ----------------------------------------------------------------- tuning on Case 1
#: Length of each tuning run on Case 1's trajectory (s): two periods of the reference.
TUNING_DURATION = 4.0
#: Payload of the robustness check (kg): the Elfin3's rated payload.  A
#: candidate must also be free of saturation and oscillation with it.
TUNING_ROBUSTNESS_PAYLOAD = 3.0
#: Relative improvement of the objective a candidate needs to replace the incumbent
#: (ties, e.g. of a gain that does not matter, keep the incumbent).
TUNING_MIN_IMPROVEMENT = 0.01
#: Passes of the coordinate search (it stops earlier when a pass changes nothing).
TUNING_MAX_PASSES = 3


@dataclass(frozen=True)
class SearchSpace:
    """The gains a controller's search may change: a builder, a starting point and a grid per gain.

    Attributes
    ----------
    builder : callable(**gains, sample_period=...) -> parameter set
    seed : dict
        Starting gains.
    grid : dict
        Gain name -> the values tried.
    """

    builder: Callable
    seed: dict
    grid: dict


#: The search spaces: a roughly log-spaced grid per gain; b0, the funnel, the
#: friction model, the observer ramp and the torque limits are fixed for every candidate.
TUNING_SPACES = {
    "ppc_vgfeso": SearchSpace(
        ppc_params_from_gains, {"k1": 5e-3, "k2": 100.0, "omegaT": 400.0, "R": 2e4},
        {"k1": (2.5e-3, 5e-3, 1e-2, 2e-2, 3e-2, 4e-2), "k2": (25.0, 50.0, 100.0, 150.0, 200.0, 300.0, 400.0),
         "omegaT": (200.0, 300.0, 400.0, 500.0, 600.0, 800.0), "R": (2e3, 2e4, 2e5)}),
    "adrc": SearchSpace(
        adrc_params_from_gains, {"wc": 100.0, "zeta": 1.0, "omegaT": 400.0},
        {"wc": (50.0, 75.0, 100.0, 150.0, 200.0, 250.0, 300.0), "zeta": (0.7, 1.0, 1.4),
         "omegaT": (200.0, 300.0, 400.0, 500.0, 600.0, 800.0)}),
    "pid": SearchSpace(
        pid_params_from_gains, {"w": 40.0, "kd_factor": 1.0, "ki_factor": 1.0},
        {"w": (30.0, 40.0, 50.0, 60.0, 70.0, 80.0), "kd_factor": (0.25, 0.5, 1.0, 2.0, 3.0),
         "ki_factor": (0.25, 0.5, 1.0, 2.0, 4.0)}),
}


class _Search:
    """Cached evaluations of one controller's candidates (nominal and robustness runs)."""

    def __init__(self, name: str, space: SearchSpace, duration: float, robustness_payload: float, log):
        self.name, self.space, self.duration = name, space, duration
        self.robustness_payload, self.log = robustness_payload, log
        self.nominal_runs: dict = {}
        self.robust_runs: dict = {}

    def nominal(self, gains: dict) -> dict:
        key = tuple(sorted(gains.items()))
        if key not in self.nominal_runs:
            r = evaluate_on_case1(self.name, self.space.builder(**gains), self.duration)
            self.nominal_runs[key] = r
            self.log(f"{self.name} {gains}: rms {r['rms']:.3e} rad, max|tau|/limit {r['max_torque_ratio']:.3f}, "
                     f"roughness {r['roughness']:.2e}{'' if r['ok'] else ' REJECTED'}")
        return self.nominal_runs[key]

    def robust(self, gains: dict) -> bool:
        if self.robustness_payload <= 0.0:
            return True
        key = tuple(sorted(gains.items()))
        if key not in self.robust_runs:
            r = evaluate_on_case1(self.name, self.space.builder(**gains), self.duration, self.robustness_payload)
            self.robust_runs[key] = r
            self.log(f"{self.name} {gains} with {self.robustness_payload:g} kg: {'ok' if r['ok'] else 'REJECTED'}")
        return self.robust_runs[key]["ok"]

    def run(self, max_passes: int) -> tuple:
        best = dict(self.space.seed)
        seed = self.nominal(best)
        best_score = seed["rms"] if seed["ok"] and self.robust(best) else math.inf
        for _ in range(max_passes):
            changed = False
            for gain, values in self.space.grid.items():
                trials = [dict(best, **{gain: v}) for v in values]
                ranked = sorted((self.nominal(g)["rms"], i) for i, g in enumerate(trials) if self.nominal(g)["ok"])
                for score, i in ranked:
                    if score >= best_score * (1.0 - TUNING_MIN_IMPROVEMENT):
                        break
                    if self.robust(trials[i]):
                        best, best_score, changed = trials[i], score, True
                        break
            if not changed:
                break
        return best, best_score


def tune_on_case1(controllers=CONTROLLER_ORDER, duration: float = TUNING_DURATION,
                  robustness_payload: float = TUNING_ROBUSTNESS_PAYLOAD, max_passes: int = TUNING_MAX_PASSES,
                  log: Callable[[str], None] | None = None) -> dict:
    """Coordinate search of each controller's gains on Case 1's trajectory (one process, ~2 CPU minutes).

    For each controller, starting from ``TUNING_SPACES[name].seed``, every
    gain in turn is set to each value of its grid (the others held); the
    admissible candidate with the lowest objective replaces the incumbent if
    it is at least ``TUNING_MIN_IMPROVEMENT`` better.  Passes repeat until one
    changes nothing (at most ``max_passes``).

    Objective: RMS of the tracking error of joints 2 and 3 over
    [``TUNING_RMS_START``, ``duration``] of Case 1 (no load).  Admissible
    (:func:`evaluate_on_case1`): no torque saturation on any joint over the
    whole run, start-up included, and no oscillation or chatter
    (:data:`OSCILLATION_ROUGHNESS`), both without load and -- checked before a
    candidate is accepted -- with ``robustness_payload``.

    Parameters
    ----------
    controllers : sequence of str
    duration : float
        Length of each run (s).
    robustness_payload : float
        Payload of the robustness check (kg); ``0`` skips it.
    max_passes : int
    log : callable(str), optional
        Receives one line per evaluation.

    Returns
    -------
    dict
        name -> ``{"gains": dict, "objective": float, "evaluation": dict,
        "robustness": dict or None, "evaluations": int, "seconds": float}``.
        The chosen constants :data:`PPC_GAINS`, :data:`ADRC_GAINS` and
        :data:`PID_GAINS` are what this returns with the defaults.
    """
    log = log or (lambda line: None)
    out = {}
    for name in controllers:
        start = time.perf_counter()
        search = _Search(name, TUNING_SPACES[name], duration, robustness_payload, log)
        best, score = search.run(max_passes)
        key = tuple(sorted(best.items()))
        out[name] = {"gains": best, "objective": score, "evaluation": search.nominal_runs[key],
                     "robustness": search.robust_runs.get(key),
                     "evaluations": len(search.nominal_runs) + len(search.robust_runs),
                     "seconds": time.perf_counter() - start}
    return out
