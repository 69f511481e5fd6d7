"""Every pythonfmu workaround of the controller side, in one place (bundled into each FMU that needs it).

pythonfmu 0.7 falls short in four ways that this module answers:

1. Its model description has no units, no dependencies and no
   InitialUnknowns.  :func:`register` records each variable's unit,
   bounds and dependencies in ``slave.fmu_meta`` for the build
   (:mod:`pcvg_fmu.fmi.packaging`), which writes them.
2. Its binary's ``findClass`` (run at every fmi2Instantiate) executes the
   FMU's entry module once more, with the module's namespace as globals and
   a fresh dict as locals, and then releases that namespace, which it only
   borrowed, once.  A generated entry module defines no functions, so the
   module is the namespace's only holder: it is freed during the first
   instantiation (before the slave's ``__init__`` runs) and the second finds
   no class ("module has no attribute ..."; the freed memory is reused and
   crashes the interpreter later, typically at exit).  The build puts
   :data:`ENTRY_NAMESPACE_FIX` into every entry module: during that
   re-execution only (``locals() is not globals()``) it adds the one
   reference that is released right after.  One taken per one released, in
   every host (fmpy, libcosim, Ecos), with no object holding extra pointers
   to the namespace (which the cycle collector would find inconsistent).
3. It ignores the return value of ``exit_initialization_mode``: only an
   exception fails the call (as fmi2Fatal).  :func:`fail_initialisation`
   logs the reason and raises, and holds the objects that the binary's error
   path releases twice.
4. Its default FMU state does not restore our variables: each slave writes
   its own ``_get_fmu_state`` / ``_set_fmu_state``.
"""
from __future__ import annotations

from pythonfmu import Boolean, Real

__all__ = ["register", "register_real", "fail_initialisation", "raise_to_host", "checked_references",
           "StepContract", "CheckedAccess", "ENTRY_NAMESPACE_FIX"]

#: Objects handed to pythonfmu's binary when an initialisation fails (see :func:`fail_initialisation`).
_HELD_AFTER_FAILURE: list = []

#: The slave methods pythonfmu's binary calls on an instance (PySlaveInstance.cpp, 0.7).  An exception that
#: leaves any of them makes the binary release the instance, its class and its log queue one time too many,
#: whoever raised it (our checks, pythonfmu's own get_integer on a bad reference, a bug): every one of them
#: is therefore guarded (:class:`CheckedAccess`), not only the failures this package raises on purpose.
ENTRY_POINTS = ("setup_experiment", "enter_initialization_mode", "exit_initialization_mode", "do_step",
                "terminate", "get_real", "set_real", "get_integer", "set_integer", "get_boolean", "set_boolean",
                "get_string", "set_string", "_get_fmu_state", "_set_fmu_state")


def _hold(slave, exc: BaseException) -> None:
    """Keep one extra reference to what pythonfmu's error handler releases, once per escaping exception."""
    if getattr(exc, "_pcvg_held", False):
        return
    try:
        exc._pcvg_held = True
    except AttributeError:       # pragma: no cover - an exception type without a __dict__
        pass
    _HELD_AFTER_FAILURE.append((slave, type(slave), getattr(slave, "log_queue", None)))


