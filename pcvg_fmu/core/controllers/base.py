"""The base of the discrete-time joint controllers, and the contract every law keeps.

Contract shared by every controller
-----------------------------------
* ``step(t, q, q_ref, dq_ref, ddq_ref)`` is called once per sample, at
  ``t = k Ts``, with the measured positions and the reference; it returns the
  torque to hold until the next sample, already saturated at
  ``torque_limit``, as a new list of n floats (the caller may keep or change
  it: the controller does not reuse it).
* Observers are fed the torque actually applied (after saturation).
* ``reset()`` returns to the initial state; ``get_state()`` / ``set_state()``
  give the whole internal state as plain data (lists of floats), which is
  what an FMU saves and restores.
* ``loop_delay = d`` (every law; 0 by default): the torque returned at t reaches the drive at
  t + d Ts (a parallel master, or a drive with d cycles of latency).  The law then keeps the d torques
  still in flight (``pending``, oldest first: ``pending[0]`` is what the drive holds over [t, t + Ts]),
  feeds its observer the torque actually applied, and acts on its prediction d samples ahead (each law's
  docstring says how).  With d = 0 there is no prediction and the law is exactly the paper's.
* After each step ``signals`` holds the values an engineer wants to watch
  (name -> list of n floats); :attr:`SIGNALS` lists the names.  Signals are
  for watching: the state that the next step needs is held apart from them,
  so overwriting a signal never changes the control.

The per-joint arithmetic runs on plain Python floats: for n <= 6 that is
several times faster than numpy, whose per-call overhead is ~1 us.
"""
from __future__ import annotations

__all__ = ["Controller", "clip", "predicted_reference"]


def clip(u: float, limit: float) -> float:
    """``u`` saturated at +-``limit``."""
    return limit if u > limit else (-limit if u < -limit else u)


class Controller:
    """Base class: bookkeeping shared by the three controllers."""

    name = "controller"
    SIGNALS: tuple[str, ...] = ("tau", "tau_command", "saturated")

    def __init__(self, params):
        self.params = params
        self.n_joints = params.n_joints
        self.reset()

    def reset(self) -> None:
        n = self.n_joints
        self.signals = {name: [0.0] * n for name in self.SIGNALS}
        #: Samples of loop delay the law compensates, and the torques in flight (oldest first).
        self.delay = int(getattr(self.params, "loop_delay", 0))
        self.pending = [[0.0] * n for _ in range(self.delay)]

    def _in_flight(self, tau) -> None:
        """The torque just computed joins the ones in flight; the oldest has been applied."""
        if self.delay:
            self.pending.pop(0)
            self.pending.append(list(tau))

    @property
    def tau(self) -> list[float]:
        return self.signals["tau"]

    def step(self, t, q, q_ref, dq_ref, ddq_ref) -> list[float]:  # pragma: no cover - abstract
        raise NotImplementedError

    def get_state(self) -> dict:
        return {"signals": {k: list(v) for k, v in self.signals.items()},
                "pending": [list(p) for p in self.pending]}

    def set_state(self, state: dict) -> None:
        self.signals = {k: [float(x) for x in v] for k, v in state["signals"].items()}
        self.pending = [[float(x) for x in p] for p in state.get("pending", [[0.0] * self.n_joints] * self.delay)]


def predicted_reference(q_ref: float, dq_ref: float, ddq_ref: float, horizon: float) -> tuple[float, float]:
    """q_ref and dq_ref ``horizon`` seconds ahead, from the sampled reference (second-order Taylor)."""
    return (q_ref + horizon * dq_ref) + ((0.5 * horizon) * horizon) * ddq_ref, dq_ref + horizon * ddq_ref
