"""Source FMUs that build elsewhere: rebuild a native FMU from its ``sources/`` as another tool would.

Two ways, neither of which sees our compiler options:

- :func:`rebuild_with_cmake`: ``binaries/`` stripped, then fmpy's CMake build
  (:func:`fmpy.build.build_platform_binary`), which reads the source files (FMI 2: ``<SourceFiles>`` of the
  model description; FMI 3: ``sources/buildDescription.xml``) and ignores ``compilerOptions`` and
  ``<Library>``: CMake's Release flags, its C standard in GNU mode (``-std=gnu99`` for FMI 3, the compiler's
  default for FMI 2), every symbol exported.
- :func:`rebuild_from_build_description` (FMI 3): one plain compiler call written from
  ``buildDescription.xml`` alone: its language (``C99`` -> ``-std=c99``), source files, include
  directories, preprocessor definitions and libraries (``-lm``), plus :data:`STRICT_FLAGS`
  (``-pedantic -Wall -Wextra -Werror``: our builds' warnings, :data:`pcvg_fmu.fmi.ccompiler.WARNINGS`, and a
  warning fails the build).  Its ``compilerOptions`` are left out
  unless asked for: what the arithmetic depends on is stated in the sources themselves (the floating-point
  block of ``pcvg_fp.h`` / ``plant.h``).

:func:`same_outputs` runs two FMUs on one fixed input sequence in fmpy and says where they differ, bit for bit.
"""
from __future__ import annotations

import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from .ccompiler import WARNINGS, run_compiler

__all__ = ["STRICT_FLAGS", "strip_binaries", "rebuild_with_cmake", "rebuild_from_build_description",
           "build_description_command", "fixed_inputs", "same_outputs", "strict_compile_check"]

#: Added to the plain compiler call: our builds' one set of warnings, as errors (no warning at all).
STRICT_FLAGS = (*WARNINGS, "-Werror")
_LANGUAGES = {"C89": "-std=c89", "C90": "-std=c90", "C99": "-std=c99", "C11": "-std=c11", "C17": "-std=c17"}


def strip_binaries(fmu, folder) -> Path:
    """Extract ``fmu`` into ``folder`` without its ``binaries/``: what a source-only FMU holds."""
    folder = Path(folder)
    with zipfile.ZipFile(fmu) as zf:
        for member in zf.namelist():
            if not member.startswith("binaries/"):
                zf.extract(member, folder)
    return folder


def _zip(folder: Path, out: Path) -> Path:
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
        for f in sorted(folder.rglob("*")):
            if f.is_file():
                zf.write(f, f.relative_to(folder).as_posix())
    return out


def rebuild_with_cmake(fmu, out) -> Path:
    """``fmu`` with its binary rebuilt from ``sources/`` by fmpy's CMake build; written to ``out``."""
    from fmpy.build import build_platform_binary

    with tempfile.TemporaryDirectory(prefix="pcvg_rebuild_") as tmp:
        unzip = strip_binaries(fmu, Path(tmp) / "fmu")
        build = Path(tmp) / "build"
        build.mkdir()
        build_platform_binary(unzip, build)
        return _zip(unzip, Path(out))


def build_description_command(unzipdir, output, cc: str, compiler_options: bool = False) -> list[str]:
    """The compiler call written from ``sources/buildDescription.xml`` of an extracted FMI 3 FMU."""
    from .ccompiler import fmi_headers

    unzipdir = Path(unzipdir)
    sources = unzipdir / "sources"
    root = ET.parse(sources / "buildDescription.xml").getroot()
    configs = root.findall("BuildConfiguration")
    if len(configs) != 1:
        raise ValueError(f"{sources / 'buildDescription.xml'}: expected one BuildConfiguration, found {len(configs)}")
    cmd = [cc]
    libs, files = [], []
    for fs in configs[0].findall("SourceFileSet"):
        lang = fs.get("language")
        if lang:
            cmd.append(_LANGUAGES[lang])
        if compiler_options and fs.get("compilerOptions"):
            cmd += fs.get("compilerOptions").split()
        cmd += [f"-I{sources / d.get('name')}" for d in fs.findall("IncludeDirectory")]
        cmd += [f"-D{d.get('name')}" + (f"={d.get('value')}" if d.get("value") else "")
                for d in fs.findall("PreprocessorDefinition")]
        files += [str(sources / f.get("name")) for f in fs.findall("SourceFile")]
    libs += [f"-l{lib.get('name')}" for lib in configs[0].findall("Library")]
    # the FMI headers are the importer's (the standard's own), as for every source FMU
    return [*cmd, *STRICT_FLAGS, "-O2", "-fPIC", "-shared", f"-I{fmi_headers()}", "-o", str(output), *files, *libs]


