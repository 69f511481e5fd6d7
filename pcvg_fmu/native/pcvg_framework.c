/* pcvg_framework.c: the native controller FMUs' instance, life cycle, checked get/set, FMU state and doStep,
 * written once for FMI 2 and FMI 3 (pcvg_framework.h).
 *
 * Every entry point of fmi2_glue.c / fmi3_glue.c is one call here.  A function allowed only in some phases
 * names them in one bit mask (pcvg_fw_check_phase); the rules of the variables and of doStep are
 * pcvg_model.c's.  Messages go to the host's logger through the FMI layer's adapter; status-OK messages only
 * with debug logging on.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pcvg_framework.h"

static const char *const PHASE_NAMES[] = {"instantiated", "initialization mode", "stepping", "terminated"};

/* ------------------------------------------------------------------------------------------- messages */
static const char *category_of(int status)
{
    switch (status) {
    case PCVG_WARNING: return "logStatusWarning";
    case PCVG_DISCARD: return "logStatusDiscard";
    case PCVG_ERROR: return "logStatusError";
    case PCVG_FATAL: return "logStatusFatal";
    default: return "logAll";
    }
}

static void vlog(pcvg_instance *c, int status, const char *format, va_list args)
{
    char text[PCVG_MSG];            /* the arguments may be c->msg itself */
    vsnprintf(text, sizeof text, format, args);
    memcpy(c->msg, text, sizeof text);
    if (c->logger && (status != PCVG_OK || c->logging_on))
        c->logger(c, status, category_of(status), c->msg);
}

void pcvg_fw_log(pcvg_instance *c, int status, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vlog(c, status, format, args);
    va_end(args);
}

static int fail(pcvg_instance *c, int status, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vlog(c, status, format, args);
    va_end(args);
    return status;
}

void pcvg_fw_log_orphan(const char *name, pcvg_logger logger, void (*host)(void), void *env, int status,
                        const char *format, ...)
{
    pcvg_instance probe;
    va_list args;
    memset(&probe, 0, sizeof probe);
    probe.name = (char *)(name ? name : "");
    probe.logger = logger;
    probe.host = host;
    probe.env = env;
    va_start(args, format);
    vlog(&probe, status, format, args);
    va_end(args);
}

/* ------------------------------------------------------------------------------------------ instances */
static void *zeroed(const pcvg_instance *c, size_t n)
{
    return c->alloc ? c->alloc(n, 1) : calloc(n, 1);
}

static void release(const pcvg_instance *c, void *p)
{
    if (!p)
        return;
    if (c->release)
        c->release(p);
    else
        free(p);
}

pcvg_instance *pcvg_fw_new(const char *name, const char *token, pcvg_logger logger, void (*host)(void), void *env,
                           void *(*alloc)(size_t, size_t), void (*release_fn)(void *), const char *real_type,
                           int logging_on, const char *function)
{
    pcvg_instance tmp, *c;
    memset(&tmp, 0, sizeof tmp);
    tmp.name = (char *)(name ? name : "");
    tmp.logger = logger;
    tmp.host = host;
    tmp.env = env;
    tmp.alloc = alloc;
    tmp.release = release_fn;
    tmp.real_type = real_type;
    tmp.logging_on = logging_on ? 1 : 0;
    if (!name || !name[0]) {
        pcvg_fw_log(&tmp, PCVG_ERROR, "%s: the instance name must not be empty", function);
        return NULL;
    }
    if (!token || strcmp(token, PCVG_TOKEN) != 0) {
        pcvg_fw_log(&tmp, PCVG_ERROR, "%s: the GUID / instantiation token \"%.100s\" does not match this FMU's "
                    "modelDescription.xml (" PCVG_MODEL_IDENTIFIER " " PCVG_TOKEN ")", function,
                    token ? token : "(null)");
        return NULL;
    }
    c = (pcvg_instance *)zeroed(&tmp, sizeof *c);
    if (!c)
        return NULL;
    *c = tmp;
    c->name = (char *)zeroed(&tmp, strlen(name) + 1);
    c->s = (pcvg_state *)zeroed(&tmp, pcvg_state_bytes());
    c->scratch = zeroed(&tmp, pcvg_scratch_bytes());
    if (!c->name || !c->s || !c->scratch) {
        pcvg_fw_log(&tmp, PCVG_ERROR, "%s: out of memory", function);
        pcvg_fw_free(c);
        return NULL;
    }
    strcpy(c->name, name);
    pcvg_state_reset(c->s);
    return c;
}

