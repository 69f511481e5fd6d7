/* plant_core.c: the plant FMUs' life cycle, checked get/set, doStep contract and FMU state (plant_core.h).
 *
 * The rules are those of the Python plant FMUs (plant_models.fmi.base.PlantSlave and .limits):
 * - a parameter outside its limit, or against its model's own rule, fails exitInitializationMode with
 *   PLANT_ERROR and "invalid parameter: <name> = <value>: <rule>";
 * - doStep refuses (PLANT_ERROR) a step after terminate or before initialisation, a non-finite time or step,
 *   a step <= 0 or > PLANT_MAX_STEP, and a step that does not start at the FMU's time (within
 *   PLANT_TIME_TOLERANCE, relative above 1 s);
 * - a non-finite input, a step that diverges and a step that would publish a non-finite output are
 *   discarded (PLANT_DISCARD): the arm and the outputs keep their values;
 * - unknown value references, writes to outputs and writes to parameters after initialisation fail with
 *   PLANT_ERROR and a message naming the variable.
 * Messages go to the host's logger; status-OK messages only with debug logging on.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plant_core.h"

static const plant_variable VARIABLES[PLANT_N_VARIABLES] = PLANT_VARIABLES;
static const int ELEMENTS[PLANT_N_ELEMENTS] = PLANT_ELEMENTS;
static const int VR_TABLE[PLANT_VR_COUNT] = PLANT_VR_TABLE;          /* value reference -> variable, or -1 */
static const char *const PARAM_NAMES[PLANT_N_PARAMS] = PLANT_PARAM_NAMES;
static const char *const INPUT_NAMES[PLANT_N_INPUTS] = PLANT_INPUT_NAMES;
static const char *const OUTPUT_NAMES[PLANT_N_OUTPUTS] = PLANT_OUTPUT_NAMES;
static const double PARAM_DEFAULTS[PLANT_N_PARAMS] = PLANT_PARAM_DEFAULTS;
static const double INPUT_START[PLANT_N_INPUTS] = PLANT_INPUT_START;
static const double OUTPUT_INITIAL[PLANT_N_OUTPUTS] = PLANT_OUTPUT_INITIAL;
static const int OUTPUT_FEEDTHROUGH[PLANT_N_OUTPUTS] = PLANT_OUTPUT_FEEDTHROUGH;
static const plant_limit LIMITS[PLANT_N_PARAMS] = PLANT_PARAM_LIMITS;

static const char *const MODE_NAMES[] = {"instantiated", "initialization mode", "step complete", "terminated"};

/* ------------------------------------------------------------------------------------------- messages */
const char *plant_repr(double v, char *buf, size_t size)
{
    char digits[40];
    const char *e;
    int p, exponent;

    if (isnan(v)) {
        snprintf(buf, size, "nan");
        return buf;
    }
    if (isinf(v)) {
        snprintf(buf, size, v > 0 ? "inf" : "-inf");
        return buf;
    }
    for (p = 1; p <= 17; p++) {                 /* the shortest digits that read back as v */
        snprintf(digits, sizeof digits, "%.*e", p - 1, v);
        if (strtod(digits, NULL) == v) break;
    }
    if (p > 17) p = 17;
    e = strchr(digits, 'e');
    exponent = e ? atoi(e + 1) : 0;
    if (exponent >= -4 && exponent < 16) {      /* Python's repr switches to the exponent outside this */
        int decimals = p - 1 - exponent;
        if (decimals > 0) snprintf(buf, size, "%.*f", decimals, v);
        else snprintf(buf, size, "%.0f.0", v);
    } else {
        snprintf(buf, size, "%s", digits);
    }
    return buf;
}

static const char *category_of(plant_status status)
{
    switch (status) {
    case PLANT_OK: return "logAll";
    case PLANT_WARNING: return "logStatusWarning";
    case PLANT_DISCARD: return "logStatusDiscard";
    case PLANT_ERROR: return "logStatusError";
    default: return "logStatusFatal";
    }
}

