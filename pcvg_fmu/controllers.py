"""Discrete-time joint controllers: PPC-VGFESO (21), (26), ADRC (34) and PID.

Contract shared by every controller
-----------------------------------
* ``step(t, q, q_ref, dq_ref, ddq_ref)`` is called once per sample, at
  ``t = k Ts``, with the measured positions and the reference; it returns the
  torque (a list of n floats) to hold until the next sample, already
  saturated at ``torque_limit``.
* Observers are fed the torque actually applied (after saturation).
* ``reset()`` returns to the initial state; ``get_state()`` / ``set_state()``
  give the whole internal state as plain data (lists of floats), which is
  what an FMU saves and restores.
* After each step ``signals`` holds the values an engineer wants to watch
  (name -> list of n floats); :attr:`SIGNALS` lists the names.

The per-joint arithmetic runs on plain Python floats: for n <= 6 that is
several times faster than numpy, whose per-call overhead is ~1 us.
"""
from __future__ import annotations

import math

from .differentiator import TrackingDifferentiator
from .observer import ExtendedStateObserver, bandwidth, eso_kernel, friction_and_slope
from .params import ADRCParams, PIDParams, PPCParams
from .performance import transform_scalar

__all__ = ["Controller", "PPCVGFESO", "ADRC", "PID", "make_controller", "CONTROLLERS"]


def _clip(u: float, limit: float) -> float:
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

    @property
    def tau(self) -> list[float]:
        return self.signals["tau"]

    def step(self, t, q, q_ref, dq_ref, ddq_ref) -> list[float]:  # pragma: no cover - abstract
        raise NotImplementedError

    def get_state(self) -> dict:
        return {"signals": {k: list(v) for k, v in self.signals.items()}}

    def set_state(self, state: dict) -> None:
        self.signals = {k: [float(x) for x in v] for k, v in state["signals"].items()}


class PPCVGFESO(Controller):
    """Prescribed performance control with VGFESO and friction compensation.

    Per joint at sample time t, with e = q - q_d:

    * mu, mu' from (5); z, r from (8)-(9) (clipped just inside the funnel if
      e is outside it, and flagged);
    * alpha1 = -k1 z r + dq_d + e mu'/mu                            (21)
    * alpha1' estimated by the discrete TD (25) fed alpha1;
    * eps_hat = x2h - alpha1;
      tau = (-x3h + alpha1'_hat - z r - k2 eps_hat) / b0 + Ff(x2h)   (26)
      then saturated;
    * the VGFESO (15) advances with q and the saturated torque.
    """

    name = "ppc_vgfeso"
    SIGNALS = ("tau", "tau_command", "saturated", "x1_hat", "x2_hat", "x3_hat", "e", "e_upper",
               "e_lower", "z", "r", "alpha1", "alpha1_dot", "omega", "inside")

    def __init__(self, params: PPCParams):
        if not isinstance(params, PPCParams):
            raise TypeError(f"PPCVGFESO needs PPCParams, got {type(params).__name__}")
        self.observer = ExtendedStateObserver(params.observer_params())
        self.td = TrackingDifferentiator(params.R, params.sample_period)
        p = params
        self._joints = list(zip(range(p.n_joints), p.mu0, p.mu_inf, p.l, p.rho1, p.rho2, p.k1, p.k2,
                                p.b0, p.torque_limit, p.omega0, p.omegaT, p.tL, self.observer._g))
        super().__init__(params)

    def reset(self) -> None:
        super().reset()
        self.observer.reset()
        self.td.reset()

    def step(self, t, q, q_ref, dq_ref, ddq_ref):
        obs, td, s = self.observer, self.td, self.signals
        ts = self.params.sample_period
        x1, x2, x3 = obs.x1, obs.x2, obs.x3
        alpha = [0.0] * self.n_joints
        zr_terms = []
        for i, mu0, mu_inf, l, rho1, rho2, k1, k2, b0, lim, w0, wT, tL, g in self._joints:
            decay = (mu0 - mu_inf) * math.exp(-l * t)
            mu, dmu = decay + mu_inf, -l * decay
            e = q[i] - q_ref[i]
            z, r, inside = transform_scalar(e, mu, rho1, rho2)
            alpha[i] = -k1 * z * r + dq_ref[i] + e * dmu / mu
            zr_terms.append((z, r, e, mu, inside))
        a1dot = td.update(alpha)
        for (i, mu0, mu_inf, l, rho1, rho2, k1, k2, b0, lim, w0, wT, tL, g), (z, r, e, mu, inside) in zip(
                self._joints, zr_terms):
            x2h = x2[i]
            fr, dfr = friction_and_slope(x2h, g)
            zr = z * r
            u = (-x3[i] + a1dot[i] - zr - k2 * (x2h - alpha[i])) / b0 + fr
            tau = _clip(u, lim)
            w = bandwidth(t, w0, wT, tL)
            s["x1_hat"][i], s["x2_hat"][i], s["x3_hat"][i] = x1[i], x2h, x3[i]
            x1[i], x2[i], x3[i] = eso_kernel(x1[i], x2h, x3[i], q[i], tau, w, b0, fr, dfr, ts)
            s["tau"][i], s["tau_command"][i], s["saturated"][i] = tau, u, float(tau != u)
            s["e"][i], s["e_upper"][i], s["e_lower"][i] = e, rho2 * mu, -rho1 * mu
            s["z"][i], s["r"][i], s["alpha1"][i], s["alpha1_dot"][i] = z, r, alpha[i], a1dot[i]
            s["omega"][i], s["inside"][i] = w, float(inside)
            obs.omega[i] = w
        return s["tau"]

    def get_state(self) -> dict:
        state = super().get_state()
        state["observer"] = self.observer.get_state()
        state["td"] = self.td.get_state()
        return state

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        self.observer.set_state(state["observer"])
        self.td.set_state(state["td"])


