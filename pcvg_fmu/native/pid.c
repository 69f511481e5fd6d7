/* pid.c: PID over the framework (pcvg_law.h), the C99 mirror of pcvg_fmu/core/controllers/pid.py, expression
 * for expression (see pcvg_kernels.h). */
#include "pcvg_law.h"

#include <string.h>

const char *const pcvg_law_fields[] = {"kp", "ki", "kd", "derivative_filter", "torque_limit"};
const int pcvg_law_nfields = 5;

PCVG_LAW_API int pcvg_law_param_count(void) { return pcvg_law_nfields * PCVG_N + 2; }

/* The fields, then sample_period and loop_delay. */
void pcvg_law_take(pcvg_law *m, const double *par)
{
    pcvg_pid_params *p = &m->p;
    par = pcvg_take(p->kp, par);
    par = pcvg_take(p->ki, par);
    par = pcvg_take(p->kd, par);
    par = pcvg_take(p->derivative_filter, par);
    par = pcvg_take(p->torque_limit, par);
    m->base.sample_period = par[0];
    m->base.loop_delay = par[1];
}

int pcvg_law_rules(const pcvg_law *m, char *msg, size_t len)
{
    return pcvg_check_loop_delay(m->base.loop_delay, msg, len);
}

PCVG_LAW_API void pcvg_law_reset(pcvg_law *m)
{
    pcvg_base_reset(&m->base);
    memset(m->e_prev, 0, sizeof m->e_prev);
    memset(m->integral, 0, sizeof m->integral);
    memset(m->de_prev, 0, sizeof m->de_prev);
    m->started = 0;
}

/* PID.step */
PCVG_LAW_API void pcvg_law_step(pcvg_law *m, double t, const double *q, const double *q_ref, const double *dq_ref,
                                const double *ddq_ref)
{
    const pcvg_pid_params *p = &m->p;
    double (*sig)[PCVG_N] = m->base.sig;
    double ts = m->base.sample_period;
    double *s_tau = sig[PCVG_SIG_TAU], *s_u = sig[PCVG_SIG_TAU_COMMAND], *s_sat = sig[PCVG_SIG_SATURATED];
    double *s_e = sig[PCVG_SIG_E], *s_int = sig[PCVG_SIG_INTEGRAL], *s_de = sig[PCVG_SIG_DE];
    int delay = pcvg_delay(&m->base), i;
    double horizon = (double)delay * ts;
    (void)t; (void)dq_ref; (void)ddq_ref;
    for (i = 0; i < PCVG_N; i++) {
        double kp = p->kp[i], ki = p->ki[i], kd = p->kd[i], lim = p->torque_limit[i];
        double blend = ts / (p->derivative_filter[i] + ts);     /* PID.__init__ */
        double e = q[i] - q_ref[i];
        double raw = m->started ? (e - m->e_prev[i]) / ts : 0.0;
        double de = m->de_prev[i] + (blend * (raw - m->de_prev[i]));
        double u, tau, ep;
        m->integral[i] = m->integral[i] + (e * ts);
        ep = delay ? e + (horizon * de) : e;
        u = -(((kp * ep) + (ki * m->integral[i])) + (kd * de));
        tau = pcvg_clip(u, lim);
        s_tau[i] = tau;
        s_u[i] = u;
        s_sat[i] = tau != u ? 1.0 : 0.0;
        s_e[i] = e;
        s_int[i] = m->integral[i];
        s_de[i] = de;
        m->e_prev[i] = e;
        m->de_prev[i] = de;
    }
    m->started = 1;
    pcvg_in_flight(&m->base, s_tau);
}
