/* pcvg_framework.h: the FMI-version-independent part of the native controller FMUs (pcvg_framework.c), under
 * the thin FMI 2 (fmi2_glue.c) and FMI 3 (fmi3_glue.c) entry points, in the shape of the plant side
 * (plant_models/native/plant_core.h) and of the Reference-FMUs' cosimulation.c.
 *
 * It holds the instance (name, the host's logger behind an adapter, memory functions, debug logging, the
 * state and the scratch block), the instantiation checks, logging, the life cycle with one allowed-phase
 * mask per function (pcvg_fw_check_phase), checked get/set by value reference, the refusal of types the FMU
 * has none of, the FMU state (tagged with the FMU it belongs to) and its serialisation, doStep and the
 * errors of unsupported functions.  The controller itself (variables, rules, doStep contract) is
 * pcvg_model.h's; this file uses only its API.
 */
#ifndef PCVG_FRAMEWORK_H
#define PCVG_FRAMEWORK_H

#include <stddef.h>

#include "pcvg_model.h"

typedef struct pcvg_instance pcvg_instance;

/* The FMI layer's adapter to the host's logger; the message is complete text (no format arguments). */
typedef void (*pcvg_logger)(const pcvg_instance *c, int status, const char *category, const char *message);

struct pcvg_instance {
    char *name;
    pcvg_logger logger;                    /* the FMI layer's adapter (NULL: no logging) */
    void (*host)(void);                    /* the host's logger function, cast back by the adapter */
    void *env;                             /* the host's component environment / instance environment */
    void *(*alloc)(size_t n, size_t size); /* calloc-like: the host's (FMI 2) or calloc */
    void (*release)(void *p);              /* the host's (FMI 2) or free */
    const char *real_type;                 /* "Real" (FMI 2) or "Float64" (FMI 3), for messages */
    int logging_on;                        /* debug logging: messages of status OK are sent only when on */
    pcvg_state *s;                         /* pcvg_state_bytes() */
    void *scratch;                         /* pcvg_scratch_bytes(): doStep's roll-back copy */
    char msg[PCVG_MSG];                    /* the last message, and pcvg_model's message buffer */
};

/* New instance in phase INSTANTIATED, or NULL (logged through `logger`) for an empty name, a wrong GUID /
 * instantiation token or no memory.  alloc / release NULL: calloc / free. */
pcvg_instance *pcvg_fw_new(const char *name, const char *token, pcvg_logger logger, void (*host)(void), void *env,
                           void *(*alloc)(size_t, size_t), void (*release)(void *), const char *real_type,
                           int logging_on, const char *function);
void pcvg_fw_free(pcvg_instance *c);

/* Log a message (printf format); OK messages only with debug logging on.  The text is kept in c->msg. */
void pcvg_fw_log(pcvg_instance *c, int status, const char *format, ...);
/* Log through a logger before there is an instance (instantiation refusals): the same categories. */
void pcvg_fw_log_orphan(const char *name, pcvg_logger logger, void (*host)(void), void *env, int status,
                        const char *format, ...);

int pcvg_fw_set_debug_logging(pcvg_instance *c, int logging_on, size_t n, const char *const categories[],
                              const char *function);

/* Refuse a call in the wrong phase: PCVG_OK if the phase is one of `allowed` (a bit mask of PCVG_MASK). */
#define PCVG_MASK(phase) (1u << (phase))
#define PCVG_ANY_PHASE (PCVG_MASK(PCVG_INSTANTIATED) | PCVG_MASK(PCVG_INITIALIZING) | PCVG_MASK(PCVG_STEPPING) \
                        | PCVG_MASK(PCVG_TERMINATED))
int pcvg_fw_check_phase(pcvg_instance *c, unsigned allowed, const char *function);

/* Life cycle.  FMI 2: setup then enter; FMI 3: enterInitializationMode does both. */
int pcvg_fw_setup(pcvg_instance *c, double start_time, const char *function);
int pcvg_fw_enter_initialization(pcvg_instance *c, const char *function);
int pcvg_fw_exit_initialization(pcvg_instance *c, const char *function);
int pcvg_fw_terminate(pcvg_instance *c, const char *function);
int pcvg_fw_reset(pcvg_instance *c, const char *function);

/* Get / set the Real (FMI 2) / Float64 (FMI 3) or Boolean values of variables by value reference: every
 * element of each variable, in order; nvalues is the length of `values` (FMI 2: nvr), checked against the
 * elements. */
int pcvg_fw_get_real(pcvg_instance *c, const unsigned *vr, size_t nvr, double *values, size_t nvalues,
                     const char *function);
int pcvg_fw_set_real(pcvg_instance *c, const unsigned *vr, size_t nvr, const double *values, size_t nvalues,
                     const char *function);
/* Booleans, whatever the FMI version's Boolean type: get writes element k through put(values, k, flag), set
 * reads it through take(values, k). */
int pcvg_fw_get_boolean(pcvg_instance *c, const unsigned *vr, size_t nvr, void *values, size_t nvalues,
                        void (*put)(void *values, size_t k, int flag), const char *function);
int pcvg_fw_set_boolean(pcvg_instance *c, const unsigned *vr, size_t nvr, const void *values, size_t nvalues,
                        int (*take)(const void *values, size_t k), const char *function);
/* A type this FMU has no variable of: OK for none, else Error. */
int pcvg_fw_refuse_type(pcvg_instance *c, size_t nvr, const char *type, const char *function);
int pcvg_fw_unsupported(pcvg_instance *c, const char *function, const char *why);

/* doStep (pcvg_model's contract), and the FMU's time (where the next step must start). */
int pcvg_fw_do_step(pcvg_instance *c, double t, double h, const char *function);
double pcvg_fw_time(const pcvg_instance *c);

/* FMU state: a tag naming this FMU, then the state block.  Another FMU's state is refused. */
int pcvg_fw_get_state(pcvg_instance *c, void **state, const char *function);
int pcvg_fw_set_state(pcvg_instance *c, const void *state, const char *function);
int pcvg_fw_free_state(pcvg_instance *c, void **state, const char *function);
int pcvg_fw_serialized_size(pcvg_instance *c, const void *state, size_t *size, const char *function);
int pcvg_fw_serialize(pcvg_instance *c, const void *state, unsigned char *bytes, size_t size, const char *function);
int pcvg_fw_deserialize(pcvg_instance *c, const unsigned char *bytes, size_t size, void **state,
                        const char *function);

#endif
