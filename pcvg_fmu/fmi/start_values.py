"""Start values checked against the FMUs they are for, before anything runs.

A start value the FMU would refuse (an unknown name, an output, a value outside the variable's declared
``min``/``max``, or for our controller FMUs a value the law's parameter rules refuse, such as ``b0[1] = 0``)
is an input error: :class:`pcvg_fmu.io.InputError`, one line naming the FMU file, the variable, the value and
the rule, so that the command line exits 2 before the run instead of 1 when the FMU refuses it in its
initialisation.
"""
from __future__ import annotations

import math

from ..io import InputError

__all__ = ["REPORT_SECTION", "load_start_values", "check_start_values", "check_law_values", "check_fmu_values", "set_values", "gather_start_values"]

COMPONENTS = ("controller", "plant", "reference")


#: The section of a start-values file that holds no values (``pcvg tune`` writes its report there).
REPORT_SECTION = "report"


def load_start_values(path) -> dict:
    """``{"controller": {"k2[1]": 30, ...}, "plant": {...}}`` from a JSON file (a ``report`` section is skipped).

    A missing, empty or malformed file, or one whose values are not numbers,
    raises :class:`pcvg_fmu.io.InputError` naming the file.
    """
    from numbers import Real

    from ..io import InputError, load_json_file

    data = load_json_file(path, "start-values file")
    shape = '{"controller": {name: value}, "plant": {...}}'
    if isinstance(data, dict):
        data = {k: v for k, v in data.items() if k != REPORT_SECTION}    # pcvg tune's report: not values
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise InputError(f"{path}: expected {shape}")
    for fmu, values in data.items():
        for name, value in values.items():
            if not isinstance(value, Real):
                raise InputError(f"{path}: {fmu}.{name} = {value!r}: a start value must be a number")
    return data


def _bound(text):
    try:
        return float(text) if text is not None else None
    except (TypeError, ValueError):
        return None


def _law_rules(kind: str, n: int, flat: dict, label: str) -> None:
    """The law's own parameter rules (:func:`pcvg_fmu.core.controllers.registry.params_from_flat`) on ``flat``;
    :class:`~pcvg_fmu.io.InputError` starting with ``label`` otherwise."""
    from ..core.controllers.registry import params_from_flat

    try:
        params_from_flat(kind, n, flat)
    except (ValueError, TypeError) as exc:
        raise InputError(f"{label}: {' '.join(str(exc).split())}") from None


def _controller_rules(path, values: dict, md) -> None:
    """Our controller FMUs (by file name): ``values`` over the FMU's start values, by the law's rules."""
    from .margins import controller_values, kind_of_fmu

    found = kind_of_fmu(path)
    if found is not None:
        kind, n = found
        _law_rules(kind, n, controller_values(kind, n, values=values, model_description=md), f"start values: {path}")


