"""The system C compiler, for the native FMUs: found, called with the flags that keep C equal to Python.

Flags: C99 (``-std=c99 -pedantic``, the FMU sources compile with no warning under ``-Wall -Wextra``),
``-O2`` without ``-ffast-math`` and with ``-ffp-contract=off`` (no fused multiply-add: each operation rounds
as Python's does), position-independent, hidden symbols except the FMI functions (two FMUs in one process
never share a symbol), linked against libm only.  None of these is needed for the results: the sources
state what they depend on (the floating-point contract ``pcvg_fp.h``), so a tool that rebuilds an FMU
from its ``sources/`` with its own flags gets the same binary behaviour (:mod:`pcvg_fmu.fmi.rebuild`).
"""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

__all__ = ["CompilerMissing", "CompileError", "find_compiler", "compiler_problem", "compile_shared", "compile_program", "fmi_headers",
           "CFLAGS"]

# One flag set, warnings included, for both native builders: plant_models.native.build.CFLAGS is the same, written
# in both as neither package imports the other (tests/native/test_fmi_conformance.py keeps them equal).
CFLAGS = ("-std=c99", "-pedantic", "-O2", "-ffp-contract=off", "-fno-fast-math", "-fPIC", "-fvisibility=hidden",
          "-Wall", "-Wextra")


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


def _run(cmd) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise CompileError(f"{' '.join(map(str, cmd))}\n{proc.stdout}{proc.stderr}")


def _compiler() -> str:
    cc = find_compiler()
    if cc is None:
        raise CompilerMissing(f"{compiler_problem()}: the native FMUs need a C compiler (set CC, or install cc, gcc "
                              "or clang)")
    return cc


def compile_shared(sources, output, include_dirs=(), defines=None) -> Path:
    """Compile C ``sources`` into the shared library ``output``; CompileError carries the compiler's messages."""
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    cmd = [_compiler(), *CFLAGS, "-shared", "-o", str(output)]
    cmd += [f"-I{d}" for d in include_dirs]
    cmd += [f"-D{k}={v}" for k, v in (defines or {}).items()]
    cmd += [str(s) for s in sources] + ["-lm"]
    _run(cmd)
    return output


def compile_program(sources, output, include_dirs=(), libs=("-lm", "-ldl")) -> Path:
    """Compile C ``sources`` into an executable ``output`` (the test host)."""
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    cmd = [_compiler(), "-std=c99", "-O2", "-Wall", "-o", str(output)]
    cmd += [f"-I{d}" for d in include_dirs] + [str(s) for s in sources] + list(libs)
    _run(cmd)
    return output
