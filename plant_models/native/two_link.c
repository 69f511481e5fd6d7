/* two_link.c: plant_models.two_link.TwoLinkArm in C99, operation for operation.
 *
 *     M(q) ddq + C(q, dq) dq + G(q) + F(dq) = sat(tau) + tau_d(t) + tau_ext
 *
 * with m2 stepping to m2_after_step at payload_step_time (the substep that starts no earlier than
 * EVENT_TIME_TOLERANCE before it), F the Stribeck-Coulomb-viscous friction and tau_d two sines per joint.
 * The parameter rules are those of plant_models.two_link.TwoLinkParams beyond the generic limits.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "plant.h"
#include "plant_rk4.h"

/* The held inputs of one step (TwoLinkArm._rhs(u1, u2)). */
typedef struct {
    const plant_model *m;
    double u1, u2;
} two_link_rhs_ctx;

/* TwoLinkArm._rhs(u1, u2)(t, x). */
static void two_link_rhs(const void *context, double t, const double *x, double *dx)
{
    const two_link_rhs_ctx *ctx = (const two_link_rhs_ctx *)context;
    const plant_model *p = ctx->m;
    double q1 = x[0], q2 = x[1], dq1 = x[2], dq2 = x[3];
    double m2 = t >= p->t_step ? p->m2b : p->m2a;
    double c2 = cos(q2), s2_ = sin(q2);
    double m11 = p->m1lc1sq_I + m2 * (p->l1sq_lc2sq + 2.0 * p->l1lc2 * c2);
    double m12 = m2 * (p->lc2sq + p->l1lc2 * c2) + p->I2;
    double m22 = m2 * p->lc2sq + p->I2;
    double h = m2 * p->l1lc2 * s2_;
    double g12 = m2 * p->lc2 * p->g * cos(q1 + q2);
    const double *a = p->fr[0], *b = p->fr[1];
    double f1 = a[0] * (tanh(a[1] * dq1) - tanh(a[2] * dq1)) + a[3] * tanh(a[4] * dq1) + a[5] * dq1;
    double f2 = b[0] * (tanh(b[1] * dq2) - tanh(b[2] * dq2)) + b[3] * tanh(b[4] * dq2) + b[5] * dq2;
    double r1 = (ctx->u1 + p->dist[0][0][0] * sin(p->dist[0][0][1] * t) + p->dist[0][1][0] * sin(p->dist[0][1][1] * t)
                 + h * (2.0 * dq1 * dq2 + dq2 * dq2) - (p->m1lc1 + m2 * p->l1) * p->g * cos(q1) - g12 - f1);
    double r2 = ctx->u2 + p->dist[1][0][0] * sin(p->dist[1][0][1] * t) + p->dist[1][1][0] * sin(p->dist[1][1][1] * t)
                - h * dq1 * dq1 - g12 - f2;
    double det = m11 * m22 - m12 * m12;

    dx[0] = dq1;
    dx[1] = dq2;
    dx[2] = (m22 * r1 - m12 * r2) / det;
    dx[3] = (m11 * r2 - m12 * r1) / det;
}

/* TwoLinkArm.saturate: min(max(u, -lim), lim) with Python's comparison order. */
static double two_link_saturate(double u, double lim)
{
    double v = u;
    if (-lim > v) v = -lim;
    if (lim < v) v = lim;
    return v;
}