void pcvg_fw_free(pcvg_instance *c)
{
    pcvg_instance copy;
    if (!c)
        return;
    copy = *c;                      /* the memory functions outlive the instance */
    release(&copy, copy.scratch);
    release(&copy, copy.s);
    release(&copy, copy.name);
    release(&copy, c);
}

int pcvg_fw_set_debug_logging(pcvg_instance *c, int logging_on, size_t n, const char *const categories[],
                              const char *function)
{
    char msg[PCVG_MSG];
    if (pcvg_check_log_categories(n, categories, function, msg))
        return fail(c, PCVG_ERROR, "%s", msg);
    c->logging_on = logging_on ? 1 : 0;
    return PCVG_OK;
}

/* ------------------------------------------------------------------------------------------ life cycle */
int pcvg_fw_check_phase(pcvg_instance *c, unsigned allowed, const char *function)
{
    const pcvg_vars *v = &c->s->v;
    if (allowed & PCVG_MASK(v->phase))
        return PCVG_OK;
    if (v->phase == PCVG_TERMINATED)
        return fail(c, PCVG_ERROR, "%s after terminate: the instance is terminated (reset or free it)", function);
    return fail(c, PCVG_ERROR, "%s is not allowed in the state %s%s%.400s%s", function, PHASE_NAMES[v->phase],
                v->failed_init ? " (the initialisation failed: " : "", v->failed_init ? v->init_error : "",
                v->failed_init ? ")" : "");
}

int pcvg_fw_setup(pcvg_instance *c, double start_time, const char *function)
{
    int status = pcvg_fw_check_phase(c, PCVG_MASK(PCVG_INSTANTIATED), function);
    if (status != PCVG_OK)
        return status;
    if (!isfinite(start_time))
        return fail(c, PCVG_ERROR, "%s: startTime = %g must be finite", function, start_time);
    pcvg_set_start_time(c->s, start_time);
    return PCVG_OK;
}

int pcvg_fw_enter_initialization(pcvg_instance *c, const char *function)
{
    int status = pcvg_fw_check_phase(c, PCVG_MASK(PCVG_INSTANTIATED), function);
    if (status == PCVG_OK)
        c->s->v.phase = PCVG_INITIALIZING;
    return status;
}

int pcvg_fw_exit_initialization(pcvg_instance *c, const char *function)
{
    int status = pcvg_fw_check_phase(c, PCVG_MASK(PCVG_INITIALIZING), function);
    if (status != PCVG_OK)
        return status;
    status = pcvg_exit_initialization(c->s, c->msg);
    if (status != PCVG_OK)
        pcvg_fw_log(c, status, "%s: %s", function, c->msg);
    return status;
}

int pcvg_fw_terminate(pcvg_instance *c, const char *function)
{
    int status = pcvg_fw_check_phase(c, PCVG_MASK(PCVG_STEPPING), function);
    if (status == PCVG_OK)
        c->s->v.phase = PCVG_TERMINATED;
    return status;
}

int pcvg_fw_reset(pcvg_instance *c, const char *function)
{
    int status = pcvg_fw_check_phase(c, PCVG_ANY_PHASE, function);
    if (status == PCVG_OK)
        pcvg_state_reset(c->s);
    return status;
}

/* ------------------------------------------------------------------------------------------- get / set */
/* The variable of value reference vr if it is one of type `type` (PCVG_TYPE_BOOLEAN or not), else NULL
 * (logged). */
