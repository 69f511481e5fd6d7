/* plant_rk4.h: the fixed-step integrator of plant_models.integrators in C99 (rk4_step, substep_count,
 * integrate), operation for operation.  States have at most PLANT_RK4_MAX_STATES entries; the work arrays
 * are on the stack (no allocation). */
#ifndef PLANT_RK4_H
#define PLANT_RK4_H

/* Floating point, as every build of these sources needs it (stated here because a tool that rebuilds the FMU
 * from sources/ may pass none of our compiler options): each operation rounds to double on its own, as in
 * Python, so that C and Python agree to the bit.  No contraction of a * b + c into a fused multiply-add
 * (C99 7.12.2, the STDC FP_CONTRACT pragma) and no fast-math.  Compilers that implement the standard pragma
 * get it below.  GCC does not implement it (it would warn that it ignores it): GCC contracts only outside
 * its ISO modes (so not under -std=c99; CMake's default is -std=gnu99) and only on a target with an FMA
 * instruction (FP_FAST_FMA from <math.h>), so that combination is refused unless -ffp-contract=off is passed
 * and stated by defining PLANT_FP_CONTRACT_OFF.  Libraries: the C library and libm (-lm), nothing else. */
#include <math.h>
#if defined(__FAST_MATH__)
#error "compiled with fast-math: the results would differ from the Python twin; compile without -ffast-math"
#endif
#if defined(__GNUC__) && !defined(__clang__)
#if !defined(__STRICT_ANSI__) && defined(FP_FAST_FMA) && !defined(PLANT_FP_CONTRACT_OFF)
#error "GCC in a GNU mode on an FMA target contracts a*b+c: compile with -std=c99, or with -ffp-contract=off -DPLANT_FP_CONTRACT_OFF"
#endif
#else
#pragma STDC FP_CONTRACT OFF
#endif

#define PLANT_RK4_MAX_STATES 30

/* A derivative f(t, x) -> dx for held inputs; ctx carries the model and the inputs. */
typedef void (*plant_rhs)(const void *ctx, double t, const double *x, double *dx);

/* substep_count: max(1, ceil(dt / max_substep * (1.0 - 1e-9))). */
int plant_substep_count(double dt, double max_substep);

/* rk4_step: one classical RK4 step of size h from (t, x), in place; n <= PLANT_RK4_MAX_STATES. */
void plant_rk4_step(plant_rhs f, const void *ctx, double t, double *x, int n, double h);

/* integrate: advance x from t to t + dt with plant_substep_count(dt, max_substep) equal RK4 substeps. */
void plant_rk4_integrate(plant_rhs f, const void *ctx, double t, double *x, int n, double dt, double max_substep);

#endif
