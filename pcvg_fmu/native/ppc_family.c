/* ppc_family.c: the PPC-VGFESO family's parameters, reset and step (see ppc_family.h), the C99 mirror of
 * pcvg_fmu/core/controllers/ppc_vgfeso.py, expression for expression (see pcvg_kernels.h). */
#include "pcvg_law.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* pcvg_fmu.core.params.START_MARGIN, START_PEAK */
#define PCVG_START_MARGIN 0.95
#define PCVG_START_PEAK 5.773502691896258

const double *pcvg_ppc_take(pcvg_ppc *m, pcvg_aux *aux, const double *par)
{
    pcvg_ppc_params *p = &m->p;
    int i, k;
    par = pcvg_take(p->mu0, par);
    par = pcvg_take(p->mu_inf, par);
    par = pcvg_take(p->l, par);
    par = pcvg_take(p->rho1, par);
    par = pcvg_take(p->rho2, par);
    par = pcvg_take(p->k1, par);
    par = pcvg_take(p->k2, par);
    par = pcvg_take(p->omegaT, par);
    par = pcvg_take(p->b0, par);
    par = pcvg_take(p->R, par);
    par = pcvg_take(p->omega0, par);
    par = pcvg_take(p->tL, par);
    par = pcvg_take(p->torque_limit, par);
    if (aux != NULL) {
        par = pcvg_take(aux->c1, par);
        par = pcvg_take(aux->c2, par);
    }
    for (i = 0; i < PCVG_N; i++)
        for (k = 0; k < 6; k++)
            p->g[i][k] = *par++;
    m->base.sample_period = *par++;
    m->base.observer_start = *par++;
    m->base.loop_delay = *par++;
    p->zr_weight = *par++;
    p->start_mode = *par++;
    p->start_torque_share = *par++;
    p->start_time_min = *par++;
    return par;
}

int pcvg_ppc_param_count(int with_aux)
{
    /* the fields, the friction rows, sample_period, observer_start, loop_delay, zr_weight, the start's three */
    return (PPC_NFIELDS + (with_aux ? 2 : 0)) * PCVG_N + 6 * PCVG_N + 7;
}

int pcvg_ppc_check(const pcvg_ppc *m, char *msg, size_t len)
{
    const pcvg_ppc_params *p = &m->p;
    int i;
    char vs[40];
    for (i = 0; i < PCVG_N; i++)
        if (!(p->mu_inf[i] < p->mu0[i]))
            return pcvg_fail(msg, len, "mu_inf", i, p->mu_inf[i], "must be <", "mu0", p->mu0[i],
                             " (eq. 5: mu0 > mu_inf > 0)");
    if (pcvg_check_observer(p->b0, p->omegaT, p->omega0, msg, len)
        || pcvg_check_observer_start(m->base.observer_start, msg, len)
        || pcvg_check_loop_delay(m->base.loop_delay, msg, len))
        return 1;
    if (!(p->start_mode == 0.0 || p->start_mode == 1.0)) {
        pcvg_repr(p->start_mode, vs, sizeof vs);
        if (msg != NULL && len > 0)
            snprintf(msg, len, "start_mode = %s: must be 0 (the paper's start: no shift whatever e(0)) or 1 "
                     "(a start outside the funnel shifts it smoothly)", vs);
        return 1;
    }
    return 0;
}

void pcvg_ppc_reset(pcvg_ppc *m)
{
    const pcvg_ppc_params *p = &m->p;
    double *up = m->base.sig[PCVG_SIG_E_UPPER], *lo = m->base.sig[PCVG_SIG_E_LOWER];
    int i;
    pcvg_base_reset(&m->base);
    memset(&m->eso, 0, sizeof m->eso);
    memset(&m->td, 0, sizeof m->td);
    memset(m->sigma0, 0, sizeof m->sigma0);
    m->start_t0 = 0.0;
    m->start_T = 0.0;
    m->start_taken = 0;
    for (i = 0; i < PCVG_N; i++) {
        /* what the Python FMU outputs before its first sample (slaves/controller.py) */
        up[i] = p->rho2[i] * p->mu0[i];
        lo[i] = (-p->rho1[i]) * p->mu0[i];
        m->eso.omega[i] = pcvg_bandwidth(0.0, p->omega0[i], p->omegaT[i], p->tL[i]);
    }
}

