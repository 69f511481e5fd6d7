"""The search spaces of ``pcvg tune``: which gains each controller's search moves, in which coordinates.

A point ``x`` of a search is a vector of *coordinates* (log10 of a gain, or the gain itself); a
:class:`SearchSpace` turns it into the controller's flat FMI parameters (``k2[1]``, ``kp[3]``, ...) for
a given b0 and funnel, and a flat parameter set back into a point (the start of the search).

By default the coordinates are shared by every joint (``per_joint=False``): the laws divide by b0
(PPC-VGFESO (26), ADRC (34)) and the PID's gains are scaled by J = 1/b0 here, so one set of coordinates
gives every joint the same normalised error dynamics, and the dimension of the search does not grow
with the number of joints.  ``per_joint=True`` gives every joint its own coordinates (n times as many).

Coordinates and bounds (Ts: sample period; mu_inf: the funnel's end width, fixed by the user)

================  ====================================================  =========================
controller        coordinate -> gain                                    range
================  ====================================================  =========================
PPC-VGFESO        kappa1: k1 = kappa1 mu_inf^2 (1/s)                    10 .. 3000 (log)
                  k2 (1/s)                                              1 .. 1000 (log)
                  omegaT (rad/s)                                        0.02/Ts .. 1/Ts (log)
                  R (rad/s^3)                                           1e2 .. 1e6 (log)
                  tL (s)                                                0 .. 1 (linear)
                  omega0_ratio: omega0 = omega0_ratio omegaT            0 .. 0.9 (linear)
ADRC              wc: kp = wc^2, kv = 2 zeta wc (rad/s)                 2 .. 0.5/Ts (log)
                  zeta                                                  0.5 .. 2 (log)
                  omegaT (rad/s)                                        0.02/Ts .. 1/Ts (log)
PID               w: kp = 3 J w^2, kd = 3 J w kd_factor,                2 .. 0.3/Ts (log)
                  ki = J w^3 ki_factor, J = 1/b0 (rad/s)
                  kd_factor                                             0.1 .. 5 (log)
                  ki_factor                                             0.01 .. 4 (log)
================  ====================================================  =========================

k1 is searched as kappa1 = k1/mu_inf^2 because the PPC law's error loop, linearised inside a funnel of
width mu_inf (z r ~ e/mu_inf^2), has its gain there: k1/mu_inf^2 + k2 is the error's damping term.  Every
range lies inside :data:`pcvg_fmu.core.params.PARAMETER_RANGES`.  The ADRC's observer ramp (omega0, tL)
and the PID's derivative filter are not searched: they keep the controller's start values (the ADRC's omega0
lowered to the searched omegaT where that is smaller: :func:`pcvg_fmu.tuning.objective.follow_observer_ramp`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.params import PARAMETER_RANGES
from ..core.controllers.registry import family

__all__ = ["Coordinate", "SearchSpace", "search_space", "SEARCHED"]


@dataclass(frozen=True)
class Coordinate:
    """One searched quantity: ``name`` in [lo, hi] (physical units); ``log``: searched as log10."""

    name: str
    lo: float
    hi: float
    log: bool = True
    joint: int | None = None          # 1-based joint of a per-joint coordinate, None if shared

    @property
    def label(self) -> str:
        return self.name if self.joint is None else f"{self.name}[{self.joint}]"

    @property
    def bounds(self) -> tuple[float, float]:
        return (math.log10(self.lo), math.log10(self.hi)) if self.log else (self.lo, self.hi)

    def value(self, x: float) -> float:
        return 10.0 ** x if self.log else float(x)

    def coordinate(self, value: float) -> float:
        """The search coordinate of ``value``, clipped into the bounds."""
        lo, hi = self.bounds
        if self.log:
            x = math.log10(value) if value > 0 else lo
        else:
            x = float(value)
        return min(max(x, lo), hi)


def _ranges(kind: str, ts: float) -> tuple:
    if family(kind) == "ppc_vgfeso":
        return (("kappa1", 10.0, 3000.0, True), ("k2", 1.0, 1000.0, True), ("omegaT", 0.02 / ts, 1.0 / ts, True),
                ("R", 1e2, 1e6, True), ("tL", 0.0, 1.0, False), ("omega0_ratio", 0.0, 0.9, False))
    if kind == "adrc":
        return (("wc", 2.0, 0.5 / ts, True), ("zeta", 0.5, 2.0, True), ("omegaT", 0.02 / ts, 1.0 / ts, True))
    if kind == "pid":
        return (("w", 2.0, 0.3 / ts, True), ("kd_factor", 0.1, 5.0, True), ("ki_factor", 0.01, 4.0, True))
    raise ValueError(f"unknown controller {kind!r}: choose from ['adrc', 'pid', 'ppc_vgfeso']")


#: The FMU parameters each controller's search sets (per joint), besides b0.
SEARCHED = {"ppc_vgfeso": ("k1", "k2", "omegaT", "R", "tL", "omega0"), "adrc": ("kp", "kv", "omegaT"),
            "pid": ("kp", "ki", "kd")}


@dataclass(frozen=True)
class SearchSpace:
    """The coordinates of one controller's search for ``n_joints`` joints.

    Build it with :func:`search_space`.  :meth:`to_flat` and :meth:`from_flat` convert between a point
    and the controller's flat parameters; b0 (per joint) and mu_inf (per joint) are inputs of both.
    """

    kind: str
    n_joints: int
    per_joint: bool
    coordinates: tuple

    @property
    def dimension(self) -> int:
        return len(self.coordinates)

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return [c.bounds for c in self.coordinates]

    def _per_joint_values(self, x) -> list[dict]:
        """Point -> per joint {coordinate name: physical value}."""
        x = np.asarray(x, dtype=float)
        if x.shape != (self.dimension,):
            raise ValueError(f"a point of the {self.kind} search has {self.dimension} coordinates, got shape {x.shape}")
        joints = [{} for _ in range(self.n_joints)]
        for c, xi in zip(self.coordinates, x):
            targets = range(self.n_joints) if c.joint is None else (c.joint - 1,)
            for j in targets:
                joints[j][c.name] = c.value(xi)
        return joints

    def to_flat(self, x, b0, mu_inf) -> dict:
        """The controller's flat parameters of point ``x`` (``b0[i]`` included for PPC-VGFESO and ADRC)."""
        out = {}
        for i, g in enumerate(self._per_joint_values(x), start=1):
            b, m = float(b0[i - 1]), float(mu_inf[i - 1])
            if family(self.kind) == "ppc_vgfeso":
                vals = {"k1": g["kappa1"] * m * m, "k2": g["k2"], "omegaT": g["omegaT"], "R": g["R"], "tL": g["tL"],
                        "omega0": g["omega0_ratio"] * g["omegaT"], "b0": b}
            elif self.kind == "adrc":
                vals = {"kp": g["wc"] ** 2, "kv": 2.0 * g["zeta"] * g["wc"], "omegaT": g["omegaT"], "b0": b}
            else:
                j = 1.0 / b
                w = g["w"]
                vals = {"kp": 3.0 * j * w * w, "kd": 3.0 * j * w * g["kd_factor"], "ki": j * w ** 3 * g["ki_factor"]}
            for name, v in vals.items():
                rng = PARAMETER_RANGES[name]
                out[f"{name}[{i}]"] = min(float(v), rng.hi)
        return out

    def from_flat(self, flat: dict, b0, mu_inf) -> np.ndarray:
        """The point nearest to the gains of ``flat`` (clipped into the bounds; shared: the joints' mean)."""
        per_joint = []
        for i in range(1, self.n_joints + 1):
            get = (lambda name, i=i: float(flat[f"{name}[{i}]"]))
            b, m = float(b0[i - 1]), float(mu_inf[i - 1])
            if family(self.kind) == "ppc_vgfeso":
                w_t = get("omegaT")
                g = {"kappa1": get("k1") / (m * m), "k2": get("k2"), "omegaT": w_t, "R": get("R"), "tL": get("tL"),
                     "omega0_ratio": get("omega0") / w_t if w_t > 0 else 0.0}
            elif self.kind == "adrc":
                kp, kv = get("kp"), get("kv")
                wc = math.sqrt(kp) if kp > 0 else 1.0
                g = {"wc": wc, "zeta": kv / (2.0 * wc), "omegaT": get("omegaT")}
            else:
                kp, ki, kd = get("kp"), get("ki"), get("kd")
                j = 1.0 / b
                w = math.sqrt(kp / (3.0 * j)) if kp > 0 else 1.0
                g = {"w": w, "kd_factor": kd / (3.0 * j * w), "ki_factor": ki / (j * w ** 3)}
            per_joint.append(g)
        x = []
        for c in self.coordinates:
            joints = per_joint if c.joint is None else [per_joint[c.joint - 1]]
            coords = [c.coordinate(g[c.name]) for g in joints]
            x.append(float(np.mean(coords)))
        return np.array(x)

    def describe(self) -> list[dict]:
        """The coordinates as plain data (for the report)."""
        return [{"name": c.label, "lo": c.lo, "hi": c.hi, "scale": "log10" if c.log else "linear"}
                for c in self.coordinates]


def search_space(kind: str, n_joints: int, sample_period: float, per_joint: bool = False) -> SearchSpace:
    """The search space of controller ``kind`` (see the module docstring for the coordinates and bounds)."""
    ranges = _ranges(family(kind), sample_period)
    if per_joint:
        coords = tuple(Coordinate(name, lo, hi, log, joint=j) for j in range(1, n_joints + 1)
                       for name, lo, hi, log in ranges)
    else:
        coords = tuple(Coordinate(name, lo, hi, log) for name, lo, hi, log in ranges)
    return SearchSpace(kind, n_joints, per_joint, coords)
