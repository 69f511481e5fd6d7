/* pcvg_core.c: the C99 mirror of the Python core (pcvg_fmu.core), see pcvg_core.h.
 *
 * Every expression below is evaluated in exactly the order and association of the Python line it mirrors
 * (named in the comment above it): Python's `a * b * c` is `(a * b) * c`, `-k1 * z * r` is `((-k1) * z) * r`,
 * `e * dmu / mu` is `(e * dmu) / mu`.  The functions of libm (exp, log, tanh, sqrt, fabs) are the ones
 * CPython's math module calls, so with -ffp-contract=off and without -ffast-math the results are bitwise
 * those of Python.  Do not "simplify" an expression here (x - 0.0, b0 * 0.0, ...): signed zeros and NaN make
 * such rewrites inexact, and the compiler, without -ffast-math, will not do them either.
 *
 * The controller is one block: a small fixed header (no pointers) and a flexible array of doubles whose
 * parts sit at offsets computed from the kind and n:
 *
 *   [0, np)                   the flat parameter vector, as given to pcvg_core_init
 *   [np, np + NSIG n)         the signals, signal s of joint i at np + s n + i
 *   [np + NSIG n, ...)        the state the next step needs:
 *       PPC-VGFESO: x1, x2, x3, omega (observer), r1, r2 (tracking differentiator),
 *                   sigma0 (the start offsets)                                          7 n
 *       PPC-VGFESO-AS: the same, then chi1, chi2 (auxiliary system)                     9 n
 *       ADRC:       x1, x2, x3, omega (observer)                                        4 n
 *       PID:        e_prev, integral, de_prev                                           3 n
 *     then, every kind, the torques in flight under loop_delay d (Controller.pending, oldest first):
 *       pending[j] of joint i at the state array (base + j), j < PCVG_MAX_LOOP_DELAY      8 n
 *
 * so memcpy of pcvg_core_bytes(c) bytes copies the whole controller.
 *
 * Public functions carry PCVG_CORE_API, empty by default (the FMUs compile with -fvisibility=hidden, so the
 * core stays private to each FMU); a test build defines it as __attribute__((visibility("default"))).
 */
#include "pcvg_core.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef PCVG_CORE_API
#define PCVG_CORE_API
#endif

/* pcvg_fmu.core.performance.FUNNEL_MARGIN */
#define PCVG_FUNNEL_MARGIN 1e-3
/* pcvg_fmu.core.params.START_MARGIN, START_PEAK */
#define PCVG_START_MARGIN 0.95
#define PCVG_START_PEAK 5.773502691896258

struct pcvg_core {
    int kind;           /* enum pcvg_kind */
    int n;              /* joints */
    int td_started;     /* TrackingDifferentiator.started (PPC-VGFESO) */
    int obs_started;    /* ExtendedStateObserver.started (PPC-VGFESO, ADRC) */
    int pid_started;    /* PID.started */
    int start_taken;    /* PPCVGFESO.start is not None (PPC-VGFESO family) */
    double start_t0;    /* PPCVGFESO.start[0]: the law's first sample time */
    double start_T;     /* PPCVGFESO.start[1]: the start-up time T */
    size_t bytes;       /* pcvg_core_size(kind, n) */
    size_t np;          /* pcvg_param_count(kind, n): the signals start at d + np */
    size_t state_off;   /* np + PCVG_NSIGNALS n: the state starts at d + state_off */
    double d[];         /* parameters, signals, state: see the top of this file */
};

/* ------------------------------------------------------------------------------------------- names */
static const char *const PPC_FIELDS[PPC_NFIELDS] = {
    "mu0", "mu_inf", "l", "rho1", "rho2", "k1", "k2", "omegaT", "b0", "R", "omega0", "tL", "torque_limit"};
static const char *const PPC_AS_FIELDS[PPC_AS_NFIELDS] = {
    "mu0", "mu_inf", "l", "rho1", "rho2", "k1", "k2", "omegaT", "b0", "R", "omega0", "tL", "torque_limit", "aux_c1",
    "aux_c2"};
static const char *const ADRC_FIELDS[ADRC_NFIELDS] = {
    "kp", "kv", "b0", "omegaT", "omega0", "tL", "torque_limit"};
static const char *const PID_FIELDS[PID_NFIELDS] = {
    "kp", "ki", "kd", "derivative_filter", "torque_limit"};
static const char *const SIGNAL_NAMES[PCVG_NSIGNALS] = {
    "tau", "tau_command", "saturated", "x1_hat", "x2_hat", "x3_hat", "e", "e_upper", "e_lower", "z", "r",
    "alpha1", "alpha1_dot", "omega", "inside", "integral", "de", "relaxation", "e_upper_relaxed", "e_lower_relaxed",
    "inside_relaxed", "start_offset"};

/* The PPC-VGFESO family: PPC-VGFESO and PPC-VGFESO-AS (friction rows, zr_weight, the TD). */
static int is_ppc(int kind) { return kind == PCVG_PPC_VGFESO || kind == PCVG_PPC_VGFESO_AS; }

/* State arrays of a kind before its pending torques. */
static int state_base(int kind)
{
    switch (kind) {
    case PCVG_PPC_VGFESO: return 7;
    case PCVG_PPC_VGFESO_AS: return 9;
    case PCVG_ADRC: return 4;
    case PCVG_PID: return 3;
    default: return -1;
    }
}

static int state_per_joint(int kind)
{
    int b = state_base(kind);
    return b < 0 ? -1 : b + PCVG_MAX_LOOP_DELAY;
}

PCVG_CORE_API int pcvg_field_count(int kind)
{
    switch (kind) {
    case PCVG_PPC_VGFESO: return PPC_NFIELDS;
    case PCVG_PPC_VGFESO_AS: return PPC_AS_NFIELDS;
    case PCVG_ADRC: return ADRC_NFIELDS;
    case PCVG_PID: return PID_NFIELDS;
    default: return -1;
    }
}

PCVG_CORE_API const char *pcvg_field_name(int kind, int field)
{
    if (field < 0 || field >= pcvg_field_count(kind))
        return NULL;
    switch (kind) {
    case PCVG_PPC_VGFESO: return PPC_FIELDS[field];
    case PCVG_PPC_VGFESO_AS: return PPC_AS_FIELDS[field];
    case PCVG_ADRC: return ADRC_FIELDS[field];
    default: return PID_FIELDS[field];
    }
}