def check_start_values(start_values, models: dict, paths: dict, reals_only: bool = False) -> dict:
    """``{component: {name: float}}`` checked against the FMUs; returns the sections that hold values.

    ``models``: fmpy model descriptions by component; ``paths``: the FMU files by component (for messages).
    Each name must be a parameter or an input of its FMU (not constant), the value a finite number (an
    integer for an Integer or Boolean variable) within the variable's ``min`` .. ``max``; our controller FMUs'
    values must also pass the law's parameter rules.  ``reals_only``: refuse non-Real variables (an SSP's
    ``.ssv`` written by :mod:`pcvg_fmu.fmi.ssp` holds Reals).
    """
    values = {}
    for comp, section in dict(start_values or {}).items():
        if comp not in COMPONENTS:
            raise InputError(f"start values: unknown section {comp!r}: expected 'controller', 'plant' or 'reference'")
        if not section:
            continue
        if comp not in models:
            raise InputError(f"start values for {comp!r}, but the loop has no {comp} FMU")
        variables = {v.name: v for v in models[comp].modelVariables}
        checked = {}
        for name, value in dict(section).items():
            v = variables.get(name)
            if v is None:
                close = [k for k in variables if k.partition("[")[0] == name.partition("[")[0]][:6]
                hint = f" (did you mean {', '.join(close)}?)" if close else ""
                raise InputError(f"start values: {paths[comp]} has no variable {name!r}{hint}")
            if v.causality not in ("parameter", "input") or v.variability == "constant":
                raise InputError(f"start values: {paths[comp]}: {comp}.{name} is {v.causality}/{v.variability}: only "
                                 "parameters and inputs take a start value")
            if reals_only and v.type not in ("Real", "Float64"):
                raise InputError(f"start values: {paths[comp]}: {comp}.{name} is a {v.type}; the start values are Reals")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"start values: {paths[comp]}: {comp}.{name} = {value!r}: must be a finite number")
            if v.type in ("Integer", "Boolean", "Int32", "Int64", "UInt32", "UInt64") and value != int(value):
                raise InputError(f"start values: {paths[comp]}: {comp}.{name} = {value!r}: {v.type} must be a whole number")
            checked[name] = float(value)
        if not checked:
            continue
        if comp == "controller":            # the law's own rule first: its message says why (b0 > 0, mu_inf < mu0)
            _controller_rules(paths[comp], checked, models[comp])
        for name, value in checked.items():
            v = variables[name]
            lo, hi = _bound(v.min), _bound(v.max)
            if (lo is not None and value < lo) or (hi is not None and value > hi):
                rng = f"{'' if lo is None else f'{lo:g}'} .. {'' if hi is None else f'{hi:g}'}"
                raise InputError(f"start values: {paths[comp]}: {comp}.{name} = {value:g}: outside its declared range "
                                 f"{rng}")
        values[comp] = checked
    return values


def check_law_values(kind: str, n_joints: int, values: dict | None, label: str) -> None:
    """Controller values for a law of ``kind`` (``pcvg tune``, ``pcvg sweep``: the FMU is chosen later) checked by
    the law's own rules over its defaults; :class:`~pcvg_fmu.io.InputError` naming ``label`` otherwise."""
    from .margins import controller_values

    if values:
        _law_rules(kind, n_joints, controller_values(kind, n_joints, values=values), f"{label}: {kind}")


def check_fmu_values(path, section: str, values: dict | None) -> None:
    """Start values for the one FMU at ``path`` (in the role ``section``), checked as :func:`check_start_values`."""
    if not values:
        return
    from fmpy import read_model_description

    check_start_values({section: values}, {section: read_model_description(str(path))}, {section: path})


def set_values(items, sections: dict, default: str | None = None) -> dict:
    """``--set controller.NAME=VALUE`` / ``plant.NAME=VALUE`` items into ``sections`` (``{"controller": {}, ...}``,
    updated and returned); with ``default``, a bare ``NAME=VALUE`` goes to that section.
    :class:`~pcvg_fmu.io.InputError` names a malformed item."""
    for item in items or ():
        key, sep, value = item.partition("=")
        fmu, dot, var = key.strip().partition(".")
        if default is not None and not dot:
            fmu, var = default, fmu
        if not sep or fmu not in sections or not var:
            expected = " or ".join(f"{name}.NAME=VALUE" for name in sections)
            raise InputError(f"--set {item!r}: expected {expected}" + (" or NAME=VALUE" if default else ""))
        try:
            sections[fmu][var] = float(value)
        except ValueError:
            raise InputError(f"--set {item!r}: {value!r} is not a number") from None
    return sections


def gather_start_values(path=None, items=(), sections=COMPONENTS, default: str | None = None) -> dict:
    """``{section: {name: value}}`` from a start-values JSON (``--start-values``, a ``pcvg tune`` result's report
    skipped) and ``--set`` items over it; a section of the file that is not one of ``sections`` is an
    :class:`~pcvg_fmu.io.InputError` naming the file."""
    values = load_start_values(path) if path else {}
    unknown = sorted(set(values) - set(sections))
    if unknown:
        raise InputError(f"{path}: unknown section {', '.join(map(repr, unknown))}: expected "
                         + " or ".join(repr(s) for s in sections))
    targets = {s: dict(values.get(s, {})) for s in sections}
    return set_values(items, targets, default)