static void vlog(const plant_instance *c, plant_status status, const char *format, va_list args)
{
    char message[2 * PLANT_MESSAGE_SIZE];

    if (c == NULL || c->logger == NULL || (status == PLANT_OK && !c->logging_on)) return;
    vsnprintf(message, sizeof message, format, args);
    c->logger(c, status, category_of(status), message);
}

void plant_log(const plant_instance *c, plant_status status, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vlog(c, status, format, args);
    va_end(args);
}

static plant_status fail(plant_instance *c, plant_status status, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vlog(c, status, format, args);
    va_end(args);
    return status;
}

/* ------------------------------------------------------------------------------------------ life cycle */
static void set_defaults(plant_state *s)
{
    memset(s, 0, sizeof *s);
    s->mode = PLANT_INSTANTIATED;
    memcpy(s->p, PARAM_DEFAULTS, sizeof s->p);
    memcpy(s->u, INPUT_START, sizeof s->u);
    memcpy(s->y, OUTPUT_INITIAL, sizeof s->y);
}

plant_instance *plant_new(const char *name, const char *token, plant_logger logger, void (*host)(void), void *env,
                          int logging_on, const char *function)
{
    plant_instance *c;
    size_t n;

    if (name == NULL || name[0] == '\0' || token == NULL || strcmp(token, PLANT_GUID) != 0) {
        plant_instance *probe = (plant_instance *)calloc(1, sizeof *probe);
        if (probe != NULL) {
            probe->name = (char *)(name ? name : "");
            probe->logger = logger;
            probe->host = host;
            probe->env = env;
            if (name == NULL || name[0] == '\0')
                plant_log(probe, PLANT_ERROR, "%s: the instance name must not be empty", function);
            else
                plant_log(probe, PLANT_ERROR, "%s: the GUID / instantiation token \"%s\" is not this FMU's "
                          "(%s \"%s\"): the modelDescription.xml does not belong to this binary", function,
                          token ? token : "(null)", PLANT_MODEL_IDENTIFIER, PLANT_GUID);
            free(probe);
        }
        return NULL;
    }
    c = (plant_instance *)calloc(1, sizeof *c);
    n = strlen(name) + 1;
    if (c != NULL) c->name = (char *)malloc(n);
    if (c == NULL || c->name == NULL) {
        free(c);
        return NULL;
    }
    memcpy(c->name, name, n);
    c->logger = logger;
    c->host = host;
    c->env = env;
    c->logging_on = logging_on;
    set_defaults(&c->s);
    return c;
}

void plant_free(plant_instance *c)
{
    if (c == NULL) return;
    free(c->name);
    free(c);
}

static const char *const LOG_CATEGORIES[] = {"logStatusWarning", "logStatusDiscard", "logStatusError",
                                             "logStatusFatal", "logAll"};

plant_status plant_set_debug_logging(plant_instance *c, int logging_on, size_t n, const char *const categories[],
                                     const char *function)
{
    size_t i, k;
    if (n > 0 && categories == NULL) {
        plant_log(c, PLANT_ERROR, "%s: the categories are NULL", function);
        return PLANT_ERROR;
    }
    for (i = 0; i < n; i++) {
        int known = 0;
        for (k = 0; k < sizeof LOG_CATEGORIES / sizeof LOG_CATEGORIES[0]; k++)
            known |= categories[i] != NULL && strcmp(categories[i], LOG_CATEGORIES[k]) == 0;
        if (!known) {
            plant_log(c, PLANT_ERROR, "%s: unknown log category \"%s\"", function,
                      categories[i] ? categories[i] : "(null)");
            return PLANT_ERROR;
        }
    }
    c->logging_on = logging_on;
    return PLANT_OK;
}

plant_status plant_check_mode(plant_instance *c, unsigned allowed, const char *function)
{
    if (allowed & PLANT_MASK(c->s.mode)) return PLANT_OK;
    if (c->s.mode == PLANT_TERMINATED)
        return fail(c, PLANT_ERROR, "%s after terminate: the instance is terminated (reset or free it)", function);
    return fail(c, PLANT_ERROR, "%s is not allowed in the state %s", function, MODE_NAMES[c->s.mode]);
}