PCVG_CORE_API int pcvg_param_count(int kind, int n)
{
    int nf = pcvg_field_count(kind);
    if (nf < 0 || n < 1)
        return -1;
    /* sample_period, observer_start (not PID), loop_delay, zr_weight and the three start parameters (PPC-VGFESO
     * family) */
    return nf * n + (is_ppc(kind) ? 6 * n : 0) + 1 + (kind == PCVG_PID ? 0 : 1) + 1 + (is_ppc(kind) ? 4 : 0);
}

PCVG_CORE_API const char *pcvg_signal_name(int signal)
{
    return signal >= 0 && signal < PCVG_NSIGNALS ? SIGNAL_NAMES[signal] : NULL;
}

static size_t doubles_of(int kind, int n)
{
    return (size_t)pcvg_param_count(kind, n) + (size_t)PCVG_NSIGNALS * (size_t)n
           + (size_t)state_per_joint(kind) * (size_t)n;
}

PCVG_CORE_API size_t pcvg_core_size(int kind, int n)
{
    size_t bytes;
    if (pcvg_param_count(kind, n) < 0)
        return 0;
    bytes = offsetof(struct pcvg_core, d) + doubles_of(kind, n) * sizeof(double);
    return bytes < sizeof(struct pcvg_core) ? sizeof(struct pcvg_core) : bytes;
}

/* ------------------------------------------------------------------------------ block layout */
/* Parameter field f of joint i: par[f * n + i]. */
#define PAR(c, f, i) ((c)->d[(size_t)(f) * (size_t)(c)->n + (size_t)(i)])

static double *par_base(pcvg_core *c) { return c->d; }

static size_t sig_offset(const pcvg_core *c, int s)
{
    return c->np + (size_t)s * (size_t)c->n;
}

static double *sig(pcvg_core *c, int s) { return c->d + sig_offset(c, s); }

/* State array k (0-based, see the top of the file). */
static double *state(pcvg_core *c, int k)
{
    return c->d + c->state_off + (size_t)k * (size_t)c->n;
}

enum { ST_X1 = 0, ST_X2 = 1, ST_X3 = 2, ST_OMEGA = 3, ST_R1 = 4, ST_R2 = 5 };     /* PPC-VGFESO, ADRC */
enum { ST_SIGMA0 = 6 };                                                          /* PPC-VGFESO family */
enum { ST_CHI1 = 7, ST_CHI2 = 8 };                                                /* PPC-VGFESO-AS */
enum { ST_E_PREV = 0, ST_INTEGRAL = 1, ST_DE_PREV = 2 };                          /* PID */

/* sample_period, then (not PID) observer_start, then loop_delay, then (PPC-VGFESO family) zr_weight, after
 * the per-joint fields and friction rows. */
static size_t scalar_offset(const pcvg_core *c)
{
    return (size_t)pcvg_field_count(c->kind) * (size_t)c->n + (is_ppc(c->kind) ? 6u * (size_t)c->n : 0u);
}

static double observer_start_of(const pcvg_core *c)
{
    return c->kind == PCVG_PID ? 0.0 : c->d[scalar_offset(c) + 1];
}

/* ExtendedStateObserver.start: at the first sample, x1_hat = q if observer_start is 1 (measured). */
static void start_observer(pcvg_core *c, const double *q)
{
    int i;
    if (c->obs_started)
        return;
    if (observer_start_of(c) != 0.0)
        for (i = 0; i < c->n; i++)
            state(c, ST_X1)[i] = q[i];
    c->obs_started = 1;
}

static double sample_period_of(const pcvg_core *c)
{
    return c->d[scalar_offset(c)];
}

static int loop_delay_of(const pcvg_core *c)
{
    return (int)c->d[scalar_offset(c) + (c->kind == PCVG_PID ? 1 : 2)];
}

static double zr_weight_of(const pcvg_core *c)
{
    return c->d[scalar_offset(c) + 3];
}

/* start_mode, start_torque_share, start_time_min (PPC-VGFESO family) */
static double start_mode_of(const pcvg_core *c) { return c->d[scalar_offset(c) + 4]; }
static double start_share_of(const pcvg_core *c) { return c->d[scalar_offset(c) + 5]; }
static double start_time_min_of(const pcvg_core *c) { return c->d[scalar_offset(c) + 6]; }

/* Controller.pending[j] (n values), j < loop_delay. */
static double *pending(pcvg_core *c, int j)
{
    return state(c, state_base(c->kind) + j);
}

/* Controller._in_flight: drop pending[0], append tau. */
static void in_flight(pcvg_core *c, const double *tau)
{
    int d = loop_delay_of(c), j, i;
    for (j = 0; j + 1 < d; j++)
        memcpy(pending(c, j), pending(c, j + 1), (size_t)c->n * sizeof(double));
    if (d > 0)
        for (i = 0; i < c->n; i++)
            pending(c, d - 1)[i] = tau[i];
}

/* pcvg_fmu.core.controllers.base.predicted_reference */
static void predicted_reference(double q_ref, double dq_ref, double ddq_ref, double horizon, double *qr,
                                double *dqr)
{
    *qr = (q_ref + (horizon * dq_ref)) + (((0.5 * horizon) * horizon) * ddq_ref);
    *dqr = dq_ref + (horizon * ddq_ref);
}

/* Friction parameter g(k+1) of joint i (PPC-VGFESO family). */
static const double *friction_row(pcvg_core *c, int i)
{
    return c->d + (size_t)pcvg_field_count(c->kind) * (size_t)c->n + 6u * (size_t)i;
}

/* ------------------------------------------------------------------------------ kernels */
/* pcvg_fmu.core.controllers.base.clip */
static double clip(double u, double limit)
{
    return u > limit ? limit : (u < -limit ? -limit : u);
}

/* pcvg_fmu.core.observer.bandwidth */
static double bandwidth(double t, double w0, double wT, double tL)
{
    double s;
    if (t >= tL)
        return wT;
    s = t / tL;
    return w0 + (((wT - w0) * s) * s) * s;
}

/* pcvg_fmu.core.observer.friction_and_slope (with a row; a row of zeros gives 0, 0 for finite v, as None) */
static void friction_and_slope(double v, const double *g, double *fr, double *dfr)
{
    double g1 = g[0], g2 = g[1], g3 = g[2], g4 = g[3], g5 = g[4], g6 = g[5];
    double t2 = tanh(g2 * v), t3 = tanh(g3 * v), t5 = tanh(g5 * v);
    *fr = ((g1 * (t2 - t3)) + (g4 * t5)) + (g6 * v);
    *dfr = ((g1 * ((g2 * (1.0 - (t2 * t2))) - (g3 * (1.0 - (t3 * t3))))) + ((g4 * g5) * (1.0 - (t5 * t5)))) + g6;
}

