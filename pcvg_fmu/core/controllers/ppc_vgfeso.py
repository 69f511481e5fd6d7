"""PPC-VGFESO: prescribed performance control (21), (26) on a VGFESO (14)-(15) with friction model (10);
and PPC-VGFESO-AS, the same law with an anti-saturation auxiliary system that relaxes the funnel while the
drive saturates."""
from __future__ import annotations

import math

from ..differentiator import TrackingDifferentiator
from ..observer import ExtendedStateObserver, bandwidth, eso_kernel, friction_and_slope
from ..params import START_MARGIN, START_PEAK, PPCASParams, PPCParams
from ..performance import transform_scalar
from .base import Controller, clip, predicted_reference

__all__ = ["PPCVGFESO", "PPCVGFESOAS", "start_profile"]


def start_profile(x: float, T: float) -> tuple[float, float, float]:
    """The start-up quintic s(x) = 1 - 10 x^3 + 15 x^4 - 6 x^5 at x = (t - t0) / T < 1, and its time derivatives
    s'(x) / T, s''(x) / T^2 (s' = s'' = 0 at x = 0 and x = 1; peak |s''| = START_PEAK)."""
    y = 1.0 - x
    xx = x * x
    s = ((y * y) * y) * (1.0 + x * (3.0 + 6.0 * x))        # = 1 - 10 x^3 + 15 x^4 - 6 x^5, no cancellation near 1
    ds = ((-30.0 * xx) * (y * y)) / T
    dds = (((-60.0 * x) * y) * (1.0 - 2.0 * x)) / (T * T)
    return s, ds, dds


