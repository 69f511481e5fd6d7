"""A URDF file to plant FMUs: :func:`make_plant_fmus` reads the arm (:func:`plant_models.arms.urdf.read_urdf`),
builds its FMI 2 and FMI 3 FMUs over the one engine, and only then puts them in the output folder, so that a
bad file or a failed build leaves nothing behind."""
from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["make_plant_fmus", "parse_tool_point", "parse_joint_list"]


def parse_tool_point(text: str | None):
    """``"0,0,0.1"`` -> (0.0, 0.0, 0.1); None -> None.  ValueError names the option."""
    if text is None:
        return None
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise ValueError(f"--tool-point {text!r}: three numbers x,y,z (m) expected") from None
    if len(values) != 3:
        raise ValueError(f"--tool-point {text!r}: three numbers x,y,z (m) expected, got {len(values)}")
    return values


def parse_joint_list(text: str | None):
    """``"a,b"`` -> ["a", "b"]; None -> None."""
    if text is None:
        return None
    names = [p.strip() for p in str(text).split(",") if p.strip()]
    if not names:
        raise ValueError(f"--joints {text!r}: a comma-separated list of joint names expected")
    return names


def make_plant_fmus(urdf, out_dir, *, base=None, tip=None, joints=None, tool_point=None, name=None,
                    fmi_versions=(2, 3), progress=None) -> list[Path]:
    """Build ``out_dir/NAME_fmi2.fmu`` and ``NAME_fmi3.fmu`` of the arm in ``urdf``; return their paths.

    Raises
    ------
    plant_models.arms.urdf.UrdfError
        A bad file (one line naming it and the joint or link); nothing is written.
    plant_models.native.build.NativeBuildUnavailable, NativeCompileError
        No C compiler, or it refused the sources; nothing is written.
    """
    from ..native.build import build_native_plant
    from .urdf import read_urdf

    arm = read_urdf(urdf, base=base, tip=tip, joints=joints, tool_point=tool_point, name=name)
    out_dir = Path(out_dir)
    built = []
    with tempfile.TemporaryDirectory(prefix="plant_urdf_") as tmp:
        for k, version in enumerate(fmi_versions, 1):
            if progress is not None:
                progress(k, len(fmi_versions), f"{arm.name}_fmi{version}")
            built.append(build_native_plant(arm, tmp, fmi_version=version))
        out_dir.mkdir(parents=True, exist_ok=True)
        final = []
        for path in built:
            target = out_dir / path.name
            fd, partial = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".fmu.part", dir=out_dir)
            os.close(fd)
            shutil.copyfile(path, partial)
            os.chmod(partial, 0o644)
            os.replace(partial, target)
            final.append(target)
    return final