/* pcvg_fmu.core.observer.eso_kernel: advances x1, x2, x3 in place. */
static void eso_kernel(double *x1, double *x2, double *x3, double y, double u, double w, double b0, double fr,
                       double dfr, double ts)
{
    double e = y - *x1;
    double stiff = b0 * dfr;
    double gain = stiff > 0.0 ? ts / (1.0 + (ts * stiff)) : ts;
    double n1 = *x1 + (ts * (*x2 + ((3.0 * w) * e)));
    double n2 = *x2 + (gain * ((((*x3 + (((3.0 * w) * w) * e)) - (b0 * fr)) + (b0 * u))));
    double n3 = *x3 + (ts * (((w * w) * w) * e));
    *x1 = n1;
    *x2 = n2;
    *x3 = n3;
}

/* pcvg_fmu.core.differentiator.fhan */
static double fhan(double x1, double x2, double R, double h)
{
    double d = R * h;
    double d0 = h * d;
    double y = x1 + (h * x2);
    double ay = fabs(y);
    double a;
    if (ay > d0)
        a = x2 + ((0.5 * (sqrt((d * d) + ((8.0 * R) * ay)) - d)) * (y > 0 ? 1.0 : -1.0));
    else
        a = x2 + (y / h);
    if (fabs(a) > d)
        return a > 0 ? -R : R;
    return ((-R) * a) / d;
}

/* pcvg_fmu.core.performance.transform_scalar; Python's max(lam, lo) keeps lam unless lo > lam, and
 * min(lam, hi) keeps lam unless hi < lam (so a NaN lam stays NaN). */
static void transform_scalar(double e, double mu, double rho1, double rho2, double *z, double *r, int *inside)
{
    double lam = e / mu, a, b;
    *inside = (-rho1 < lam) && (lam < rho2);
    if (!*inside) {
        double margin = PCVG_FUNNEL_MARGIN * (rho1 + rho2);
        double lo = (-rho1) + margin, hi = rho2 - margin;
        if (lo > lam)
            lam = lo;
        if (hi < lam)
            lam = hi;
    }
    a = lam + rho1;
    b = rho2 - lam;
    *z = 0.5 * log(a / b);
    *r = (0.5 / mu) * ((1.0 / a) + (1.0 / b));
}

/* ------------------------------------------------------------------------------ check, init, reset */
/* A double as Python's repr writes it: the shortest digits that read back, fixed notation for decimal
 * exponents -4..15 (with ".0" if integral), otherwise d.ddde+XX. */
PCVG_CORE_API void pcvg_repr(double v, char *out, size_t len)
{
    char buf[40], digits[20];
    int p, nd = 0, exp10, neg, k;
    size_t pos = 0;
    const char *s;

    if (len == 0)
        return;
    if (isnan(v)) { snprintf(out, len, "%s", "nan"); return; }
    if (isinf(v)) { snprintf(out, len, "%s", v > 0 ? "inf" : "-inf"); return; }
    if (v == 0.0) { snprintf(out, len, "%s", signbit(v) ? "-0.0" : "0.0"); return; }
    for (p = 1; p <= 17; p++) {
        snprintf(buf, sizeof buf, "%.*e", p - 1, v);
        if (strtod(buf, NULL) == v)
            break;
    }
    /* buf: [-]d[<point>ddd]e<sign>dd..., the point being whatever the locale writes */
    s = buf;
    neg = *s == '-';
    if (neg)
        s++;
    for (; *s && *s != 'e' && *s != 'E'; s++)
        if (*s >= '0' && *s <= '9' && nd < (int)sizeof digits - 1)
            digits[nd++] = *s;
    exp10 = *s ? atoi(s + 1) : 0;
    while (nd > 1 && digits[nd - 1] == '0')
        nd--;
    digits[nd] = '\0';

#define PUT(ch) do { if (pos + 1 < len) out[pos++] = (ch); } while (0)
    if (neg)
        PUT('-');
    if (exp10 >= -4 && exp10 < 16) {
        if (exp10 < 0) {
            PUT('0'); PUT('.');
            for (k = 0; k < -exp10 - 1; k++) PUT('0');
            for (k = 0; k < nd; k++) PUT(digits[k]);
        } else {
            for (k = 0; k <= exp10; k++) PUT(k < nd ? digits[k] : '0');
            PUT('.');
            if (nd > exp10 + 1)
                for (k = exp10 + 1; k < nd; k++) PUT(digits[k]);
            else
                PUT('0');
        }
    } else {
        char ebuf[16];
        PUT(digits[0]);
        if (nd > 1) {
            PUT('.');
            for (k = 1; k < nd; k++) PUT(digits[k]);
        }
        snprintf(ebuf, sizeof ebuf, "e%c%02d", exp10 < 0 ? '-' : '+', exp10 < 0 ? -exp10 : exp10);
        for (k = 0; ebuf[k]; k++) PUT(ebuf[k]);
    }
#undef PUT
    out[pos] = '\0';
}

static int fail(char *msg, size_t len, const char *name, int i, double v, const char *rule, const char *other,
                double ov, const char *tail)
{
    char vs[40], os[40];
    if (msg == NULL || len == 0)
        return 1;
    pcvg_repr(v, vs, sizeof vs);
    if (other != NULL) {
        pcvg_repr(ov, os, sizeof os);
        snprintf(msg, len, "%s[%d] = %s: %s %s[%d] = %s%s", name, i + 1, vs, rule, other, i + 1, os, tail);
    } else {
        snprintf(msg, len, "%s[%d] = %s: %s", name, i + 1, vs, rule);
    }
    return 1;
}

/* _JointParams._normalise: loop_delay a whole number 0..PCVG_MAX_LOOP_DELAY (the range is the range table's). */
static int check_loop_delay(int kind, int n, const double *par, char *msg, size_t len)
{
    size_t off = (size_t)pcvg_field_count(kind) * (size_t)n + (is_ppc(kind) ? 6u * (size_t)n : 0u);
    double d = par[off + (kind == PCVG_PID ? 1 : 2)];
    if (!(d == floor(d) && d >= 0.0 && d <= (double)PCVG_MAX_LOOP_DELAY)) {
        char vs[40];
        pcvg_repr(d, vs, sizeof vs);
        if (msg != NULL && len > 0)
            snprintf(msg, len, "loop_delay = %s: must be a whole number of communication steps, 0 to %d", vs,
                     PCVG_MAX_LOOP_DELAY);
        return 1;
    }
    return 0;
}