class PPCVGFESO(Controller):
    """Prescribed performance control with VGFESO and friction compensation.

    Per joint at sample time t, with e = q - q_d:

    * mu, mu' from (5); z, r from (8)-(9) (clipped just inside the funnel if
      e is outside it, and flagged);
    * alpha1 = -k1 z r + dq_d + e mu'/mu                            (21)
    * alpha1' estimated by the discrete TD (25) fed alpha1;
    * eps_hat = x2h - alpha1;
      tau = (-x3h + alpha1'_hat - gamma z r - k2 eps_hat) / b0 + Ff(x2h)   (26)
      then saturated, gamma = ``zr_weight`` (1: the paper's);
    * the VGFESO (15) advances with q and the saturated torque.

    With ``loop_delay = d >= 1`` (the torque reaches the drive d samples late):

    * the VGFESO first advances with q and the torque the drive holds now (``pending[0]``), then runs
      open loop (no measurement) over the d - 1 torques still in flight: x_hat(t + j Ts), j = 1..d;
    * the law acts at t_p = t + d Ts on q_p = q + Ts sum_j x2h(t + j Ts), the reference
      q_d + d Ts dq_d + (d Ts)^2 ddq_d / 2, dq_d + d Ts ddq_d, and mu(t_p), mu'(t_p);
    * its funnel stiffness is divided by 1 + d: k1 -> k1/(1 + d) in (21) and gamma -> gamma/(1 + d) in
      (26).  Near the funnel's end z r ~ c^2 e / mu^2 (c = 1/rho1 + 1/rho2), a loop of ~k1 c^2/mu^2 =
      1300 1/s on the paper's values, which one sample of delay destabilises even with the prediction;
      each sample of delay halves, then thirds, ... that bandwidth.
    Signals e, e_upper, e_lower, z, r, inside are then those of the prediction.

    Start far from the reference (``start_mode = 1``, the default; docs/equations.md 5b).  At the law's first
    sample t0 (t0 + d Ts under loop_delay d), joint i with e0 = e(t0) and centre e_c = mu(t0) (rho2 - rho1) / 2
    (z = 0) gets a start offset sigma0 = e0 - e_c if not |e0 - e_c| < START_MARGIN mu(t0) (rho1 + rho2) / 2,
    otherwise sigma0 = 0.  One start-up time for all joints with an offset,

        T = max(start_time_min, max_i sqrt(START_PEAK |sigma0_i| / (start_torque_share b0_i torque_limit_i))),

    and sigma(t) = sigma0 s((t - t0) / T), s the quintic of :func:`start_profile`, 0 from t0 + T on.  While a
    joint's sigma is active the law acts on e_m = e - sigma (- chi1 in PPC-VGFESO-AS): z, r of e_m / mu,

        alpha1 = -k1 z r + dq_d - c1 chi1 + e_m mu'/mu  (fed to the TD)  + sigma'       (21'')
        alpha1'_hat = TD estimate + sigma''  (the shift's acceleration, known exactly, fed forward)

    and the stated funnel is (-rho1 mu + sigma, rho2 mu + sigma) (signals e_upper, e_lower, inside,
    start_offset = sigma).  A joint without an offset, and every joint from t0 + T on, runs the expressions
    above without the sigma terms: the paper's law bit for bit (``start_mode = 0``: never an offset).
    """

    name = "ppc_vgfeso"
    SIGNALS = ("tau", "tau_command", "saturated", "x1_hat", "x2_hat", "x3_hat", "e", "e_upper",
               "e_lower", "z", "r", "alpha1", "alpha1_dot", "omega", "inside", "start_offset")

    def __init__(self, params: PPCParams):
        if not isinstance(params, PPCParams):
            raise TypeError(f"PPCVGFESO needs PPCParams, got {type(params).__name__}")
        self.observer = ExtendedStateObserver(params.observer_params())
        self.td = TrackingDifferentiator(params.R, params.sample_period)
        p = params
        #: Per joint: its parameters, friction row and, last, the auxiliary system's rates c1, c2 (PPC-VGFESO-AS;
        #: 0 in the paper's law, whose chi stays 0, so that every chi term is an exact - 0.0).
        zeros = (0.0,) * p.n_joints
        self._joints = list(zip(range(p.n_joints), p.mu0, p.mu_inf, p.l, p.rho1, p.rho2, p.k1, p.k2,
                                p.b0, p.torque_limit, p.omega0, p.omegaT, p.tL, self.observer.friction_rows,
                                getattr(p, "aux_c1", zeros), getattr(p, "aux_c2", zeros)))
        super().__init__(params)

    #: The law has the anti-saturation auxiliary system (PPCVGFESOAS).
    aux = False

    def reset(self) -> None:
        super().reset()
        self.observer.reset()
        self.td.reset()
        #: Auxiliary system state chi1 (rad), chi2 (rad/s) per joint: the funnel's shift.
        self.chi1 = [0.0] * self.n_joints
        self.chi2 = [0.0] * self.n_joints
        self._set_start(None)

    def _set_start(self, start) -> None:
        """The start-up shift, taken at the law's first sample: None before it, then (t0, T, sigma0 per joint);
        ``_shifting`` (derived from it, kept so that a step need not look at every sigma0) says whether a joint
        took an offset."""
        #: The start-up shift: None before the law's first sample, then (t0, T, sigma0 per joint).
        self.start = start
        self._shifting = start is not None and any(start[2])

    def _take_start(self, t, errors):
        """The start offset sigma0 of every joint and the common start-up time T, from the law's first errors at t."""
        p = self.params
        sigma0 = [0.0] * self.n_joints
        T = p.start_time_min
        if p.start_mode:
            share = p.start_torque_share
            for (i, mu0, mu_inf, l, rho1, rho2, k1, k2, b0, lim, *_), e in zip(self._joints, errors):
                mu = (mu0 - mu_inf) * math.exp(-l * t) + mu_inf
                off = e - (mu * (rho2 - rho1)) * 0.5
                if not abs(off) < START_MARGIN * ((mu * (rho1 + rho2)) * 0.5):
                    sigma0[i] = off
                    need = math.sqrt((START_PEAK * abs(off)) / ((share * b0) * lim))
                    if need > T:
                        T = need
        self._set_start((t, T, sigma0))

    def _shifts(self, t):
        """Per joint, the start-up shift (sigma, sigma', sigma'') at the law's time t, or None for a joint without an
        offset; None for every joint when none took one (the paper's start) or from t0 + T on."""
        if not self._shifting:
            return None
        t0, T, sigma0 = self.start
        x = (t - t0) / T
        if not x < 1.0:
            return None
        s, ds, dds = start_profile(x, T)
        return [None if sg0 == 0.0 else (sg0 * s, sg0 * ds, sg0 * dds) for sg0 in sigma0]

    def _relax(self, i, e, mu, rho1, rho2, b0, tau, u, sg=None):
        """PPC-VGFESO-AS: the aux signals of joint i, then the auxiliary system advanced over one sample.  ``e`` is the
        error less the start offset ``sg`` (None: no start-up shift on this joint now)."""
        s, ts = self.signals, self.params.sample_period
        c1, c2 = self._joints[i][-2:]
        chi1, chi2 = self.chi1[i], self.chi2[i]
        lam = e / mu
        s["inside"][i] = float(-rho1 < lam < rho2)      # the stated funnel (the step wrote e_m's: inside_relaxed)
        s["relaxation"][i] = chi1
        if sg is None:
            s["e_upper_relaxed"][i], s["e_lower_relaxed"][i] = rho2 * mu + chi1, -rho1 * mu + chi1
        else:
            s["e_upper_relaxed"][i], s["e_lower_relaxed"][i] = (rho2 * mu + sg) + chi1, (-rho1 * mu + sg) + chi1
        self.chi1[i] = chi1 + ts * (-c1 * chi1 + chi2)
        self.chi2[i] = chi2 + ts * (-c2 * chi2 + b0 * (tau - u))

    def step(self, t, q, q_ref, dq_ref, ddq_ref):
        if self.delay:
            return self._step_delayed(t, q, q_ref, dq_ref, ddq_ref)
        obs, td, s = self.observer, self.td, self.signals
        ts = self.params.sample_period
        gamma = self.params.zr_weight
        if not obs.started:
            obs.start(q)
        if self.start is None:
            self._take_start(t, [a - b for a, b in zip(q, q_ref)])
        shifts = self._shifts(t)
        x1, x2, x3 = obs.x1, obs.x2, obs.x3
        alpha = [0.0] * self.n_joints
        zr_terms = []
        chi1, chi2 = self.chi1, self.chi2
        for i, mu0, mu_inf, l, rho1, rho2, k1, k2, b0, lim, w0, wT, tL, g, c1, c2 in self._joints:
            decay = (mu0 - mu_inf) * math.exp(-l * t)
            mu, dmu = decay + mu_inf, -l * decay
            e = q[i] - q_ref[i]
            sh = shifts[i] if shifts else None                    # the start-up shift of this joint (5b)
            em = e - chi1[i] if sh is None else (e - sh[0]) - chi1[i]
            z, r, inside = transform_scalar(em, mu, rho1, rho2)
            alpha[i] = -k1 * z * r + dq_ref[i] - c1 * chi1[i] + em * dmu / mu
            zr_terms.append((z, r, e, mu, inside, sh))
        a1dot = td.update(alpha)
        for (i, mu0, mu_inf, l, rho1, rho2, k1, k2, b0, lim, w0, wT, tL, g, c1, c2), (z, r, e, mu, inside, sh) in zip(
                self._joints, zr_terms):
            x2h = x2[i]
            fr, dfr = friction_and_slope(x2h, g)
            zr = z * r
            if sh is None:
                a1, a1d = alpha[i], a1dot[i]
            else:
                a1, a1d = alpha[i] + sh[1], a1dot[i] + sh[2]
            u = (-x3[i] + a1d - c2 * chi2[i] - gamma * zr - k2 * (x2h - a1 - chi2[i])) / b0 + fr
            tau = clip(u, lim)
            w = bandwidth(t, w0, wT, tL)
            s["x1_hat"][i], s["x2_hat"][i], s["x3_hat"][i] = x1[i], x2h, x3[i]
            x1[i], x2[i], x3[i] = eso_kernel(x1[i], x2h, x3[i], q[i], tau, w, b0, fr, dfr, ts)
            s["tau"][i], s["tau_command"][i], s["saturated"][i] = tau, u, float(tau != u)
            if sh is None:
                s["e"][i], s["e_upper"][i], s["e_lower"][i], s["start_offset"][i] = e, rho2 * mu, -rho1 * mu, 0.0
            else:
                s["e"][i], s["e_upper"][i], s["e_lower"][i] = e, rho2 * mu + sh[0], -rho1 * mu + sh[0]
                s["start_offset"][i] = sh[0]
            s["z"][i], s["r"][i], s["alpha1"][i], s["alpha1_dot"][i] = z, r, a1, a1d
            s["omega"][i], s["inside"][i] = w, float(inside)
            obs.omega[i] = w
            if self.aux:
                s["inside_relaxed"][i] = float(inside)
                self._relax(i, e if sh is None else e - sh[0], mu, rho1, rho2, b0, tau, u,
                            None if sh is None else sh[0])
        return list(s["tau"])

    def _step_delayed(self, t, q, q_ref, dq_ref, ddq_ref):
        obs, td, s = self.observer, self.td, self.signals
        ts = self.params.sample_period
        d = self.delay
        if not obs.started:
            obs.start(q)
        x1, x2, x3 = obs.x1, obs.x2, obs.x3
        pending = self.pending
        horizon = d * ts
        scale = 1.0 / (1.0 + d)
        weight = self.params.zr_weight * scale
        tp = t + horizon
        alpha = [0.0] * self.n_joints
        predicted = []
        for i, mu0, mu_inf, l, rho1, rho2, k1, k2, b0, lim, w0, wT, tL, g, c1, c2 in self._joints:
            w = bandwidth(t, w0, wT, tL)
            fr, dfr = friction_and_slope(x2[i], g)
            s["x1_hat"][i], s["x2_hat"][i], s["x3_hat"][i] = x1[i], x2[i], x3[i]
            x1[i], x2[i], x3[i] = eso_kernel(x1[i], x2[i], x3[i], q[i], pending[0][i], w, b0, fr, dfr, ts)
            s["omega"][i] = w
            obs.omega[i] = w
            p1, p2, p3 = x1[i], x2[i], x3[i]
            travel = p2
            for j in range(1, d):
                fr, dfr = friction_and_slope(p2, g)
                p1, p2, p3 = eso_kernel(p1, p2, p3, p1, pending[j][i], w, b0, fr, dfr, ts)
                travel = travel + p2
            qr, dqr = predicted_reference(q_ref[i], dq_ref[i], ddq_ref[i], horizon)
            predicted.append(((q[i] + ts * travel) - qr, dqr, p2, p3))
        if self.start is None:                      # the law's first sample is at t_p: the start is taken there
            self._take_start(tp, [pr[0] for pr in predicted])
        shifts = self._shifts(tp)
        terms = []
        for (i, mu0, mu_inf, l, rho1, rho2, k1, k2, b0, lim, w0, wT, tL, g, c1, c2), (e, dqr, p2, p3) in zip(
                self._joints, predicted):
            decay = (mu0 - mu_inf) * math.exp(-l * tp)
            mu, dmu = decay + mu_inf, -l * decay
            sh = shifts[i] if shifts else None
            em = e - self.chi1[i] if sh is None else (e - sh[0]) - self.chi1[i]
            z, r, inside = transform_scalar(em, mu, rho1, rho2)
            alpha[i] = -(k1 * scale) * z * r + dqr - c1 * self.chi1[i] + em * dmu / mu
            terms.append((z, r, e, mu, inside, p2, p3, sh))
        a1dot = td.update(alpha)
        for (i, mu0, mu_inf, l, rho1, rho2, k1, k2, b0, lim, w0, wT, tL, g, c1, c2), (z, r, e, mu, inside, p2, p3, sh) \
                in zip(self._joints, terms):
            fr, _ = friction_and_slope(p2, g)
            chi2 = self.chi2[i]
            if sh is None:
                a1, a1d = alpha[i], a1dot[i]
            else:
                a1, a1d = alpha[i] + sh[1], a1dot[i] + sh[2]
            u = (-p3 + a1d - c2 * chi2 - weight * (z * r) - k2 * (p2 - a1 - chi2)) / b0 + fr
            tau = clip(u, lim)
            s["tau"][i], s["tau_command"][i], s["saturated"][i] = tau, u, float(tau != u)
            if sh is None:
                s["e"][i], s["e_upper"][i], s["e_lower"][i], s["start_offset"][i] = e, rho2 * mu, -rho1 * mu, 0.0
            else:
                s["e"][i], s["e_upper"][i], s["e_lower"][i] = e, rho2 * mu + sh[0], -rho1 * mu + sh[0]
                s["start_offset"][i] = sh[0]
            s["z"][i], s["r"][i], s["alpha1"][i], s["alpha1_dot"][i] = z, r, a1, a1d
            s["inside"][i] = float(inside)
            if self.aux:
                s["inside_relaxed"][i] = float(inside)
                self._relax(i, e if sh is None else e - sh[0], mu, rho1, rho2, b0, tau, u,
                            None if sh is None else sh[0])
        tau = list(s["tau"])
        self._in_flight(tau)
        return tau

    def get_state(self) -> dict:
        state = super().get_state()
        state["observer"] = self.observer.get_state()
        state["td"] = self.td.get_state()
        state["aux"] = [list(self.chi1), list(self.chi2)]
        state["start"] = None if self.start is None else [self.start[0], self.start[1], list(self.start[2])]
        return state

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        self.observer.set_state(state["observer"])
        self.td.set_state(state["td"])
        chi1, chi2 = state.get("aux", ([0.0] * self.n_joints, [0.0] * self.n_joints))
        self.chi1, self.chi2 = [float(x) for x in chi1], [float(x) for x in chi2]
        start = state.get("start")
        self._set_start(None if start is None else (float(start[0]), float(start[1]), [float(x) for x in start[2]]))