static const pcvg_var *variable(pcvg_instance *c, unsigned vr, int boolean, const char *function)
{
    const pcvg_var *var;
    char name[64];
    if (vr >= PCVG_NVARS) {
        fail(c, PCVG_ERROR, "%s: valueReference %u is not a variable of this FMU", function, vr);
        return NULL;
    }
    var = &pcvg_var_table[vr];
    if ((var->type == PCVG_TYPE_BOOLEAN) != (boolean != 0)) {
        if (var->first >= 0)
            pcvg_index_name(var->first, name, sizeof name);
        else
            snprintf(name, sizeof name, "time");
        fail(c, PCVG_ERROR, "%s: %s (valueReference %u) is a %s, not a %s", function, name, vr,
             var->type == PCVG_TYPE_BOOLEAN ? "Boolean" : c->real_type, boolean ? "Boolean" : c->real_type);
        return NULL;
    }
    return var;
}

/* Every element of the variables vr[0..nvr), checked (NULL arrays, references, types, nvalues): 0, or -1
 * (logged).  Never dereferences a NULL array. */
static int check_access(pcvg_instance *c, const unsigned *vr, size_t nvr, int boolean, const void *values,
                        size_t nvalues, const char *function)
{
    size_t k, total = 0;
    if (nvr > 0 && !vr) {
        fail(c, PCVG_ERROR, "%s: the value references are NULL", function);
        return -1;
    }
    if ((nvalues > 0 || nvr > 0) && !values) {
        fail(c, PCVG_ERROR, "%s: the values are NULL", function);
        return -1;
    }
    for (k = 0; k < nvr; k++) {
        const pcvg_var *var = variable(c, vr[k], boolean, function);
        if (!var)
            return -1;
        total += (size_t)var->count;
    }
    if (total != nvalues) {
        fail(c, PCVG_ERROR, "%s: the variables hold %lu values, nValues is %lu", function, (unsigned long)total,
             (unsigned long)nvalues);
        return -1;
    }
    return 0;
}

int pcvg_fw_get_real(pcvg_instance *c, const unsigned *vr, size_t nvr, double *values, size_t nvalues,
                     const char *function)
{
    size_t k, at = 0;
    int e;
    if (check_access(c, vr, nvr, 0, values, nvalues, function) < 0)
        return PCVG_ERROR;
    for (k = 0; k < nvr; k++) {
        const pcvg_var *var = &pcvg_var_table[vr[k]];
        if (var->first < 0) {
            values[at++] = c->s->v.time;
            continue;
        }
        for (e = 0; e < var->count; e++)
            values[at++] = pcvg_get(c->s, var->first + e * var->stride);
    }
    return PCVG_OK;
}

int pcvg_fw_get_boolean(pcvg_instance *c, const unsigned *vr, size_t nvr, void *values, size_t nvalues,
                        void (*put)(void *values, size_t k, int flag), const char *function)
{
    size_t k, at = 0;
    int e;
    if (check_access(c, vr, nvr, 1, values, nvalues, function) < 0)
        return PCVG_ERROR;
    for (k = 0; k < nvr; k++) {
        const pcvg_var *var = &pcvg_var_table[vr[k]];
        for (e = 0; e < var->count; e++)
            put(values, at++, pcvg_get(c->s, var->first + e * var->stride) != 0.0);
    }
    return PCVG_OK;
}

/* Write the values, element by element, through pcvg_set (its causality and phase rules): reals, or flags
 * read through take() (boolean). */
