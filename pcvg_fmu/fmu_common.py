"""What the controller-side FMU adapters share (pythonfmu): variable registration with build metadata."""
from __future__ import annotations

from pythonfmu import Real

__all__ = ["register_real", "fail_initialisation"]

#: Objects handed to pythonfmu's binary when an initialisation fails (see :func:`fail_initialisation`).
_HELD_AFTER_FAILURE: list = []


def register_real(slave, name, causality, variability, unit, description, getter, setter=None, start=None,
                  deps=None, init_deps=None) -> None:
    """Register a Real on ``slave`` and record ``(unit, output deps, initial deps)`` in ``slave.fmu_meta``.

    The build step (build_scripts.fmu_tools) writes the units and the
    ModelStructure dependencies from ``fmu_meta``; pythonfmu writes neither.
    """
    kw = dict(causality=causality, variability=variability, description=description, getter=getter, setter=setter)
    if start is not None:
        kw["start"] = start
    slave.register_variable(Real(name, **kw), nested=False)
    slave.fmu_meta[name] = (unit, deps, init_deps)


def fail_initialisation(slave, exc: Exception) -> None:
    """Log ``exc`` as the reason initialisation failed and raise it (pythonfmu's only non-OK status here).

    pythonfmu ignores the return value of ``exit_initialization_mode``, so
    only an exception makes the call fail (fmi2Fatal).  On that path its
    binary releases the slave instance, its class and its log queue once in
    its error handler and once more if the instance is later freed (its
    source shows both); one extra reference to each, held for the life of the
    process, keeps those objects valid for a master that frees a failed
    instance.  (Our master never calls a failed instance again.)
    """
    from pythonfmu.enums import Fmi2Status

    slave.log(f"invalid parameter: {exc}", Fmi2Status.error)
    _HELD_AFTER_FAILURE.append((slave, type(slave), slave.log_queue))
    raise exc

