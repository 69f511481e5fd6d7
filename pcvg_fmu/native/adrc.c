/* adrc.c: ADRC over the framework (pcvg_law.h), the C99 mirror of pcvg_fmu/core/controllers/adrc.py,
 * expression for expression (see pcvg_kernels.h). */
#include "pcvg_law.h"

#include <string.h>

const char *const pcvg_law_fields[] = {"kp", "kv", "b0", "omegaT", "omega0", "tL", "torque_limit"};
const int pcvg_law_nfields = 7;

PCVG_LAW_API int pcvg_law_param_count(void) { return pcvg_law_nfields * PCVG_N + 3; }

/* The fields, then sample_period, observer_start, loop_delay. */
void pcvg_law_take(pcvg_law *m, const double *par)
{
    pcvg_adrc_params *p = &m->p;
    par = pcvg_take(p->kp, par);
    par = pcvg_take(p->kv, par);
    par = pcvg_take(p->b0, par);
    par = pcvg_take(p->omegaT, par);
    par = pcvg_take(p->omega0, par);
    par = pcvg_take(p->tL, par);
    par = pcvg_take(p->torque_limit, par);
    m->base.sample_period = par[0];
    m->base.observer_start = par[1];
    m->base.loop_delay = par[2];
}

int pcvg_law_rules(const pcvg_law *m, char *msg, size_t len)
{
    return pcvg_check_observer(m->p.b0, m->p.omegaT, m->p.omega0, msg, len)
           || pcvg_check_observer_start(m->base.observer_start, msg, len)
           || pcvg_check_loop_delay(m->base.loop_delay, msg, len);
}

PCVG_LAW_API void pcvg_law_reset(pcvg_law *m)
{
    int i;
    pcvg_base_reset(&m->base);
    memset(&m->eso, 0, sizeof m->eso);
    for (i = 0; i < PCVG_N; i++)
        m->eso.omega[i] = pcvg_bandwidth(0.0, m->p.omega0[i], m->p.omegaT[i], m->p.tL[i]);
}

/* ADRC.step */
static void step_now(pcvg_law *m, double t, const double *q, const double *q_ref, const double *dq_ref,
                     const double *ddq_ref)
{
    const pcvg_adrc_params *p = &m->p;
    double (*sig)[PCVG_N] = m->base.sig;
    double ts = m->base.sample_period;
    double *x1 = m->eso.x1, *x2 = m->eso.x2, *x3 = m->eso.x3, *om = m->eso.omega;
    double *s_tau = sig[PCVG_SIG_TAU], *s_u = sig[PCVG_SIG_TAU_COMMAND], *s_sat = sig[PCVG_SIG_SATURATED];
    double *s_x1 = sig[PCVG_SIG_X1_HAT], *s_x2 = sig[PCVG_SIG_X2_HAT], *s_x3 = sig[PCVG_SIG_X3_HAT];
    double *s_w = sig[PCVG_SIG_OMEGA];
    int i;
    pcvg_eso_start(&m->eso, &m->base, q);
    for (i = 0; i < PCVG_N; i++) {
        double kp = p->kp[i], kv = p->kv[i], b0 = p->b0[i], lim = p->torque_limit[i];
        double u = ((((kp * (q_ref[i] - x1[i])) + (kv * (dq_ref[i] - x2[i]))) + ddq_ref[i]) - x3[i]) / b0;
        double tau = pcvg_clip(u, lim);
        double w = pcvg_bandwidth(t, p->omega0[i], p->omegaT[i], p->tL[i]);
        s_x1[i] = x1[i];
        s_x2[i] = x2[i];
        s_x3[i] = x3[i];
        pcvg_eso_kernel(&x1[i], &x2[i], &x3[i], q[i], tau, w, b0, 0.0, 0.0, ts);
        s_tau[i] = tau;
        s_u[i] = u;
        s_sat[i] = tau != u ? 1.0 : 0.0;
        s_w[i] = w;
        om[i] = w;
    }
}

/* ADRC._step_delayed (loop_delay >= 1) */
static void step_delayed(pcvg_law *m, double t, const double *q, const double *q_ref, const double *dq_ref,
                         const double *ddq_ref)
{
    const pcvg_adrc_params *p = &m->p;
    double (*sig)[PCVG_N] = m->base.sig;
    int i, j, d = pcvg_delay(&m->base);
    double ts = m->base.sample_period;
    double horizon = (double)d * ts;
    double *x1 = m->eso.x1, *x2 = m->eso.x2, *x3 = m->eso.x3, *om = m->eso.omega;
    double *s_tau = sig[PCVG_SIG_TAU], *s_u = sig[PCVG_SIG_TAU_COMMAND], *s_sat = sig[PCVG_SIG_SATURATED];
    double *s_x1 = sig[PCVG_SIG_X1_HAT], *s_x2 = sig[PCVG_SIG_X2_HAT], *s_x3 = sig[PCVG_SIG_X3_HAT];
    double *s_w = sig[PCVG_SIG_OMEGA];
    const double *applied = m->base.pending[0];
    pcvg_eso_start(&m->eso, &m->base, q);
    for (i = 0; i < PCVG_N; i++) {
        double kp = p->kp[i], kv = p->kv[i], b0 = p->b0[i], lim = p->torque_limit[i];
        double w = pcvg_bandwidth(t, p->omega0[i], p->omegaT[i], p->tL[i]);
        double p1, p2, p3, qr, dqr, u, tau;
        s_x1[i] = x1[i];
        s_x2[i] = x2[i];
        s_x3[i] = x3[i];
        pcvg_eso_kernel(&x1[i], &x2[i], &x3[i], q[i], applied[i], w, b0, 0.0, 0.0, ts);
        p1 = x1[i];
        p2 = x2[i];
        p3 = x3[i];
        for (j = 1; j < d; j++)
            pcvg_eso_kernel(&p1, &p2, &p3, p1, m->base.pending[j][i], w, b0, 0.0, 0.0, ts);
        pcvg_predicted_reference(q_ref[i], dq_ref[i], ddq_ref[i], horizon, &qr, &dqr);
        u = ((((kp * (qr - p1)) + (kv * (dqr - p2))) + ddq_ref[i]) - p3) / b0;
        tau = pcvg_clip(u, lim);
        s_tau[i] = tau;
        s_u[i] = u;
        s_sat[i] = tau != u ? 1.0 : 0.0;
        s_w[i] = w;
        om[i] = w;
    }
    pcvg_in_flight(&m->base, s_tau);
}

PCVG_LAW_API void pcvg_law_step(pcvg_law *m, double t, const double *q, const double *q_ref, const double *dq_ref,
                                const double *ddq_ref)
{
    if (pcvg_delay(&m->base) > 0)
        step_delayed(m, t, q, q_ref, dq_ref, ddq_ref);
    else
        step_now(m, t, q, q_ref, dq_ref, ddq_ref);
}