static int set_values(pcvg_instance *c, const unsigned *vr, size_t nvr, int boolean, const void *values,
                      int (*take)(const void *values, size_t k), size_t nvalues, const char *function)
{
    const unsigned allowed = PCVG_MASK(PCVG_INSTANTIATED) | PCVG_MASK(PCVG_INITIALIZING) | PCVG_MASK(PCVG_STEPPING);
    size_t k, at = 0;
    int e, status = pcvg_fw_check_phase(c, allowed, function);
    if (status != PCVG_OK)
        return status;
    if (check_access(c, vr, nvr, boolean, values, nvalues, function) < 0)
        return PCVG_ERROR;
    for (k = 0; k < nvr; k++) {
        const pcvg_var *var = &pcvg_var_table[vr[k]];
        if (var->first < 0)
            return fail(c, PCVG_ERROR, "%s: time (valueReference %u) is the independent variable: it cannot be set",
                        function, vr[k]);
        for (e = 0; e < var->count; e++, at++) {
            double v = boolean ? (take(values, at) ? 1.0 : 0.0) : ((const double *)values)[at];
            if (pcvg_set(c->s, var->first + e * var->stride, v, c->msg) != PCVG_OK)
                return fail(c, PCVG_ERROR, "%s: %s", function, c->msg);
        }
    }
    return PCVG_OK;
}

int pcvg_fw_set_real(pcvg_instance *c, const unsigned *vr, size_t nvr, const double *values, size_t nvalues,
                     const char *function)
{
    return set_values(c, vr, nvr, 0, values, NULL, nvalues, function);
}

int pcvg_fw_set_boolean(pcvg_instance *c, const unsigned *vr, size_t nvr, const void *values, size_t nvalues,
                        int (*take)(const void *values, size_t k), const char *function)
{
    return set_values(c, vr, nvr, 1, values, take, nvalues, function);
}

int pcvg_fw_refuse_type(pcvg_instance *c, size_t nvr, const char *type, const char *function)
{
    if (nvr == 0)
        return PCVG_OK;
    return fail(c, PCVG_ERROR, "%s: this FMU has no %s variables", function, type);
}

int pcvg_fw_unsupported(pcvg_instance *c, const char *function, const char *why)
{
    return fail(c, PCVG_ERROR, "%s: %s", function, why);
}

/* --------------------------------------------------------------------------------------------- doStep */
int pcvg_fw_do_step(pcvg_instance *c, double t, double h, const char *function)
{
    int status = pcvg_fw_check_phase(c, PCVG_MASK(PCVG_STEPPING), function);
    if (status != PCVG_OK)
        return status;
    status = pcvg_do_step(c->s, c->scratch, t, h, c->msg);
    if (status != PCVG_OK)
        pcvg_fw_log(c, status, "%s: %s", function, c->msg);
    return status;
}

double pcvg_fw_time(const pcvg_instance *c)
{
    return c->s->v.time;
}

/* ------------------------------------------------------------------------------------------- FMU state */
/* A saved FMU state: the tag naming the FMU it belongs to, then the state block (pcvg_state_bytes()).  The
 * union keeps the block that follows aligned for its doubles. */
#define STATE_TAG "pcvg_fmu native controller state " PCVG_MODEL_IDENTIFIER " " PCVG_TOKEN
typedef union {
    char tag[128];
    double align_double;
    long long align_long;
} saved_header;

static pcvg_state *block_of(void *saved) { return (pcvg_state *)((char *)saved + sizeof(saved_header)); }

static size_t saved_bytes(void) { return sizeof(saved_header) + pcvg_state_bytes(); }

static int is_ours(const void *saved)
{
    return strncmp(((const saved_header *)saved)->tag, STATE_TAG, sizeof(saved_header)) == 0;
}

static void write_tag(void *saved)
{
    memset(saved, 0, sizeof(saved_header));
    strncpy(((saved_header *)saved)->tag, STATE_TAG, sizeof(saved_header) - 1);
}

int pcvg_fw_get_state(pcvg_instance *c, void **state, const char *function)
{
    void *saved;
    if (!state)
        return fail(c, PCVG_ERROR, "%s: the FMU state pointer is NULL", function);
    saved = *state;
    if (saved && !is_ours(saved))
        return fail(c, PCVG_ERROR, "%s: the FMU state to overwrite is not a state of this FMU", function);
    if (!saved) {
        saved = zeroed(c, saved_bytes());
        if (!saved)
            return fail(c, PCVG_ERROR, "%s: out of memory", function);
    }
    write_tag(saved);
    memcpy(block_of(saved), c->s, pcvg_state_bytes());
    *state = saved;
    return PCVG_OK;
}

