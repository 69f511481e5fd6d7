/* arm.c: the arm plant contract over the rigid-body engine (arm_engine.c): the Elfin3 and any URDF arm
 * (plant_models.fmi.arm.ArmSlave's variables).
 *
 *     (M(q) + diag(gear^2 J_rotor)) ddq + C(q, dq) dq + G(q) = sat(tau) - F(dq) + tau_ext
 *
 * For the Elfin3 every operation is that of plant_models.elfin3.Elfin3Arm, so that the native plant agrees
 * with the Python plant to the bit.  A payload point mass at the tool point may step once (the integration
 * is split there); q is reported as the encoders see it when quantise_encoder = 1; the tool point comes from
 * a homogeneous-transform chain.  The drive imperfections (plant_models.drive) follow
 * Elfin3Arm._derivative_drive and its measurement channel (true angle -> noise -> quantisation -> latency).
 * The parameter rules are those of Elfin3Slave._params and Elfin3Params beyond the generic limits.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "plant.h"
#include "plant_rk4.h"

#define N ARM_JOINTS

/* The chain's links with the payload in force (Elfin3Arm._select_payload). */
static void chain_links(const plant_model *m, const double *links[N])
{
    int i;
    for (i = 0; i < N - 1; i++) links[i] = ARM_LINK[i];
    links[N - 1] = m->after ? m->last_after : m->last_before;
}

/* Elfin3Params.payload_mass_at(t) != payload_mass */
static int payload_after_at(const plant_model *m, double t)
{
    return m->has_step && t >= m->step_time - ARM_PAYLOAD_TIME_TOL;
}

/* The held torque of one step and the chain it acts on (Elfin3Arm._tau_total, Elfin3Arm._chain). */
typedef struct {
    const plant_model *m;
    const double *links[N];
    double tau_total[N];
    double applied[N], ext[N];      /* Elfin3Arm._tau_applied, _tau_ext */
    int failed;             /* a pivot was not > 0 (the Python raises ValueError) */
} arm_rhs_ctx;

/* Elfin3Arm._derivative(t, x) */
static void arm_rhs(const void *context, double t, const double *x, double *dx)
{
    arm_rhs_ctx *ctx = (arm_rhs_ctx *)context;
    const plant_model *m = ctx->m;
    static const double zero[N];
    const double *q = x, *dq = x + N;
    double rhs[N], bias[N], rot[N][9], off[N][3], mass[N][N];
    int i;

    (void)t;
    for (i = 0; i < N; i++) {
        const double *f = m->friction[i];
        double v = dq[i];
        rhs[i] = ctx->tau_total[i] - (f[0] * (tanh(f[1] * v) - tanh(f[2] * v)) + f[3] * tanh(f[4] * v) + f[5] * v);
    }
    arm_frames(ARM_ORIGIN, q, rot, off);
    arm_rnea(ctx->links, m->rotor, rot, off, dq, zero, m->gravity, bias);
    for (i = 0; i < N; i++) rhs[i] = rhs[i] - bias[i];
    arm_crba(ctx->links, m->rotor, rot, off, mass);
    if (arm_solve_spd(mass, rhs, dx + N)) ctx->failed = 1;
    for (i = 0; i < N; i++) dx[i] = dq[i];
}

/* Elfin3Arm._derivative_drive(t, x) */
static void arm_rhs_drive(const void *context, double t, const double *x, double *dx)
{
    arm_rhs_ctx *ctx = (arm_rhs_ctx *)context;
    const plant_model *m = ctx->m;
    const plant_drive *d = &m->drive;
    static const double zero[N];
    const double *q = x, *dq = x + N;
    double rhs[N], bias[N], rot[N][9], off[N][3], mass[N][N], ddq[N];
    int i;

    (void)t;
    for (i = 0; i < m->nx; i++) dx[i] = 0.0;
    for (i = 0; i < N; i++)
        rhs[i] = plant_joint_drive(d, i, N, m->motor, m->memory, m->friction[i], m->motor_inertia[i], ctx->applied[i],
                                   ctx->ext[i], x, dx);
    arm_frames(ARM_ORIGIN, q, rot, off);
    arm_rnea(ctx->links, m->rotor, rot, off, dq, zero, m->gravity, bias);
    for (i = 0; i < N; i++) rhs[i] = rhs[i] - bias[i];
    arm_crba(ctx->links, m->rotor, rot, off, mass);
    if (arm_solve_spd(mass, rhs, ddq)) ctx->failed = 1;
    for (i = 0; i < N; i++) {
        dx[i] = dq[i];
        dx[N + i] = ddq[i];
    }
}

