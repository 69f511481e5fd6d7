/* pcvg_model.h: one controller FMU's variables, rules and doStep, shared by the FMI 2 and FMI 3 glue.
 *
 * The FMU's values live in one flat index space: the parameters (flat_params order), then the inputs
 * (q, q_ref, dq_ref, ddq_ref, joint-minor), then the outputs (the registry's order, joint-minor).  The glue
 * maps its value references onto it through the generated table (pcvg_config.h).  Everything an FMU state
 * holds is one struct, pcvg_state: the values, the clock, the phase and the law (pcvg_law.h); saving,
 * restoring and serialising a state copy it whole (memcpy of sizeof(pcvg_state)).
 * It is the C twin of pcvg_fmu/fmi/slaves/controller.py and fmi/compat.py (StepContract, checked access).
 */
#ifndef PCVG_MODEL_H
#define PCVG_MODEL_H

#include <stddef.h>
#include "pcvg_law.h"   /* the law, and the generated pcvg_config.h */

#define PCVG_NIN (4 * PCVG_N)
#define PCVG_NOUTV (PCVG_NOUT * PCVG_N)
#define PCVG_NVALUES (PCVG_NPAR + PCVG_NIN + PCVG_NOUTV)

/* Status, in the order of fmi2Status / fmi3Status. */
enum { PCVG_OK = 0, PCVG_WARNING = 1, PCVG_DISCARD = 2, PCVG_ERROR = 3, PCVG_FATAL = 4 };

/* Where an instance is in the FMI state machine. */
enum { PCVG_INSTANTIATED = 0, PCVG_INITIALIZING = 1, PCVG_STEPPING = 2, PCVG_TERMINATED = 3 };

/* The message buffer every call may fill. */
#define PCVG_MSG 512

/* setDebugLogging's rule, for both FMI versions: every one of the n categories must be one of the
 * modelDescription.xml's <LogCategories> (pcvg_fmu.fmi.native_build).  0, or 1 with the reason in msg
 * (`function`: the FMI function's name, for the message). */
int pcvg_check_log_categories(size_t n, const char *const categories[], const char *function, char *msg);

typedef struct {
    double value[PCVG_NVALUES];   /* parameters, inputs, outputs */
    double t0;                    /* start time: ticks are at t0 + k Ts */
    double time;                  /* the FMU's time: where the next doStep must start */
    long long next_tick;          /* index of the next controller sample */
    int phase;                    /* STEPPING: the law is set up (initialisation succeeded) */
    int failed_init;              /* exitInitializationMode refused the parameters */
    char init_error[PCVG_MSG];    /* why */
} pcvg_vars;

typedef struct {
    pcvg_vars v;
    pcvg_law law;                 /* the controller (set up from phase STEPPING on) */
} pcvg_state;

/* sizeof(pcvg_state). */
size_t pcvg_state_bytes(void);
/* sizeof(pcvg_law): the scratch copy doStep needs to roll back a refused step. */
size_t pcvg_scratch_bytes(void);

/* Start values, phase INSTANTIATED, t0 = time = 0. */
void pcvg_state_reset(pcvg_state *s);
/* Start time (fmi2SetupExperiment / fmi3EnterInitializationMode). */
void pcvg_set_start_time(pcvg_state *s, double t0);

/* Check every parameter against the range table and the core's rules; on success set up the controller,
 * the initial outputs, and enter STEPPING.  Returns PCVG_OK or PCVG_ERROR with msg naming the parameter. */
int pcvg_exit_initialization(pcvg_state *s, char *msg);

/* doStep(t, h) in phase STEPPING (the caller's phase mask, pcvg_framework.c, is the one state machine): the
 * contract, then every tick in [t, t + h).  scratch: pcvg_scratch_bytes() bytes. */
int pcvg_do_step(pcvg_state *s, void *scratch, double t, double h, char *msg);

/* Flat index of a value: what it is. */
enum { PCVG_PARAMETER = 0, PCVG_INPUT = 1, PCVG_OUTPUT = 2 };
int pcvg_index_causality(int index);
int pcvg_index_is_boolean(int index);
/* FMI name of a flat index ("k2[1]", "q[2]", "tau[1]") into buf. */
void pcvg_index_name(int index, char *buf, size_t len);

/* Read or write one value by flat index; writing (in a phase the caller allows) checks the causality: an output
 * is refused, a parameter once STEPPING (msg says why).  Booleans are stored as 0.0 / 1.0. */
double pcvg_get(const pcvg_state *s, int index);
int pcvg_set(pcvg_state *s, int index, double value, char *msg);

/* A serialized FMU state: a header (magic, layout version, size) and the state block.  Size in bytes of
 * one; write one (0, or nonzero if size is too small); read one into a state block (0, 1 wrong size, 2 not
 * a state of this FMU's layout). */
size_t pcvg_serialized_bytes(void);
int pcvg_serialize(const void *state, unsigned char *bytes, size_t size);
int pcvg_deserialize(const unsigned char *bytes, size_t size, void *state);

#endif
