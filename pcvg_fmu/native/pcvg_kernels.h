/* pcvg_kernels.h: what the joint-control laws share: the part of the controller every law has (Controller in
 * pcvg_fmu/core/controllers/base.py), the extended state observer's and the tracking differentiator's state,
 * and the numerical kernels, each the C99 mirror of the Python function it names.
 *
 * Every expression is evaluated in exactly the order and association of the Python line it mirrors: Python's
 * `a * b * c` is `(a * b) * c`, `-k1 * z * r` is `((-k1) * z) * r`, `e * dmu / mu` is `(e * dmu) / mu`.  The
 * functions of libm (exp, log, tanh, sqrt, fabs) are the ones CPython's math module calls, so with the
 * floating-point contract of pcvg_fp.h the results are bitwise those of Python.  Do not "simplify" an
 * expression here (x - 0.0, b0 * 0.0, ...): signed zeros and NaN make such rewrites inexact, and the compiler,
 * without -ffast-math, will not do them either.
 *
 * Included through pcvg_law.h (which defines PCVG_N and the signals first).
 */
#ifndef PCVG_KERNELS_H
#define PCVG_KERNELS_H

#include "pcvg_law.h"

#include <math.h>
#include <stddef.h>

/* pcvg_fmu.core.performance.FUNNEL_MARGIN */
#define PCVG_FUNNEL_MARGIN 1e-3

/* What every law has (controllers/base.py Controller): its scalars, the torques in flight, the signals. */
typedef struct {
    double sample_period;                       /* Ts */
    double observer_start;                      /* 1: x1_hat(0) = q(0), 0: x1_hat(0) = 0 (not PID: stays 0) */
    double loop_delay;                          /* d: samples by which tau reaches the drive late */
    double pending[PCVG_MAX_LOOP_DELAY][PCVG_N];/* Controller.pending, oldest first; pending[j], j < d */
    double sig[PCVG_NSIGNALS][PCVG_N];          /* the signals after the last step */
} pcvg_base;

/* ExtendedStateObserver (pcvg_fmu.core.observer): the estimates and the gain's bandwidth. */
typedef struct {
    double x1[PCVG_N], x2[PCVG_N], x3[PCVG_N];
    double omega[PCVG_N];
    int started;
} pcvg_eso;

/* TrackingDifferentiator (pcvg_fmu.core.differentiator). */
typedef struct {
    double r1[PCVG_N], r2[PCVG_N];
    int started;
} pcvg_td;

/* Taking the flat parameter vector in order: n values into a per-joint field, or one scalar. */
static inline const double *pcvg_take(double *field, const double *par)
{
    int i;
    for (i = 0; i < PCVG_N; i++)
        field[i] = par[i];
    return par + PCVG_N;
}

/* pcvg_fmu.core.controllers.base.clip */
static inline double pcvg_clip(double u, double limit)
{
    return u > limit ? limit : (u < -limit ? -limit : u);
}

/* pcvg_fmu.core.observer.bandwidth */
static inline double pcvg_bandwidth(double t, double w0, double wT, double tL)
{
    double s;
    if (t >= tL)
        return wT;
    s = t / tL;
    return w0 + (((wT - w0) * s) * s) * s;
}

/* pcvg_fmu.core.observer.friction_and_slope (with a row; a row of zeros gives 0, 0 for finite v, as None) */
static inline void pcvg_friction_and_slope(double v, const double *g, double *fr, double *dfr)
{
    double g1 = g[0], g2 = g[1], g3 = g[2], g4 = g[3], g5 = g[4], g6 = g[5];
    double t2 = tanh(g2 * v), t3 = tanh(g3 * v), t5 = tanh(g5 * v);
    *fr = ((g1 * (t2 - t3)) + (g4 * t5)) + (g6 * v);
    *dfr = ((g1 * ((g2 * (1.0 - (t2 * t2))) - (g3 * (1.0 - (t3 * t3))))) + ((g4 * g5) * (1.0 - (t5 * t5)))) + g6;
}

/* pcvg_fmu.core.observer.eso_kernel: advances x1, x2, x3 in place. */
static inline void pcvg_eso_kernel(double *x1, double *x2, double *x3, double y, double u, double w, double b0, double fr,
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
static inline double pcvg_fhan(double x1, double x2, double R, double h)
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
static inline void pcvg_transform_scalar(double e, double mu, double rho1, double rho2, double *z, double *r, int *inside)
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

/* pcvg_fmu.core.controllers.base.predicted_reference */
static inline void pcvg_predicted_reference(double q_ref, double dq_ref, double ddq_ref, double horizon, double *qr,
                                     double *dqr)
{
    *qr = (q_ref + (horizon * dq_ref)) + (((0.5 * horizon) * horizon) * ddq_ref);
    *dqr = dq_ref + (horizon * ddq_ref);
}

/* The loop delay d as a count (the parameter is a whole number 0..PCVG_MAX_LOOP_DELAY once checked). */
static inline int pcvg_delay(const pcvg_base *b) { return (int)b->loop_delay; }

/* Controller._in_flight: drop pending[0], append tau. */
void pcvg_in_flight(pcvg_base *b, const double *tau);

/* ExtendedStateObserver.start: at the first sample, x1_hat = q if observer_start is 1 (measured). */
void pcvg_eso_start(pcvg_eso *o, const pcvg_base *b, const double *q);

/* Every signal and torque in flight to zero (Controller.reset); the parameters stay. */
void pcvg_base_reset(pcvg_base *b);

/* The parameter checks the laws share, each 0 or 1 with the message (see pcvg_law_check):
 *   a per-joint rule broken: "name[i] = v: rule" or "name[i] = v: rule other[i] = ov<tail>";
 *   loop_delay a whole number 0..PCVG_MAX_LOOP_DELAY; observer_start 0 or 1. */
int pcvg_fail(char *msg, size_t len, const char *name, int i, double v, const char *rule, const char *other,
              double ov, const char *tail);
int pcvg_check_loop_delay(double d, char *msg, size_t len);
int pcvg_check_observer_start(double start, char *msg, size_t len);
/* The observer's rules (ObserverParams.__post_init__): b0 != 0, then omegaT >= omega0 and omegaT > 0. */
int pcvg_check_observer(const double *b0, const double *omegaT, const double *omega0, char *msg, size_t len);

#endif
