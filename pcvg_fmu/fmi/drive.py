"""Drive presets of a plant FMU: named sets of plant parameter values that the plant FMU itself ships.

A plant FMU may carry ``resources/drive_presets.json``, ``{"ideal": {}, "real": {"encoder_noise[1]": ..., ...}}``:
per preset, FMI parameter name -> value.  Our plant FMUs ship one (``plant_models``: encoder noise and
latency, torque ripple, joint elasticity and a Stribeck friction with memory, cited in their documentation);
``pcvg reproduce elfin-cartesian --drive real`` and ``python -m pcvg_fmu.studies.elfin.retune --drive real``
read it from the FMU, as any user's tool could, so this package needs nothing of ``plant_models`` to apply it.
"""
from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path

from ..io import InputError

__all__ = ["PRESETS_FILE", "drive_presets", "drive_preset"]

#: Where a plant FMU keeps its presets.
PRESETS_FILE = "resources/drive_presets.json"


def drive_presets(plant_fmu) -> dict:
    """``{preset: {parameter: value}}`` of ``plant_fmu`` (``{"ideal": {}}`` if it ships none)."""
    path = Path(plant_fmu)
    try:
        with zipfile.ZipFile(path) as zf:
            if PRESETS_FILE not in zf.namelist():
                return {"ideal": {}}
            data = json.loads(zf.read(PRESETS_FILE).decode("utf-8"))
    except (OSError, zipfile.BadZipFile, UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"{path}: cannot read its drive presets ({PRESETS_FILE}): {exc}") from None
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise InputError(f"{path}: {PRESETS_FILE} must map preset names to {{parameter: value}} objects")
    out = {"ideal": {}}
    for name, values in data.items():
        clean = {}
        for key, value in values.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
                raise InputError(f"{path}: {PRESETS_FILE}: preset {name!r}, {key} = {value!r} is not a number")
            clean[str(key)] = float(value)
        out[str(name)] = clean
    return out


def drive_preset(plant_fmu, name: str) -> dict:
    """The parameter values of preset ``name`` of ``plant_fmu``; InputError lists the presets it has."""
    presets = drive_presets(plant_fmu)
    if name not in presets:
        raise InputError(f"{plant_fmu}: no drive preset {name!r}; it has {', '.join(sorted(presets))}")
    return dict(presets[name])
