"""Discrete PID: the paper's second baseline."""
from __future__ import annotations

from ..params import PIDParams
from .base import Controller, clip

__all__ = ["PID"]


class PID(Controller):
    """u = -(kp e + ki sum(e) Ts + kd de), e = q - q_d, then saturated.

    ``de`` is the backward difference (e_k - e_{k-1}) / Ts (zero on the first
    sample), optionally low-passed with time constant ``derivative_filter``.

    With ``loop_delay = d >= 1`` the proportional term acts on the error predicted d samples ahead,
    e + d Ts de: u = -(kp (e + d Ts de) + ki sum(e) Ts + kd de).
    """

    name = "pid"
    SIGNALS = ("tau", "tau_command", "saturated", "e", "integral", "de")

    def __init__(self, params: PIDParams):
        if not isinstance(params, PIDParams):
            raise TypeError(f"PID needs PIDParams, got {type(params).__name__}")
        p = params
        ts = p.sample_period
        self._joints = list(zip(range(p.n_joints), p.kp, p.ki, p.kd, p.torque_limit,
                                [ts / (tf + ts) for tf in p.derivative_filter]))
        super().__init__(params)

    def reset(self) -> None:
        super().reset()
        n = self.n_joints
        #: The state the next step needs: previous error, running integral of e, filtered derivative.
        self._e_prev, self._integral, self._de_prev = [0.0] * n, [0.0] * n, [0.0] * n
        self.started = False

    def step(self, t, q, q_ref, dq_ref, ddq_ref):
        s = self.signals
        ts = self.params.sample_period
        e_prev, integral, de_prev = self._e_prev, self._integral, self._de_prev
        horizon = self.delay * ts
        for i, kp, ki, kd, lim, blend in self._joints:
            e = q[i] - q_ref[i]
            raw = (e - e_prev[i]) / ts if self.started else 0.0
            de = de_prev[i] + blend * (raw - de_prev[i])
            integral[i] += e * ts
            ep = e + horizon * de if self.delay else e
            u = -(kp * ep + ki * integral[i] + kd * de)
            tau = clip(u, lim)
            s["tau"][i], s["tau_command"][i], s["saturated"][i] = tau, u, float(tau != u)
            s["e"][i], s["integral"][i], s["de"][i] = e, integral[i], de
            e_prev[i], de_prev[i] = e, de
        self.started = True
        tau = list(s["tau"])
        self._in_flight(tau)
        return tau

    def get_state(self) -> dict:
        state = super().get_state()
        state.update(started=self.started, e_prev=list(self._e_prev), integral=list(self._integral),
                     de_prev=list(self._de_prev))
        return state

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        self.started = bool(state["started"])
        for name in ("e_prev", "integral", "de_prev"):
            getattr(self, f"_{name}")[:] = [float(x) for x in state[name]]