/* Elfin3Arm._sensed */
static void sensed(const plant_model *m, double *angle, double *velocity)
{
    int i, motor = m->motor >= 0 && m->drive.encoder_side == 1;
    for (i = 0; i < N; i++) {
        int e = motor && m->drive.elastic[i];
        angle[i] = e ? m->x[m->motor + i] : m->x[i];
        velocity[i] = e ? m->x[m->motor + N + i] : m->x[N + i];
    }
}

int plant_model_init(plant_model *m, const double *p, double t0, char *msg, size_t size)
{
    static const int q0[N] = PLANT_P_Q0, dq0[N] = PLANT_P_DQ0, effort[N] = PLANT_P_EFFORT_LIMIT,
                     rotor[N] = PLANT_P_ROTOR_INERTIA;
    static const int fr[6][N] = {PLANT_P_FRICTION_STICTION, PLANT_P_FRICTION_STRIBECK_FAST,
                                 PLANT_P_FRICTION_STRIBECK_SLOW, PLANT_P_FRICTION_COULOMB,
                                 PLANT_P_FRICTION_COULOMB_RATE, PLANT_P_FRICTION_VISCOUS};
    char a[40], b[40];
    double flag = p[P_QUANTISE_ENCODER];
    int i, k;

    /* Elfin3Slave._params */
    if (!(flag == 0.0 || flag == 1.0)) {
        snprintf(msg, size, "quantise_encoder = %s: must be 0 or 1", plant_repr(flag, a, sizeof a));
        return 1;
    }
    /* Elfin3Params.__post_init__, in its order, beyond plant_models.fmi.limits */
#if ARM_EFFORT_FINITE
    for (i = 0; i < N; i++) {
        if (!isfinite(p[effort[i]])) {
            snprintf(msg, size, "effort_limit[%d] = %s: must be finite", i + 1, plant_repr(p[effort[i]], a, sizeof a));
            return 1;
        }
    }
#endif
    for (i = 0; i < N; i++) {
        double s = p[fr[0][i]], fast = p[fr[1][i]], slow = p[fr[2][i]];
        if (s > 0.0 && fast < slow) {
            snprintf(msg, size, "friction_stribeck_fast[%d] = %s: must be >= friction_stribeck_slow[%d] = %s "
                     "when friction_stiction[%d] > 0 (the break-away hump must add to the Coulomb torque)",
                     i + 1, plant_repr(fast, a, sizeof a), i + 1, plant_repr(slow, b, sizeof b), i + 1);
            return 1;
        }
    }
    if (p[P_PAYLOAD_STEP_TIME] >= 0 && !isfinite(p[P_PAYLOAD_STEP_TIME])) {
        snprintf(msg, size, "payload_step_time = %s: must be finite (a negative value: no step)",
                 plant_repr(p[P_PAYLOAD_STEP_TIME], a, sizeof a));
        return 1;
    }
    memset(m, 0, sizeof *m);
    m->has_step = p[P_PAYLOAD_STEP_TIME] >= 0;
    m->step_time = m->has_step ? p[P_PAYLOAD_STEP_TIME] : 0.0;
    m->quantise = flag == 1.0;
    m->gravity = p[P_GRAVITY];
    m->max_substep = p[P_MAX_SUBSTEP];
    /* Elfin3Arm.__init__ */
    arm_add_point_mass(ARM_LINK[N - 1], p[P_PAYLOAD_MASS], ARM_TOOL, m->last_before);
    if (m->has_step) arm_add_point_mass(ARM_LINK[N - 1], p[P_PAYLOAD_MASS_AFTER], ARM_TOOL, m->last_after);
    for (i = 0; i < N; i++) {
        m->rotor[i] = ARM_GEAR[i] * ARM_GEAR[i] * p[rotor[i]];
        for (k = 0; k < 6; k++) m->friction[i][k] = p[fr[k][i]];
        m->limit[i] = p[effort[i]];
        /* Elfin3Arm.reset(q0, dq0, t0) */
        m->x[i] = p[q0[i]];
        m->x[N + i] = p[dq0[i]];
    }
    m->t = t0;
    m->after = payload_after_at(m, t0);
    {
        static const int noise[N] = PLANT_P_ENCODER_NOISE, ra[N] = PLANT_P_RIPPLE_AMPLITUDE,
                         ro[N] = PLANT_P_RIPPLE_ORDER, rp[N] = PLANT_P_RIPPLE_PHASE, k[N] = PLANT_P_GEAR_STIFFNESS,
                         dmp[N] = PLANT_P_GEAR_DAMPING, fs[N] = PLANT_P_STRIBECK_STATIC,
                         fc[N] = PLANT_P_STRIBECK_COULOMB, vs[N] = PLANT_P_STRIBECK_VELOCITY,
                         s2[N] = PLANT_P_STRIBECK_VISCOUS, eps[N] = PLANT_P_STRIBECK_SMOOTHING,
                         lag[N] = PLANT_P_FRICTION_LAG;
        plant_drive_index ix = {noise, ra, ro, rp, k, dmp, NULL, fs, fc, vs, s2, eps, lag,
                                P_NOISE_SEED, P_MEASUREMENT_LATENCY, P_ENCODER_SIDE, P_FRICTION_LAW};
        plant_drive_init(&m->drive, N, p, &ix);
    }
    /* Elfin3Params.__post_init__: an elastic joint needs a rotor inertia */
    for (i = 0; i < N; i++) {
        if (m->drive.elastic[i] && !(p[rotor[i]] > 0.0)) {
            snprintf(msg, size, "gear_stiffness[%d] = %s: an elastic joint needs rotor_inertia[%d] > 0 (got %s)", i + 1,
                     plant_repr(m->drive.k[i], a, sizeof a), i + 1, plant_repr(p[rotor[i]], b, sizeof b));
            return 1;
        }
    }
    /* Elfin3Arm.__init__: the rotor of an elastic joint leaves M for the motor side */
    for (i = 0; i < N; i++) {
        m->motor_inertia[i] = m->rotor[i];
        if (m->drive.elastic[i]) m->rotor[i] = 0.0;
    }
    m->motor = m->drive.any_elastic ? 2 * N : -1;
    m->memory = m->drive.memory ? (m->drive.any_elastic ? 4 * N : 2 * N) : -1;
    m->nx = m->memory >= 0 ? m->memory + N : m->motor >= 0 ? 4 * N : 2 * N;
    if (m->motor >= 0) {        /* theta0 = q0 + G(q0) / K (Elfin3Arm.gravity_torque) */
        static const double zero[N];
        const double *links[N];
        double rot[N][9], off[N][3], g[N];
        chain_links(m, links);
        arm_frames(ARM_ORIGIN, m->x, rot, off);
        arm_rnea(links, m->rotor, rot, off, zero, zero, m->gravity, g);
        for (i = 0; i < N; i++) {
            m->x[2 * N + i] = m->drive.elastic[i] ? m->x[i] + g[i] / m->drive.k[i] : m->x[i];
            m->x[3 * N + i] = m->x[N + i];
        }
    }
    if (m->memory >= 0)
        for (i = 0; i < N; i++) m->x[m->memory + i] = m->motor < 0 ? m->x[N + i] : m->x[3 * N + i];
    {
        double angle[N], velocity[N];
        sensed(m, angle, velocity);
        plant_channel_reset(&m->channel, &m->drive, angle, velocity, m->quantise ? ARM_RESOLUTION : NULL);
    }
    if (m->drive.any_elastic || m->drive.law == 1) {   /* Elfin3Arm._inverse_mass_diagonal, substep_problem */
        const double *links[N];
        double rot[N][9], off[N][3], mass[N][N], minv[N];
        chain_links(m, links);
        arm_frames(ARM_ORIGIN, m->x, rot, off);
        arm_crba(links, m->rotor, rot, off, mass);
        for (i = 0; i < N; i++) {
            double e[N], col[N];
            int j;
            for (j = 0; j < N; j++) e[j] = j == i ? 1.0 : 0.0;
            arm_solve_spd(mass, e, col);
            minv[i] = col[i];
        }
        if (plant_substep_problem(&m->drive, m->max_substep, minv, m->motor_inertia, msg, size)) return 1;
    }
    return 0;
}

