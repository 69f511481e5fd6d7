"""Build the native (C99) plant FMUs: generate, compile with the system compiler, zip atomically.

``build_native_plant("two_link", out)`` writes ``out/TwoLinkArm_fmi2.fmu``: the FMI 2.0 co-simulation twin
of the pythonfmu FMU ``TwoLinkArm`` (same variables, rules and results) that runs with no Python.  The FMU
holds ``modelDescription.xml``, ``binaries/<platform>/<model identifier>.so``, the C sources it was compiled
from (``sources/``, the generated ``plant_config.h`` included), ``documentation/index.html`` and the
caller's ``resources`` besides ``resources/drive_presets.json`` (:mod:`plant_models.drive_presets`).

The compiler is ``$CC``, else the first of ``cc``, ``gcc``, ``clang``; the flags keep the C arithmetic equal
to Python's (:data:`CFLAGS`: C99, ``-O2`` with ``-ffp-contract=off`` and no fast-math, hidden symbols except
the FMI functions).  The FMI headers are fmpy's (``fmpy/c-code``).

The one compiler driver of plant_models: every C compile of the package goes through :func:`compile_c` (the
FMUs, the engine probe of :mod:`plant_models.native.probe`, the tests' C hosts) with :data:`CFLAGS`, and any
other compiler call through :func:`run_compiler`.  The controller side's driver, ``pcvg_fmu.fmi.ccompiler``,
has the same functions and the same flags (tests/native/test_compiler_drivers.py).

This module needs neither pcvg_fmu nor pythonfmu to import; generating the variable table instantiates
the Python plant's slave class, which needs pythonfmu.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path

__all__ = ["NativeBuildUnavailable", "NativeCompileError", "build_native_plant", "native_sources",
           "model_identifier", "find_compiler", "compile_c", "run_compiler", "fmi_headers", "CFLAGS", "WARNINGS",
           "NATIVE_DIR"]

NATIVE_DIR = Path(__file__).resolve().parent
PLANT_DIR = NATIVE_DIR.parent
#: Compiler flags: each floating-point operation rounds as Python's does (no contraction into fused
#: multiply-adds, no fast-math); only the FMI functions are visible.
# One flag set, warnings included, for both native builders: pcvg_fmu.fmi.ccompiler.CFLAGS is the same, written
# in both as neither package imports the other (tests/native/test_fmi_conformance.py keeps them equal).
CFLAGS = ("-std=c99", "-pedantic", "-O2", "-ffp-contract=off", "-fno-fast-math", "-fPIC", "-fvisibility=hidden",
          "-Wall", "-Wextra")
#: The warnings of :data:`CFLAGS`: the one set, for every compile (``strict``: as errors).
WARNINGS = tuple(f for f in CFLAGS if f == "-pedantic" or f.startswith("-W"))
#: The framework's sources, shared by every plant (plant_models/native/).
FRAMEWORK_SOURCES = ("plant_core.c", "plant_rk4.c", "plant_drive.c")
FRAMEWORK_HEADERS = ("plant_fp.h", "plant.h", "plant_core.h", "plant_rk4.h", "plant_drive.h")
#: FMI version -> the framework's entry-point source, and the FMI header it needs.
ENTRY_POINTS = {2: "plant_fmi2.c", 3: "plant_fmi3.c"}
FMI_HEADERS = {2: "fmi2Functions.h", 3: "fmi3Functions.h"}
#: The Python files whose text shapes the FMU besides the plant's own modules.
GENERATOR_FILES = ("native/generate.py", "native/build.py")
#: The modules that make an arm's variables (an arm over the engine has no pythonfmu twin).
ARM_MODULES = ("arms/description.py", "fmi/arm.py", "fmi/base.py", "fmi/limits.py", "fmi/units.py",
               "fmi/drive_params.py", "drive.py", "drive_presets.py")


class NativeBuildUnavailable(RuntimeError):
    """A native FMU cannot be built here: no C compiler, no FMI headers or an unsupported platform."""


class NativeCompileError(RuntimeError):
    """The compiler refused the sources; the message holds its command and output."""


def _is_arm(plant) -> bool:
    return not isinstance(plant, str)


def model_identifier(name, fmi_version: int = 2) -> str:
    """``TwoLinkArm_fmi2`` for the plant ``two_link``: the Python FMU's identifier and the FMI version (an
    :class:`~plant_models.arms.ArmDescription`: its name and the FMI version)."""
    from ..fmi.specs import PLANTS

    if _is_arm(name):
        return f"{name.name}_fmi{fmi_version}"
    try:
        return f"{PLANTS[name].model_identifier}_fmi{fmi_version}"
    except KeyError:
        raise ValueError(f"unknown plant {name!r}: choose from {sorted(PLANTS)}") from None


def find_compiler() -> str:
    """Path of the C compiler: ``$CC`` if set, else cc, gcc or clang on PATH.

    Raises
    ------
    NativeBuildUnavailable
        ``$CC`` names no program, or none of cc, gcc, clang is installed.
    """
    env = os.environ.get("CC")
    if env:
        path = shutil.which(env)
        if path is None:
            raise NativeBuildUnavailable(f"CC = {env!r}: no such compiler on this machine (a native plant FMU "
                                         "needs a C compiler)")
        return path
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    raise NativeBuildUnavailable("no C compiler found: set CC, or install cc, gcc or clang (a native plant FMU is "
                                 "compiled on this machine)")


def fmi_headers(fmi_version: int = 2) -> Path:
    """fmpy's folder of the FMI C headers (``fmpy/c-code``)."""
    try:
        import fmpy
    except ImportError:
        raise NativeBuildUnavailable("fmpy is not installed: the native plant FMUs take the FMI headers from its "
                                     "c-code folder") from None
    path = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (path / FMI_HEADERS.get(fmi_version, "fmi2Functions.h")).is_file():
        raise NativeBuildUnavailable(f"fmpy's FMI {fmi_version} headers are missing from {path}")
    return path


