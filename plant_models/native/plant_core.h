/* plant_core.h: the FMI-version-independent part of the plant FMUs (plant_core.c), under the thin FMI 2
 * (plant_fmi2.c) and FMI 3 (plant_fmi3.c) entry points, after the Reference-FMUs' cosimulation.c.
 *
 * It holds the doStep contract of plant_models.fmi.base.PlantSlave (step size and time checks, non-finite
 * inputs and outputs refused with the outputs kept), the parameter limits of plant_models.fmi.limits, the
 * checked get/set by value reference, the life cycle, and the FMU state.  An instance's whole simulation
 * state is one struct without pointers (plant_state): get/set FMU state and (de)serialisation copy it.
 */
#ifndef PLANT_CORE_H
#define PLANT_CORE_H

#include <stddef.h>

#include "plant.h"

/* Statuses, numbered as fmi2Status and fmi3Status are. */
typedef enum { PLANT_OK = 0, PLANT_WARNING = 1, PLANT_DISCARD = 2, PLANT_ERROR = 3, PLANT_FATAL = 4 } plant_status;

/* Life cycle (FMI 2 co-simulation states; FMI 3 maps its own onto them). */
typedef enum {
    PLANT_INSTANTIATED = 0,
    PLANT_INITIALIZATION = 1,
    PLANT_STEP_COMPLETE = 2,
    PLANT_TERMINATED = 3
} plant_mode;

typedef struct plant_instance plant_instance;

/* The FMI layer's adapter to the host's logger; the message is complete (no format arguments). */
typedef void (*plant_logger)(const plant_instance *c, plant_status status, const char *category,
                             const char *message);

/* Everything a saved FMU state restores: the life-cycle state, time, parameters, inputs, outputs, the arm. */
typedef struct {
    int mode;
    double t0;          /* start time (setupExperiment / enterInitializationMode) */
    double time;        /* where the next doStep must start */
    double p[PLANT_N_PARAMS];
    double u[PLANT_N_INPUTS];
    double y[PLANT_N_OUTPUTS];
    plant_model model;
} plant_state;

/* A saved FMU state: a tag naming the FMU it belongs to, and the state. */
typedef struct {
    char tag[96];
    plant_state state;
} plant_saved_state;

struct plant_instance {
    char *name;
    plant_logger logger;    /* the FMI layer's adapter (NULL: no logging) */
    void (*host)(void);     /* the host's logger function, cast back by the adapter */
    void *env;              /* the host's component environment / instance environment */
    int logging_on;         /* debug logging: messages of status OK are sent only when on */
    plant_state s;
};

/* New instance with the defaults, or NULL (logged) for a wrong GUID / instantiation token or no memory. */
plant_instance *plant_new(const char *name, const char *token, plant_logger logger, void (*host)(void), void *env,
                          int logging_on, const char *function);
void plant_free(plant_instance *c);
void plant_log(const plant_instance *c, plant_status status, const char *format, ...);

/* setDebugLogging's rule, for both FMI versions: every one of the n categories must be one of the
 * modelDescription.xml's <LogCategories> (plant_models.native.generate.LOG_CATEGORIES); else Error, logged
 * (naming the category). */
plant_status plant_set_debug_logging(plant_instance *c, int logging_on, size_t n, const char *const categories[],
                                     const char *function);

/* Refuse a call in the wrong state: PLANT_OK if `c->s.mode` is one of `allowed` (a bit mask of 1 << mode). */
plant_status plant_check_mode(plant_instance *c, unsigned allowed, const char *function);
#define PLANT_MASK(mode) (1u << (mode))

plant_status plant_setup(plant_instance *c, double start_time, const char *function);
plant_status plant_enter_initialization(plant_instance *c, const char *function);
plant_status plant_exit_initialization(plant_instance *c, const char *function);
plant_status plant_terminate(plant_instance *c, const char *function);
plant_status plant_reset(plant_instance *c);

/* Get/set the Float64 (FMI 3) / Real (FMI 2) values of variables by value reference: every element of each
 * variable, in order.  nvalues is the length of `values` (checked against the elements). */
plant_status plant_get_real(plant_instance *c, const unsigned *vr, size_t nvr, double *values, size_t nvalues,
                            const char *function);
plant_status plant_set_real(plant_instance *c, const unsigned *vr, size_t nvr, const double *values,
                            size_t nvalues, const char *function);
/* Any value reference of a type this FMU has no variable of is refused (with its name if it is one). */
plant_status plant_refuse_type(plant_instance *c, const unsigned *vr, size_t nvr, const char *type,
                               const char *function);
plant_status plant_unsupported(plant_instance *c, const char *function, const char *why);

plant_status plant_do_step(plant_instance *c, double t, double h, const char *function);

plant_status plant_get_state(plant_instance *c, void **state, const char *function);
plant_status plant_set_state(plant_instance *c, const void *state, const char *function);
plant_status plant_free_state(plant_instance *c, void **state, const char *function);
size_t plant_serialized_size(void);
plant_status plant_serialize(plant_instance *c, const void *state, char *buffer, size_t size, const char *function);
plant_status plant_deserialize(plant_instance *c, const char *buffer, size_t size, void **state,
                               const char *function);

#endif
