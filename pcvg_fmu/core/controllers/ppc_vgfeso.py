"""PPC-VGFESO: prescribed performance control (21), (26) on a VGFESO (14)-(15) with friction model (10)."""
from __future__ import annotations

import math

from ..differentiator import TrackingDifferentiator
from ..observer import ExtendedStateObserver, bandwidth, eso_kernel, friction_and_slope
from ..params import PPCParams
from ..performance import transform_scalar
from .base import Controller, clip

__all__ = ["PPCVGFESO"]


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
                                p.b0, p.torque_limit, p.omega0, p.omegaT, p.tL, self.observer.friction_rows))
        super().__init__(params)

    def reset(self) -> None:
        super().reset()
        self.observer.reset()
        self.td.reset()

    def step(self, t, q, q_ref, dq_ref, ddq_ref):
        obs, td, s = self.observer, self.td, self.signals
        ts = self.params.sample_period
        if not obs.started:
            obs.start(q)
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
            tau = clip(u, lim)
            w = bandwidth(t, w0, wT, tL)
            s["x1_hat"][i], s["x2_hat"][i], s["x3_hat"][i] = x1[i], x2h, x3[i]
            x1[i], x2[i], x3[i] = eso_kernel(x1[i], x2h, x3[i], q[i], tau, w, b0, fr, dfr, ts)
            s["tau"][i], s["tau_command"][i], s["saturated"][i] = tau, u, float(tau != u)
            s["e"][i], s["e_upper"][i], s["e_lower"][i] = e, rho2 * mu, -rho1 * mu
            s["z"][i], s["r"][i], s["alpha1"][i], s["alpha1_dot"][i] = z, r, alpha[i], a1dot[i]
            s["omega"][i], s["inside"][i] = w, float(inside)
            obs.omega[i] = w
        return list(s["tau"])

    def get_state(self) -> dict:
        state = super().get_state()
        state["observer"] = self.observer.get_state()
        state["td"] = self.td.get_state()
        return state

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        self.observer.set_state(state["observer"])
        self.td.set_state(state["td"])