class PPCVGFESOAS(PPCVGFESO):
    """PPC-VGFESO-AS: PPC-VGFESO whose funnel is relaxed while the drive saturates, and restored after.

    An auxiliary system per joint, driven by the torque the drive could not give (Delta tau = tau - u, tau the
    saturated torque, u the law's command), after Chen, Ge & Ren (Automatica 47(3), 2011) for backstepping
    under input saturation, here shifting the prescribed funnel:

        chi1' = -c1 chi1 + chi2,   chi2' = -c2 chi2 + b0 Delta tau          (forward Euler at Ts)

    chi1 is the part of the error that the missing torque causes in the nominal joint (x1'' = f + b0 tau).
    The law is PPC-VGFESO on the modified error e_m = e - chi1 and the modified virtual-control error
    eps = x2h - alpha1 - chi2:

        z, r = (8), (9) of e_m / mu
        alpha1 = -k1 z r + dq_d - c1 chi1 + e_m mu'/mu                                   (21')
        u = (-x3h + alpha1'_hat - c2 chi2 - gamma z r - k2 eps) / b0 + Ff(x2h),  tau = sat(u)   (26')

    so that eps' = -gamma z r - k2 eps, z' = r (eps - k1 z r) in the nominal model whatever the saturation
    (V = z^2/2 + eps^2/(2 gamma) decreases): e_m stays inside the paper's funnel, i.e. e stays inside the
    relaxed funnel (-rho1 mu + chi1, rho2 mu + chi1).  When nothing saturates, Delta tau = 0, chi stays 0 and
    the law is PPC-VGFESO exactly (bit for bit: every chi term is a +-0.0).  Once the drive stops saturating,
    chi1(s) = exp(-c s) (chi1 + s chi2) s seconds later (c1 = c2 = c, chi taken when it stopped), and e is back in
    the paper's funnel as soon as |chi1| is below the room e_m leaves inside it.

    Extra signals: ``relaxation`` (chi1, rad), ``e_upper_relaxed``, ``e_lower_relaxed`` (the relaxed funnel),
    ``inside_relaxed`` (e_m inside the funnel); ``inside`` is e inside the stated funnel (the paper's, shifted by the
    start offset sigma, see :class:`PPCVGFESO`; e_m = e - sigma - chi1), and z, r are those of e_m.
    """

    name = "ppc_vgfeso_as"
    aux = True
    SIGNALS = PPCVGFESO.SIGNALS + ("relaxation", "e_upper_relaxed", "e_lower_relaxed", "inside_relaxed")

    def __init__(self, params: PPCASParams):
        if not isinstance(params, PPCASParams):
            raise TypeError(f"PPCVGFESOAS needs PPCASParams, got {type(params).__name__}")
        super().__init__(params)