def rebuild_from_build_description(fmu, out, cc: str | None = None, compiler_options: bool = False) -> Path:
    """An FMI 3 ``fmu`` rebuilt by one compiler call from its ``buildDescription.xml``; written to ``out``."""
    from fmpy import platform_tuple, read_model_description

    from .ccompiler import find_compiler

    cc = cc or find_compiler()
    md = read_model_description(str(fmu))
    if md.fmiVersion != "3.0":
        raise ValueError(f"{fmu}: FMI {md.fmiVersion}; buildDescription.xml is FMI 3's")
    ident = md.coSimulation.modelIdentifier
    with tempfile.TemporaryDirectory(prefix="pcvg_rebuild_") as tmp:
        unzip = strip_binaries(fmu, Path(tmp) / "fmu")
        target = unzip / "binaries" / platform_tuple / f"{ident}.so"
        target.parent.mkdir(parents=True)
        cmd = build_description_command(unzip, target, cc, compiler_options)
        proc = run_compiler(cmd)
        if proc.returncode != 0 or proc.stderr.strip():
            raise RuntimeError(f"{' '.join(cmd)}\n{proc.stdout}{proc.stderr}")
        return _zip(unzip, Path(out))


def strict_compile_check(fmu, cc: str | None = None) -> list[str]:
    """The C files of ``fmu``'s sources/ compiled alone with ``-std=c99`` and :data:`WARNINGS`; the
    compiler's messages (none when clean)."""
    from .ccompiler import find_compiler, fmi_headers

    cc = cc or find_compiler()
    with tempfile.TemporaryDirectory(prefix="pcvg_strict_") as tmp:
        unzip = strip_binaries(fmu, tmp)
        sources = sorted((unzip / "sources").glob("*.c"))
        cmd = [cc, "-std=c99", *WARNINGS, "-fsyntax-only", f"-I{unzip / 'sources'}", f"-I{fmi_headers()}",
               *map(str, sources)]
        proc = run_compiler(cmd)
        return [line for line in (proc.stdout + proc.stderr).splitlines() if line.strip()]


def fixed_inputs(fmu, n_steps: int = 400, step: float = 1e-3) -> np.ndarray:
    """A fixed input sequence for every Real input of ``fmu`` (on the communication grid, FMI 2 or 3 names)."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    t = np.arange(n_steps + 1) * step
    cols = [("time", np.float64)]
    values = {"time": t}
    for k, v in enumerate(x for x in md.modelVariables if x.causality == "input" and x.type in ("Real", "Float64")):
        shape = tuple(int(d.start) for d in v.dimensions) if getattr(v, "dimensions", None) else ()
        n = int(np.prod(shape)) if shape else 1
        base = v.name.partition("[")[0]
        scale = 3.0 if base.startswith("tau") else 0.5
        sig = np.column_stack([scale * np.sin(2 * np.pi * (1 + j + k) * t + 0.3 * j) + (0.1 if j % 2 else 0.0)
                               for j in range(n)])
        if base.endswith("_ext"):
            sig = 0.1 * sig
        values[v.name] = sig if shape else sig[:, 0]
        cols.append((v.name, np.float64, shape) if shape else (v.name, np.float64))
    out = np.zeros(len(t), dtype=cols)
    for name, sig in values.items():
        out[name] = sig
    return out


def _bits(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.uint64)


def same_outputs(fmu_a, fmu_b, n_steps: int = 400, step: float = 1e-3) -> list[str]:
    """Run both FMUs on :func:`fixed_inputs` in fmpy and compare every output bit for bit; the names that differ."""
    from fmpy import read_model_description, simulate_fmu

    md = read_model_description(str(fmu_a))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    inputs = fixed_inputs(fmu_a, n_steps, step)
    runs = [simulate_fmu(str(f), stop_time=n_steps * step, step_size=step, input=inputs, output=outputs)
            for f in (fmu_a, fmu_b)]
    return [name for name in outputs if not np.array_equal(_bits(runs[0][name]), _bits(runs[1][name]))]


def copy_binary_free(fmu, out) -> Path:
    """``fmu`` without ``binaries/`` (a source-only FMU), written to ``out``."""
    with tempfile.TemporaryDirectory(prefix="pcvg_src_") as tmp:
        return _zip(strip_binaries(fmu, tmp), Path(out))

