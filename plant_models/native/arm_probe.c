/* arm_probe.c: the rigid-body engine (arm.c) of one arm as a plain shared library, for tests and benchmarks
 * (plant_models.native.probe.EngineProbe loads it with ctypes).  Never part of an FMU.
 *
 * Every function takes the chain's generated links (ARM_LINK_TABLE: no payload) and a rotor term per joint
 * (NULL: none).  Matrices are rows first.  The timers run the engine in C on a batch of states (state s of
 * call i is i mod n_states) and return the mean nanoseconds per call of one timed run, measured with
 * clock_gettime(CLOCK_MONOTONIC); a result of every call is added to *sink so that no call can be dropped. */
#define _POSIX_C_SOURCE 199309L

#include <string.h>
#include <time.h>

#include "plant.h"
#include "plant_rk4.h"

#define N ARM_JOINTS
#define PROBE_API __attribute__((visibility("default")))

static const double NO_ROTOR[N];

static const double *rotor_or_none(const double *rotor)
{
    return rotor ? rotor : NO_ROTOR;
}

PROBE_API int arm_probe_joints(void)
{
    return N;
}

/* The links the engine was generated with, N rows of (m, m c, I_O) as arm.h describes them. */
PROBE_API void arm_probe_links(double *out)
{
    int i;
    for (i = 0; i < N; i++) memcpy(out + 10 * i, ARM_LINK_TABLE[i], 10 * sizeof(double));
}

PROBE_API void arm_probe_mass_matrix(const double *rotor, const double *q, double *mass)
{
    arm_mass_matrix(ARM_LINK_TABLE, rotor_or_none(rotor), q, (double (*)[N])mass);
}

/* (M + diag(rotor)) ddq + C dq + G */
PROBE_API void arm_probe_rnea(const double *rotor, const double *q, const double *dq, const double *ddq,
                              double gravity, double *tau)
{
    arm_bias(ARM_LINK_TABLE, rotor_or_none(rotor), q, dq, ddq, gravity, tau);
}

/* ddq of (M + diag(rotor)) ddq + C dq + G = tau; returns 1 when M is not positive definite */
PROBE_API int arm_probe_forward_dynamics(const double *rotor, const double *q, const double *dq, const double *tau,
                                         double gravity, double *ddq)
{
    return arm_forward_dynamics(ARM_LINK_TABLE, rotor_or_none(rotor), q, dq, tau, gravity, ddq);
}

PROBE_API void arm_probe_tool_position(const double *q, double *p)
{
    arm_tool_position(q, p);
}

/* One classical RK4 step on x = (q, dq) with tau held, by the framework's integrator (plant_rk4.c) */
typedef struct {
    const double *rotor, *tau;
    double gravity;
    int failed;
} probe_rhs_ctx;

static void probe_rhs(const void *context, double t, const double *x, double *dx)
{
    probe_rhs_ctx *ctx = (probe_rhs_ctx *)context;
    (void)t;
    if (arm_forward_dynamics(ARM_LINK_TABLE, ctx->rotor, x, x + N, ctx->tau, ctx->gravity, dx + N))
        ctx->failed = 1;
    memcpy(dx, x + N, N * sizeof(double));
}

/* x = (q, dq) in place; returns 1 when a mass matrix was not positive definite on the way */
PROBE_API int arm_probe_rk4_step(const double *rotor, double *x, const double *tau, double gravity, double h)
{
    probe_rhs_ctx ctx;
    ctx.rotor = rotor_or_none(rotor);
    ctx.tau = tau;
    ctx.gravity = gravity;
    ctx.failed = 0;
    plant_rk4_step(probe_rhs, &ctx, 0.0, x, 2 * N, h);
    return ctx.failed;
}

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

/* ns per arm_forward_dynamics call over n_calls calls on the states (q, dq, tau: n_states rows of N) */
PROBE_API double arm_probe_time_fd(long n_calls, int n_states, const double *q, const double *dq, const double *tau,
                                   const double *rotor, double gravity, double *sink)
{
    const double *r = rotor_or_none(rotor);
    double ddq[N], acc = 0.0, t0, t1;
    long i;
    int s = 0;

    t0 = now_ns();
    for (i = 0; i < n_calls; i++) {
        arm_forward_dynamics(ARM_LINK_TABLE, r, q + N * s, dq + N * s, tau + N * s, gravity, ddq);
        acc += ddq[0];
        if (++s == n_states) s = 0;
    }
    t1 = now_ns();
    *sink += acc;
    return (t1 - t0) / (double)(n_calls > 0 ? n_calls : 1);
}

/* ns per RK4 step of size h (4 forward dynamics, tau held) from each state, as arm_probe_rk4_step */
PROBE_API double arm_probe_time_rk4(long n_calls, int n_states, const double *q, const double *dq, const double *tau,
                                    const double *rotor, double gravity, double h, double *sink)
{
    probe_rhs_ctx ctx;
    double x[2 * N], acc = 0.0, t0, t1;
    long i;
    int s = 0;

    ctx.rotor = rotor_or_none(rotor);
    ctx.gravity = gravity;
    ctx.failed = 0;
    t0 = now_ns();
    for (i = 0; i < n_calls; i++) {
        memcpy(x, q + N * s, N * sizeof(double));
        memcpy(x + N, dq + N * s, N * sizeof(double));
        ctx.tau = tau + N * s;
        plant_rk4_step(probe_rhs, &ctx, 0.0, x, 2 * N, h);
        acc += x[0] + x[N];
        if (++s == n_states) s = 0;
    }
    t1 = now_ns();
    *sink += acc;
    return (t1 - t0) / (double)(n_calls > 0 ? n_calls : 1);
}

/* ns per arm_mass_matrix call (CRBA) */
PROBE_API double arm_probe_time_mass_matrix(long n_calls, int n_states, const double *q, const double *rotor,
                                            double *sink)
{
    const double *r = rotor_or_none(rotor);
    double mass[N][N], acc = 0.0, t0, t1;
    long i;
    int s = 0;

    t0 = now_ns();
    for (i = 0; i < n_calls; i++) {
        arm_mass_matrix(ARM_LINK_TABLE, r, q + N * s, mass);
        acc += mass[0][N - 1];
        if (++s == n_states) s = 0;
    }
    t1 = now_ns();
    *sink += acc;
    return (t1 - t0) / (double)(n_calls > 0 ? n_calls : 1);
}

/* ns per arm_bias call with an acceleration (RNEA) */
PROBE_API double arm_probe_time_rnea(long n_calls, int n_states, const double *q, const double *dq,
                                     const double *ddq, const double *rotor, double gravity, double *sink)
{
    const double *r = rotor_or_none(rotor);
    double tau[N], acc = 0.0, t0, t1;
    long i;
    int s = 0;

    t0 = now_ns();
    for (i = 0; i < n_calls; i++) {
        arm_bias(ARM_LINK_TABLE, r, q + N * s, dq + N * s, ddq + N * s, gravity, tau);
        acc += tau[0];
        if (++s == n_states) s = 0;
    }
    t1 = now_ns();
    *sink += acc;
    return (t1 - t0) / (double)(n_calls > 0 ? n_calls : 1);
}