plant_status plant_setup(plant_instance *c, double start_time, const char *function)
{
    char a[40];
    plant_status status = plant_check_mode(c, PLANT_MASK(PLANT_INSTANTIATED), function);

    if (status != PLANT_OK) return status;
    if (!isfinite(start_time))
        return fail(c, PLANT_ERROR, "%s: start time = %s: must be finite", function,
                    plant_repr(start_time, a, sizeof a));
    c->s.t0 = c->s.time = start_time;
    return PLANT_OK;
}

plant_status plant_enter_initialization(plant_instance *c, const char *function)
{
    plant_status status = plant_check_mode(c, PLANT_MASK(PLANT_INSTANTIATED), function);
    if (status == PLANT_OK) c->s.mode = PLANT_INITIALIZATION;
    return status;
}

/* plant_models.fmi.limits.check_parameters: the first parameter outside its range, or -1. */
static int check_limits(const double *p)
{
    int k;
    for (k = 0; k < PLANT_N_PARAMS; k++) {
        const plant_limit *l = &LIMITS[k];
        double v = p[k];
        int ok;
        if (!l->has_limit) continue;
        if (isinf(v)) ok = v > 0 ? l->pos_inf_ok : l->neg_inf_ok;
        else ok = !isnan(v) && (l->lo_open ? v > l->lo : v >= l->lo) && v <= l->hi && (!l->integer || v == floor(v));
        if (!ok) return k;
    }
    return -1;
}

plant_status plant_exit_initialization(plant_instance *c, const char *function)
{
    char why[PLANT_MESSAGE_SIZE], a[40];
    plant_status status = plant_check_mode(c, PLANT_MASK(PLANT_INITIALIZATION), function);
    int bad;

    if (status != PLANT_OK) return status;
    bad = check_limits(c->s.p);
    if (bad >= 0)
        return fail(c, PLANT_ERROR, "%s: invalid parameter: %s = %s: %s", function, PARAM_NAMES[bad],
                    plant_repr(c->s.p[bad], a, sizeof a), LIMITS[bad].rule);
    if (plant_model_init(&c->s.model, c->s.p, c->s.t0, why, sizeof why))
        return fail(c, PLANT_ERROR, "%s: invalid parameter: %s", function, why);
    plant_model_publish(&c->s.model, c->s.y);
    c->s.time = c->s.t0;
    c->s.mode = PLANT_STEP_COMPLETE;
    return PLANT_OK;
}

plant_status plant_terminate(plant_instance *c, const char *function)
{
    plant_status status = plant_check_mode(c, PLANT_MASK(PLANT_STEP_COMPLETE), function);
    if (status == PLANT_OK) c->s.mode = PLANT_TERMINATED;
    return status;
}

plant_status plant_reset(plant_instance *c)
{
    set_defaults(&c->s);
    return PLANT_OK;
}

/* ------------------------------------------------------------------------------------------- get / set */
/* The variable of a value reference, or -1 (logged). */
static int lookup(plant_instance *c, unsigned vr, const char *function)
{
    int v = vr < (unsigned)PLANT_VR_COUNT ? VR_TABLE[vr] : -1;
    if (v < 0) fail(c, PLANT_ERROR, "%s: valueReference %u is not a variable of this FMU", function, vr);
    return v;
}

/* Every element of the variables vr[0..nvr), checked: the count of their elements, or -1 (logged). */
static long count_elements(plant_instance *c, const unsigned *vr, size_t nvr, size_t nvalues, const char *function)
{
    size_t i, total = 0;
    if (nvr > 0 && vr == NULL) {
        fail(c, PLANT_ERROR, "%s: the value references are NULL", function);
        return -1;
    }
    for (i = 0; i < nvr; i++) {
        int v = lookup(c, vr[i], function);
        if (v < 0) return -1;
        total += (size_t)VARIABLES[v].count;
    }
    if (total != nvalues) {
        fail(c, PLANT_ERROR, "%s: %lu values given for %lu elements of the %lu variables", function,
             (unsigned long)nvalues, (unsigned long)total, (unsigned long)nvr);
        return -1;
    }
    return (long)total;
}

