"""The axes of ``pcvg sweep`` (``--vary``), the sample designs over them, and what one sample sets.

An axis is ``NAME=LO:HI`` (a range), ``NAME=V1,V2,...`` (listed values) or ``NAME=V`` (fixed).  Names:

``payload`` (kg, >= 0)
    the mass the arm picks up at the plant's payload step: ``payload_mass_after`` where the plant has it
    (the Elfin3), else ``m2_after_step = m2 + payload`` (the two-link arm; the paper's case is 4 kg).
``fric_scale`` (>= 0)
    the plant's friction amplitudes (``friction_stiction``, ``friction_coulomb``, ``friction_viscous``)
    times this; the shape rates are kept.
``b0_scale`` (> 0)
    the controller's inertia estimate off by this factor: ``b0[i]`` times it (PID: its gains, which are
    1/b0 times normalised ones, divided by it) (:func:`pcvg_fmu.tuning.objective.scale_b0`).
``loop_delay`` (0 or 1)
    communication steps by which the plant gets the torque late: 0 runs the master in Gauss-Seidel order
    (controller first), 1 in Jacobi order (every FMU from the previous step's outputs, as a parallel
    master does).  This is the loop's delay; the controller's own ``loop_delay`` parameter (what the law
    compensates) is ``controller.loop_delay``.
``disturbance`` (>= 0)
    the plant's ``disturbance_amplitude`` entries times this.
``q0`` (rad)
    the plant's initial angle of every joint (``q0[i]``); ``q0_offset`` (rad) adds to the plant's start pose
    instead.
``plant.NAME`` / ``controller.NAME``
    any Real parameter of either FMU by its FMI name (``plant.m1``, ``controller.k2[2]``); a name without an
    index sets every index (``controller.k2`` sets ``k2[1]``, ..., ``k2[n]``).

Designs: ``grid`` (``--samples`` points on every range, every listed value; the product), ``lhs`` (a Latin
hypercube of ``--samples`` points, seeded; listed values are drawn by equal shares of [0, 1)), ``random``
(independent uniform draws, seeded).  Samples are numbered 0, 1, ... in the design's order.
"""
from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass

import numpy as np

from ..io import InputError

__all__ = ["Axis", "parse_axis", "parse_axes", "design_points", "DESIGNS", "NAMED_AXES", "apply_point",
           "FRICTION_AMPLITUDES", "AXIS_UNITS"]

DESIGNS = ("grid", "lhs", "random")
#: Named axes and the rule their values obey (the text of the error when they do not).
NAMED_AXES = {
    "payload": (lambda v: v >= 0.0, "a payload in kg, >= 0"),
    "fric_scale": (lambda v: v >= 0.0, "a factor >= 0"),
    "b0_scale": (lambda v: v > 0.0, "a factor > 0"),
    "loop_delay": (lambda v: v in (0.0, 1.0), "0 or 1 communication steps"),
    "disturbance": (lambda v: v >= 0.0, "a factor >= 0"),
    "q0": (lambda v: True, "an angle in rad"),
    "q0_offset": (lambda v: True, "an angle in rad"),
}
#: The unit of each named axis, for the maps' labels (a factor multiplies the plant's or the controller's value).
AXIS_UNITS = {"payload": "kg", "fric_scale": "\u00d7 nominal", "b0_scale": "\u00d7 nominal",
              "loop_delay": "communication steps", "disturbance": "\u00d7 nominal", "q0": "rad", "q0_offset": "rad"}
#: Plant parameters that ``fric_scale`` multiplies (amplitudes; the shape rates stay).
FRICTION_AMPLITUDES = ("friction_stiction", "friction_coulomb", "friction_viscous")
_DIRECT = re.compile(r"^(plant|controller)\.([A-Za-z_][A-Za-z0-9_]*)(\[[0-9,]+\])?$")


@dataclass(frozen=True)
class Axis:
    """One varied (or fixed) quantity: ``values`` listed, or the range ``lo``..``hi``."""

    name: str
    lo: float | None = None
    hi: float | None = None
    values: tuple = ()

    @property
    def is_range(self) -> bool:
        return not self.values

    @property
    def varied(self) -> bool:
        return (self.lo != self.hi) if self.is_range else len(set(self.values)) > 1

    def grid(self, samples: int) -> np.ndarray:
        if not self.is_range:
            return np.array(self.values, dtype=float)
        if self.lo == self.hi:
            return np.array([self.lo])
        return np.linspace(self.lo, self.hi, samples)

    def at(self, u: np.ndarray) -> np.ndarray:
        """The axis values at unit-interval coordinates ``u``."""
        if self.is_range:
            return self.lo + (self.hi - self.lo) * u
        k = np.minimum((u * len(self.values)).astype(int), len(self.values) - 1)
        return np.array(self.values, dtype=float)[k]

    def text(self) -> str:
        if self.is_range:
            return f"{self.name}={self.lo!r}:{self.hi!r}"
        return f"{self.name}={','.join(repr(v) for v in self.values)}"


def _number(item: str, text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"--vary {item!r}: {text.strip()!r} is not a number") from None
    if not math.isfinite(v):
        raise InputError(f"--vary {item!r}: {text.strip()!r} is not finite")
    return v


