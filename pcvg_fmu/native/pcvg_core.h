/* pcvg_core.h: the joint-control laws of pcvg_fmu.core (PPC-VGFESO, PPC-VGFESO-AS, ADRC, PID) in C99.
 *
 * This is a mirror of the Python core, operation for operation, so that the two agree to rounding
 * (compile with -ffp-contract=off and without -ffast-math).  The Python core is the readable reference;
 * every function here names the Python function it mirrors.
 *
 * No global state and no allocation: a controller is one block of pcvg_core_size(kind, n) bytes that the
 * caller allocates once.  The block holds no pointers, so copying it (memcpy) copies the whole controller:
 * that is how an FMU saves, restores and serialises its state.
 */
#ifndef PCVG_CORE_H
#define PCVG_CORE_H

/* Floating point, as every build of these sources needs it (stated here because a tool that rebuilds the FMU
 * from sources/ may pass none of our compiler options): each operation rounds to double on its own, as in
 * Python, so that C and Python agree to the bit.  No contraction of a * b + c into a fused multiply-add
 * (C99 7.12.2, the STDC FP_CONTRACT pragma) and no fast-math.  Compilers that implement the standard pragma
 * get it below.  GCC does not implement it (it would warn that it ignores it): GCC contracts only outside
 * its ISO modes (so not under -std=c99; CMake's default is -std=gnu99) and only on a target with an FMA
 * instruction (FP_FAST_FMA from <math.h>), so that combination is refused unless -ffp-contract=off is passed
 * and stated by defining PCVG_FP_CONTRACT_OFF.  Libraries: the C library and libm (-lm), nothing else. */
#include <math.h>
#if defined(__FAST_MATH__)
#error "compiled with fast-math: the results would differ from the Python twin; compile without -ffast-math"
#endif
#if defined(__GNUC__) && !defined(__clang__)
#if !defined(__STRICT_ANSI__) && defined(FP_FAST_FMA) && !defined(PCVG_FP_CONTRACT_OFF)
#error "GCC in a GNU mode on an FMA target contracts a*b+c: compile with -std=c99, or with -ffp-contract=off -DPCVG_FP_CONTRACT_OFF"
#endif
#else
#pragma STDC FP_CONTRACT OFF
#endif

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Controller kinds (pcvg_fmu.core.controllers.registry.KINDS; the FMU build maps the keys onto these). */
enum pcvg_kind { PCVG_PPC_VGFESO = 0, PCVG_ADRC = 1, PCVG_PID = 2, PCVG_PPC_VGFESO_AS = 3, PCVG_NKINDS = 4 };

/* Per-joint parameter fields of each kind, in the order of the Python classes' _per_joint_fields. */
enum { PPC_MU0, PPC_MU_INF, PPC_L, PPC_RHO1, PPC_RHO2, PPC_K1, PPC_K2, PPC_OMEGAT, PPC_B0, PPC_R, PPC_OMEGA0,
       PPC_TL, PPC_TORQUE_LIMIT, PPC_NFIELDS };
/* PPC-VGFESO-AS: the PPC-VGFESO fields, then the auxiliary system's rates (PPCASParams._per_joint_fields). */
enum { PPC_AUX_C1 = PPC_NFIELDS, PPC_AUX_C2, PPC_AS_NFIELDS };
enum { ADRC_KP, ADRC_KV, ADRC_B0, ADRC_OMEGAT, ADRC_OMEGA0, ADRC_TL, ADRC_TORQUE_LIMIT, ADRC_NFIELDS };
enum { PID_KP, PID_KI, PID_KD, PID_DERIVATIVE_FILTER, PID_TORQUE_LIMIT, PID_NFIELDS };

/* Flat parameter vector, the order of pcvg_fmu.core.params.flat_params:
 *   field f of joint i          at  f * n + i                    (f < nfields)
 *   friction g(k+1) of joint i  at  nfields * n + 6 * i + k      (PPC-VGFESO and -AS only, k = 0..5)
 *   sample_period               next
 *   observer_start              next (not PID): 1 = x1_hat(0) = q(0), 0 = x1_hat(0) = 0
 *   loop_delay                  next: samples by which tau reaches the drive late (0..PCVG_MAX_LOOP_DELAY)
 *   zr_weight                   next (PPC-VGFESO and -AS only): weight of the -z r term of (26)
 *   start_mode, start_torque_share, start_time_min   last (PPC-VGFESO and -AS only): the start-up shift
 */

