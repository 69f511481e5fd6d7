"""One way back to an experiment's start on a user's plant FMU: setFMUstate if it round-trips, else a fresh instance.

Every experiment that runs a user's plant FMU several times from one start (the inertia pulses of
:mod:`pcvg_fmu.identification.inertia_experiment`, the tuning evaluations of :mod:`pcvg_fmu.tuning.executor`)
returns it to that start the same way, decided here:

``"fmu-state"``
    fmi2SetFMUstate to a state taken at the start.  Only where the FMU declares
    ``canGetAndSetFMUstate`` *and* the declaration holds: checked once, on first use, by the probe
    (state taken, the experiment's first run, state set back, the first run again: its outputs must
    equal the first ones bit for bit).  A declaration alone is not enough: pythonfmu FMUs declare it
    and its default state holds the variables' values only, not a slave's internal state (the pulses
    of the inertia experiment then pile up: issue 19).
``"re-instantiate"``
    A fresh instance for every run: the FMU loaded, instantiated and initialised again with the same
    start values.  Exact by construction (the state right after initialisation is all the FMU has),
    slower.  Used when the FMU does not declare the capability (it is then never asked for a state),
    when getFMUstate/setFMUstate fail, or when the probe finds a difference.

(fmi2Reset with a second initialisation would be cheaper than a fresh instance, but nothing shows it
exact on an FMU that does not restore its state either; it is not used.)

:class:`Rewind` does this for experiments whose start is the initialised loop (the pulses);
:func:`may_take_state` and :func:`same_bits` are the rules the executor's loaded loops apply to their
start (the instantiated, not yet initialised pair, which pythonfmu's restored state does not include).
"""
from __future__ import annotations

import numpy as np

from .master import Cosimulation, CosimError

__all__ = ["FMU_STATE", "RE_INSTANTIATE", "NO_PHASE_IN_STATE", "declares_fmu_state", "may_take_state",
           "same_bits", "Rewind"]

FMU_STATE = "fmu-state"
RE_INSTANTIATE = "re-instantiate"
#: FMUs whose restored state does not include their initialisation phase (by ``generationTool``): a state
#: taken before initialisation cannot bring them back to it.
NO_PHASE_IN_STATE = ("PythonFMU",)


def declares_fmu_state(md) -> bool:
    """Whether the model description declares ``canGetAndSetFMUstate`` (co-simulation)."""
    cs = getattr(md, "coSimulation", None)
    return bool(cs is not None and cs.canGetAndSetFMUstate)


def may_take_state(md, before_initialisation: bool = False) -> bool:
    """Whether to try setFMUstate on this FMU at all (the probe then decides): it declares the capability,
    and, for a state taken ``before_initialisation``, its restored state includes the phase."""
    if not declares_fmu_state(md):
        return False
    if before_initialisation:
        tool = getattr(md, "generationTool", None) or ""
        return not any(tool.startswith(t) for t in NO_PHASE_IN_STATE)
    return True


def same_bits(a, b) -> bool:
    """Two runs' outputs (arrays, or sequences of arrays) equal bit for bit (NaN equal to the same NaN)."""
    if isinstance(a, (tuple, list)):
        return isinstance(b, (tuple, list)) and len(a) == len(b) and all(same_bits(x, y) for x, y in zip(a, b))
    x, y = np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(b, dtype=float)
    return x.shape == y.shape and x.tobytes() == y.tobytes()


