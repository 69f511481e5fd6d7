"""The system C compiler, for the native FMUs: found, called with the flags that keep C equal to Python.

Flags: C99 (``-std=c99 -pedantic``, the FMU sources compile with no warning under ``-Wall -Wextra``),
``-O2`` without ``-ffast-math`` and with ``-ffp-contract=off`` (no fused multiply-add: each operation rounds
as Python's does), position-independent, hidden symbols except the FMI functions (two FMUs in one process
never share a symbol), linked against libm only.  None of these is needed for the results: the sources
state what they depend on (the floating-point contract ``pcvg_fp.h``), so a tool that rebuilds an FMU
from its ``sources/`` with its own flags gets the same binary behaviour (:mod:`pcvg_fmu.fmi.rebuild`).

The one compiler driver of pcvg_fmu: every C compile of the package goes through :func:`compile_c` (the FMUs,
the stepper library, the benchmark's C host and empty FMU, the tests' libraries) with :data:`CFLAGS`, and
every other compiler call (:mod:`pcvg_fmu.fmi.rebuild`'s rebuild as another tool would, with its stated
flags and :data:`WARNINGS` as errors) through :func:`run_compiler`.  The plant side's driver,
``plant_models.native.build``, has the same functions and the same flags (tests/native/test_compiler_drivers.py).
"""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

__all__ = ["CompilerMissing", "CompileError", "find_compiler", "compiler_problem", "compile_c", "compile_shared",
           "run_compiler", "fmi_headers", "CFLAGS", "WARNINGS"]

# One flag set, warnings included, for both native builders: plant_models.native.build.CFLAGS is the same, written
# in both as neither package imports the other (tests/native/test_fmi_conformance.py keeps them equal).
CFLAGS = ("-std=c99", "-pedantic", "-O2", "-ffp-contract=off", "-fno-fast-math", "-fPIC", "-fvisibility=hidden",
          "-Wall", "-Wextra")
#: The warnings of :data:`CFLAGS`: the one set, for every compile (``strict``: as errors).
WARNINGS = tuple(f for f in CFLAGS if f == "-pedantic" or f.startswith("-W"))


class CompilerMissing(RuntimeError):
    """No C compiler on this machine (``$CC``, ``cc``, ``gcc`` or ``clang``)."""


class CompileError(RuntimeError):
    """The compiler refused the sources; the message holds its output."""


def _runs(path: str) -> str | None:
    """None if ``path --version`` runs and exits 0, else what happened (one line)."""
    try:
        proc = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{path} --version failed: {' '.join(str(exc).split())}"
    if proc.returncode != 0:
        return f"{path} --version exited {proc.returncode}"
    return None


def _probe() -> tuple[str | None, str | None]:
    """(compiler path, None) or (None, why there is none), for the current ``$CC`` and PATH."""
    env = os.environ.get("CC")
    if env:
        path = shutil.which(env)
        if path is None:
            return None, f"CC = {env!r}: no such program on this machine"
        why = _runs(path)
        return (path, None) if why is None else (None, f"CC = {env!r} does not run as a C compiler ({why})")
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path and _runs(path) is None:
            return path, None
    return None, "no C compiler found (CC is not set; none of cc, gcc, clang on PATH runs)"


_PROBED: dict = {}


def _probed() -> tuple[str | None, str | None]:
    key = (os.environ.get("CC"), os.environ.get("PATH"))
    if key not in _PROBED:
        _PROBED[key] = _probe()
    return _PROBED[key]


def find_compiler() -> str | None:
    """Path of the C compiler: ``$CC`` if set, else the first of cc, gcc, clang on PATH that runs
    (``--version`` exits 0); None if there is none (:func:`compiler_problem` says why)."""
    return _probed()[0]


def compiler_problem() -> str | None:
    """Why there is no usable C compiler, naming the ``$CC`` value tried; None if there is one."""
    return _probed()[1]


def fmi_headers() -> Path:
    """The FMI 2 and 3 C headers that fmpy ships (``fmpy/c-code``)."""
    import fmpy

    path = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (path / "fmi2Functions.h").is_file() or not (path / "fmi3Functions.h").is_file():
        raise FileNotFoundError(f"fmpy's FMI headers are missing from {path}")
    return path


def run_compiler(cmd) -> subprocess.CompletedProcess:
    """Run one compiler command line (its first item the compiler) and return what it did; the one place the
    package starts the C compiler."""
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True)


def _compiler() -> str:
    cc = find_compiler()
    if cc is None:
        raise CompilerMissing(f"{compiler_problem()}: the native FMUs need a C compiler (set CC, or install cc, gcc "
                              "or clang)")
    return cc


def compile_c(sources, output, *, shared: bool = True, include_dirs=(), defines=None, libs=("-lm",),
              strict: bool = False, cc: str | None = None) -> Path:
    """Compile C ``sources`` with :data:`CFLAGS` into ``output``: a shared library (``shared``) or a program,
    linked with ``libs``; ``strict`` makes the warnings errors (``-Werror``).  The compiler is ``cc``, else
    :func:`find_compiler`'s (CompilerMissing when there is none); CompileError carries the compiler's messages."""
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    cmd = [cc or _compiler(), *CFLAGS, *(["-Werror"] if strict else []), *(["-shared"] if shared else []),
           "-o", str(output)]
    cmd += [f"-I{d}" for d in include_dirs]
    cmd += [f"-D{k}={v}" for k, v in (defines or {}).items()]
    cmd += [str(s) for s in sources] + list(libs)
    proc = run_compiler(cmd)
    if proc.returncode != 0:
        raise CompileError(f"{' '.join(cmd)}\n{proc.stdout}{proc.stderr}")
    return output


def compile_shared(sources, output, include_dirs=(), defines=None) -> Path:
    """Compile C ``sources`` into the shared library ``output`` (:func:`compile_c`), linked with libm."""
    return compile_c(sources, output, include_dirs=include_dirs, defines=defines)

