"""The FMI 2 callbacks the master hands its FMUs, and how long they must live.

A binary keeps the pointer to its callback structure until ``fmi2FreeInstance`` (and one that failed before it
was freed may keep it for the life of the process), and fmpy's logger proxy keeps a pointer to the logger in a
static variable.  So the process has one logger, allocator and deallocator callback, created on first use and
never freed (:func:`_process_callbacks`), and each owner (a :class:`~pcvg_fmu.fmi.master.Cosimulation`) gets
its own structure with its own ``componentEnvironment`` (:func:`register`, :func:`structure`).  The logger
hands every message to the owner of that environment (held weakly: an owner that is gone gets nothing).
:func:`release` drops an owner's structure at close, or keeps it for the rest of the process when one of its
FMUs was not freed.  :mod:`pcvg_fmu.fmi.master` only steps.
"""
from __future__ import annotations

import itertools
import weakref

__all__ = ["register", "structure", "release", "next_serial"]

_SERIAL = itertools.count(1)

#: Owners by their environment id (what the logger gets as ``componentEnvironment``).
_OWNERS: "weakref.WeakValueDictionary[int, object]" = weakref.WeakValueDictionary()

#: The process's logger, allocator and deallocator (created once, never freed).
_PROCESS: dict = {}

#: Callback structure of each owner whose FMUs may still call it.
_STRUCTURES: dict = {}

#: Structures of owners that closed with an FMU not freed: kept for the life of the process.
_KEEP_ALIVE: list = []


def next_serial() -> int:
    """A number never handed out before in this process (environments, FMU-state serials)."""
    return next(_SERIAL)


def register(owner) -> int:
    """A new environment id for ``owner``, whose ``_log(instance_name, status, message)`` gets its FMUs'
    messages."""
    env = next_serial()
    _OWNERS[env] = owner
    return env


def _process_callbacks() -> dict:
    if not _PROCESS:
        from fmpy import calloc, free
        from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackLoggerTYPE

        def logger(env, instance_name, status, category, message):
            owner = _OWNERS.get(env or 0)
            if owner is not None:
                owner._log(instance_name, status, message)

        _PROCESS.update(logger=fmi2CallbackLoggerTYPE(logger), allocate=fmi2CallbackAllocateMemoryTYPE(calloc),
                        free=fmi2CallbackFreeMemoryTYPE(free))
    return _PROCESS


def structure(env: int):
    """The ``fmi2CallbackFunctions`` of environment ``env`` (made on first use): the process's logger with
    ``env`` as its environment."""
    cb = _STRUCTURES.get(env)
    if cb is None:
        from ctypes import byref

        from fmpy.fmi2 import fmi2CallbackFunctions

        shared = _process_callbacks()
        cb = fmi2CallbackFunctions()
        cb.logger = shared["logger"]
        cb.allocateMemory = shared["allocate"]
        cb.freeMemory = shared["free"]
        cb.componentEnvironment = env
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(byref(cb))
        except Exception:  # pragma: no cover - the proxy only formats printf-style messages
            pass
        _STRUCTURES[env] = cb
    return cb


def release(env: int, keep: bool) -> None:
    """``env``'s owner has closed: drop its structure, or (``keep``: an FMU of it was not freed and may still
    call it) keep it alive for the rest of the process."""
    cb = _STRUCTURES.pop(env, None)
    if cb is not None and keep:
        _KEEP_ALIVE.append(cb)