/* The rules of PPCParams / ADRCParams / ObserverParams.__post_init__ that are not ranges, in Python's order. */
PCVG_CORE_API int pcvg_core_check(int kind, int n, const double *par, char *msg, size_t len)
{
    int i, f_b0, f_wT, f_w0;
    if (msg != NULL && len > 0)
        msg[0] = '\0';
    if (pcvg_param_count(kind, n) < 0) {
        if (msg != NULL && len > 0)
            snprintf(msg, len, "unknown controller kind %d or joint count %d", kind, n);
        return 1;
    }
    if (kind == PCVG_PID)
        return check_loop_delay(kind, n, par, msg, len);
    if (is_ppc(kind)) {
        for (i = 0; i < n; i++) {
            double m0 = par[PPC_MU0 * n + i], mi = par[PPC_MU_INF * n + i];
            if (!(mi < m0))
                return fail(msg, len, "mu_inf", i, mi, "must be <", "mu0", m0, " (eq. 5: mu0 > mu_inf > 0)");
        }
        f_b0 = PPC_B0; f_wT = PPC_OMEGAT; f_w0 = PPC_OMEGA0;
    } else {
        f_b0 = ADRC_B0; f_wT = ADRC_OMEGAT; f_w0 = ADRC_OMEGA0;
    }
    for (i = 0; i < n; i++) {
        double b0 = par[f_b0 * n + i];
        if (!(b0 != 0))
            return fail(msg, len, "b0", i, b0, "must be nonzero (it divides the control law)", NULL, 0.0, "");
    }
    for (i = 0; i < n; i++) {
        double w0 = par[f_w0 * n + i], wt = par[f_wT * n + i];
        if (wt < w0)
            return fail(msg, len, "omegaT", i, wt, "must be >=", "omega0", w0, "");
        if (wt <= 0)
            return fail(msg, len, "omegaT", i, wt, "must be > 0", NULL, 0.0, "");
    }
    {
        int nf = pcvg_field_count(kind);
        double start = par[(size_t)nf * n + (is_ppc(kind) ? 6 * n : 0) + 1];
        if (!(start == 0.0 || start == 1.0)) {
            char vs[40];
            pcvg_repr(start, vs, sizeof vs);
            if (msg != NULL && len > 0)
                snprintf(msg, len, "observer_start = %s: must be 0 ('zero': x1_hat(0) = 0, the paper's start) or 1 "
                         "('measured': x1_hat(0) = q(0))", vs);
            return 1;
        }
    }
    if (check_loop_delay(kind, n, par, msg, len))
        return 1;
    if (is_ppc(kind)) {
        int nf = pcvg_field_count(kind);
        double mode = par[(size_t)nf * n + 6 * n + 4];
        if (!(mode == 0.0 || mode == 1.0)) {
            char vs[40];
            pcvg_repr(mode, vs, sizeof vs);
            if (msg != NULL && len > 0)
                snprintf(msg, len, "start_mode = %s: must be 0 (the paper's start: no shift whatever e(0)) or 1 "
                         "(a start outside the funnel shifts it smoothly)", vs);
            return 1;
        }
    }
    return 0;
}

PCVG_CORE_API int pcvg_core_init(pcvg_core *c, int kind, int n, const double *par)
{
    int np = pcvg_param_count(kind, n);
    if (c == NULL || par == NULL || np < 0)
        return -1;
    c->kind = kind;
    c->n = n;
    c->bytes = pcvg_core_size(kind, n);
    c->np = (size_t)np;
    c->state_off = (size_t)np + (size_t)PCVG_NSIGNALS * (size_t)n;
    memcpy(par_base(c), par, (size_t)np * sizeof(double));
    pcvg_core_reset(c);
    return 0;
}

PCVG_CORE_API void pcvg_core_reset(pcvg_core *c)
{
    int n = c->n, i;
    size_t k, end = c->state_off + (size_t)state_per_joint(c->kind) * (size_t)n;
    /* signals and state all to zero (Controller.reset, ExtendedStateObserver.reset, ...) */
    for (k = c->np; k < end; k++)
        c->d[k] = 0.0;
    c->td_started = 0;
    c->obs_started = 0;
    c->pid_started = 0;
    c->start_taken = 0;
    c->start_t0 = 0.0;
    c->start_T = 0.0;
    if (is_ppc(c->kind)) {
        double *up = sig(c, PCVG_SIG_E_UPPER), *lo = sig(c, PCVG_SIG_E_LOWER), *om = state(c, ST_OMEGA);
        double *upr = sig(c, PCVG_SIG_E_UPPER_RELAXED), *lor = sig(c, PCVG_SIG_E_LOWER_RELAXED);
        for (i = 0; i < n; i++) {
            /* what the Python FMU outputs before its first sample (slaves/controller.py) */
            up[i] = PAR(c, PPC_RHO2, i) * PAR(c, PPC_MU0, i);
            lo[i] = (-PAR(c, PPC_RHO1, i)) * PAR(c, PPC_MU0, i);
            if (c->kind == PCVG_PPC_VGFESO_AS) {
                upr[i] = up[i];
                lor[i] = lo[i];
            }
            om[i] = bandwidth(0.0, PAR(c, PPC_OMEGA0, i), PAR(c, PPC_OMEGAT, i), PAR(c, PPC_TL, i));
        }
    } else if (c->kind == PCVG_ADRC) {
        double *om = state(c, ST_OMEGA);
        for (i = 0; i < n; i++)
            om[i] = bandwidth(0.0, PAR(c, ADRC_OMEGA0, i), PAR(c, ADRC_OMEGAT, i), PAR(c, ADRC_TL, i));
    }
}

/* ------------------------------------------------------------------------------ the three laws */
/* pcvg_fmu.core.differentiator.TrackingDifferentiator.update(alpha) over all joints (PPC-VGFESO: h0 = Ts,
 * init_on_first); a1dot gets r2. */
static void td_update(pcvg_core *c, const double *alpha, double *a1dot)
{
    int n = c->n, i;
    double ts = sample_period_of(c);
    double *r1 = state(c, ST_R1), *r2 = state(c, ST_R2);
    if (!c->td_started) {
        for (i = 0; i < n; i++)
            r1[i] = alpha[i];
        c->td_started = 1;
    }
    for (i = 0; i < n; i++) {
        double a = r1[i], b = r2[i];
        r1[i] = a + (ts * b);
        r2[i] = b + (ts * fhan(a - alpha[i], b, PAR(c, PPC_R, i), ts));
        a1dot[i] = r2[i];
    }
}