/* Elfin3Slave._publish: q as the encoders report it (Elfin3Arm.measured_q), dq, the tool point. */
void plant_model_publish(const plant_model *m, double *y)
{
    static const int yq[N] = PLANT_Y_Q, ydq[N] = PLANT_Y_DQ, ylink[N] = PLANT_Y_Q_LINK;
    const plant_channel *ch = &m->channel;
    double tool[3];
    int i;

    for (i = 0; i < N; i++) {
        y[yq[i]] = ch->angle[ch->head][i];
        y[ydq[i]] = ch->velocity[ch->head][i];
        y[ylink[i]] = m->x[i];
    }
    arm_tool(ARM_ORIGIN, ARM_TOOL, m->x, tool);
    y[Y_X] = tool[0];
    y[Y_Y] = tool[1];
    y[Y_Z] = tool[2];
}

/* Elfin3Arm.step(tau, dt, tau_ext) */
int plant_model_step(plant_model *m, const double *u, double dt, char *msg, size_t size)
{
    static const int tau[N] = PLANT_U_TAU, tau_ext[N] = PLANT_U_TAU_EXT;
    arm_rhs_ctx ctx;
    plant_rhs rhs = m->drive.dynamics ? arm_rhs_drive : arm_rhs;
    double x[ARM_MAX_STATES], t0 = m->t, t_end = t0 + dt, t_split = m->step_time, total;
    char a[40], b[40], c[40];
    int i, diverged;

    for (i = 0; i < N; i++) {
        double v = u[tau[i]], lim = m->limit[i];
        if (-lim > v) v = -lim;
        if (lim < v) v = lim;
        m->tau_applied[i] = v;
        ctx.tau_total[i] = v + u[tau_ext[i]];
        ctx.applied[i] = v;
        ctx.ext[i] = u[tau_ext[i]];
    }
    ctx.m = m;
    ctx.failed = 0;
    memcpy(x, m->x, sizeof x);
    if (m->has_step && t0 + ARM_PAYLOAD_TIME_TOL < t_split && t_split < t_end - ARM_PAYLOAD_TIME_TOL) {
        chain_links(m, ctx.links);
        plant_rk4_integrate(rhs, &ctx, t0, x, m->nx, t_split - t0, m->max_substep);
        m->after = payload_after_at(m, t_split);
        chain_links(m, ctx.links);
        plant_rk4_integrate(rhs, &ctx, t_split, x, m->nx, t_end - t_split, m->max_substep);
    } else {
        chain_links(m, ctx.links);
        plant_rk4_integrate(rhs, &ctx, t0, x, m->nx, dt, m->max_substep);
    }
    total = 0.0;
    for (i = 0; i < m->nx; i++) total = total + x[i];
    diverged = ctx.failed || !isfinite(total);
    if (diverged) {
        m->after = payload_after_at(m, t0);
        snprintf(msg, size, ARM_CLASS ".step: the state became non-finite between t = %s and %s s; max_substep = %s "
                 "s is too large for this motion (state left at t = %s)", plant_repr(t0, a, sizeof a),
                 plant_repr(t_end, b, sizeof b), plant_repr(m->max_substep, c, sizeof c), a);
        return 1;
    }
    memcpy(m->x, x, sizeof x);
    m->t = t_end;
    m->after = payload_after_at(m, t_end);
    {
        double angle[N], velocity[N];
        sensed(m, angle, velocity);
        plant_channel_sample(&m->channel, &m->drive, angle, velocity, m->quantise ? ARM_RESOLUTION : NULL);
    }
    return 0;
}

void plant_model_feedthrough(const plant_model *m, int initialised, const double *u, double *y)
{
    (void)m;
    (void)initialised;
    (void)u;
    (void)y;
}
