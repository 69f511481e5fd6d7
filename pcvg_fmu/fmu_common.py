"""What the controller-side FMU adapters share (pythonfmu): variable registration with build metadata."""
from __future__ import annotations

from pythonfmu import Real

__all__ = ["own_float", "register_real", "fail_initialisation"]

#: Objects handed to pythonfmu's binary when an initialisation fails (see :func:`fail_initialisation`).
_HELD_AFTER_FAILURE: list = []


def own_float(value) -> float:
    """A float object of our own with the value of ``value``.

    pythonfmu's setReal hands the setter a float whose reference it also
    releases, so keeping that very object (``float(x)`` returns ``x`` itself)
    would leave a dangling reference.  Multiplying by 1.0 makes a new object
    and keeps -0.0, inf and NaN.
    """
    return float(value) * 1.0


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
    its error handler and once more when the instance is destroyed; one
    extra reference to each, held for the life of the process, keeps those
    objects valid (without it the process was seen to abort at exit with a
    corrupted heap).
    """
    from pythonfmu.enums import Fmi2Status

    slave.log(f"invalid parameter: {exc}", Fmi2Status.error)
    _HELD_AFTER_FAILURE.append((slave, type(slave), slave.log_queue))
    raise exc

