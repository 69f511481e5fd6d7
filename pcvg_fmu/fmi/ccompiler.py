"""The system C compiler, for the native FMUs: found, called with the flags that keep C equal to Python.

Flags: C99, ``-O2`` without ``-ffast-math`` and with ``-ffp-contract=off`` (no
fused multiply-add: each operation rounds as Python's does), position-independent,
hidden symbols except the FMI functions (two FMUs in one process never share a
symbol), linked against libm only.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

__all__ = ["CompilerMissing", "CompileError", "find_compiler", "compile_shared", "compile_program", "fmi_headers",
           "CFLAGS"]

CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fno-fast-math", "-fPIC", "-fvisibility=hidden",
          "-Wall", "-Wextra", "-Wno-unused-parameter")


class CompilerMissing(RuntimeError):
    """No C compiler on this machine (``$CC``, ``cc``, ``gcc`` or ``clang``)."""


class CompileError(RuntimeError):
    """The compiler refused the sources; the message holds its output."""


def find_compiler() -> str | None:
    """Path of the C compiler: ``$CC`` if set, else the first of cc, gcc, clang on PATH; None if there is none."""
    env = os.environ.get("CC")
    if env:
        return shutil.which(env)
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    return None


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
        raise CompilerMissing("no C compiler found (set CC, or install cc, gcc or clang): native FMUs need one")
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
