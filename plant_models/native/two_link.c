/* two_link.c: plant_models.two_link.TwoLinkArm in C99, operation for operation.
 *
 *     M(q) ddq + C(q, dq) dq + G(q) + F(dq) = sat(tau) + tau_d(t) + tau_ext
 *
 * with m2 stepping to m2_after_step at payload_step_time (the substep that starts no earlier than
 * EVENT_TIME_TOLERANCE before it), F the Stribeck-Coulomb-viscous friction and tau_d two sines per joint.
 * The parameter rules are those of plant_models.two_link.TwoLinkParams beyond the generic limits.
 * The drive imperfections (plant_models.drive: noise, latency, ripple, elasticity, Stribeck friction with
 * memory) follow TwoLinkArm._rhs_drive and the measurement channel, operation for operation.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "plant.h"
#include "plant_rk4.h"

/* The held inputs of one step (TwoLinkArm._rhs(u1, u2); _rhs_drive(u, e)). */
typedef struct {
    const plant_model *m;
    double u1, u2;
    double u[2], e[2];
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

/* TwoLinkArm._rhs_drive(u, e)(t, x) */
static void two_link_rhs_drive(const void *context, double t, const double *x, double *dx)
{
    const two_link_rhs_ctx *ctx = (const two_link_rhs_ctx *)context;
    const plant_model *p = ctx->m;
    const plant_drive *d = &p->drive;
    double q1 = x[0], q2 = x[1], dq1 = x[2], dq2 = x[3];
    double torque[2], m2, c2, s2_, m11, m12, m22, h, g12, r1, r2, det;
    int i;

    for (i = 0; i < p->nx; i++) dx[i] = 0.0;
    dx[0] = dq1;
    dx[1] = dq2;
    for (i = 0; i < 2; i++) {
        const double *fr = p->fr[i];
        double th, v, fric, drive;
        if (d->elastic[i]) {
            th = x[p->motor + i];
            v = x[p->motor + 2 + i];
        } else {
            th = x[i];
            v = x[2 + i];
        }
        if (d->law == 0) {
            fric = fr[0] * (tanh(fr[1] * v) - tanh(fr[2] * v)) + fr[3] * tanh(fr[4] * v) + fr[5] * v;
        } else {
            double vf = d->lag[i] > 0.0 ? x[p->memory + i] : v;
            fric = plant_stribeck_torque(v, vf, d->fs[i], d->fc[i], d->vs[i], d->sigma2[i], d->eps[i]);
            if (d->lag[i] > 0.0) dx[p->memory + i] = (v - vf) / d->lag[i];
        }
        drive = d->ripple ? ctx->u[i] + d->ripple_a[i] * sin(d->ripple_order[i] * th + d->ripple_phase[i]) : ctx->u[i];
        if (d->elastic[i]) {
            double spring = d->k[i] * (th - x[i]) + d->d[i] * (v - x[2 + i]);
            torque[i] = spring + ctx->e[i];
            dx[p->motor + i] = v;
            dx[p->motor + 2 + i] = (drive - fric - spring) / d->j[i];
        } else {
            torque[i] = drive + ctx->e[i] - fric;
        }
    }
    m2 = t >= p->t_step ? p->m2b : p->m2a;
    c2 = cos(q2);
    s2_ = sin(q2);
    m11 = p->m1lc1sq_I + m2 * (p->l1sq_lc2sq + 2.0 * p->l1lc2 * c2);
    m12 = m2 * (p->lc2sq + p->l1lc2 * c2) + p->I2;
    m22 = m2 * p->lc2sq + p->I2;
    h = m2 * p->l1lc2 * s2_;
    g12 = m2 * p->lc2 * p->g * cos(q1 + q2);
    r1 = (torque[0] + p->dist[0][0][0] * sin(p->dist[0][0][1] * t) + p->dist[0][1][0] * sin(p->dist[0][1][1] * t)
          + h * (2.0 * dq1 * dq2 + dq2 * dq2) - (p->m1lc1 + m2 * p->l1) * p->g * cos(q1) - g12);
    r2 = torque[1] + p->dist[1][0][0] * sin(p->dist[1][0][1] * t) + p->dist[1][1][0] * sin(p->dist[1][1][1] * t)
         - h * dq1 * dq1 - g12;
    det = m11 * m22 - m12 * m12;
    dx[2] = (m22 * r1 - m12 * r2) / det;
    dx[3] = (m11 * r2 - m12 * r1) / det;
}

/* TwoLinkArm._sensed: the angles and velocities at the encoders. */
static void sensed(const plant_model *m, double *angle, double *velocity)
{
    int i, motor = m->motor >= 0 && m->drive.encoder_side == 1;
    for (i = 0; i < 2; i++) {
        int e = motor && m->drive.elastic[i];
        angle[i] = e ? m->x[4 + i] : m->x[i];
        velocity[i] = e ? m->x[6 + i] : m->x[2 + i];
    }
}

/* TwoLinkArm.payload_mass(t) */
static double payload_mass(const plant_model *m, double t)
{
    return t >= m->t_step ? m->m2b : m->m2a;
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
    m->m1 = p[P_M1];
    m->lc1 = p[P_LC1];
    m->l1_ = p[P_L1];
    m->lc2_ = p[P_LC2];
    m->I1 = p[P_I1];
    m->I2_ = p[P_I2];
    {
        static const int noise[2] = PLANT_P_ENCODER_NOISE, ra[2] = PLANT_P_RIPPLE_AMPLITUDE,
                         ro[2] = PLANT_P_RIPPLE_ORDER, rp[2] = PLANT_P_RIPPLE_PHASE, k[2] = PLANT_P_GEAR_STIFFNESS,
                         dmp[2] = PLANT_P_GEAR_DAMPING, jm[2] = PLANT_P_MOTOR_INERTIA, fs[2] = PLANT_P_STRIBECK_STATIC,
                         fc[2] = PLANT_P_STRIBECK_COULOMB, vs[2] = PLANT_P_STRIBECK_VELOCITY,
                         s2[2] = PLANT_P_STRIBECK_VISCOUS, eps[2] = PLANT_P_STRIBECK_SMOOTHING,
                         lag[2] = PLANT_P_FRICTION_LAG;
        plant_drive_index ix = {noise, ra, ro, rp, k, dmp, jm, fs, fc, vs, s2, eps, lag,
                                P_NOISE_SEED, P_MEASUREMENT_LATENCY, P_ENCODER_SIDE, P_FRICTION_LAW};
        plant_drive_init(&m->drive, 2, p, &ix);
    }
    /* TwoLinkParams.__post_init__: an elastic joint needs a motor inertia */
    for (i = 0; i < 2; i++) {
        if (m->drive.elastic[i] && !(m->drive.j[i] > 0.0)) {
            char b[40];
            snprintf(msg, size, "gear_stiffness[%d] = %s: an elastic joint needs motor_inertia[%d] > 0 (got %s)", i + 1,
                     plant_repr(m->drive.k[i], value, sizeof value), i + 1, plant_repr(m->drive.j[i], b, sizeof b));
            return 1;
        }
    }
    m->motor = m->drive.any_elastic ? 4 : -1;
    m->memory = m->drive.memory ? (m->drive.any_elastic ? 8 : 4) : -1;
    m->nx = m->memory >= 0 ? m->memory + 2 : m->motor >= 0 ? 8 : 4;
    /* TwoLinkArm.reset(q0, dq0, t0) */
    m->x[0] = p[P_Q0_1];
    m->x[1] = p[P_Q0_2];
    m->x[2] = p[P_DQ0_1];
    m->x[3] = p[P_DQ0_2];
    m->t = t0;
    if (m->motor >= 0) {        /* TwoLinkArm.gravity_torque(q0, payload_mass(t0)): theta0 = q0 + G / K */
        double m2 = payload_mass(m, t0), c12 = cos(m->x[0] + m->x[1]), g[2];
        g[0] = (m->m1 * m->lc1 + m2 * m->l1_) * m->g * cos(m->x[0]) + m2 * m->lc2_ * m->g * c12;
        g[1] = m2 * m->lc2_ * m->g * c12;
        for (i = 0; i < 2; i++) {
            m->x[4 + i] = m->drive.elastic[i] ? m->x[i] + g[i] / m->drive.k[i] : m->x[i];
            m->x[6 + i] = m->x[2 + i];
        }
    }
    if (m->memory >= 0)
        for (i = 0; i < 2; i++) m->x[m->memory + i] = m->motor < 0 ? m->x[2 + i] : m->x[6 + i];
    {
        double angle[2], velocity[2];
        sensed(m, angle, velocity);
        plant_channel_reset(&m->channel, &m->drive, angle, velocity, NULL);
    }
    if (m->drive.any_elastic || m->drive.law == 1) {   /* TwoLinkArm.__init__: substep_problem at the start pose */
        double m2 = payload_mass(m, t0), c2 = cos(m->x[1]), minv[2], a, b, dd, det;
        b = m2 * (m->lc2_ * m->lc2_ + m->l1_ * m->lc2_ * c2) + m->I2_;
        a = m->m1 * (m->lc1 * m->lc1) + m2 * (m->l1_ * m->l1_ + m->lc2_ * m->lc2_ + 2.0 * m->l1_ * m->lc2_ * c2)
            + m->I1 + m->I2_;
        dd = m2 * (m->lc2_ * m->lc2_) + m->I2_;
        det = a * dd - b * b;
        minv[0] = dd / det;
        minv[1] = a / det;
        if (plant_substep_problem(&m->drive, m->max_substep, minv, m->drive.j, msg, size)) return 1;
    }
    return 0;
}

void plant_model_publish(const plant_model *m, double *y)
{
    const plant_channel *ch = &m->channel;
    y[Y_Q_1] = ch->angle[ch->head][0];
    y[Y_Q_2] = ch->angle[ch->head][1];
    y[Y_DQ_1] = ch->velocity[ch->head][0];
    y[Y_DQ_2] = ch->velocity[ch->head][1];
    y[Y_Q_LINK_1] = m->x[0];
    y[Y_Q_LINK_2] = m->x[1];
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
    ctx.u[0] = m->tau_applied[0];
    ctx.u[1] = m->tau_applied[1];
    ctx.e[0] = u[U_TAU_EXT_1];
    ctx.e[1] = u[U_TAU_EXT_2];
    plant_rk4_integrate(m->drive.dynamics ? two_link_rhs_drive : two_link_rhs, &ctx, t0, m->x, m->nx, dt,
                        m->max_substep);
    m->t = t0 + dt;
    {
        double angle[2], velocity[2];
        sensed(m, angle, velocity);
        plant_channel_sample(&m->channel, &m->drive, angle, velocity, NULL);
    }
    for (i = 0; i < m->nx; i++) {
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
    double dx[TWO_LINK_MAX_STATES];

    if (!initialised) {
        y[Y_DDQ_1] = 0.0;
        y[Y_DDQ_2] = 0.0;
        return;
    }
    ctx.m = m;
    ctx.u1 = two_link_saturate(u[U_TAU_1], m->torque_limit[0]) + u[U_TAU_EXT_1];
    ctx.u2 = two_link_saturate(u[U_TAU_2], m->torque_limit[1]) + u[U_TAU_EXT_2];
    ctx.u[0] = two_link_saturate(u[U_TAU_1], m->torque_limit[0]);
    ctx.u[1] = two_link_saturate(u[U_TAU_2], m->torque_limit[1]);
    ctx.e[0] = u[U_TAU_EXT_1];
    ctx.e[1] = u[U_TAU_EXT_2];
    (m->drive.dynamics ? two_link_rhs_drive : two_link_rhs)(&ctx, m->t, m->x, dx);
    y[Y_DDQ_1] = dx[2];
    y[Y_DDQ_2] = dx[3];
}