/* The auxiliary system's state chi1 or chi2 of joint i (PPC-VGFESO-AS), or 0 (PPC-VGFESO: never advanced). */
static double chi_of(pcvg_core *c, int k, int i)
{
    return c->kind == PCVG_PPC_VGFESO_AS ? state(c, k)[i] : 0.0;
}

/* Rate aux_c1 (f = PPC_AUX_C1) or aux_c2 of joint i (PPC-VGFESO-AS), or 0. */
static double aux_rate(pcvg_core *c, int f, int i)
{
    return c->kind == PCVG_PPC_VGFESO_AS ? PAR(c, f, i) : 0.0;
}

/* pcvg_fmu.core.controllers.ppc_vgfeso.PPCVGFESO._relax (PPC-VGFESO-AS): the signals of joint i, then the
 * auxiliary system over one sample; e and mu are the law's (the prediction's under loop_delay). */
static void relax(pcvg_core *c, int i, double e, double mu, double tau, double u, int shifted, double sg)
{
    double ts = sample_period_of(c);
    double rho1 = PAR(c, PPC_RHO1, i), rho2 = PAR(c, PPC_RHO2, i), b0 = PAR(c, PPC_B0, i);
    double c1 = PAR(c, PPC_AUX_C1, i), c2 = PAR(c, PPC_AUX_C2, i);
    double *chi1 = state(c, ST_CHI1), *chi2 = state(c, ST_CHI2);
    double x1 = chi1[i], x2 = chi2[i], lam = e / mu;
    sig(c, PCVG_SIG_INSIDE_RELAXED)[i] = sig(c, PCVG_SIG_INSIDE)[i];
    sig(c, PCVG_SIG_INSIDE)[i] = ((-rho1 < lam) && (lam < rho2)) ? 1.0 : 0.0;
    sig(c, PCVG_SIG_RELAXATION)[i] = x1;
    if (!shifted) {
        sig(c, PCVG_SIG_E_UPPER_RELAXED)[i] = (rho2 * mu) + x1;
        sig(c, PCVG_SIG_E_LOWER_RELAXED)[i] = ((-rho1) * mu) + x1;
    } else {
        sig(c, PCVG_SIG_E_UPPER_RELAXED)[i] = ((rho2 * mu) + sg) + x1;
        sig(c, PCVG_SIG_E_LOWER_RELAXED)[i] = (((-rho1) * mu) + sg) + x1;
    }
    chi1[i] = x1 + (ts * (((-c1) * x1) + x2));
    chi2[i] = x2 + (ts * (((-c2) * x2) + (b0 * (tau - u))));
}

/* mu of (5) at time t for joint i, as the first loop of the PPC steps computes it. */
static double funnel_mu(pcvg_core *c, int i, double t)
{
    double mu0 = PAR(c, PPC_MU0, i), mu_inf = PAR(c, PPC_MU_INF, i), l = PAR(c, PPC_L, i);
    return ((mu0 - mu_inf) * exp((-l) * t)) + mu_inf;
}

/* pcvg_fmu.core.controllers.ppc_vgfeso.PPCVGFESO._take_start: the start offsets sigma0 and the common start-up
 * time T from the law's first errors e at its time t. */
