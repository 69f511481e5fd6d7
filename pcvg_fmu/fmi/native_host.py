"""The C host of the native FMUs (``pcvg_fmu/native/native_host.c``: an FMI 2 master in C, no Python in the
process) and the empty FMU (``pcvg_fmu/native/empty_fmi2.c``: an FMI 2 FMU that computes nothing, the FMI call
floor): compiling them, unpacking an FMU for them, the host's configuration and its summary.

The benchmarks (:mod:`pcvg_fmu.benchmarks.native`, :mod:`pcvg_fmu.benchmarks.plant`) and the tests of the
native FMUs in other hosts use them.  The host's modes and configuration are described at the top of
``native_host.c``.
"""
from __future__ import annotations

import json
import math
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree as ET

__all__ = ["HOST_SOURCE", "EMPTY_SOURCE", "Extracted", "extract_fmu", "compile_host", "host_config", "run_host",
           "read_rows", "build_empty_fmu", "has_libpython"]

#: The C master and the empty FMU (only in a source checkout).
HOST_SOURCE = Path(__file__).resolve().parent.parent / "native" / "native_host.c"
EMPTY_SOURCE = Path(__file__).resolve().parent.parent / "native" / "empty_fmi2.c"


# ------------------------------------------------------------------ FMUs on disk
@dataclass
class Extracted:
    """An FMU unpacked: its FMI 2 binary, GUID, resource URI and variables."""

    fmu: Path
    folder: Path
    so: Path
    guid: str
    resources: str
    fmi: int
    vr: dict = field(default_factory=dict)          # name -> value reference
    causality: dict = field(default_factory=dict)   # name -> causality
    model_identifier: str = ""


def extract_fmu(fmu, into) -> Extracted:
    """Unzip ``fmu`` into the folder ``into`` (created) and find its linux binary."""
    from fmpy import read_model_description

    fmu, into = Path(fmu), Path(into)
    into.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(into)
    md = read_model_description(str(fmu))
    fmi = 3 if md.fmiVersion.startswith("3") else 2
    ident = md.coSimulation.modelIdentifier
    platform = "linux64" if fmi == 2 else "x86_64-linux"
    so = into / "binaries" / platform / f"{ident}.so"
    token = md.guid if fmi == 2 else md.instantiationToken
    return Extracted(fmu, into, so, token, (into / "resources").resolve().as_uri(), fmi,
                     {v.name: v.valueReference for v in md.modelVariables},
                     {v.name: v.causality for v in md.modelVariables}, ident)


def compile_host(out_dir) -> Path:
    """Compile pcvg_fmu/native/native_host.c into ``out_dir``/native_host (CompilerMissing if there is no compiler)."""
    from . import ccompiler

    if not HOST_SOURCE.is_file():
        raise FileNotFoundError(f"{HOST_SOURCE}: the C host source is missing from this installation")
    # the FMUs' flags (ccompiler.CFLAGS), -ffp-contract=off included: the host's reference rounds as Python's
    return ccompiler.compile_c([HOST_SOURCE], Path(out_dir) / "native_host", shared=False,
                               include_dirs=[ccompiler.fmi_headers()], libs=("-lm", "-ldl"))


def _vrs(fmu: Extracted, base: str, n: int) -> str:
    return " ".join(str(fmu.vr[f"{base}[{i}]"]) for i in range(1, n + 1))


def host_config(path, controller: Extracted, n: int, *, plant: Extracted | None = None, steps: int = 10000,
                h: float = 1e-3, controller_params=None, plant_params=None, fixed=None, out=None,
                reference=(0.05, math.pi), with_io: bool = True) -> Path:
    """Write the host's configuration (see the top of pcvg_fmu/native/native_host.c); ``with_io=False``: no value
    references (the cycles mode on an FMU without controller inputs, a plant)."""
    lines = [f"controller_so {controller.so}", f"controller_guid {controller.guid}",
             f"controller_resources {controller.resources}", f"n {n}", f"h {h!r}", f"steps {int(steps)}",
             f"ref_decay {reference[0]!r}", f"ref_omega {reference[1]!r}"]
    if with_io:
        for key, base in (("c_q", "q"), ("c_qref", "q_ref"), ("c_dqref", "dq_ref"), ("c_ddqref", "ddq_ref"),
                          ("c_tau", "tau")):
            lines.append(f"{key} {_vrs(controller, base, n)}")
    for name, value in dict(controller_params or {}).items():
        lines.append(f"c_param {controller.vr[name]} {float(value)!r}")
    if plant is not None:
        lines += [f"plant_so {plant.so}", f"plant_guid {plant.guid}", f"plant_resources {plant.resources}",
                  f"p_q {_vrs(plant, 'q', n)}", f"p_tau {_vrs(plant, 'tau', n)}"]
        for name, value in dict(plant_params or {}).items():
            lines.append(f"p_param {plant.vr[name]} {float(value)!r}")
    if fixed is not None:
        lines.append("fixed " + " ".join(repr(float(v)) for v in fixed))
    if out is not None:
        lines.append(f"out {out}")
    path = Path(path)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def run_host(host, mode: str, config, timeout: float = 120.0) -> dict:
    """Run the host; its JSON summary (RuntimeError with its stderr if it fails)."""
    proc = subprocess.run([str(host), mode, str(config)], capture_output=True, text=True, timeout=timeout)
    summary = [line for line in proc.stdout.splitlines() if line.startswith("{")]
    if proc.returncode != 0 or not summary:
        raise RuntimeError(f"native_host {mode} {config}: exit {proc.returncode}\n{proc.stderr[-3000:]}")
    out = json.loads(summary[-1])
    out["stderr"] = proc.stderr
    return out