int plant_model_init(plant_model *m, const double *p, double t0, char *msg, size_t size)
{
    static const int friction[2][6] = {
        {P_FRICTION_STICTION_1, P_FRICTION_STRIBECK_FAST_1, P_FRICTION_STRIBECK_SLOW_1, P_FRICTION_COULOMB_1,
         P_FRICTION_COULOMB_RATE_1, P_FRICTION_VISCOUS_1},
        {P_FRICTION_STICTION_2, P_FRICTION_STRIBECK_FAST_2, P_FRICTION_STRIBECK_SLOW_2, P_FRICTION_COULOMB_2,
         P_FRICTION_COULOMB_RATE_2, P_FRICTION_VISCOUS_2}};
    static const int amplitude[2][2] = {{P_DISTURBANCE_AMPLITUDE_1_1, P_DISTURBANCE_AMPLITUDE_1_2},
                                        {P_DISTURBANCE_AMPLITUDE_2_1, P_DISTURBANCE_AMPLITUDE_2_2}};
    static const int frequency[2][2] = {{P_DISTURBANCE_FREQUENCY_1_1, P_DISTURBANCE_FREQUENCY_1_2},
                                        {P_DISTURBANCE_FREQUENCY_2_1, P_DISTURBANCE_FREQUENCY_2_2}};
    char value[40];
    int i, k;

    /* TwoLinkParams.__post_init__ beyond plant_models.fmi.limits (which already holds every other rule) */
    if (!(p[P_PAYLOAD_STEP_TIME] >= 0)) {
        snprintf(msg, size, "payload_step_time = %s: must be >= 0 (inf: no step)",
                 plant_repr(p[P_PAYLOAD_STEP_TIME], value, sizeof value));
        return 1;
    }
    memset(m, 0, sizeof *m);
    /* TwoLinkArm._rhs: the constants, in the Python's order of operations */
    m->m1lc1sq_I = p[P_M1] * p[P_LC1] * p[P_LC1] + p[P_I1] + p[P_I2];
    m->l1sq_lc2sq = p[P_L1] * p[P_L1] + p[P_LC2] * p[P_LC2];
    m->l1lc2 = p[P_L1] * p[P_LC2];
    m->lc2sq = p[P_LC2] * p[P_LC2];
    m->I2 = p[P_I2];
    m->g = p[P_GRAVITY];
    m->lc2 = p[P_LC2];
    m->m1lc1 = p[P_M1] * p[P_LC1];
    m->l1 = p[P_L1];
    m->t_step = p[P_PAYLOAD_STEP_TIME] - TWO_LINK_EVENT_TIME_TOLERANCE;
    m->m2a = p[P_M2];
    m->m2b = p[P_M2_AFTER_STEP];
    for (i = 0; i < 2; i++) {
        for (k = 0; k < 6; k++) m->fr[i][k] = p[friction[i][k]];
        for (k = 0; k < 2; k++) {
            m->dist[i][k][0] = p[amplitude[i][k]];
            m->dist[i][k][1] = p[frequency[i][k]];
        }
    }
    m->torque_limit[0] = p[P_TORQUE_LIMIT_1];
    m->torque_limit[1] = p[P_TORQUE_LIMIT_2];
    m->max_substep = p[P_MAX_SUBSTEP];
    /* TwoLinkArm.reset(q0, dq0, t0) */
    m->x[0] = p[P_Q0_1];
    m->x[1] = p[P_Q0_2];
    m->x[2] = p[P_DQ0_1];
    m->x[3] = p[P_DQ0_2];
    m->t = t0;
    return 0;
}

void plant_model_publish(const plant_model *m, double *y)
{
    y[Y_Q_1] = m->x[0];
    y[Y_Q_2] = m->x[1];
    y[Y_DQ_1] = m->x[2];
    y[Y_DQ_2] = m->x[3];
}

/* TwoLinkArm.step(tau, dt, tau_ext). */
int plant_model_step(plant_model *m, const double *u, double dt, char *msg, size_t size)
{
    two_link_rhs_ctx ctx;
    double t0 = m->t;
    char a[40], b[40];
    int i;

    m->tau_applied[0] = two_link_saturate(u[U_TAU_1], m->torque_limit[0]);
    m->tau_applied[1] = two_link_saturate(u[U_TAU_2], m->torque_limit[1]);
    ctx.m = m;
    ctx.u1 = m->tau_applied[0] + u[U_TAU_EXT_1];
    ctx.u2 = m->tau_applied[1] + u[U_TAU_EXT_2];
    plant_rk4_integrate(two_link_rhs, &ctx, t0, m->x, TWO_LINK_STATES, dt, m->max_substep);
    m->t = t0 + dt;
    for (i = 0; i < TWO_LINK_STATES; i++) {
        if (!isfinite(m->x[i])) {
            snprintf(msg, size, "TwoLinkArm.step: the state became non-finite between t = %s and %s s",
                     plant_repr(t0, a, sizeof a), plant_repr(m->t, b, sizeof b));
            return 1;
        }
    }
    return 0;
}

/* TwoLinkArm.acceleration_now(tau, tau_ext): ddq at the arm's time and state with the current inputs. */
void plant_model_feedthrough(const plant_model *m, int initialised, const double *u, double *y)
{
    two_link_rhs_ctx ctx;
    double dx[TWO_LINK_STATES];

    if (!initialised) {
        y[Y_DDQ_1] = 0.0;
        y[Y_DDQ_2] = 0.0;
        return;
    }
    ctx.m = m;
    ctx.u1 = two_link_saturate(u[U_TAU_1], m->torque_limit[0]) + u[U_TAU_EXT_1];
    ctx.u2 = two_link_saturate(u[U_TAU_2], m->torque_limit[1]) + u[U_TAU_EXT_2];
    two_link_rhs(&ctx, m->t, m->x, dx);
    y[Y_DDQ_1] = dx[2];
    y[Y_DDQ_2] = dx[3];
}
