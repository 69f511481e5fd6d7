"""FMI naming of the controller side: model identifiers, FMU file names, array-notation variables, units.

Variables use FMI array notation, 1-based: ``q[1]`` .. ``q[n]``.  Every unit a
controller-side FMU may use is in :data:`UNITS` with its SI base-unit
exponents; a unit that is not there is a build error.
"""
from __future__ import annotations

from pathlib import Path

from ..core.controllers.registry import get_kind

__all__ = ["UNITS", "NATIVE_SUFFIX", "model_identifier", "fmu_file", "native_twin", "indexed", "base_name",
           "REFERENCE_MODEL_IDENTIFIER"]

#: Every unit a controller-side FMU uses, with its SI base-unit exponents (kg, m, s, rad).
UNITS = {"rad": dict(rad=1), "rad/s": dict(rad=1, s=-1), "rad/s2": dict(rad=1, s=-2), "rad/s3": dict(rad=1, s=-3),
         "N.m": dict(kg=1, m=2, s=-2), "1": {}, "1/s": dict(s=-1), "1/s2": dict(s=-2), "s": dict(s=1),
         "rad2/s": dict(rad=2, s=-1), "s/rad": dict(s=1, rad=-1), "N.m.s/rad": dict(kg=1, m=2, s=-1, rad=-1),
         "N.m/rad": dict(kg=1, m=2, s=-2, rad=-1), "N.m/(rad.s)": dict(kg=1, m=2, s=-3, rad=-1),
         "rad/(N.m.s2)": dict(kg=-1, m=-2, rad=1), "m": dict(m=1)}

#: The reference-trajectory FMU of the Elfin3 experiments.
REFERENCE_MODEL_IDENTIFIER = "PcvgElfinReference"


#: The native (C) twin of an FMU carries its stem plus the FMI version it implements:
#: ``PcvgPpcVgfeso2`` (pythonfmu, FMI 2), ``PcvgPpcVgfeso2_fmi2`` and ``PcvgPpcVgfeso2_fmi3`` (C).
NATIVE_SUFFIX = {2: "_fmi2", 3: "_fmi3"}


def model_identifier(kind: str, n_joints: int, native: int | None = None) -> str:
    """``Pcvg<Kind><n>``, e.g. ``PcvgPpcVgfeso2``; ``native=2`` or ``3``: the C twin for that FMI version."""
    base = get_kind(kind).model_identifier(n_joints)
    return base + NATIVE_SUFFIX[native] if native else base


def fmu_file(fmu_dir, kind: str, n_joints: int, native: int | None = None) -> Path:
    """Path of the controller FMU of ``kind`` for ``n_joints`` joints in ``fmu_dir`` (``native``: its C twin)."""
    return Path(fmu_dir) / f"{model_identifier(kind, n_joints, native)}.fmu"


def native_twin(path) -> Path:
    """``dist/fmus/PcvgPid2.fmu`` -> ``dist/fmus/PcvgPid2_fmi2.fmu``, its native FMI 2 twin beside it (a native
    FMU is returned as it is); :class:`~pcvg_fmu.io.InputError` if there is none."""
    from ..io import InputError

    p = Path(path)
    if any(p.stem.endswith(sfx) for sfx in NATIVE_SUFFIX.values()):
        return p
    twin = p.with_name(p.stem + NATIVE_SUFFIX[2] + p.suffix)
    if not twin.exists():
        raise InputError(f"{twin}: no native twin of {p} (pcvg build makes one beside each FMU of this project)")
    return twin


def indexed(name: str, joint: int) -> str:
    """``indexed("q", 1)`` -> ``"q[1]"`` (1-based joint)."""
    return f"{name}[{joint}]"


def base_name(variable: str) -> str:
    """``"q[1]"`` -> ``"q"``."""
    return variable.partition("[")[0]