def _platform(fmi_version: int = 2) -> tuple[str, str]:
    """(FMI platform folder, shared-library suffix) of this machine: ``linux64`` (FMI 2), ``x86_64-linux``
    (FMI 3), ..."""
    import platform

    if sys.maxsize <= 2 ** 32:
        raise NativeBuildUnavailable("native plant FMUs are built for 64-bit platforms only")
    if sys.platform.startswith("linux"):
        system, suffix = "linux", ".so"
    elif sys.platform == "darwin":
        system, suffix = "darwin", ".dylib"
    else:
        raise NativeBuildUnavailable(f"native plant FMUs are not built on {sys.platform} (linux and darwin only)")
    if fmi_version == 2:
        return f"{system}64", suffix
    machine = {"amd64": "x86_64", "arm64": "aarch64"}.get(platform.machine().lower(), platform.machine().lower())
    return f"{machine}-{system}", suffix


def _c_files(name, fmi_version: int) -> tuple[list[str], list[str]]:
    """(C sources, headers) in plant_models/native/ that the FMU of ``name`` (or of an ArmDescription) is
    compiled from."""
    from .generate import ENGINE, ENGINE_HEADERS, ENGINE_SOURCES, NATIVE_MODELS

    try:
        model = ENGINE if _is_arm(name) else NATIVE_MODELS[name]
    except KeyError:
        raise ValueError(f"no native model of plant {name!r}: choose from {sorted(NATIVE_MODELS)}") from None
    try:
        entry = ENTRY_POINTS[fmi_version]
    except KeyError:
        raise ValueError(f"fmi_version = {fmi_version!r}: choose from {sorted(ENTRY_POINTS)}") from None
    # every plant model is a contract over the one engine
    return [*FRAMEWORK_SOURCES, entry, *ENGINE_SOURCES, model.source], [*FRAMEWORK_HEADERS, *ENGINE_HEADERS,
                                                                         model.header]


def native_sources(name, fmi_version: int | None = None) -> list[Path]:
    """Every file the native FMU of plant ``name`` is made from, for a staleness digest.

    The C sources and headers (of ``fmi_version``, or of every FMI version when None), the generator and
    this builder, and the Python modules and data files whose variables and figures the generated header
    bakes in (the plant's spec: ``PLANTS[name].modules`` and ``data_files``, with the spec module itself).
    """
    from ..fmi.specs import PLANTS

    files = []
    for version in sorted(ENTRY_POINTS) if fmi_version is None else [fmi_version]:
        sources, headers = _c_files(name, version)
        files += [NATIVE_DIR / f for f in (*sources, *headers)]
    if _is_arm(name):       # the arm's own figures enter the digest through its description (see _digest)
        files += [PLANT_DIR / f for f in (*GENERATOR_FILES, "fmi/specs.py", *ARM_MODULES)]
    else:
        spec = PLANTS[name]
        files += [PLANT_DIR / f for f in (*GENERATOR_FILES, "fmi/specs.py", *spec.modules, *spec.data_files)]
        if name == "two_link":      # its chain (the engine's tables)
            from .generate import TWO_LINK_CHAIN

            files += [PLANT_DIR / f for f in (TWO_LINK_CHAIN, "arms/urdf.py", "arms/description.py")]
    return list(dict.fromkeys(files))


def _digest(files, arm=None) -> str:
    h = hashlib.sha256()
    if arm is not None:
        h.update(repr(arm).encode() + b"\0")
    for f in files:
        h.update(str(Path(f).relative_to(PLANT_DIR)).encode() + b"\0" + Path(f).read_bytes())
    return h.hexdigest()


def run_compiler(cmd) -> subprocess.CompletedProcess:
    """Run one compiler command line (its first item the compiler) and return what it did; the one place the
    package starts the C compiler."""
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True)