class ADRC(Controller):
    """Active disturbance rejection control (34) on a LESO:

    u = [kp (q_d - x1h) + kv (dq_d - x2h) + ddq_d - x3h] / b0, then saturated;
    the LESO advances with q and the saturated torque.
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
        obs, s = self.observer, self.signals
        ts = self.params.sample_period
        x1, x2, x3 = obs.x1, obs.x2, obs.x3
        for i, kp, kv, b0, lim, w0, wT, tL in self._joints:
            u = (kp * (q_ref[i] - x1[i]) + kv * (dq_ref[i] - x2[i]) + ddq_ref[i] - x3[i]) / b0
            tau = _clip(u, lim)
            w = bandwidth(t, w0, wT, tL)
            s["x1_hat"][i], s["x2_hat"][i], s["x3_hat"][i] = x1[i], x2[i], x3[i]
            x1[i], x2[i], x3[i] = eso_kernel(x1[i], x2[i], x3[i], q[i], tau, w, b0, 0.0, 0.0, ts)
            s["tau"][i], s["tau_command"][i], s["saturated"][i], s["omega"][i] = tau, u, float(tau != u), w
            obs.omega[i] = w
        return s["tau"]

    def get_state(self) -> dict:
        state = super().get_state()
        state["observer"] = self.observer.get_state()
        return state

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        self.observer.set_state(state["observer"])


class PID(Controller):
    """u = -(kp e + ki sum(e) Ts + kd de), e = q - q_d, then saturated.

    ``de`` is the backward difference (e_k - e_{k-1}) / Ts (zero on the first
    sample), optionally low-passed with time constant ``derivative_filter``.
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
        self.started = False

    def step(self, t, q, q_ref, dq_ref, ddq_ref):
        s = self.signals
        ts = self.params.sample_period
        e_prev, integral, de_prev = s["e"], s["integral"], s["de"]
        for i, kp, ki, kd, lim, blend in self._joints:
            e = q[i] - q_ref[i]
            raw = (e - e_prev[i]) / ts if self.started else 0.0
            de = de_prev[i] + blend * (raw - de_prev[i])
            integral[i] += e * ts
            u = -(kp * e + ki * integral[i] + kd * de)
            tau = _clip(u, lim)
            s["tau"][i], s["tau_command"][i], s["saturated"][i] = tau, u, float(tau != u)
            e_prev[i], de_prev[i] = e, de
        self.started = True
        return s["tau"]

    def get_state(self) -> dict:
        state = super().get_state()
        state["started"] = self.started
        return state

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        self.started = bool(state["started"])


CONTROLLERS = {"ppc_vgfeso": (PPCVGFESO, PPCParams), "adrc": (ADRC, ADRCParams), "pid": (PID, PIDParams)}


def make_controller(name: str, params) -> Controller:
    """Controller by its short name (``ppc_vgfeso``, ``adrc``, ``pid``)."""
    try:
        cls, _ = CONTROLLERS[name]
    except KeyError:
        raise ValueError(f"unknown controller {name!r}: choose from {sorted(CONTROLLERS)}") from None
    return cls(params)