int pcvg_fw_set_state(pcvg_instance *c, const void *state, const char *function)
{
    if (!state)
        return fail(c, PCVG_ERROR, "%s: the FMU state is NULL (freed or never taken)", function);
    if (!is_ours(state))
        return fail(c, PCVG_ERROR, "%s: the FMU state is not a state of this FMU (" PCVG_MODEL_IDENTIFIER ")",
                    function);
    memcpy(c->s, block_of((void *)state), pcvg_state_bytes());
    return PCVG_OK;
}

/* FMI 2.0.4 and 3.0, fmi2FreeFMUstate / fmi3FreeFMUState: "If a null pointer is provided, the call is ignored." */
int pcvg_fw_free_state(pcvg_instance *c, void **state, const char *function)
{
    (void)function;
    if (state && *state) {
        release(c, *state);
        *state = NULL;
    }
    return PCVG_OK;
}

int pcvg_fw_serialized_size(pcvg_instance *c, const void *state, size_t *size, const char *function)
{
    (void)state;
    if (!size)
        return fail(c, PCVG_ERROR, "%s: the size pointer is NULL", function);
    *size = sizeof(saved_header) + pcvg_serialized_bytes();
    return PCVG_OK;
}

/* The bytes: the tag, then pcvg_serialize's (its header and the state block). */
int pcvg_fw_serialize(pcvg_instance *c, const void *state, unsigned char *bytes, size_t size, const char *function)
{
    if (!state)
        return fail(c, PCVG_ERROR, "%s: the FMU state is NULL", function);
    if (!is_ours(state))
        return fail(c, PCVG_ERROR, "%s: the FMU state is not a state of this FMU", function);
    if (!bytes)
        return fail(c, PCVG_ERROR, "%s: the buffer is NULL", function);
    if (size < sizeof(saved_header)
        || pcvg_serialize(block_of((void *)state), bytes + sizeof(saved_header), size - sizeof(saved_header)) != 0)
        return fail(c, PCVG_ERROR, "%s: the buffer of %lu bytes is too small for the %lu of a state", function,
                    (unsigned long)size, (unsigned long)(sizeof(saved_header) + pcvg_serialized_bytes()));
    memcpy(bytes, state, sizeof(saved_header));
    return PCVG_OK;
}

int pcvg_fw_deserialize(pcvg_instance *c, const unsigned char *bytes, size_t size, void **state,
                        const char *function)
{
    void *saved, *mine = NULL;
    int status;
    if (!state)
        return fail(c, PCVG_ERROR, "%s: the FMU state pointer is NULL", function);
    if (!bytes)
        return fail(c, PCVG_ERROR, "%s: the serialized state is NULL", function);
    if (size != sizeof(saved_header) + pcvg_serialized_bytes())
        return fail(c, PCVG_ERROR, "%s: %lu bytes are not a serialized state of this FMU (%lu bytes)", function,
                    (unsigned long)size, (unsigned long)(sizeof(saved_header) + pcvg_serialized_bytes()));
    if (!is_ours(bytes))
        return fail(c, PCVG_ERROR, "%s: the bytes are not a serialized state of this FMU (" PCVG_MODEL_IDENTIFIER
                    ")", function);
    saved = *state;
    if (saved && !is_ours(saved))
        return fail(c, PCVG_ERROR, "%s: the FMU state to overwrite is not a state of this FMU", function);
    if (!saved) {
        saved = mine = zeroed(c, saved_bytes());
        if (!saved)
            return fail(c, PCVG_ERROR, "%s: out of memory", function);
    }
    status = pcvg_deserialize(bytes + sizeof(saved_header), size - sizeof(saved_header), block_of(saved));
    if (status != 0) {
        release(c, mine);
        return fail(c, PCVG_ERROR, "%s: %s", function, status == 1 ? "the size is not that of a state of this FMU"
                    : "the bytes are not a state of this FMU's layout");
    }
    write_tag(saved);
    *state = saved;
    return PCVG_OK;
}
