"""ADRC (34) on a linear extended state observer: the paper's first baseline."""
from __future__ import annotations

from ..observer import ExtendedStateObserver, bandwidth, eso_kernel
from ..params import ADRCParams
from .base import Controller, clip, predicted_reference

__all__ = ["ADRC"]


class ADRC(Controller):
    """Active disturbance rejection control (34) on a LESO:

    u = [kp (q_d - x1h) + kv (dq_d - x2h) + ddq_d - x3h] / b0, then saturated;
    the LESO advances with q and the saturated torque.

    With ``loop_delay = d >= 1``: the LESO advances with q and the torque the drive holds now
    (``pending[0]``), then open loop over the d - 1 torques still in flight, and (34) acts on that
    prediction x_hat(t + d Ts) and on the reference predicted d Ts ahead (q_d + d Ts dq_d +
    (d Ts)^2 ddq_d / 2, dq_d + d Ts ddq_d).
    """

    name = "adrc"
    SIGNALS = ("tau", "tau_command", "saturated", "x1_hat", "x2_hat", "x3_hat", "omega")

    def __init__(self, params: ADRCParams):
        if not isinstance(params, ADRCParams):
            raise TypeError(f"ADRC needs ADRCParams, got {type(params).__name__}")
        self.observer = ExtendedStateObserver(params.observer_params())
        p = params
        self._joints = list(zip(range(p.n_joints), p.kp, p.kv, p.b0, p.torque_limit, p.omega0, p.omegaT, p.tL))
        super().__init__(params)

    def reset(self) -> None:
        super().reset()
        self.observer.reset()

    def step(self, t, q, q_ref, dq_ref, ddq_ref):
        if self.delay:
            return self._step_delayed(t, q, q_ref, dq_ref, ddq_ref)
        obs, s = self.observer, self.signals
        ts = self.params.sample_period
        if not obs.started:
            obs.start(q)
        x1, x2, x3 = obs.x1, obs.x2, obs.x3
        for i, kp, kv, b0, lim, w0, wT, tL in self._joints:
            u = (kp * (q_ref[i] - x1[i]) + kv * (dq_ref[i] - x2[i]) + ddq_ref[i] - x3[i]) / b0
            tau = clip(u, lim)
            w = bandwidth(t, w0, wT, tL)
            s["x1_hat"][i], s["x2_hat"][i], s["x3_hat"][i] = x1[i], x2[i], x3[i]
            x1[i], x2[i], x3[i] = eso_kernel(x1[i], x2[i], x3[i], q[i], tau, w, b0, 0.0, 0.0, ts)
            s["tau"][i], s["tau_command"][i], s["saturated"][i], s["omega"][i] = tau, u, float(tau != u), w
            obs.omega[i] = w
        return list(s["tau"])

    def _step_delayed(self, t, q, q_ref, dq_ref, ddq_ref):
        obs, s = self.observer, self.signals
        ts = self.params.sample_period
        d, pending = self.delay, self.pending
        horizon = d * ts
        if not obs.started:
            obs.start(q)
        x1, x2, x3 = obs.x1, obs.x2, obs.x3
        for i, kp, kv, b0, lim, w0, wT, tL in self._joints:
            w = bandwidth(t, w0, wT, tL)
            s["x1_hat"][i], s["x2_hat"][i], s["x3_hat"][i] = x1[i], x2[i], x3[i]
            x1[i], x2[i], x3[i] = eso_kernel(x1[i], x2[i], x3[i], q[i], pending[0][i], w, b0, 0.0, 0.0, ts)
            p1, p2, p3 = x1[i], x2[i], x3[i]
            for j in range(1, d):
                p1, p2, p3 = eso_kernel(p1, p2, p3, p1, pending[j][i], w, b0, 0.0, 0.0, ts)
            qr, dqr = predicted_reference(q_ref[i], dq_ref[i], ddq_ref[i], horizon)
            u = (kp * (qr - p1) + kv * (dqr - p2) + ddq_ref[i] - p3) / b0
            tau = clip(u, lim)
            s["tau"][i], s["tau_command"][i], s["saturated"][i], s["omega"][i] = tau, u, float(tau != u), w
            obs.omega[i] = w
        tau = list(s["tau"])
        self._in_flight(tau)
        return tau

    def get_state(self) -> dict:
        state = super().get_state()
        state["observer"] = self.observer.get_state()
        return state

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        self.observer.set_state(state["observer"])
