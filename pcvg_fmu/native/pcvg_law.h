/* pcvg_law.h: the contract between the controller FMU framework (pcvg_model.c and the FMI 2 / FMI 3 entry
 * points) and one joint-control law, after the Modelica Reference-FMUs (the plant side's plant.h is its twin).
 *
 * A build compiles the framework with exactly one law: ppc_vgfeso.c, ppc_vgfeso_as.c (both over the
 * PPC-VGFESO family, ppc_family.c), adrc.c or pid.c, each over the shared kernels (pcvg_kernels.c).  The
 * generated header pcvg_config.h (pcvg_fmu.fmi.native_build) gives the FMU's identity, its joint count PCVG_N,
 * its variables, and includes the law's header, which defines `pcvg_law`: everything the controller is (its
 * parameters, the observer, differentiator and filter states, the torques in flight, the signals) as plain
 * data with named fields and no pointers, so that a copy of the struct (memcpy) is a copy of the controller:
 * that is how an FMU saves, restores and serialises its state.
 *
 * The law mirrors the Python core (pcvg_fmu.core) operation for operation, so that the two agree to the bit
 * (the floating-point contract is pcvg_fp.h); every function names the Python function it mirrors.
 *
 * Functions carry PCVG_LAW_API, empty by default (the FMUs compile with -fvisibility=hidden, so the law stays
 * private to each FMU); a test build defines it as __attribute__((visibility("default"))).
 */
#ifndef PCVG_LAW_H
#define PCVG_LAW_H

#include "pcvg_fp.h"

#include <stddef.h>

#ifndef PCVG_LAW_API
#define PCVG_LAW_API
#endif

/* pcvg_fmu.core.params.MAX_LOOP_DELAY: torques in flight a controller holds per joint. */
#define PCVG_MAX_LOOP_DELAY 8

/* Signals (pcvg_fmu.core.controllers.*.SIGNALS), PCVG_N values each; a law leaves the ones it lacks at 0. */
enum pcvg_signal {
    PCVG_SIG_TAU, PCVG_SIG_TAU_COMMAND, PCVG_SIG_SATURATED, PCVG_SIG_X1_HAT, PCVG_SIG_X2_HAT, PCVG_SIG_X3_HAT,
    PCVG_SIG_E, PCVG_SIG_E_UPPER, PCVG_SIG_E_LOWER, PCVG_SIG_Z, PCVG_SIG_R, PCVG_SIG_ALPHA1, PCVG_SIG_ALPHA1_DOT,
    PCVG_SIG_OMEGA, PCVG_SIG_INSIDE, PCVG_SIG_INTEGRAL, PCVG_SIG_DE, PCVG_SIG_RELAXATION, PCVG_SIG_E_UPPER_RELAXED,
    PCVG_SIG_E_LOWER_RELAXED, PCVG_SIG_INSIDE_RELAXED, PCVG_SIG_START_OFFSET, PCVG_NSIGNALS
};

#include "pcvg_config.h"   /* generated: PCVG_N, the variables, and the law's header (typedef ... pcvg_law) */

/* ---- what each law file defines (its own): its fields, how it takes its parameters, its rules, reset, step.
 * Its header also defines PCVG_LAW_BASE(m): where its pcvg_base (pcvg_kernels.h) is in a pcvg_law. */

/* The parameters arrive as one flat vector, in the order of pcvg_fmu.core.params.flat_params: the per-joint
 * fields, field-major (every joint's mu0, then every joint's mu_inf, ...), then the law's friction rows
 * (g1..g6 of joint 1, of joint 2, ...), then its scalars.  pcvg_law_param_count() is its length. */
PCVG_LAW_API int pcvg_law_param_count(void);
/* The Python names of the per-joint fields ("mu0", "torque_limit", ...), in flat order. */
extern const char *const pcvg_law_fields[];
extern const int pcvg_law_nfields;
/* Take the flat parameters into a zeroed law. */
void pcvg_law_take(pcvg_law *m, const double *par);
/* The rules between parameters that a range table cannot express (params.py), in Python's order, on taken
 * parameters: 0 if they hold, otherwise nonzero with a message naming the parameter (FMI name, joint index from
 * 1), its value and the rule in msg (at most len bytes, NUL-terminated; msg may be NULL). */
int pcvg_law_rules(const pcvg_law *m, char *msg, size_t len);

/* Back to the initial state (Controller.reset): observers, differentiator and filter memory at zero, nothing
 * started, no start-up shift taken, no torque in flight; the signals at zero except what the Python FMU outputs
 * before its first sample (e_upper = rho2 mu0, e_lower = -rho1 mu0 for the PPC-VGFESO family). */
PCVG_LAW_API void pcvg_law_reset(pcvg_law *m);

/* One sample at time t (Controller.step); afterwards pcvg_law_signal(m, PCVG_SIG_TAU) is the torque to hold. */
PCVG_LAW_API void pcvg_law_step(pcvg_law *m, double t, const double *q, const double *q_ref, const double *dq_ref,
                                const double *ddq_ref);

/* ---- the rest of the contract, written once over those (pcvg_kernels.c) */

/* Python name of per-joint field f, or NULL outside the fields. */
PCVG_LAW_API const char *pcvg_law_field_name(int field);
/* Name of a signal ("tau", "x1_hat", ...), or NULL. */
PCVG_LAW_API const char *pcvg_signal_name(int signal);
/* pcvg_law_rules on the flat parameters (msg cleared first). */
PCVG_LAW_API int pcvg_law_check(const double *par, char *msg, size_t len);
/* Set up a controller from parameters that passed the range table and pcvg_law_check, and reset it. */
PCVG_LAW_API void pcvg_law_init(pcvg_law *m, const double *par);
/* The PCVG_N values of a signal after the last step (NULL for an unknown signal). */
PCVG_LAW_API const double *pcvg_law_signal(const pcvg_law *m, int signal);
/* The sample period Ts of a set-up controller. */
PCVG_LAW_API double pcvg_law_sample_period(const pcvg_law *m);
/* sizeof(pcvg_law), for a host that holds the controller in its own buffer (the tests). */
PCVG_LAW_API size_t pcvg_law_bytes(void);

/* v as Python's repr(float) writes it ("0.0", "1e-05", "inf", "nan"), into out (len bytes). */
void pcvg_repr(double v, char *out, size_t len);

#endif
