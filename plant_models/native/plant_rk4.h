/* plant_rk4.h: the fixed-step integrator of plant_models.integrators in C99 (rk4_step, substep_count,
 * integrate), operation for operation.  States have at most PLANT_RK4_MAX_STATES entries; the work arrays
 * are on the stack (no allocation). */
#ifndef PLANT_RK4_H
#define PLANT_RK4_H

#include "plant_fp.h"   /* the floating-point contract every build needs */

#define PLANT_RK4_MAX_STATES 60  /* 5 per joint (q, dq, theta, dtheta, vf) for 12 joints */

/* A derivative f(t, x) -> dx for held inputs; ctx carries the model and the inputs. */
typedef void (*plant_rhs)(const void *ctx, double t, const double *x, double *dx);

/* substep_count: max(1, ceil(dt / max_substep * (1.0 - 1e-9))). */
int plant_substep_count(double dt, double max_substep);

/* rk4_step: one classical RK4 step of size h from (t, x), in place; n <= PLANT_RK4_MAX_STATES. */
void plant_rk4_step(plant_rhs f, const void *ctx, double t, double *x, int n, double h);

/* integrate: advance x from t to t + dt with plant_substep_count(dt, max_substep) equal RK4 substeps. */
void plant_rk4_integrate(plant_rhs f, const void *ctx, double t, double *x, int n, double dt, double max_substep);

#endif