def compile_c(sources, output, *, shared: bool = True, include_dirs=(), defines=None, libs=("-lm",),
              strict: bool = False, cc: str | None = None) -> Path:
    """Compile C ``sources`` with :data:`CFLAGS` into ``output``: a shared library (``shared``) or a program,
    linked with ``libs``; ``strict`` makes the warnings errors (``-Werror``).  The compiler is ``cc``, else
    :func:`find_compiler`'s (NativeBuildUnavailable when there is none); NativeCompileError carries the
    compiler's messages."""
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    cmd = [cc or find_compiler(), *CFLAGS, *(["-Werror"] if strict else []), *(["-shared"] if shared else []),
           "-o", str(output)]
    cmd += [f"-I{d}" for d in include_dirs]
    cmd += [f"-D{k}={v}" for k, v in (defines or {}).items()]
    cmd += [str(s) for s in sources] + list(libs)
    proc = run_compiler(cmd)
    if proc.returncode != 0:
        raise NativeCompileError(f"{' '.join(cmd)}\n{proc.stdout}{proc.stderr}")
    return output


def build_native_plant(name, out_dir, resources: dict | None = None, fmi_version: int = 2) -> Path:
    """Build the native FMU of plant ``name`` ("two_link", "elfin3", or an arm) into ``out_dir``; return its path.

    Parameters
    ----------
    name : str or ArmDescription
        A plant of ``plant_models.fmi.specs.PLANTS``, or a :class:`plant_models.arms.ArmDescription` (from
        :func:`plant_models.arms.urdf.read_urdf`): its FMU is ``<arm.name>_fmi<version>.fmu`` over the engine.
    out_dir : path-like
        Folder of the FMU ``<model identifier>.fmu`` (created if missing); the file is replaced atomically.
    resources : dict, optional
        File name -> text or bytes, written into the FMU's ``resources/`` folder.
    fmi_version : int, default 2
        2: ``<identifier>_fmi2.fmu``, one scalar per Python variable; 3: ``<identifier>_fmi3.fmu``, the
        per-joint variables as arrays, with ``sources/buildDescription.xml``.

    Raises
    ------
    NativeBuildUnavailable
        No C compiler (or no FMI headers, or an unsupported platform) on this machine.
    NativeCompileError
        The compiler refused the sources.

    Examples
    --------
    >>> fmu = build_native_plant("two_link", "dist/fmus")     # doctest: +SKIP
    >>> fmu.name                                              # doctest: +SKIP
    'TwoLinkArm_fmi2.fmu'
    """
    from . import generate

    cc = find_compiler()
    arm = name if _is_arm(name) else None
    identifier = model_identifier(name, fmi_version)
    sources, own_headers = _c_files(name, fmi_version)
    headers = fmi_headers(fmi_version)
    platform, suffix = _platform(fmi_version)
    guid = str(uuid.uuid5(uuid.NAMESPACE_URL, f"{generate.GENERATION_TOOL}/{identifier}/"
                                              f"{_digest(native_sources(name, fmi_version), arm)}"))
    table = generate.arm_table(name) if arm is not None else generate.plant_table(name)
    files: dict[str, bytes] = {}
    with tempfile.TemporaryDirectory(prefix="plant_native_build_") as tmp:
        src = Path(tmp) / "sources"
        src.mkdir()
        for f in (*sources, *own_headers):
            shutil.copyfile(NATIVE_DIR / f, src / f)
        (src / "plant_config.h").write_text(generate.config_header(table, identifier, guid, fmi_version),
                                            encoding="utf-8")
        if fmi_version == 3:
            (src / "buildDescription.xml").write_bytes(generate.build_description(
                identifier, sources, " ".join(f for f in CFLAGS if f.startswith(("-std", "-ffp", "-fno-fast")))))
        binary = Path(tmp) / f"{identifier}{suffix}"
        compile_c([src / f for f in sources], binary, include_dirs=[src, headers], cc=cc)
        files["modelDescription.xml"] = generate.model_description(table, fmi_version, identifier, guid, sources)
        files[f"binaries/{platform}/{identifier}{suffix}"] = binary.read_bytes()
        for f in sorted(src.iterdir()):
            files[f"sources/{f.name}"] = f.read_bytes()
        files["documentation/index.html"] = generate.documentation_html(table, identifier, fmi_version).encode("utf-8")
    from ..drive_presets import FILE_NAME, presets_json

    resources = {FILE_NAME: presets_json(None if arm is not None else name), **(resources or {})}
    for rel, content in resources.items():
        rel = str(rel)
        if rel.startswith(("/", "\\")) or ".." in Path(rel).parts:
            raise ValueError(f"resources: {rel!r} is not a file name inside resources/")
        files[f"resources/{rel}"] = content.encode("utf-8") if isinstance(content, str) else bytes(content)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    final = out_dir / f"{identifier}.fmu"
    fd, partial = tempfile.mkstemp(prefix=f".{identifier}.", suffix=".fmu.part", dir=out_dir)
    try:
        with os.fdopen(fd, "wb") as stream, zipfile.ZipFile(stream, "w", zipfile.ZIP_DEFLATED) as zf:
            for rel in sorted(files):
                zf.writestr(rel, files[rel])
        os.chmod(partial, 0o644)
        os.replace(partial, final)
    except BaseException:
        try:
            os.unlink(partial)
        except FileNotFoundError:
            pass
        raise
    return final