def parse_axis(item: str) -> Axis:
    """``NAME=LO:HI``, ``NAME=V1,V2`` or ``NAME=V``; :class:`~pcvg_fmu.io.InputError` names what is wrong."""
    name, sep, rest = item.partition("=")
    name, rest = name.strip(), rest.strip()
    if not sep or not name or not rest:
        raise InputError(f"--vary {item!r}: expected NAME=LO:HI, NAME=V1,V2,... or NAME=V")
    if name not in NAMED_AXES and not _DIRECT.match(name):
        raise InputError(f"--vary {item!r}: unknown axis {name!r}; known: {', '.join(NAMED_AXES)}, "
                         "plant.NAME, controller.NAME")
    if ":" in rest:
        lo_text, _, hi_text = rest.partition(":")
        lo, hi = _number(item, lo_text), _number(item, hi_text)
        if hi < lo:
            raise InputError(f"--vary {item!r}: the range ends below its start")
        axis = Axis(name, lo, hi)
        checked = (lo, hi)
    else:
        values = tuple(_number(item, v) for v in rest.split(","))
        axis = Axis(name, values=values)
        checked = values
    if name in NAMED_AXES:
        ok, rule = NAMED_AXES[name]
        bad = [v for v in checked if not ok(v)]
        if bad:
            raise InputError(f"--vary {item!r}: {bad[0]:g} is not {rule}")
        if name == "loop_delay" and axis.is_range and axis.lo != axis.hi:
            raise InputError(f"--vary {item!r}: loop_delay takes listed values (loop_delay=0,1), not a range")
    return axis


def parse_axes(items) -> tuple:
    """The axes of ``--vary``; each name at most once."""
    axes = tuple(parse_axis(i) for i in items)
    names = [a.name for a in axes]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InputError(f"--vary: {', '.join(twice)} given more than once")
    if not axes:
        raise InputError("--vary: give at least one axis, e.g. --vary payload=0:8 fric_scale=0.5:2")
    return axes


def design_points(axes, samples: int, design: str = "lhs", seed: int = 0) -> list[dict]:
    """The samples: ``[{axis name: value}, ...]`` in the design's order (see the module docstring)."""
    if design not in DESIGNS:
        raise InputError(f"--design {design!r}: choose one of {', '.join(DESIGNS)}")
    if samples < 1:
        raise InputError(f"--samples {samples}: must be >= 1")
    names = [a.name for a in axes]
    if design == "grid":
        if any(a.is_range and a.varied for a in axes) and samples < 2:
            raise InputError("--samples: a grid needs at least 2 points on each range")
        columns = [a.grid(samples) for a in axes]
        return [dict(zip(names, map(float, combo))) for combo in itertools.product(*columns)]
    if design == "lhs":
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=len(axes), seed=np.random.default_rng(seed)).random(samples)
    else:
        u = np.random.default_rng(seed).random((samples, len(axes)))
    columns = [a.at(u[:, k]) for k, a in enumerate(axes)]
    return [{name: float(col[i]) for name, col in zip(names, columns)} for i in range(samples)]


def _indexed(params: dict, base: str) -> list[str]:
    return [k for k in params if k == base or k.startswith(base + "[")]


def apply_point(point: dict, kind: str, controller: dict, plant: dict) -> tuple[dict, dict, str]:
    """``(controller values, plant values, master order)`` of one sample on top of the base start values.

    ``controller`` and ``plant`` are the full start values of the two FMUs (name -> value); the returned
    dicts hold only what the sample changes.  Raises :class:`~pcvg_fmu.io.InputError` when the plant or
    controller lacks what an axis needs.
    """
    from ..tuning.objective import scale_b0

    c_out, p_out, order = {}, {}, "gauss-seidel"
    for name, v in point.items():
        if name == "payload":
            if "payload_mass_after" in plant:
                p_out["payload_mass_after"] = v
            elif "m2_after_step" in plant and "m2" in plant:
                p_out["m2_after_step"] = plant["m2"] + v
            else:
                raise InputError("--vary payload: the plant has neither payload_mass_after nor m2/m2_after_step")
        elif name == "fric_scale":
            keys = [k for base in FRICTION_AMPLITUDES for k in _indexed(plant, base)]
            if not keys:
                raise InputError("--vary fric_scale: the plant has no friction_stiction/coulomb/viscous parameters")
            p_out.update({k: plant[k] * v for k in keys})
        elif name == "disturbance":
            keys = _indexed(plant, "disturbance_amplitude")
            if not keys:
                raise InputError("--vary disturbance: the plant has no disturbance_amplitude parameters")
            p_out.update({k: plant[k] * v for k in keys})
        elif name in ("q0", "q0_offset"):
            keys = [k for k in _indexed(plant, "q0") if k != "q0"]
            if not keys:
                raise InputError(f"--vary {name}: the plant has no q0[i] parameters")
            p_out.update({k: (v if name == "q0" else plant[k] + v) for k in keys})
        elif name == "loop_delay":
            order = "jacobi" if v == 1.0 else "gauss-seidel"
        elif name == "b0_scale":
            scaled = scale_b0(kind, controller, v)
            c_out.update({k: x for k, x in scaled.items() if x != controller[k]})
        else:
            fmu, var = name.split(".", 1)
            target, out = (plant, p_out) if fmu == "plant" else (controller, c_out)
            keys = [var] if var in target else ([] if "[" in var else _indexed(target, var))
            if not keys:
                if fmu == "controller":
                    continue                      # a parameter this controller kind does not have
                raise InputError(f"--vary {name}: the plant has no Real parameter {var!r}")
            out.update({k: v for k in keys})
    return c_out, p_out, order
