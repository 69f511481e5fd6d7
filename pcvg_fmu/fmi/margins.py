"""The stability margins (:mod:`pcvg_fmu.analysis.margins`) of a controller FMU, or of the start values a
controller FMU of a kind would get: for ``pcvg margin``, the FMUs' documentation, the ``pcvg simulate``
warning and the reports.
"""
from __future__ import annotations

import functools
import re
from pathlib import Path

__all__ = ["controller_values", "kind_of_fmu", "margins_of", "margins_text", "margins_section", "step_report"]

_IDENT = re.compile(r"^Pcvg([A-Za-z]+?)(\d+)(_fmi[23])?$")


def kind_of_fmu(path) -> tuple[str, int] | None:
    """(kind, joints) of one of our controller FMUs from its file name (``PcvgPpcVgfeso2_fmi2.fmu``), else None."""
    from ..core.controllers.registry import KINDS

    m = _IDENT.match(Path(path).stem)
    if not m:
        return None
    for kind in KINDS.values():
        if kind.fmu_id == m.group(1):
            return kind.key, int(m.group(2))
    return None


def controller_values(kind: str, n: int, fmu=None, values: dict | None = None, model_description=None) -> dict:
    """The flat parameter values of the controller: the FMU's start values (``fmu``, or its ``model_description``
    when read already) or the parameter defaults of ``kind`` for ``n`` joints, then ``values`` on top (give the
    build's start values there: :func:`pcvg_fmu.fmi.build.default_start_values`)."""
    from ..core.controllers.registry import default_params
    from ..core.params import flat_params

    if fmu is not None or model_description is not None:
        md = model_description
        if md is None:
            from fmpy import read_model_description

            md = read_model_description(str(fmu))
        flat = {v.name: float(v.start) for v in md.modelVariables
                if v.causality == "parameter" and v.type in ("Real", "Float64") and v.start is not None}
    else:
        flat = flat_params(default_params(kind, n))
    flat.update({k: float(v) for k, v in (values or {}).items()})
    return flat


def margins_of(kind: str, n: int, flat: dict, plant_b0=None, v0=None):
    """(params, per-joint margins) of the flat values; PID's joints get the b0 of our PPC-VGFESO FMU for n joints
    unless ``plant_b0`` is given."""
    from ..analysis.margins import OPERATING_VELOCITY, margins
    from ..core.controllers.registry import params_from_flat

    params = params_from_flat(kind, n, flat)
    if plant_b0 is None and kind == "pid":
        from ..core.controllers.registry import default_params

        if n == 6:
            from ..gains import ELFIN_B0 as b0
        else:
            b0 = default_params("ppc_vgfeso", n).b0
        plant_b0 = b0
    return params, margins(kind, params, OPERATING_VELOCITY if v0 is None else v0, plant_b0)


def margins_text(kind: str, n: int, flat: dict) -> str:
    """The margins section of an FMU's documentation (plain text)."""
    from ..analysis.margins import format_margins, parallel_master_warning

    params, rows = margins_of(kind, n, flat)
    h = params.sample_period
    warn = parallel_master_warning(rows, h, int(getattr(params, "loop_delay", 0)), h)
    text = format_margins(rows, h)
    note = ("Delay margin: the smallest loop delay at which the discrete loop, linearised at the funnel's end "
            "(pcvg_fmu.analysis.margins), is unstable; gain margin K: the range of the joint's true input gain over "
            "b0 within which it is stable.  Reproduce: pcvg margin --controller THIS.fmu")
    return text + "\n" + note + ("\n" + warn.replace("warning:", "WARNING:", 1) if warn else "")


def margins_section(kind: str, n_joints: int, start_values: dict) -> str:
    """The stability margins of these start values, for an FMU's documentation (after its equations)."""
    return _margins_section(kind, n_joints, tuple(sorted(dict(start_values).items())))


@functools.lru_cache(maxsize=64)
def _margins_section(kind: str, n_joints: int, start_values: tuple) -> str:
    """(cached: the pythonfmu FMU and its native twins of one build share it)"""
    import numpy as np

    start_values = dict(start_values)
    try:
        text = margins_text(kind, n_joints, controller_values(kind, n_joints, values=start_values))
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:      # documentation only: never fail a build
        text = f"not computed: {exc}"
    return "\n\nStability margins of the start values (pcvg margin):\n" + text