/* pcvg_fmu.core.params.MAX_LOOP_DELAY: torques in flight a controller holds per joint. */
#define PCVG_MAX_LOOP_DELAY 8

/* Signals (pcvg_fmu.core.controllers.*.SIGNALS), n values each; a kind leaves the ones it lacks at 0. */
enum pcvg_signal {
    PCVG_SIG_TAU, PCVG_SIG_TAU_COMMAND, PCVG_SIG_SATURATED, PCVG_SIG_X1_HAT, PCVG_SIG_X2_HAT, PCVG_SIG_X3_HAT,
    PCVG_SIG_E, PCVG_SIG_E_UPPER, PCVG_SIG_E_LOWER, PCVG_SIG_Z, PCVG_SIG_R, PCVG_SIG_ALPHA1, PCVG_SIG_ALPHA1_DOT,
    PCVG_SIG_OMEGA, PCVG_SIG_INSIDE, PCVG_SIG_INTEGRAL, PCVG_SIG_DE, PCVG_SIG_RELAXATION, PCVG_SIG_E_UPPER_RELAXED,
    PCVG_SIG_E_LOWER_RELAXED, PCVG_SIG_INSIDE_RELAXED, PCVG_SIG_START_OFFSET, PCVG_NSIGNALS
};

typedef struct pcvg_core pcvg_core;   /* opaque: one block of pcvg_core_size() bytes, no pointers inside */

/* Number of per-joint fields of a kind (PPC_NFIELDS, ...), or -1 for an unknown kind. */
int pcvg_field_count(int kind);
/* Python name of per-joint field f of a kind ("mu0", "torque_limit", ...), or NULL. */
const char *pcvg_field_name(int kind, int field);
/* Length of the flat parameter vector for n joints, or -1 for an unknown kind or n < 1. */
int pcvg_param_count(int kind, int n);
/* Name of a signal ("tau", "x1_hat", ...), or NULL. */
const char *pcvg_signal_name(int signal);

/* Bytes of one controller of this kind and joint count (0 for an unknown kind or n < 1). */
size_t pcvg_core_size(int kind, int n);

/* The rules between parameters that a range table cannot express (params.py): mu_inf < mu0,
 * omegaT >= omega0, omegaT > 0, b0 != 0.  Returns 0 if they hold, otherwise nonzero with a message naming the
 * parameter (FMI name, joint index from 1), its value and the rule in msg (at most len bytes, NUL-terminated). */
int pcvg_core_check(int kind, int n, const double *par, char *msg, size_t len);

/* Set up a controller in a block of pcvg_core_size(kind, n) bytes: copy the parameters and reset.
 * The parameters must have passed the range table and pcvg_core_check.  Returns 0, or -1 for a bad kind or n. */
int pcvg_core_init(pcvg_core *c, int kind, int n, const double *par);

/* Back to the initial state (Controller.reset): observers, TD and PID memory at zero, TD and PID not started,
 * no start-up shift taken yet,
 * signals at zero except e_upper = rho2 mu0 and e_lower = -rho1 mu0 (what the FMU outputs before its first
 * sample), and omega = omega(0) in the observer state. */
void pcvg_core_reset(pcvg_core *c);

/* One sample at time t (Controller.step); afterwards pcvg_core_signal(c, PCVG_SIG_TAU) is the torque to hold. */
void pcvg_core_step(pcvg_core *c, double t, const double *q, const double *q_ref, const double *dq_ref,
                    const double *ddq_ref);

/* The n values of a signal after the last step. */
const double *pcvg_core_signal(const pcvg_core *c, int signal);

/* v as Python's repr(float) writes it ("0.0", "1e-05", "inf", "nan"), into out (len bytes). */
void pcvg_repr(double v, char *out, size_t len);

/* Kind, joint count, bytes and sample period of a set-up controller. */
int pcvg_core_kind(const pcvg_core *c);
int pcvg_core_joints(const pcvg_core *c);
size_t pcvg_core_bytes(const pcvg_core *c);
double pcvg_core_sample_period(const pcvg_core *c);

#ifdef __cplusplus
}
#endif
#endif