def read_rows(path, n: int):
    """The loop's rows (t, q[1..n], tau[1..n]) written by the host: an array (steps, 1 + 2n)."""
    import numpy as np

    return np.fromfile(path, dtype=np.float64).reshape(-1, 1 + 2 * n)


def has_libpython(binary) -> bool | None:
    """True if ``ldd binary`` lists a libpython (None if ldd is not there)."""
    ldd = shutil.which("ldd")
    if ldd is None:
        return None
    proc = subprocess.run([ldd, str(binary)], capture_output=True, text=True)
    return "libpython" in proc.stdout + proc.stderr


# ------------------------------------------------------------------ the empty FMU (the FMI call floor)
EMPTY_SHAPES = {
    # a controller of n joints: what our master connects and records
    "controller": (("sample_period", "parameter", 1e-3),
                   *((f"{b}[{{i}}]", "input", 0.0) for b in ("q", "q_ref", "dq_ref", "ddq_ref")),
                   ("tau[{i}]", "output", None)),
    # a plant of n joints
    "plant": (("q0[{i}]", "parameter", 0.0), ("tau[{i}]", "input", 0.0), ("q[{i}]", "output", None),
              ("dq[{i}]", "output", None)),
}


def _empty_description(ident: str, shape: str, n: int) -> bytes:
    root = ET.Element("fmiModelDescription", fmiVersion="2.0", modelName=ident, guid="{" + str(
        uuid.uuid5(uuid.NAMESPACE_URL, f"pcvg-fmu:{ident}")) + "}", numberOfEventIndicators="0",
                      generationTool="pcvg-fmu bench_native", variableNamingConvention="structured",
                      description="An FMU that computes nothing: the FMI call floor")
    ET.SubElement(root, "CoSimulation", modelIdentifier=ident, canHandleVariableCommunicationStepSize="true",
                  canBeInstantiatedOnlyOncePerProcess="false", canNotUseMemoryManagementFunctions="false")
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime="10.0", stepSize="0.001")
    mv = ET.SubElement(root, "ModelVariables")
    outputs = []
    vr = 0
    for pattern, causality, start in EMPTY_SHAPES[shape]:
        for i in (range(1, n + 1) if "{i}" in pattern else (None,)):
            name = pattern.format(i=i)
            attrs = {"name": name, "valueReference": str(vr), "causality": causality,
                     "variability": "fixed" if causality == "parameter" else "continuous"}
            if causality == "parameter":
                attrs["initial"] = "exact"
            sv = ET.SubElement(mv, "ScalarVariable", attrs)
            ET.SubElement(sv, "Real", {} if start is None else {"start": repr(float(start))})
            vr += 1
            if causality == "output":
                outputs.append(len(mv))
    ms = ET.SubElement(root, "ModelStructure")
    out = ET.SubElement(ms, "Outputs")
    for index in outputs:
        ET.SubElement(out, "Unknown", index=str(index), dependencies="")
    init = ET.SubElement(ms, "InitialUnknowns")
    for index in outputs:
        ET.SubElement(init, "Unknown", index=str(index), dependencies="")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def build_empty_fmu(out_dir, shape: str = "controller", n: int = 2) -> Path:
    """``PcvgEmpty<Shape><n>.fmu`` in ``out_dir``: empty_fmi2.c behind the variables of a controller or a plant."""
    from . import ccompiler

    ident = f"PcvgEmpty{shape.capitalize()}{n}"
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="pcvg_empty_") as tmp:
        so = ccompiler.compile_shared([EMPTY_SOURCE], Path(tmp) / f"{ident}.so",
                                      include_dirs=[ccompiler.fmi_headers()])
        final = out_dir / f"{ident}.fmu"
        with zipfile.ZipFile(final, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("modelDescription.xml", _empty_description(ident, shape, n))
            zf.write(so, f"binaries/linux64/{ident}.so")
            zf.write(EMPTY_SOURCE, "sources/empty_fmi2.c")
    return final