plant_status plant_get_real(plant_instance *c, const unsigned *vr, size_t nvr, double *values, size_t nvalues,
                            const char *function)
{
    double y[PLANT_N_OUTPUTS];
    const double *out = c->s.y;
    size_t i, n = 0;
    int k, feedthrough = 0;

    if (count_elements(c, vr, nvr, nvalues, function) < 0) return PLANT_ERROR;
    if (nvalues > 0 && values == NULL) return fail(c, PLANT_ERROR, "%s: the values are NULL", function);
    for (i = 0; i < nvr && !feedthrough; i++) {
        const plant_variable *var = &VARIABLES[VR_TABLE[vr[i]]];
        if (var->cls == PLANT_OUTPUT)
            for (k = 0; k < var->count; k++) feedthrough |= OUTPUT_FEEDTHROUGH[ELEMENTS[var->first + k]];
    }
    if (feedthrough) {      /* direct feedthrough: computed now from the current inputs (Python: the getter) */
        memcpy(y, c->s.y, sizeof y);
        plant_model_feedthrough(&c->s.model, c->s.mode == PLANT_STEP_COMPLETE || c->s.mode == PLANT_TERMINATED,
                                c->s.u, y);
        out = y;
    }
    for (i = 0; i < nvr; i++) {
        const plant_variable *var = &VARIABLES[VR_TABLE[vr[i]]];
        const double *store = var->cls == PLANT_PARAMETER ? c->s.p : var->cls == PLANT_INPUT ? c->s.u : out;
        if (var->cls == PLANT_INDEPENDENT) {
            values[n++] = c->s.time;
            continue;
        }
        for (k = 0; k < var->count; k++) values[n++] = store[ELEMENTS[var->first + k]];
    }
    return PLANT_OK;
}

plant_status plant_set_real(plant_instance *c, const unsigned *vr, size_t nvr, const double *values,
                            size_t nvalues, const char *function)
{
    const unsigned allowed = PLANT_MASK(PLANT_INSTANTIATED) | PLANT_MASK(PLANT_INITIALIZATION)
                             | PLANT_MASK(PLANT_STEP_COMPLETE);
    plant_status status = plant_check_mode(c, allowed, function);
    size_t i, n = 0;
    int k;

    if (status != PLANT_OK) return status;
    if (count_elements(c, vr, nvr, nvalues, function) < 0) return PLANT_ERROR;
    if (nvalues > 0 && values == NULL) return fail(c, PLANT_ERROR, "%s: the values are NULL", function);
    for (i = 0; i < nvr; i++) {     /* all or nothing: every reference is checked before any value is set */
        const plant_variable *var = &VARIABLES[VR_TABLE[vr[i]]];
        if (var->cls == PLANT_OUTPUT)
            return fail(c, PLANT_ERROR, "%s: %s (valueReference %u) is an output: only inputs and parameters can be "
                        "set", function, var->name, vr[i]);
        if (var->cls == PLANT_INDEPENDENT)
            return fail(c, PLANT_ERROR, "%s: %s (valueReference %u) is the independent variable: only inputs and "
                        "parameters can be set", function, var->name, vr[i]);
        if (var->cls == PLANT_PARAMETER && c->s.mode == PLANT_STEP_COMPLETE)
            return fail(c, PLANT_ERROR, "%s: %s (valueReference %u) is a fixed parameter: set it before "
                        "exitInitializationMode", function, var->name, vr[i]);
    }
    for (i = 0; i < nvr; i++) {
        const plant_variable *var = &VARIABLES[VR_TABLE[vr[i]]];
        double *store = var->cls == PLANT_PARAMETER ? c->s.p : c->s.u;
        for (k = 0; k < var->count; k++) store[ELEMENTS[var->first + k]] = values[n++];
    }
    return PLANT_OK;
}

