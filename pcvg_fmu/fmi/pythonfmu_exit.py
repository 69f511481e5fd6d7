"""The exit abort of a process that ran pythonfmu FMUs (issue 8): its cause and its fix, for every host.

Cause
-----
pythonfmu 0.7's binary (``libpythonfmu-export.so``, copied into each FMU as
``binaries/linux64/<model>.so``) keeps its interpreter guard in a global
``std::shared_ptr<PyState> pyState`` (PySlaveInstance.cpp) and releases it
in two places: the C++ destructor of that global, and
``finalizePythonInterpreter()`` (``pyState = nullptr``), which it calls from
an ``__attribute__((destructor))`` function.  A library that the host
unloads with ``dlclose`` runs those two in a safe order: the destructor
attribute first, then the global's destructor, which then finds it null.

A pythonfmu library that is still loaded when the process exits runs them
the other way round.  ``exit()`` calls the global's destructor from the
C++ exit handlers (it was registered with ``__cxa_atexit``), and that
destructor frees the 128-byte ``make_shared`` block but leaves the
pointer in place.  Then ``_dl_fini`` runs the destructor attribute, and
``pyState = nullptr`` releases that pointer again: it decrements the
use count in freed memory (offset 8, which is where malloc keeps a free
chunk's ``bk`` link).  The heap corruption shows up later, in whichever
library's exit code next consolidates that chunk, e.g. scipy's
libgfortran, as "corrupted double-linked list".  Whether a run aborts
depends on where the freed chunk lands: in tcache the decrement is harmless,
in the unsorted or small bins it breaks the link.

One pythonfmu library always stays loaded, whatever the host does: the
first one loaded into the process.  The binary defines ``STB_GNU_UNIQUE``
symbols (statics of libstdc++'s regex and ``make_shared`` templates), and
glibc marks the first library that defines them as not unloadable (every
later copy binds to it), so fmpy's ``freeLibrary`` and libcosim's unloading
of that library do nothing.  A library whose instance failed and was never
freed stays loaded too.

Fix
---
Before the C exit handlers run, call ``finalizePythonInterpreter()`` (the
library's own exported release, which also nulls the pointer) in every
pythonfmu library still loaded.  The global's destructor and the
destructor attribute then both find a null pointer.  In a Python host the
PyState owns nothing: its thread only checked ``Py_IsInitialized()`` and
ended, so the interpreter and the instances do not depend on it, and a
later ``fmi2Instantiate`` in that library would make a new one.
:func:`install` registers :func:`release_loaded` with :mod:`atexit`.
Python runs those handlers in ``Py_FinalizeEx``, before ``exit()``.  Linux
(glibc) only; elsewhere it does nothing.
"""
from __future__ import annotations

import atexit
import ctypes
import os
import sys

__all__ = ["install", "release_loaded", "SYMBOL"]

#: pythonfmu's exported release of its PyState (PySlaveInstance.cpp).
SYMBOL = "finalizePythonInterpreter"

_INSTALLED = [False]


class _PhdrInfo(ctypes.Structure):
    # the leading fields of struct dl_phdr_info (<link.h>); the callback only reads the name
    _fields_ = [("dlpi_addr", ctypes.c_void_p), ("dlpi_name", ctypes.c_char_p)]


_CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(_PhdrInfo), ctypes.c_size_t, ctypes.c_void_p)


def _loaded_objects() -> list[bytes]:
    """The names (as loaded) of the shared objects in the process, from ``dl_iterate_phdr``."""
    names: list[bytes] = []

    def collect(info, size, data):
        name = info.contents.dlpi_name
        if name:
            names.append(name)
        return 0

    ctypes.CDLL(None).dl_iterate_phdr(_CALLBACK(collect), None)
    return names


def release_loaded() -> int:
    """Call ``finalizePythonInterpreter()`` in every loaded pythonfmu library; returns how many were found.

    Each library is looked up by the name it was loaded under, with ``RTLD_NOLOAD``. That never loads
    anything and works after the FMU's folder is removed. Every handle taken here is given back.
    """
    if not sys.platform.startswith("linux"):
        return 0
    import _ctypes

    found = 0
    for name in _loaded_objects():
        try:
            handle = _ctypes.dlopen(name.decode(sys.getfilesystemencoding(), "surrogateescape"),
                                    os.RTLD_NOLOAD | os.RTLD_LAZY)
        except OSError:
            continue
        try:
            try:
                address = _ctypes.dlsym(handle, SYMBOL)
                _ctypes.dlsym(handle, "fmi2Instantiate")      # an FMU binary, not some other library
            except OSError:
                continue
            ctypes.CFUNCTYPE(None)(address)()
            found += 1
        finally:
            _ctypes.dlclose(handle)
    return found


def install() -> None:
    """Register :func:`release_loaded` to run at interpreter exit (once per process)."""
    if not _INSTALLED[0]:
        _INSTALLED[0] = True
        atexit.register(release_loaded)