class Rewind:
    """Runs of one experiment, each from the same start (see the module docstring for how).

    Parameters
    ----------
    open_loop : callable
        ``open_loop() -> Cosimulation``: a new Cosimulation with the FMUs added and connected, at the
        experiment's start (the same start values every time): initialised, or, with
        ``before_initialisation``, not yet (each run then initialises it with its own start values).
        Called once in ``"fmu-state"`` mode, once per run in ``"re-instantiate"`` mode.
    before_initialisation : bool
        The start is the instantiated, not yet initialised loop (:func:`may_take_state`).

    Use :meth:`run` for each run, as a context manager or with :meth:`close`.  :attr:`mode` is None until
    the first run, then ``"fmu-state"`` or ``"re-instantiate"``; :attr:`reason` says why; :attr:`loads`
    counts the instances made.
    """

    def __init__(self, open_loop, before_initialisation: bool = False):
        self._open = open_loop
        self.before_initialisation = before_initialisation
        self._sim: Cosimulation | None = None
        self._start = None
        self.mode: str | None = None
        self.reason: str | None = None
        self.loads = 0

    def _load(self) -> Cosimulation:
        sim = self._open()
        self.loads += 1
        return sim

    def run(self, experiment, probe=None):
        """``experiment(sim)`` from the start; returns what it returns.

        ``probe(sim, first) -> bool``, on the first run only, after setFMUstate back to the start: whether
        the FMUs came back (default: the experiment again, its result equal to ``first`` by
        :func:`same_bits`; so ``experiment`` should return the run's outputs).  An exception in a run
        discards that instance (the next run gets a fresh one) and is raised.
        """
        if self.mode is None:
            return self._first(experiment, probe)
        if self.mode == FMU_STATE:
            rewind = False
            if self._sim is None:                  # discarded after a failure (or closed): a new instance
                sim = self._load()
                try:
                    self._start = sim.get_state()
                except CosimError:
                    self.mode, self.reason = RE_INSTANTIATE, "getFMUstate failed on a new instance"
                    return self._fresh_run(experiment, sim)
                self._sim = sim
            else:
                rewind = True
            try:
                if rewind:
                    self._sim.set_state(self._start)
                return experiment(self._sim)
            except BaseException:
                self.discard()
                raise
        return self._fresh_run(experiment, self._load())

    @staticmethod
    def _fresh_run(experiment, sim):
        try:
            return experiment(sim)
        finally:
            try:
                sim.close()
            except CosimError:
                pass

    def _first(self, experiment, probe):
        sim = self._load()
        fmus = [i for i in sim.fmus.values() if hasattr(i, "model_description")]
        declared = all(may_take_state(i.model_description, self.before_initialisation) for i in fmus)
        start = None
        if declared:
            try:
                start = sim.get_state()
            except CosimError as exc:
                self.reason = f"getFMUstate failed ({' '.join(str(exc).split())})"
        elif not all(declares_fmu_state(i.model_description) for i in fmus):
            self.reason = "an FMU of the loop does not declare canGetAndSetFMUstate"
        else:
            self.reason = ("a state taken before initialisation does not include the phase on "
                           f"{', '.join(NO_PHASE_IN_STATE)} FMUs")
        try:
            first = experiment(sim)
            if start is not None:
                try:
                    sim.set_state(start)
                    ok = probe(sim, first) if probe is not None else same_bits(first, experiment(sim))
                except CosimError as exc:
                    ok, why = False, f"setFMUstate or the probe failed ({' '.join(str(exc).split())})"
                else:
                    why = ("declares canGetAndSetFMUstate, but the first run repeated after setFMUstate differs "
                           "from it: an FMU does not restore its state")
                if ok:
                    self.mode, self.reason = FMU_STATE, ("declares canGetAndSetFMUstate; the first run repeated "
                                                         "after setFMUstate gave the same bits")
                    self._sim, self._start = sim, start
                    return first
                self.reason = why
        except BaseException:
            try:
                sim.close()
            except CosimError:
                pass
            raise
        # the first run ran on a fresh instance: it stands; every later one gets its own
        self.mode = RE_INSTANTIATE
        try:
            sim.close()
        except CosimError:
            pass
        return first

    def discard(self) -> None:
        """Close the instance kept for setFMUstate (after a failure); the next run makes a new one."""
        sim, self._sim, self._start = self._sim, None, None
        if sim is not None:
            try:
                sim.close()
            except CosimError:
                pass

    def close(self) -> None:
        self.discard()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