plant_status plant_refuse_type(plant_instance *c, const unsigned *vr, size_t nvr, const char *type,
                               const char *function)
{
    size_t i;
    if (nvr > 0 && vr == NULL) return fail(c, PLANT_ERROR, "%s: the value references are NULL", function);
    for (i = 0; i < nvr; i++) {
        int v = vr[i] < (unsigned)PLANT_VR_COUNT ? VR_TABLE[vr[i]] : -1;
        if (v < 0)
            return fail(c, PLANT_ERROR, "%s: valueReference %u is not a variable of this FMU", function, vr[i]);
        return fail(c, PLANT_ERROR, "%s: %s (valueReference %u) is not a %s variable (this FMU has only Real ones)",
                    function, VARIABLES[v].name, vr[i], type);
    }
    return PLANT_OK;
}

plant_status plant_unsupported(plant_instance *c, const char *function, const char *why)
{
    return fail(c, PLANT_ERROR, "%s is not supported: %s", function, why);
}

/* ---------------------------------------------------------------------------------------------- doStep */
plant_status plant_do_step(plant_instance *c, double t, double h, const char *function)
{
    plant_model saved;
    double y_saved[PLANT_N_OUTPUTS];
    char why[PLANT_MESSAGE_SIZE], a[40], b[40];
    int k;

    if (c->s.mode == PLANT_TERMINATED)
        return fail(c, PLANT_ERROR, "%s after terminate: the instance is terminated (reset or free it)", function);
    if (c->s.mode != PLANT_STEP_COMPLETE)
        return fail(c, PLANT_ERROR, "%s before a successful initialisation (%s)", function, MODE_NAMES[c->s.mode]);
    /* PlantSlave._refusal */
    if (!(isfinite(t) && isfinite(h)))
        return fail(c, PLANT_ERROR, "%s(t = %s, h = %s): time and step must be finite", function,
                    plant_repr(t, a, sizeof a), plant_repr(h, b, sizeof b));
    if (!(0.0 < h && h <= PLANT_MAX_STEP))
        return fail(c, PLANT_ERROR, "%s(h = %g s): the step must be > 0 and <= %g s", function, h, PLANT_MAX_STEP);
    if (fabs(t - c->s.time) > PLANT_TIME_TOLERANCE * fmax(1.0, fabs(c->s.time)))
        return fail(c, PLANT_ERROR, "%s(t = %.12g s): the FMU is at t = %.12g s; a step must start where the last "
                    "one ended (roll back with setFMUstate)", function, t, c->s.time);
    /* PlantSlave.do_step */
    for (k = 0; k < PLANT_N_INPUTS; k++) {
        if (!isfinite(c->s.u[k])) {
            return fail(c, PLANT_DISCARD, "%s: input %s = %s at t = %g s must be finite (the step is refused; the "
                        "outputs keep their values)", function, INPUT_NAMES[k], plant_repr(c->s.u[k], a, sizeof a), t);
        }
    }
    memcpy(&saved, &c->s.model, sizeof saved);
    memcpy(y_saved, c->s.y, sizeof y_saved);
    if (plant_model_step(&c->s.model, c->s.u, h, why, sizeof why)) {
        memcpy(&c->s.model, &saved, sizeof saved);
        return fail(c, PLANT_DISCARD, "%s: at t = %g s: %s", function, t, why);
    }
    plant_model_publish(&c->s.model, c->s.y);
    for (k = 0; k < PLANT_N_OUTPUTS; k++) {
        if (!OUTPUT_FEEDTHROUGH[k] && !isfinite(c->s.y[k])) {
            plant_repr(c->s.y[k], a, sizeof a);
            memcpy(&c->s.model, &saved, sizeof saved);
            memcpy(c->s.y, y_saved, sizeof y_saved);
            return fail(c, PLANT_DISCARD, "%s: output %s = %s at t = %g s is not finite: the step is refused and the "
                        "outputs keep their last finite values", function, OUTPUT_NAMES[k], a, t);
        }
    }
    c->s.time = t + h;
    return PLANT_OK;
}

/* ------------------------------------------------------------------------------------------- FMU state */
#define PLANT_STATE_TAG "plant_models native state 2 " PLANT_GUID