double pcvg_ppc_funnel_mu(const pcvg_ppc *m, int i, double t)
{
    const pcvg_ppc_params *p = &m->p;
    return ((p->mu0[i] - p->mu_inf[i]) * exp((-p->l[i]) * t)) + p->mu_inf[i];
}

/* pcvg_fmu.core.differentiator.TrackingDifferentiator.update(alpha) over all joints (PPC-VGFESO: h0 = Ts,
 * init_on_first); a1dot gets r2. */
static void td_update(pcvg_ppc *m, const double *alpha, double *a1dot)
{
    double ts = m->base.sample_period;
    double *r1 = m->td.r1, *r2 = m->td.r2;
    int i;
    if (!m->td.started) {
        for (i = 0; i < PCVG_N; i++)
            r1[i] = alpha[i];
        m->td.started = 1;
    }
    for (i = 0; i < PCVG_N; i++) {
        double a = r1[i], b = r2[i];
        r1[i] = a + (ts * b);
        r2[i] = b + (ts * pcvg_fhan(a - alpha[i], b, m->p.R[i], ts));
        a1dot[i] = r2[i];
    }
}

/* PPCVGFESO._take_start: the start offsets sigma0 and the common start-up time T from the law's first errors
 * e at its time t. */
static void take_start(pcvg_ppc *m, double t, const double *e)
{
    const pcvg_ppc_params *p = &m->p;
    double T = p->start_time_min;
    int i;
    for (i = 0; i < PCVG_N; i++)
        m->sigma0[i] = 0.0;
    if (p->start_mode != 0.0) {
        double share = p->start_torque_share;
        for (i = 0; i < PCVG_N; i++) {
            double rho1 = p->rho1[i], rho2 = p->rho2[i], b0 = p->b0[i], lim = p->torque_limit[i];
            double mu = pcvg_ppc_funnel_mu(m, i, t);
            double off = e[i] - ((mu * (rho2 - rho1)) * 0.5);
            if (!(fabs(off) < (PCVG_START_MARGIN * ((mu * (rho1 + rho2)) * 0.5)))) {
                double need = sqrt((PCVG_START_PEAK * fabs(off)) / ((share * b0) * lim));
                m->sigma0[i] = off;
                if (need > T)
                    T = need;
            }
        }
    }
    m->start_t0 = t;
    m->start_T = T;
    m->start_taken = 1;
}

/* The stated funnel of a joint (5b): the designed bounds rho2 mu and -rho1 mu, shifted by the start offset sg
 * while the joint's start-up runs (act); the unshifted expressions otherwise, as the Python writes them. */
static void stated_funnel(double mu, double rho1, double rho2, int act, double sg, double *up, double *lo)
{
    if (act) {
        *up = (rho2 * mu) + sg;
        *lo = ((-rho1) * mu) + sg;
    } else {
        *up = rho2 * mu;
        *lo = (-rho1) * mu;
    }
}

/* ppc_vgfeso.start_profile via PPCVGFESO._shifts: 1 with s, s'/T, s''/T^2 while the start-up runs at the law's
 * time t, else 0. */
static int start_shift(const pcvg_ppc *m, double t, double *s, double *ds, double *dds)
{
    double T = m->start_T, x = (t - m->start_t0) / T, y, xx;
    if (!(x < 1.0))
        return 0;
    y = 1.0 - x;
    xx = x * x;
    *s = ((y * y) * y) * (1.0 + (x * (3.0 + (6.0 * x))));
    *ds = ((-30.0 * xx) * (y * y)) / T;
    *dds = (((-60.0 * x) * y) * (1.0 - (2.0 * x))) / (T * T);
    return 1;
}

/* The auxiliary system's state and rates of joint i, or 0 without one (PPC-VGFESO: every chi term is then an
 * exact - 0.0, as in the Python). */
static double chi1_of(const pcvg_aux *aux, int i) { return aux != NULL ? aux->chi1[i] : 0.0; }
static double chi2_of(const pcvg_aux *aux, int i) { return aux != NULL ? aux->chi2[i] : 0.0; }
static double c1_of(const pcvg_aux *aux, int i) { return aux != NULL ? aux->c1[i] : 0.0; }
static double c2_of(const pcvg_aux *aux, int i) { return aux != NULL ? aux->c2[i] : 0.0; }

