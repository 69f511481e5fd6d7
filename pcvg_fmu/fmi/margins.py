"""The stability margins (:mod:`pcvg_fmu.analysis.margins`) of a controller FMU, or of the start values a
controller FMU of a kind would get: for ``pcvg margin``, the FMUs' documentation, the ``pcvg simulate``
warning and the reports.
"""
from __future__ import annotations

import functools
import re
from pathlib import Path

__all__ = ["controller_values", "kind_of_fmu", "margins_of", "margins_text", "margins_section"]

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


def controller_values(kind: str, n: int, fmu=None, values: dict | None = None) -> dict:
    """The flat parameter values of the controller: the FMU's start values (``fmu``) or the parameter
    defaults of ``kind`` for ``n`` joints, then ``values`` on top (give the build's start values there:
    :func:`pcvg_fmu.fmi.build.default_start_values`)."""
    from ..core.controllers.registry import default_params
    from ..core.params import flat_params

    if fmu is not None:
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
            from ..studies.elfin.gains import ELFIN_B0 as b0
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