static int is_ours(const plant_saved_state *saved)
{
    return strncmp(saved->tag, PLANT_STATE_TAG, sizeof saved->tag) == 0 && saved->state.mode >= PLANT_INSTANTIATED
           && saved->state.mode <= PLANT_TERMINATED;
}

plant_status plant_get_state(plant_instance *c, void **state, const char *function)
{
    plant_saved_state *saved;

    if (state == NULL) return fail(c, PLANT_ERROR, "%s: the state pointer is NULL", function);
    saved = (plant_saved_state *)*state;
    if (saved != NULL && !is_ours(saved))
        return fail(c, PLANT_ERROR, "%s: the state to overwrite is not a state of this FMU", function);
    if (saved == NULL) {
        saved = (plant_saved_state *)calloc(1, sizeof *saved);
        if (saved == NULL) return fail(c, PLANT_ERROR, "%s: out of memory", function);
    }
    strncpy(saved->tag, PLANT_STATE_TAG, sizeof saved->tag);
    memcpy(&saved->state, &c->s, sizeof saved->state);
    *state = saved;
    return PLANT_OK;
}

plant_status plant_set_state(plant_instance *c, const void *state, const char *function)
{
    const plant_saved_state *saved = (const plant_saved_state *)state;
    if (saved == NULL) return fail(c, PLANT_ERROR, "%s: the state is NULL", function);
    if (!is_ours(saved)) return fail(c, PLANT_ERROR, "%s: the state is not a state of this FMU", function);
    memcpy(&c->s, &saved->state, sizeof c->s);
    return PLANT_OK;
}

/* FMI 2.0.4 and 3.0, fmi2FreeFMUstate / fmi3FreeFMUState: "If a null pointer is provided, the call is ignored." */
plant_status plant_free_state(plant_instance *c, void **state, const char *function)
{
    (void)c;
    (void)function;
    if (state == NULL || *state == NULL) return PLANT_OK;
    free(*state);
    *state = NULL;
    return PLANT_OK;
}

size_t plant_serialized_size(void)
{
    return sizeof(plant_saved_state);
}

plant_status plant_serialize(plant_instance *c, const void *state, char *buffer, size_t size, const char *function)
{
    const plant_saved_state *saved = (const plant_saved_state *)state;
    if (saved == NULL || !is_ours(saved))
        return fail(c, PLANT_ERROR, "%s: the state is not a state of this FMU", function);
    if (buffer == NULL || size < sizeof *saved)
        return fail(c, PLANT_ERROR, "%s: the buffer of %lu bytes is too small for the %lu of a state", function,
                    (unsigned long)size, (unsigned long)sizeof *saved);
    memcpy(buffer, saved, sizeof *saved);
    return PLANT_OK;
}

plant_status plant_deserialize(plant_instance *c, const char *buffer, size_t size, void **state,
                               const char *function)
{
    plant_saved_state probe, *saved;

    if (state == NULL) return fail(c, PLANT_ERROR, "%s: the state pointer is NULL", function);
    if (buffer == NULL || size != sizeof probe)
        return fail(c, PLANT_ERROR, "%s: %lu bytes are not a serialized state of this FMU (%lu bytes)", function,
                    (unsigned long)size, (unsigned long)sizeof probe);
    memcpy(&probe, buffer, sizeof probe);
    if (!is_ours(&probe))
        return fail(c, PLANT_ERROR, "%s: the bytes are not a serialized state of this FMU (%s)", function,
                    PLANT_MODEL_IDENTIFIER);
    saved = (plant_saved_state *)*state;
    if (saved != NULL && !is_ours(saved))
        return fail(c, PLANT_ERROR, "%s: the state to overwrite is not a state of this FMU", function);
    if (saved == NULL) {
        saved = (plant_saved_state *)malloc(sizeof *saved);
        if (saved == NULL) return fail(c, PLANT_ERROR, "%s: out of memory", function);
    }
    memcpy(saved, &probe, sizeof probe);
    *state = saved;
    return PLANT_OK;
}
