/* two_link.c: the paper's two-link plant (plant_models.two_link.TwoLinkArm's contract) over the rigid-body
 * engine (arm_engine.c).
 *
 *     M(q) ddq + C(q, dq) dq + G(q) + F(dq) = sat(tau) + tau_d(t) + tau_ext
 *
 * The chain is plant_models/data/two_link.urdf (two parallel revolute joints in the base's x-z plane, angles
 * from the horizontal); the links' figures come from the FMU's parameters m1, m2, l1, lc1, lc2, I1, I2:
 * link i has its mass at lc_i along the link (TWO_LINK_ALONG in the engine's frame) and the inertia I_i about
 * its centre of mass, and joint 2 sits at l1 along link 1.  m2 steps to m2_after_step at payload_step_time
 * inside the derivative (the substep stage that starts no earlier than EVENT_TIME_TOLERANCE before it), as
 * TwoLinkArm does; F the Stribeck-Coulomb-viscous friction, tau_d two sines per joint.  The parameter rules
 * are those of plant_models.two_link.TwoLinkParams beyond the generic limits.  The drive imperfections
 * (plant_models.drive) follow TwoLinkArm._rhs_drive and the measurement channel.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "plant.h"
#include "plant_rk4.h"

static const double ALONG[3] = TWO_LINK_ALONG;  /* the links' length direction in their engine frames */
static const double NO_ROTOR[2];
static const double AT_REST[2];

/* A link of mass `mass` with its centre at `lc` along the link and the inertia `inertia` about it (the same
 * about every axis: only the joint axis's enters the planar motion): inertia_about_origin. */
static void planar_link(double mass, double lc, double inertia, double *out)
{
    double cx = lc * ALONG[0], cy = lc * ALONG[1], cz = lc * ALONG[2];
    out[0] = mass;
    out[1] = mass * cx;
    out[2] = mass * cy;
    out[3] = mass * cz;
    out[4] = inertia + mass * (cy * cy + cz * cz);
    out[5] = inertia + mass * (cx * cx + cz * cz);
    out[6] = inertia + mass * (cx * cx + cy * cy);
    out[7] = -mass * cx * cy;
    out[8] = -mass * cx * cz;
    out[9] = -mass * cy * cz;
}

/* The links in force at time t (TwoLinkArm.payload_mass(t)). */
static void chain_at(const plant_model *m, double t, const double *links[2])
{
    const double(*l)[10] = t >= m->t_step ? m->links_after : m->links_before;
    links[0] = l[0];
    links[1] = l[1];
}

/* ddq from the joint torques `torque` (everything but the rigid-body terms) at (t, q, dq). */
static int accelerate(const plant_model *m, double t, const double *q, const double *dq, const double *torque,
                      double *ddq)
{
    const double *links[2];
    double rot[2][9], off[2][3], bias[2], rhs[2], mass[2][2];
    int i;
    chain_at(m, t, links);
    arm_frames((const double(*)[3])m->origin, q, rot, off);
    arm_rnea(links, NO_ROTOR, rot, off, dq, AT_REST, m->gravity, bias);
    for (i = 0; i < 2; i++)
        rhs[i] = torque[i] + m->dist[i][0][0] * sin(m->dist[i][0][1] * t) + m->dist[i][1][0] * sin(m->dist[i][1][1] * t)
                 - bias[i];
    arm_crba(links, NO_ROTOR, rot, off, mass);
    return arm_solve_spd(mass, rhs, ddq);
}

/* The held inputs of one step (TwoLinkArm._rhs(u1, u2); _rhs_drive(u, e)). */
typedef struct {
    const plant_model *m;
    double u[2], e[2];
} two_link_rhs_ctx;

/* TwoLinkArm._rhs(u1, u2)(t, x). */
static void two_link_rhs(const void *context, double t, const double *x, double *dx)
{
    const two_link_rhs_ctx *ctx = (const two_link_rhs_ctx *)context;
    const plant_model *p = ctx->m;
    double torque[2];
    int i;
    for (i = 0; i < 2; i++) {
        const double *f = p->fr[i];
        double v = x[2 + i];
        torque[i] = ctx->u[i] + ctx->e[i] - (f[0] * (tanh(f[1] * v) - tanh(f[2] * v)) + f[3] * tanh(f[4] * v) + f[5] * v);
    }
    dx[0] = x[2];
    dx[1] = x[3];
    accelerate(p, t, x, x + 2, torque, dx + 2);
}