/* PPCVGFESO.step (and PPCVGFESOAS.step) */
static void step_now(pcvg_ppc *m, pcvg_aux *aux, pcvg_relax_fn relax, double t, const double *q,
                     const double *q_ref, const double *dq_ref)
{
    const pcvg_ppc_params *p = &m->p;
    double (*sig)[PCVG_N] = m->base.sig;
    double ts = m->base.sample_period, gamma = p->zr_weight;
    double *x1 = m->eso.x1, *x2 = m->eso.x2, *x3 = m->eso.x3, *om = m->eso.omega;
    double *s_tau = sig[PCVG_SIG_TAU], *s_u = sig[PCVG_SIG_TAU_COMMAND], *s_sat = sig[PCVG_SIG_SATURATED];
    double *s_x1 = sig[PCVG_SIG_X1_HAT], *s_x2 = sig[PCVG_SIG_X2_HAT], *s_x3 = sig[PCVG_SIG_X3_HAT];
    double *s_e = sig[PCVG_SIG_E], *s_up = sig[PCVG_SIG_E_UPPER], *s_lo = sig[PCVG_SIG_E_LOWER];
    double *s_z = sig[PCVG_SIG_Z], *s_r = sig[PCVG_SIG_R], *alpha = sig[PCVG_SIG_ALPHA1];
    double *a1dot = sig[PCVG_SIG_ALPHA1_DOT], *s_w = sig[PCVG_SIG_OMEGA], *s_in = sig[PCVG_SIG_INSIDE];
    double *s_sg = sig[PCVG_SIG_START_OFFSET], *sigma0 = m->sigma0;
    double sh_s = 0.0, sh_ds = 0.0, sh_dds = 0.0;
    int i, shifting;

    pcvg_eso_start(&m->eso, &m->base, q);
    if (!m->start_taken) {                  /* the first errors, as the first loop computes them */
        for (i = 0; i < PCVG_N; i++)
            s_e[i] = q[i] - q_ref[i];
        take_start(m, t, s_e);
    }
    shifting = start_shift(m, t, &sh_s, &sh_ds, &sh_dds);

    /* first joint loop: funnel, transform, virtual control alpha1 (21).  The Python keeps z, r, e, mu,
     * inside in a list until the second loop; their signals (and e_upper, e_lower, which only depend on
     * mu and the shift) are written here instead, which is the same since nothing reads them in between. */
    for (i = 0; i < PCVG_N; i++) {
        double mu0 = p->mu0[i], mu_inf = p->mu_inf[i], l = p->l[i];
        double rho1 = p->rho1[i], rho2 = p->rho2[i], k1 = p->k1[i];
        double decay = (mu0 - mu_inf) * exp((-l) * t);
        double mu = decay + mu_inf, dmu = (-l) * decay;
        double e = q[i] - q_ref[i], z, r;
        double chi1 = chi1_of(aux, i), em, sg = 0.0;
        int inside, act = shifting && sigma0[i] != 0.0;
        if (act)
            sg = sigma0[i] * sh_s;
        em = act ? (e - sg) - chi1 : e - chi1;
        pcvg_transform_scalar(em, mu, rho1, rho2, &z, &r, &inside);
        alpha[i] = (((((-k1) * z) * r) + dq_ref[i]) - (c1_of(aux, i) * chi1)) + ((em * dmu) / mu);
        s_e[i] = e;
        stated_funnel(mu, rho1, rho2, act, sg, &s_up[i], &s_lo[i]);
        s_sg[i] = sg;
        s_z[i] = z;
        s_r[i] = r;
        s_in[i] = inside ? 1.0 : 0.0;
    }

    /* TrackingDifferentiator.update(alpha) over all joints, h0 = Ts, init_on_first */
    td_update(m, alpha, a1dot);

    /* second joint loop: control law (26), saturation, VGFESO (15) */
    for (i = 0; i < PCVG_N; i++) {
        double k2 = p->k2[i], b0 = p->b0[i], lim = p->torque_limit[i];
        double x2h = x2[i], fr, dfr, zr, u, tau, w, chi2 = chi2_of(aux, i);
        int act = shifting && sigma0[i] != 0.0;
        pcvg_friction_and_slope(x2h, p->g[i], &fr, &dfr);
        zr = s_z[i] * s_r[i];
        if (act) {                          /* the shift's velocity and acceleration (5b) */
            alpha[i] = alpha[i] + (sigma0[i] * sh_ds);
            a1dot[i] = a1dot[i] + (sigma0[i] * sh_dds);
        }
        u = ((((((-x3[i]) + a1dot[i]) - (c2_of(aux, i) * chi2)) - (gamma * zr))
              - (k2 * ((x2h - alpha[i]) - chi2))) / b0) + fr;
        tau = pcvg_clip(u, lim);
        w = pcvg_bandwidth(t, p->omega0[i], p->omegaT[i], p->tL[i]);
        s_x1[i] = x1[i];
        s_x2[i] = x2h;
        s_x3[i] = x3[i];
        pcvg_eso_kernel(&x1[i], &x2[i], &x3[i], q[i], tau, w, b0, fr, dfr, ts);
        s_tau[i] = tau;
        s_u[i] = u;
        s_sat[i] = tau != u ? 1.0 : 0.0;
        s_w[i] = w;
        om[i] = w;
        if (relax != NULL)
            relax(m, aux, i, act ? s_e[i] - s_sg[i] : s_e[i], pcvg_ppc_funnel_mu(m, i, t), tau, u, act, s_sg[i]);
    }
}

