/* plant_rk4.c: plant_models.integrators (rk4_step, substep_count, integrate) in C99. */
#include <math.h>

#include "plant_rk4.h"

/* integrators.substep_count: a relative slack of 1e-9 keeps 1e-3 / 5e-5 at 20 rather than 21. */
#define PLANT_SUBSTEP_SLACK 1e-9

int plant_substep_count(double dt, double max_substep)
{
    double n = ceil(dt / max_substep * (1.0 - PLANT_SUBSTEP_SLACK));
    return n > 1.0 ? (int)n : 1;
}

void plant_rk4_step(plant_rhs f, const void *ctx, double t, double *x, int n, double h)
{
    double k1[PLANT_RK4_MAX_STATES], k2[PLANT_RK4_MAX_STATES], k3[PLANT_RK4_MAX_STATES];
    double k4[PLANT_RK4_MAX_STATES], y[PLANT_RK4_MAX_STATES];
    double s;
    int i;

    f(ctx, t, x, k1);
    for (i = 0; i < n; i++) y[i] = x[i] + 0.5 * h * k1[i];
    f(ctx, t + 0.5 * h, y, k2);
    for (i = 0; i < n; i++) y[i] = x[i] + 0.5 * h * k2[i];
    f(ctx, t + 0.5 * h, y, k3);
    for (i = 0; i < n; i++) y[i] = x[i] + h * k3[i];
    f(ctx, t + h, y, k4);
    s = h / 6.0;
    for (i = 0; i < n; i++) x[i] = x[i] + s * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
}

void plant_rk4_integrate(plant_rhs f, const void *ctx, double t, double *x, int n, double dt, double max_substep)
{
    int count = plant_substep_count(dt, max_substep);
    double h = dt / count;
    int i;

    for (i = 0; i < count; i++) plant_rk4_step(f, ctx, t + i * h, x, n, h);
}