/* TwoLinkArm._rhs_drive(u, e)(t, x) */
static void two_link_rhs_drive(const void *context, double t, const double *x, double *dx)
{
    const two_link_rhs_ctx *ctx = (const two_link_rhs_ctx *)context;
    const plant_model *p = ctx->m;
    const plant_drive *d = &p->drive;
    double torque[2];
    int i;

    for (i = 0; i < p->nx; i++) dx[i] = 0.0;
    dx[0] = x[2];
    dx[1] = x[3];
    for (i = 0; i < 2; i++)
        torque[i] = plant_joint_drive(d, i, 2, p->motor, p->memory, p->fr[i], d->j[i], ctx->u[i], ctx->e[i], x, dx);
    accelerate(p, t, x, x + 2, torque, dx + 2);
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
    /* the chain: joint 2 at l1 along link 1, the links from their figures */
    for (k = 0; k < 3; k++) {
        m->origin[0][k] = ARM_ORIGIN[0][k];
        m->origin[1][k] = p[P_L1] * ALONG[k];
    }
    planar_link(p[P_M1], p[P_LC1], p[P_I1], m->links_before[0]);
    planar_link(p[P_M2], p[P_LC2], p[P_I2], m->links_before[1]);
    memcpy(m->links_after[0], m->links_before[0], sizeof m->links_after[0]);
    planar_link(p[P_M2_AFTER_STEP], p[P_LC2], p[P_I2], m->links_after[1]);
    m->t_step = p[P_PAYLOAD_STEP_TIME] - TWO_LINK_EVENT_TIME_TOLERANCE;
    m->gravity = p[P_GRAVITY];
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
    {
        static const int noise[2] = PLANT_P_ENCODER_NOISE, ra[2] = PLANT_P_RIPPLE_AMPLITUDE,
                         ro[2] = PLANT_P_RIPPLE_ORDER, rp[2] = PLANT_P_RIPPLE_PHASE, kk[2] = PLANT_P_GEAR_STIFFNESS,
                         dmp[2] = PLANT_P_GEAR_DAMPING, jm[2] = PLANT_P_MOTOR_INERTIA, fs[2] = PLANT_P_STRIBECK_STATIC,
                         fc[2] = PLANT_P_STRIBECK_COULOMB, vs[2] = PLANT_P_STRIBECK_VELOCITY,
                         s2[2] = PLANT_P_STRIBECK_VISCOUS, eps[2] = PLANT_P_STRIBECK_SMOOTHING,
                         lag[2] = PLANT_P_FRICTION_LAG;
        plant_drive_index ix = {noise, ra, ro, rp, kk, dmp, jm, fs, fc, vs, s2, eps, lag,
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
    if (m->motor >= 0) {        /* at rest under gravity, with the payload in force at t0: theta0 = q0 + G / K */
        const double *links[2];
        double rot[2][9], off[2][3], g[2];
        chain_at(m, t0, links);
        arm_frames((const double(*)[3])m->origin, m->x, rot, off);
        arm_rnea(links, NO_ROTOR, rot, off, AT_REST, AT_REST, m->gravity, g);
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
        const double *links[2];
        double rot[2][9], off[2][3], mass[2][2], det, minv[2];
        chain_at(m, t0, links);
        arm_frames((const double(*)[3])m->origin, m->x, rot, off);
        arm_crba(links, NO_ROTOR, rot, off, mass);
        det = mass[0][0] * mass[1][1] - mass[0][1] * mass[0][1];
        minv[0] = mass[1][1] / det;
        minv[1] = mass[0][0] / det;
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

/* The held inputs: sat(tau) and tau_ext. */
static void held(const plant_model *m, const double *u, two_link_rhs_ctx *ctx)
{
    ctx->m = m;
    ctx->u[0] = two_link_saturate(u[U_TAU_1], m->torque_limit[0]);
    ctx->u[1] = two_link_saturate(u[U_TAU_2], m->torque_limit[1]);
    ctx->e[0] = u[U_TAU_EXT_1];
    ctx->e[1] = u[U_TAU_EXT_2];
}

/* TwoLinkArm.step(tau, dt, tau_ext). */
int plant_model_step(plant_model *m, const double *u, double dt, char *msg, size_t size)
{
    two_link_rhs_ctx ctx;
    double t0 = m->t;
    char a[40], b[40];
    int i;

    held(m, u, &ctx);
    m->tau_applied[0] = ctx.u[0];
    m->tau_applied[1] = ctx.u[1];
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
    held(m, u, &ctx);
    (m->drive.dynamics ? two_link_rhs_drive : two_link_rhs)(&ctx, m->t, m->x, dx);
    y[Y_DDQ_1] = dx[2];
    y[Y_DDQ_2] = dx[3];
}