def step_report(controller_fmu, values: dict | None, step: float,
                order: str = "gauss-seidel") -> tuple[list[str], list[str]]:
    """What the communication ``step`` means for ``controller_fmu``: ``(notes, warnings)``, printed before a run.

    A controller FMU with a ``sample_period`` samples its inputs at each tick of it and holds ``tau``; with a
    step of m sample periods the m samples of a step all see the measurement set before it and the plant gets
    the last one's torque for the whole step, so the last sample acts on a measurement (m - 1) samples old.
    That staleness, plus in a parallel (Jacobi) master one step of torque delay, is the loop's extra delay (at the
    sample period a parallel master's one step alone: :func:`~pcvg_fmu.analysis.margins.parallel_master_warning`);
    for our controller FMUs it is compared with the delay margin of :func:`margins_of` (the loop linearised
    at the funnel's end), and a warning is given when it exceeds the margin.  A step that divides the sample
    period gives the same torques as a step at the sample period (no note).
    """
    from fmpy import read_model_description

    notes, warnings = [], []
    values = dict(values or {})
    md = read_model_description(str(controller_fmu))
    var = next((v for v in md.modelVariables if v.name == "sample_period"), None)
    ts = float(values["sample_period"]) if "sample_period" in values else (
        float(var.start) if var is not None and var.start is not None else None)
    if ts is None or not ts > 0:
        return notes, warnings
    ratio = step / ts
    m = round(ratio)
    integer = abs(ratio - m) <= 1e-9 * max(1.0, ratio)
    k = round(1.0 / ratio) if ratio < 1 else 1
    divides = ratio < 1 and abs(1.0 / ratio - k) <= 1e-9 * k
    stale = 0.0
    if integer and m > 1:
        stale = (m - 1) * ts
        notes.append(f"communication step {step * 1e3:g} ms = {m} controller samples of {ts * 1e3:g} ms: the {m} "
                     f"samples of each step see the measurement set before it and the plant gets the last one's torque "
                     f"for the whole step, so the loop runs on measurements up to {stale * 1e3:g} ms old")
    elif not integer and not divides:
        lo, hi = int(ratio), int(ratio) + 1
        stale = max(hi - 1, 0) * ts
        notes.append(f"communication step {step * 1e3:g} ms is {ratio:.4g} controller samples of {ts * 1e3:g} ms, "
                     f"neither a multiple nor a divisor: each step runs {lo} or {hi} samples, on the measurement set "
                     "before it; the torques differ from those at the sample period")
    if stale <= 0 and order != "jacobi":     # at the sample period, or a divisor of it: the designed loop
        return notes, warnings
    found = kind_of_fmu(controller_fmu)
    if found is None:
        return notes, warnings
    kind, n = found
    try:
        params, rows = margins_of(kind, n, controller_values(kind, n, values=values, model_description=md))
    except (ValueError, ArithmeticError, OSError):       # advice, not the run: a failure to compute stays silent
        return notes, warnings
    if stale <= 0:                          # a parallel master at the sample period: one step of torque delay
        from ..analysis.margins import parallel_master_warning

        warn = parallel_master_warning(rows, step, int(getattr(params, "loop_delay", 0)), params.sample_period)
        if warn:
            warnings.append(f"{warn} (pcvg margin --controller {controller_fmu})")
        return notes, warnings
    delay = stale + (step if order == "jacobi" else 0.0)
    worst = min(rows, key=lambda r: r.delay_margin_s)
    what = (f"measurements {stale * 1e3:g} ms old" if stale else "") + (
        (" and " if stale else "") + f"the parallel master's one-step torque delay ({step * 1e3:g} ms)"
        if order == "jacobi" else "")
    if worst.delay_margin_s < delay:
        warnings.append(f"warning: {what} exceed the loop's delay margin ({worst.delay_margin_s * 1e3:.3g} ms on "
                        f"joint {worst.joint}, pcvg margin --controller {controller_fmu}): expect the loop to lose its "
                        f"funnel; step at the sample period ({ts * 1e3:g} ms)"
                        + (" in Gauss-Seidel order" if order == "jacobi" else ""))
    else:
        notes.append(f"{what}: within the loop's delay margin ({worst.delay_margin_s * 1e3:.3g} ms on joint "
                     f"{worst.joint})")
    return notes, warnings
