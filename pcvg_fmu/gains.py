"""The stored controller gains of the arms this project ships: data, read by the FMU build (the six-joint FMUs'
start values), the margins and the studies.

``pcvg_fmu/data/elfin3_gains.json`` (ideal drive) and ``elfin3_gains_real.json`` (the plant's real-drive preset)
hold one ``pcvg tune`` result per controller for the simulated Elfin3, written by
``python -m pcvg_fmu.studies.elfin.retune``; :mod:`pcvg_fmu.studies.elfin.gains` tells how they were found and
what they give.  A gains file tuned with plant values on top of a preset (``retune --set plant.NAME=VALUE``, e.g.
link-side encoders: ``elfin3_gains_real_link.json``) records them: ``"drive"`` (the preset), ``"plant"`` (the values
on top of it) and ``"label"``; :func:`find_gains_file` finds the file of a (drive, plant values) pair.
"""
from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

from .core.params import PAPER_SAMPLE_PERIOD

__all__ = ["ELFIN_B0", "ELFIN_JOINTS", "GAINS_FILE", "GAINS_FILES", "gains_file", "tuned_values",
           "elfin_controller_params", "find_gains_file", "gains_variant"]

#: Joints of the Elfin3.
ELFIN_JOINTS = 6

#: b0 = 1 / M_ii at HOME_POSE without payload (1/(kg m^2)), 4 significant digits
#: of :func:`pcvg_fmu.studies.elfin.gains.plant_inertia_b0` (the Elfin3 home pose, the Cartesian start pose).
ELFIN_B0 = (1.978, 1.354, 2.732, 15.52, 17.14, 19.51)


#: The gains file: one pcvg tune result per controller (written by ``python -m pcvg_fmu.studies.elfin.retune``).
GAINS_FILE = Path(__file__).resolve().parent / "data" / "elfin3_gains.json"
#: The gains file per drive preset of the plant (``pcvg reproduce elfin-cartesian --drive real``): the ideal
#: drive's is :data:`GAINS_FILE`; the real drive's was tuned the same way with the plant's "real" preset on.
GAINS_FILES = {"ideal": GAINS_FILE, "real": GAINS_FILE.with_name("elfin3_gains_real.json")}


def gains_file(drive: str = "ideal") -> Path:
    """The gains file of a drive preset; ValueError names the known ones."""
    try:
        return GAINS_FILES[drive]
    except KeyError:
        raise ValueError(f"drive {drive!r}: choose from {sorted(GAINS_FILES)}") from None


def gains_variant(path) -> tuple:
    """``(drive, plant values, label)`` a gains file was tuned for: its ``drive``, ``plant`` and ``label`` entries, or
    for a file without them (the ideal and real drive's) the drive :data:`GAINS_FILES` gives it, no plant values and
    no label."""
    path = Path(path)
    data = _gains_file(str(path.resolve()))
    drive = data.get("drive") or next((d for d, f in GAINS_FILES.items() if f == path.resolve()), "ideal")
    return str(drive), {str(k): float(v) for k, v in dict(data.get("plant") or {}).items()}, data.get("label")


def find_gains_file(drive: str = "ideal", plant: dict | None = None):
    """The gains file of this package tuned for the preset ``drive`` with the plant values ``plant`` on top (equal
    keys and values), or None.  Without plant values: :data:`GAINS_FILES`' file of ``drive``."""
    plant = {str(k): float(v) for k, v in dict(plant or {}).items()}
    if not plant:
        return gains_file(drive)
    for path in sorted(GAINS_FILE.parent.glob("elfin3_gains*.json")):
        try:
            found = gains_variant(path)
        except (OSError, ValueError, AttributeError):
            continue
        if found[0] == drive and found[1] == plant:
            return path
    return None


def tuned_values(kind: str, drive: str = "ideal", path=None) -> dict:
    """The ``controller`` section pcvg tune wrote for ``kind`` into the gains file of ``drive`` (or into ``path``)."""
    path = Path(path) if path is not None else gains_file(drive)
    data = _gains_file(str(path.resolve())) if path.is_file() else {}
    if kind not in data:
        raise KeyError(f"{path} holds no gains for {kind!r}: run python -m pcvg_fmu.studies.elfin.retune "
                       f"--kinds {kind}" + (f" --drive {drive}" if drive != "ideal" else ""))
    return dict(data[kind]["controller"])


@lru_cache(maxsize=8)
def _gains_file(path: str) -> dict:
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def elfin_controller_params(sample_period: float = PAPER_SAMPLE_PERIOD, drive: str = "ideal", path=None) -> dict:
    """The fixed gains of every Elfin3 case: ``{"ppc_vgfeso": PPCParams, "adrc": ADRCParams, "pid": PIDParams}``.

    Parameters
    ----------
    sample_period : float
        Control period (s).
    drive : str
        The plant's drive preset the gains were tuned for (:data:`GAINS_FILES`).
    path : path, optional
        Another gains file (:func:`find_gains_file`) instead of ``drive``'s.

    Returns
    -------
    dict
        Six-joint parameter sets: pcvg tune's (:func:`tuned_values`, see the module docstring).
        ``pcvg_fmu.core.params.flat_params`` turns each into FMU start values.
    """
    from .core.controllers.registry import params_from_flat

    return {kind: params_from_flat(kind, ELFIN_JOINTS, {**tuned_values(kind, drive, path),
                                                        "sample_period": sample_period})
            for kind in ("ppc_vgfeso", "adrc", "pid")}