static void take_start(pcvg_core *c, double t, const double *e)
{
    int n = c->n, i;
    double *sigma0 = state(c, ST_SIGMA0);
    double T = start_time_min_of(c);
    for (i = 0; i < n; i++)
        sigma0[i] = 0.0;
    if (start_mode_of(c) != 0.0) {
        double share = start_share_of(c);
        for (i = 0; i < n; i++) {
            double rho1 = PAR(c, PPC_RHO1, i), rho2 = PAR(c, PPC_RHO2, i);
            double b0 = PAR(c, PPC_B0, i), lim = PAR(c, PPC_TORQUE_LIMIT, i);
            double mu = funnel_mu(c, i, t);
            double off = e[i] - ((mu * (rho2 - rho1)) * 0.5);
            if (!(fabs(off) < (PCVG_START_MARGIN * ((mu * (rho1 + rho2)) * 0.5)))) {
                double need = sqrt((PCVG_START_PEAK * fabs(off)) / ((share * b0) * lim));
                sigma0[i] = off;
                if (need > T)
                    T = need;
            }
        }
    }
    c->start_t0 = t;
    c->start_T = T;
    c->start_taken = 1;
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

/* pcvg_fmu.core.controllers.ppc_vgfeso.start_profile via PPCVGFESO._shifts: 1 with s, s'/T, s''/T^2 while the
 * start-up runs at the law's time t, else 0. */
static int start_shift(const pcvg_core *c, double t, double *s, double *ds, double *dds)
{
    double T = c->start_T, x = (t - c->start_t0) / T, y, xx;
    if (!(x < 1.0))
        return 0;
    y = 1.0 - x;
    xx = x * x;
    *s = ((y * y) * y) * (1.0 + (x * (3.0 + (6.0 * x))));
    *ds = ((-30.0 * xx) * (y * y)) / T;
    *dds = (((-60.0 * x) * y) * (1.0 - (2.0 * x))) / (T * T);
    return 1;
}

/* pcvg_fmu.core.controllers.ppc_vgfeso.PPCVGFESO.step (and PPCVGFESOAS.step: chi and the rates are 0 for
 * PPC-VGFESO, which makes every chi term an exact - 0.0) */
static void step_ppc(pcvg_core *c, double t, const double *q, const double *q_ref, const double *dq_ref)
{
    int n = c->n, i;
    double ts = sample_period_of(c), gamma = zr_weight_of(c);
    start_observer(c, q);
    double *x1 = state(c, ST_X1), *x2 = state(c, ST_X2), *x3 = state(c, ST_X3), *om = state(c, ST_OMEGA);
    double *s_tau = sig(c, PCVG_SIG_TAU), *s_u = sig(c, PCVG_SIG_TAU_COMMAND), *s_sat = sig(c, PCVG_SIG_SATURATED);
    double *s_x1 = sig(c, PCVG_SIG_X1_HAT), *s_x2 = sig(c, PCVG_SIG_X2_HAT), *s_x3 = sig(c, PCVG_SIG_X3_HAT);
    double *s_e = sig(c, PCVG_SIG_E), *s_up = sig(c, PCVG_SIG_E_UPPER), *s_lo = sig(c, PCVG_SIG_E_LOWER);
    double *s_z = sig(c, PCVG_SIG_Z), *s_r = sig(c, PCVG_SIG_R), *alpha = sig(c, PCVG_SIG_ALPHA1);
    double *a1dot = sig(c, PCVG_SIG_ALPHA1_DOT), *s_w = sig(c, PCVG_SIG_OMEGA), *s_in = sig(c, PCVG_SIG_INSIDE);
    double *s_sg = sig(c, PCVG_SIG_START_OFFSET), *sigma0 = state(c, ST_SIGMA0);
    double sh_s = 0.0, sh_ds = 0.0, sh_dds = 0.0;
    int shifting;

    if (!c->start_taken) {                  /* the first errors, as the first loop computes them */
        for (i = 0; i < n; i++)
            s_e[i] = q[i] - q_ref[i];
        take_start(c, t, s_e);
    }
    shifting = start_shift(c, t, &sh_s, &sh_ds, &sh_dds);

    /* first joint loop: funnel, transform, virtual control alpha1 (21).  The Python keeps z, r, e, mu,
     * inside in a list until the second loop; their signals (and e_upper, e_lower, which only depend on
     * mu and the shift) are written here instead, which is the same since nothing reads them in between. */
    for (i = 0; i < n; i++) {
        double mu0 = PAR(c, PPC_MU0, i), mu_inf = PAR(c, PPC_MU_INF, i), l = PAR(c, PPC_L, i);
        double rho1 = PAR(c, PPC_RHO1, i), rho2 = PAR(c, PPC_RHO2, i), k1 = PAR(c, PPC_K1, i);
        double decay = (mu0 - mu_inf) * exp((-l) * t);
        double mu = decay + mu_inf, dmu = (-l) * decay;
        double e = q[i] - q_ref[i], z, r;
        double chi1 = chi_of(c, ST_CHI1, i), em, sg = 0.0;
        int inside, act = shifting && sigma0[i] != 0.0;
        if (act)
            sg = sigma0[i] * sh_s;
        em = act ? (e - sg) - chi1 : e - chi1;
        transform_scalar(em, mu, rho1, rho2, &z, &r, &inside);
        alpha[i] = (((((-k1) * z) * r) + dq_ref[i]) - (aux_rate(c, PPC_AUX_C1, i) * chi1)) + ((em * dmu) / mu);
        s_e[i] = e;
        stated_funnel(mu, rho1, rho2, act, sg, &s_up[i], &s_lo[i]);
        s_sg[i] = sg;
        s_z[i] = z;
        s_r[i] = r;
        s_in[i] = inside ? 1.0 : 0.0;
    }

    /* TrackingDifferentiator.update(alpha) over all joints, h0 = Ts, init_on_first */
    td_update(c, alpha, a1dot);

    /* second joint loop: control law (26), saturation, VGFESO (15) */
    for (i = 0; i < n; i++) {
        double k2 = PAR(c, PPC_K2, i), b0 = PAR(c, PPC_B0, i), lim = PAR(c, PPC_TORQUE_LIMIT, i);
        double x2h = x2[i], fr, dfr, zr, u, tau, w, chi2 = chi_of(c, ST_CHI2, i);
        int act = shifting && sigma0[i] != 0.0;
        friction_and_slope(x2h, friction_row(c, i), &fr, &dfr);
        zr = s_z[i] * s_r[i];
        if (act) {                          /* the shift's velocity and acceleration (5b) */
            alpha[i] = alpha[i] + (sigma0[i] * sh_ds);
            a1dot[i] = a1dot[i] + (sigma0[i] * sh_dds);
        }
        u = ((((((-x3[i]) + a1dot[i]) - (aux_rate(c, PPC_AUX_C2, i) * chi2)) - (gamma * zr))
              - (k2 * ((x2h - alpha[i]) - chi2))) / b0) + fr;
        tau = clip(u, lim);
        w = bandwidth(t, PAR(c, PPC_OMEGA0, i), PAR(c, PPC_OMEGAT, i), PAR(c, PPC_TL, i));
        s_x1[i] = x1[i];
        s_x2[i] = x2h;
        s_x3[i] = x3[i];
        eso_kernel(&x1[i], &x2[i], &x3[i], q[i], tau, w, b0, fr, dfr, ts);
        s_tau[i] = tau;
        s_u[i] = u;
        s_sat[i] = tau != u ? 1.0 : 0.0;
        s_w[i] = w;
        om[i] = w;
        if (c->kind == PCVG_PPC_VGFESO_AS)
            relax(c, i, act ? s_e[i] - s_sg[i] : s_e[i], funnel_mu(c, i, t), tau, u, act, s_sg[i]);
    }
}

/* pcvg_fmu.core.controllers.ppc_vgfeso.PPCVGFESO._step_delayed (loop_delay >= 1) */
static void step_ppc_delayed(pcvg_core *c, double t, const double *q, const double *q_ref, const double *dq_ref,
                             const double *ddq_ref)
{
    int n = c->n, i, j, d = loop_delay_of(c), shifting;
    double ts = sample_period_of(c);
    double horizon = (double)d * ts;
    double scale = 1.0 / (1.0 + (double)d);
    double weight = zr_weight_of(c) * scale;
    double tp = t + horizon;
    double sh_s = 0.0, sh_ds = 0.0, sh_dds = 0.0;
    start_observer(c, q);
    double *x1 = state(c, ST_X1), *x2 = state(c, ST_X2), *x3 = state(c, ST_X3), *om = state(c, ST_OMEGA);
    double *s_tau = sig(c, PCVG_SIG_TAU), *s_u = sig(c, PCVG_SIG_TAU_COMMAND), *s_sat = sig(c, PCVG_SIG_SATURATED);
    double *s_x1 = sig(c, PCVG_SIG_X1_HAT), *s_x2 = sig(c, PCVG_SIG_X2_HAT), *s_x3 = sig(c, PCVG_SIG_X3_HAT);
    double *s_e = sig(c, PCVG_SIG_E), *s_up = sig(c, PCVG_SIG_E_UPPER), *s_lo = sig(c, PCVG_SIG_E_LOWER);
    double *s_z = sig(c, PCVG_SIG_Z), *s_r = sig(c, PCVG_SIG_R), *alpha = sig(c, PCVG_SIG_ALPHA1);
    double *a1dot = sig(c, PCVG_SIG_ALPHA1_DOT), *s_w = sig(c, PCVG_SIG_OMEGA), *s_in = sig(c, PCVG_SIG_INSIDE);
    double *s_sg = sig(c, PCVG_SIG_START_OFFSET), *sigma0 = state(c, ST_SIGMA0);
    /* the prediction's x2h and x3h of each joint, until the third loop: kept in tau_command and tau, which
     * the third loop overwrites only after reading them; its e in e, its dq_ref in z until the second loop */
    double *p2s = s_u, *p3s = s_tau, *dqrs = s_z;
    const double *applied = pending(c, 0);

    for (i = 0; i < n; i++) {
        double b0 = PAR(c, PPC_B0, i);
        const double *g = friction_row(c, i);
        double w = bandwidth(t, PAR(c, PPC_OMEGA0, i), PAR(c, PPC_OMEGAT, i), PAR(c, PPC_TL, i));
        double fr, dfr, p1, p2, p3, travel, qr, dqr;
        friction_and_slope(x2[i], g, &fr, &dfr);
        s_x1[i] = x1[i];
        s_x2[i] = x2[i];
        s_x3[i] = x3[i];
        eso_kernel(&x1[i], &x2[i], &x3[i], q[i], applied[i], w, b0, fr, dfr, ts);
        s_w[i] = w;
        om[i] = w;
        p1 = x1[i];
        p2 = x2[i];
        p3 = x3[i];
        travel = p2;
        for (j = 1; j < d; j++) {
            friction_and_slope(p2, g, &fr, &dfr);
            eso_kernel(&p1, &p2, &p3, p1, pending(c, j)[i], w, b0, fr, dfr, ts);
            travel = travel + p2;
        }
        predicted_reference(q_ref[i], dq_ref[i], ddq_ref[i], horizon, &qr, &dqr);
        s_e[i] = (q[i] + (ts * travel)) - qr;
        dqrs[i] = dqr;
        p2s[i] = p2;
        p3s[i] = p3;
    }

    if (!c->start_taken)                    /* the law's first sample is at t_p: the start is taken there */
        take_start(c, tp, s_e);
    shifting = start_shift(c, tp, &sh_s, &sh_ds, &sh_dds);

    for (i = 0; i < n; i++) {
        double mu0 = PAR(c, PPC_MU0, i), mu_inf = PAR(c, PPC_MU_INF, i), l = PAR(c, PPC_L, i);
        double rho1 = PAR(c, PPC_RHO1, i), rho2 = PAR(c, PPC_RHO2, i), k1 = PAR(c, PPC_K1, i);
        double decay = (mu0 - mu_inf) * exp((-l) * tp);
        double mu = decay + mu_inf, dmu = (-l) * decay, e = s_e[i], dqr = dqrs[i], z, r, sg = 0.0, em;
        double chi1 = chi_of(c, ST_CHI1, i);
        int inside, act = shifting && sigma0[i] != 0.0;
        if (act)
            sg = sigma0[i] * sh_s;
        em = act ? (e - sg) - chi1 : e - chi1;
        transform_scalar(em, mu, rho1, rho2, &z, &r, &inside);
        alpha[i] = (((((-(k1 * scale)) * z) * r) + dqr) - (aux_rate(c, PPC_AUX_C1, i) * chi1)) + ((em * dmu) / mu);
        stated_funnel(mu, rho1, rho2, act, sg, &s_up[i], &s_lo[i]);
        s_sg[i] = sg;
        s_z[i] = z;
        s_r[i] = r;
        s_in[i] = inside ? 1.0 : 0.0;
    }

    td_update(c, alpha, a1dot);

    for (i = 0; i < n; i++) {
        double k2 = PAR(c, PPC_K2, i), b0 = PAR(c, PPC_B0, i), lim = PAR(c, PPC_TORQUE_LIMIT, i);
        double p2 = p2s[i], p3 = p3s[i], fr, dfr, u, tau, chi2 = chi_of(c, ST_CHI2, i);
        int act = shifting && sigma0[i] != 0.0;
        friction_and_slope(p2, friction_row(c, i), &fr, &dfr);
        if (act) {
            alpha[i] = alpha[i] + (sigma0[i] * sh_ds);
            a1dot[i] = a1dot[i] + (sigma0[i] * sh_dds);
        }
        u = ((((((-p3) + a1dot[i]) - (aux_rate(c, PPC_AUX_C2, i) * chi2)) - (weight * (s_z[i] * s_r[i])))
              - (k2 * ((p2 - alpha[i]) - chi2))) / b0) + fr;
        tau = clip(u, lim);
        s_tau[i] = tau;
        s_u[i] = u;
        s_sat[i] = tau != u ? 1.0 : 0.0;
        if (c->kind == PCVG_PPC_VGFESO_AS)
            relax(c, i, act ? s_e[i] - s_sg[i] : s_e[i], funnel_mu(c, i, tp), tau, u, act, s_sg[i]);
    }
    in_flight(c, s_tau);
}

/* pcvg_fmu.core.controllers.adrc.ADRC._step_delayed (loop_delay >= 1) */
static void step_adrc_delayed(pcvg_core *c, double t, const double *q, const double *q_ref, const double *dq_ref,
                              const double *ddq_ref)
{
    int n = c->n, i, j, d = loop_delay_of(c);
    double ts = sample_period_of(c);
    double horizon = (double)d * ts;
    start_observer(c, q);
    double *x1 = state(c, ST_X1), *x2 = state(c, ST_X2), *x3 = state(c, ST_X3), *om = state(c, ST_OMEGA);
    double *s_tau = sig(c, PCVG_SIG_TAU), *s_u = sig(c, PCVG_SIG_TAU_COMMAND), *s_sat = sig(c, PCVG_SIG_SATURATED);
    double *s_x1 = sig(c, PCVG_SIG_X1_HAT), *s_x2 = sig(c, PCVG_SIG_X2_HAT), *s_x3 = sig(c, PCVG_SIG_X3_HAT);
    double *s_w = sig(c, PCVG_SIG_OMEGA);
    const double *applied = pending(c, 0);
    for (i = 0; i < n; i++) {
        double kp = PAR(c, ADRC_KP, i), kv = PAR(c, ADRC_KV, i), b0 = PAR(c, ADRC_B0, i);
        double lim = PAR(c, ADRC_TORQUE_LIMIT, i);
        double w = bandwidth(t, PAR(c, ADRC_OMEGA0, i), PAR(c, ADRC_OMEGAT, i), PAR(c, ADRC_TL, i));
        double p1, p2, p3, qr, dqr, u, tau;
        s_x1[i] = x1[i];
        s_x2[i] = x2[i];
        s_x3[i] = x3[i];
        eso_kernel(&x1[i], &x2[i], &x3[i], q[i], applied[i], w, b0, 0.0, 0.0, ts);
        p1 = x1[i];
        p2 = x2[i];
        p3 = x3[i];
        for (j = 1; j < d; j++)
            eso_kernel(&p1, &p2, &p3, p1, pending(c, j)[i], w, b0, 0.0, 0.0, ts);
        predicted_reference(q_ref[i], dq_ref[i], ddq_ref[i], horizon, &qr, &dqr);
        u = ((((kp * (qr - p1)) + (kv * (dqr - p2))) + ddq_ref[i]) - p3) / b0;
        tau = clip(u, lim);
        s_tau[i] = tau;
        s_u[i] = u;
        s_sat[i] = tau != u ? 1.0 : 0.0;
        s_w[i] = w;
        om[i] = w;
    }
    in_flight(c, s_tau);
}

/* pcvg_fmu.core.controllers.adrc.ADRC.step */
static void step_adrc(pcvg_core *c, double t, const double *q, const double *q_ref, const double *dq_ref,
                      const double *ddq_ref)
{
    int n = c->n, i;
    double ts = sample_period_of(c);
    start_observer(c, q);
    double *x1 = state(c, ST_X1), *x2 = state(c, ST_X2), *x3 = state(c, ST_X3), *om = state(c, ST_OMEGA);
    double *s_tau = sig(c, PCVG_SIG_TAU), *s_u = sig(c, PCVG_SIG_TAU_COMMAND), *s_sat = sig(c, PCVG_SIG_SATURATED);
    double *s_x1 = sig(c, PCVG_SIG_X1_HAT), *s_x2 = sig(c, PCVG_SIG_X2_HAT), *s_x3 = sig(c, PCVG_SIG_X3_HAT);
    double *s_w = sig(c, PCVG_SIG_OMEGA);
    for (i = 0; i < n; i++) {
        double kp = PAR(c, ADRC_KP, i), kv = PAR(c, ADRC_KV, i), b0 = PAR(c, ADRC_B0, i);
        double lim = PAR(c, ADRC_TORQUE_LIMIT, i);
        double u = ((((kp * (q_ref[i] - x1[i])) + (kv * (dq_ref[i] - x2[i]))) + ddq_ref[i]) - x3[i]) / b0;
        double tau = clip(u, lim);
        double w = bandwidth(t, PAR(c, ADRC_OMEGA0, i), PAR(c, ADRC_OMEGAT, i), PAR(c, ADRC_TL, i));
        s_x1[i] = x1[i];
        s_x2[i] = x2[i];
        s_x3[i] = x3[i];
        eso_kernel(&x1[i], &x2[i], &x3[i], q[i], tau, w, b0, 0.0, 0.0, ts);
        s_tau[i] = tau;
        s_u[i] = u;
        s_sat[i] = tau != u ? 1.0 : 0.0;
        s_w[i] = w;
        om[i] = w;
    }
}

/* pcvg_fmu.core.controllers.pid.PID.step */
static void step_pid(pcvg_core *c, const double *q, const double *q_ref)
{
    int n = c->n, i;
    double ts = sample_period_of(c);
    double *e_prev = state(c, ST_E_PREV), *integral = state(c, ST_INTEGRAL), *de_prev = state(c, ST_DE_PREV);
    double *s_tau = sig(c, PCVG_SIG_TAU), *s_u = sig(c, PCVG_SIG_TAU_COMMAND), *s_sat = sig(c, PCVG_SIG_SATURATED);
    double *s_e = sig(c, PCVG_SIG_E), *s_int = sig(c, PCVG_SIG_INTEGRAL), *s_de = sig(c, PCVG_SIG_DE);
    int delay = loop_delay_of(c);
    double horizon = (double)delay * ts;
    for (i = 0; i < n; i++) {
        double kp = PAR(c, PID_KP, i), ki = PAR(c, PID_KI, i), kd = PAR(c, PID_KD, i);
        double lim = PAR(c, PID_TORQUE_LIMIT, i);
        double blend = ts / (PAR(c, PID_DERIVATIVE_FILTER, i) + ts);     /* PID.__init__ */
        double e = q[i] - q_ref[i];
        double raw = c->pid_started ? (e - e_prev[i]) / ts : 0.0;
        double de = de_prev[i] + (blend * (raw - de_prev[i]));
        double u, tau, ep;
        integral[i] = integral[i] + (e * ts);
        ep = delay ? e + (horizon * de) : e;
        u = -(((kp * ep) + (ki * integral[i])) + (kd * de));
        tau = clip(u, lim);
        s_tau[i] = tau;
        s_u[i] = u;
        s_sat[i] = tau != u ? 1.0 : 0.0;
        s_e[i] = e;
        s_int[i] = integral[i];
        s_de[i] = de;
        e_prev[i] = e;
        de_prev[i] = de;
    }
    c->pid_started = 1;
    in_flight(c, s_tau);
}

PCVG_CORE_API void pcvg_core_step(pcvg_core *c, double t, const double *q, const double *q_ref,
                                  const double *dq_ref, const double *ddq_ref)
{
    switch (c->kind) {
    case PCVG_PPC_VGFESO:
    case PCVG_PPC_VGFESO_AS:
        if (loop_delay_of(c) > 0)
            step_ppc_delayed(c, t, q, q_ref, dq_ref, ddq_ref);
        else
            step_ppc(c, t, q, q_ref, dq_ref);
        break;
    case PCVG_ADRC:
        if (loop_delay_of(c) > 0)
            step_adrc_delayed(c, t, q, q_ref, dq_ref, ddq_ref);
        else
            step_adrc(c, t, q, q_ref, dq_ref, ddq_ref);
        break;
    case PCVG_PID: step_pid(c, q, q_ref); break;
    default: break;
    }
}

/* ------------------------------------------------------------------------------ accessors */
PCVG_CORE_API const double *pcvg_core_signal(const pcvg_core *c, int signal)
{
    if (signal < 0 || signal >= PCVG_NSIGNALS)
        return NULL;
    return c->d + sig_offset(c, signal);
}

PCVG_CORE_API int pcvg_core_kind(const pcvg_core *c) { return c->kind; }
PCVG_CORE_API int pcvg_core_joints(const pcvg_core *c) { return c->n; }
PCVG_CORE_API size_t pcvg_core_bytes(const pcvg_core *c) { return c->bytes; }
PCVG_CORE_API double pcvg_core_sample_period(const pcvg_core *c) { return sample_period_of(c); }