/* PPCVGFESO._step_delayed (loop_delay >= 1) */
static void step_delayed(pcvg_ppc *m, pcvg_aux *aux, pcvg_relax_fn relax, double t, const double *q,
                         const double *q_ref, const double *dq_ref, const double *ddq_ref)
{
    const pcvg_ppc_params *p = &m->p;
    double (*sig)[PCVG_N] = m->base.sig;
    int i, j, d = pcvg_delay(&m->base), shifting;
    double ts = m->base.sample_period;
    double horizon = (double)d * ts;
    double scale = 1.0 / (1.0 + (double)d);
    double weight = p->zr_weight * scale;
    double tp = t + horizon;
    double sh_s = 0.0, sh_ds = 0.0, sh_dds = 0.0;
    double *x1 = m->eso.x1, *x2 = m->eso.x2, *x3 = m->eso.x3, *om = m->eso.omega;
    double *s_tau = sig[PCVG_SIG_TAU], *s_u = sig[PCVG_SIG_TAU_COMMAND], *s_sat = sig[PCVG_SIG_SATURATED];
    double *s_x1 = sig[PCVG_SIG_X1_HAT], *s_x2 = sig[PCVG_SIG_X2_HAT], *s_x3 = sig[PCVG_SIG_X3_HAT];
    double *s_e = sig[PCVG_SIG_E], *s_up = sig[PCVG_SIG_E_UPPER], *s_lo = sig[PCVG_SIG_E_LOWER];
    double *s_z = sig[PCVG_SIG_Z], *s_r = sig[PCVG_SIG_R], *alpha = sig[PCVG_SIG_ALPHA1];
    double *a1dot = sig[PCVG_SIG_ALPHA1_DOT], *s_w = sig[PCVG_SIG_OMEGA], *s_in = sig[PCVG_SIG_INSIDE];
    double *s_sg = sig[PCVG_SIG_START_OFFSET], *sigma0 = m->sigma0;
    /* the prediction's x2h and x3h of each joint, until the third loop: kept in tau_command and tau, which
     * the third loop overwrites only after reading them; its e in e, its dq_ref in z until the second loop */
    double *p2s = s_u, *p3s = s_tau, *dqrs = s_z;
    const double *applied = m->base.pending[0];

    pcvg_eso_start(&m->eso, &m->base, q);
    for (i = 0; i < PCVG_N; i++) {
        double b0 = p->b0[i];
        const double *g = p->g[i];
        double w = pcvg_bandwidth(t, p->omega0[i], p->omegaT[i], p->tL[i]);
        double fr, dfr, p1, p2, p3, travel, qr, dqr;
        pcvg_friction_and_slope(x2[i], g, &fr, &dfr);
        s_x1[i] = x1[i];
        s_x2[i] = x2[i];
        s_x3[i] = x3[i];
        pcvg_eso_kernel(&x1[i], &x2[i], &x3[i], q[i], applied[i], w, b0, fr, dfr, ts);
        s_w[i] = w;
        om[i] = w;
        p1 = x1[i];
        p2 = x2[i];
        p3 = x3[i];
        travel = p2;
        for (j = 1; j < d; j++) {
            pcvg_friction_and_slope(p2, g, &fr, &dfr);
            pcvg_eso_kernel(&p1, &p2, &p3, p1, m->base.pending[j][i], w, b0, fr, dfr, ts);
            travel = travel + p2;
        }
        pcvg_predicted_reference(q_ref[i], dq_ref[i], ddq_ref[i], horizon, &qr, &dqr);
        s_e[i] = (q[i] + (ts * travel)) - qr;
        dqrs[i] = dqr;
        p2s[i] = p2;
        p3s[i] = p3;
    }

    if (!m->start_taken)                    /* the law's first sample is at t_p: the start is taken there */
        take_start(m, tp, s_e);
    shifting = start_shift(m, tp, &sh_s, &sh_ds, &sh_dds);

    for (i = 0; i < PCVG_N; i++) {
        double mu0 = p->mu0[i], mu_inf = p->mu_inf[i], l = p->l[i];
        double rho1 = p->rho1[i], rho2 = p->rho2[i], k1 = p->k1[i];
        double decay = (mu0 - mu_inf) * exp((-l) * tp);
        double mu = decay + mu_inf, dmu = (-l) * decay, e = s_e[i], dqr = dqrs[i], z, r, sg = 0.0, em;
        double chi1 = chi1_of(aux, i);
        int inside, act = shifting && sigma0[i] != 0.0;
        if (act)
            sg = sigma0[i] * sh_s;
        em = act ? (e - sg) - chi1 : e - chi1;
        pcvg_transform_scalar(em, mu, rho1, rho2, &z, &r, &inside);
        alpha[i] = (((((-(k1 * scale)) * z) * r) + dqr) - (c1_of(aux, i) * chi1)) + ((em * dmu) / mu);
        stated_funnel(mu, rho1, rho2, act, sg, &s_up[i], &s_lo[i]);
        s_sg[i] = sg;
        s_z[i] = z;
        s_r[i] = r;
        s_in[i] = inside ? 1.0 : 0.0;
    }

    td_update(m, alpha, a1dot);

    for (i = 0; i < PCVG_N; i++) {
        double k2 = p->k2[i], b0 = p->b0[i], lim = p->torque_limit[i];
        double p2 = p2s[i], p3 = p3s[i], fr, dfr, u, tau, chi2 = chi2_of(aux, i);
        int act = shifting && sigma0[i] != 0.0;
        pcvg_friction_and_slope(p2, p->g[i], &fr, &dfr);
        if (act) {
            alpha[i] = alpha[i] + (sigma0[i] * sh_ds);
            a1dot[i] = a1dot[i] + (sigma0[i] * sh_dds);
        }
        u = ((((((-p3) + a1dot[i]) - (c2_of(aux, i) * chi2)) - (weight * (s_z[i] * s_r[i])))
              - (k2 * ((p2 - alpha[i]) - chi2))) / b0) + fr;
        tau = pcvg_clip(u, lim);
        s_tau[i] = tau;
        s_u[i] = u;
        s_sat[i] = tau != u ? 1.0 : 0.0;
        if (relax != NULL)
            relax(m, aux, i, act ? s_e[i] - s_sg[i] : s_e[i], pcvg_ppc_funnel_mu(m, i, tp), tau, u, act, s_sg[i]);
    }
    pcvg_in_flight(&m->base, s_tau);
}

void pcvg_ppc_step(pcvg_ppc *m, pcvg_aux *aux, pcvg_relax_fn relax, double t, const double *q, const double *q_ref,
                   const double *dq_ref, const double *ddq_ref)
{
    if (pcvg_delay(&m->base) > 0)
        step_delayed(m, aux, relax, t, q, q_ref, dq_ref, ddq_ref);
    else
        step_now(m, aux, relax, t, q, q_ref, dq_ref);
}