def _guarded(method):
    """``method`` with every escaping exception answered by :func:`_hold` (no cost when none escapes)."""
    import functools

    if getattr(method, "_pcvg_guarded", False):
        return method

    @functools.wraps(method)
    def guarded(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except BaseException as exc:
            _hold(self, exc)
            raise

    guarded._pcvg_guarded = True
    return guarded
#: Code at the top of every generated entry module (workaround 2 of the module docstring).
ENTRY_NAMESPACE_FIX = (
    "import ctypes as _ctypes\n"
    "if locals() is not globals():   # pythonfmu 0.7 re-executes this module, then releases its namespace once\n"
    "    _ctypes.pythonapi.Py_IncRef(_ctypes.py_object(globals()))\n"
)


def register(slave, name, causality, variability, unit, description, getter, setter=None, start=None,
             deps=None, init_deps=None, boolean=False, bounds=(None, None)) -> None:
    """Register a Real (or a Boolean) on ``slave`` and record its build metadata in ``slave.fmu_meta``.

    ``fmu_meta[name]`` is a dict: ``unit``, ``deps`` (the inputs an output
    depends on at the same communication point, or None for "not
    declared"), ``init_deps`` (for InitialUnknowns), ``min`` and ``max``.
    """
    if not description or not isinstance(description, str):
        raise ValueError(f"{name}: a variable needs a description")
    if not boolean and not unit:
        raise ValueError(f"{name}: a Real needs a unit")
    kw = dict(causality=causality, variability=variability, description=description, getter=getter, setter=setter)
    if start is not None:
        kw["start"] = start
    slave.register_variable((Boolean if boolean else Real)(name, **kw), nested=False)
    lo, hi = bounds
    slave.fmu_meta[name] = dict(unit=None if boolean else unit, deps=deps, init_deps=init_deps, min=lo, max=hi)


def register_real(slave, name, causality, variability, unit, description, getter, setter=None, start=None,
                  deps=None, init_deps=None) -> None:
    """:func:`register` for a Real without bounds."""
    register(slave, name, causality, variability, unit, description, getter, setter, start, deps, init_deps)


def raise_to_host(slave, exc: Exception) -> None:
    """Log ``exc`` as an error and raise it: pythonfmu's only non-OK status outside doStep (fmi2Fatal).

    Any exception that leaves a slave method makes pythonfmu's binary release
    the slave instance, its class and its log queue once in its error handler
    and once more when the instance is freed; one extra reference to each,
    held for the life of the process, keeps them valid.
    """
    from pythonfmu.enums import Fmi2Status

    slave.log(str(exc), Fmi2Status.error)
    _hold(slave, exc)
    raise exc


def checked_references(slave, vrs, kind: str, writing: bool) -> None:
    """Refuse value references this FMU does not have, of another type, or (writing) not writable now.

    ``kind`` is ``"Real"`` or ``"Boolean"``.  Inputs may be set at any time;
    parameters only before exitInitializationMode (they are fixed).
    """
    variables = slave.vars
    for vr in vrs:
        var = variables.get(vr)
        if var is None:
            raise_to_host(slave, ValueError(f"valueReference {vr} is not a variable of this FMU"))
        if type(var).__name__ != kind:
            raise_to_host(slave, TypeError(f"{var.name} (valueReference {vr}) is a {type(var).__name__}, "
                                           f"not a {kind}"))
        if writing:
            causality = getattr(var.causality, "name", str(var.causality))
            if causality not in ("input", "parameter"):
                raise_to_host(slave, ValueError(f"{var.name} (valueReference {vr}) is an {causality}: only inputs "
                                                "and parameters can be set"))
            if causality == "parameter" and slave.initialised:
                raise_to_host(slave, ValueError(f"{var.name} (valueReference {vr}) is a fixed parameter: set it "
                                                "before exitInitializationMode"))


def fail_initialisation(slave, exc: Exception) -> None:
    """Log ``exc`` as the reason initialisation failed and raise it (pythonfmu's only non-OK status here).

    On that path pythonfmu's binary releases the slave instance, its class and
    its log queue once in its error handler and once more if the instance is
    later freed (its source shows both); one extra reference to each, held for
    the life of the process, keeps those objects valid for a master that frees
    a failed instance.
    """
    from pythonfmu.enums import Fmi2Status

    slave.log(f"invalid parameter: {exc}", Fmi2Status.error)
    _hold(slave, exc)
    raise exc


class StepContract:
    """The checks every slave of ours makes before ``doStep`` (the FMI doStep contract).

    ``current_time`` must equal the FMU's own time (within ``TIME_TOLERANCE``),
    ``0 < step_size <= MAX_STEP`` and finite, and the instance must be
    initialised and not terminated.  :meth:`refusal` returns why a call is
    refused (the slave logs it and returns False: fmi2Discard), or None.
    """

    #: Largest communication step accepted (s).
    MAX_STEP = 1.0
    #: Allowed distance between doStep's currentCommunicationPoint and the FMU's time (s).
    TIME_TOLERANCE = 1e-8

    def __init__(self):
        self.time = 0.0
        self.terminated = False

    def refusal(self, current_time: float, step_size: float) -> str | None:
        import math

        if self.terminated:
            return "doStep after fmi2Terminate"
        if not (math.isfinite(current_time) and math.isfinite(step_size)):
            return f"doStep(t = {current_time}, h = {step_size}): time and step must be finite"
        if not 0.0 < step_size <= self.MAX_STEP:
            return f"doStep(h = {step_size:g} s): the step must be > 0 and <= {self.MAX_STEP:g} s"
        if abs(current_time - self.time) > self.TIME_TOLERANCE * max(1.0, abs(self.time)):
            return (f"doStep(t = {current_time:.12g} s): the FMU is at t = {self.time:.12g} s; a step must start "
                    "where the last one ended (roll back with setFMUstate)")
        return None


class CheckedAccess:
    """Mixin for a pythonfmu slave: get/set that refuse bad value references, and fmi2Terminate recorded.

    The slave defines ``initialised`` and ``contract`` (a :class:`StepContract`).
    Sets of inputs and of Reals are built at the first call, so the common
    case (inputs set, Reals read) costs one subset test.
    """

    _fast_inputs = _fast_reals = None

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        for name in ENTRY_POINTS:          # the entry points a slave class defines itself
            if name in cls.__dict__:
                setattr(cls, name, _guarded(cls.__dict__[name]))

    def _fast_sets(self):
        reals = [v for v in self.vars.values() if type(v).__name__ == "Real"]
        self._fast_reals = frozenset(v.value_reference for v in reals)
        self._fast_inputs = frozenset(v.value_reference for v in reals
                                      if getattr(v.causality, "name", "") == "input")

    def set_real(self, vrs, values):
        if self._fast_inputs is None:
            self._fast_sets()
        if not self._fast_inputs.issuperset(vrs):
            checked_references(self, vrs, "Real", writing=True)
        super().set_real(vrs, values)

    def get_real(self, vrs):
        if self._fast_reals is None:
            self._fast_sets()
        if not self._fast_reals.issuperset(vrs):
            checked_references(self, vrs, "Real", writing=False)
        return super().get_real(vrs)

    def set_boolean(self, vrs, values):
        checked_references(self, vrs, "Boolean", writing=True)
        super().set_boolean(vrs, values)

    def get_boolean(self, vrs):
        checked_references(self, vrs, "Boolean", writing=False)
        return super().get_boolean(vrs)

    def terminate(self):
        self.contract.terminated = True

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        return super().setup_experiment(start_time, stop_time, tolerance)

    def enter_initialization_mode(self):
        return super().enter_initialization_mode()

    def get_integer(self, vrs):
        return super().get_integer(vrs)

    def set_integer(self, vrs, values):
        return super().set_integer(vrs, values)

    def get_string(self, vrs):
        return super().get_string(vrs)

    def set_string(self, vrs, values):
        return super().set_string(vrs, values)


for _name in ENTRY_POINTS:
    if _name in CheckedAccess.__dict__:
        setattr(CheckedAccess, _name, _guarded(CheckedAccess.__dict__[_name]))
del _name
