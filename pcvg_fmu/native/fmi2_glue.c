/* fmi2_glue.c: the FMI 2.0 co-simulation interface of a native controller FMU, over pcvg_model.
 *
 * Every function of fmi2Functions.h is defined.  Model-exchange functions, directional derivatives and input
 * derivatives are not supported by this co-simulation FMU: they return fmi2Error with a message.  Error and
 * discard messages are always logged (the host's logger decides what to show); debug logging adds nothing.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "pcvg_model.h"


typedef struct {
    fmi2CallbackFunctions cb;
    char *name;
    int logging;
    int last_status;
    pcvg_state *s;
    void *scratch;
    char msg[PCVG_MSG];
} glue;

static void *alloc(const fmi2CallbackFunctions *cb, size_t n)
{
    return (cb && cb->allocateMemory) ? cb->allocateMemory(n, 1) : calloc(n, 1);
}

static void release(const fmi2CallbackFunctions *cb, void *p)
{
    if (!p)
        return;
    if (cb && cb->freeMemory)
        cb->freeMemory(p);
    else
        free(p);
}

static const char *category(int status)
{
    switch (status) {
    case PCVG_WARNING: return "logStatusWarning";
    case PCVG_DISCARD: return "logStatusDiscard";
    case PCVG_ERROR: return "logStatusError";
    case PCVG_FATAL: return "logStatusFatal";
    default: return "logAll";
    }
}

/* The FMI 2 logger is printf-like: the complete message goes as the format, every '%' doubled, so that the
 * host prints the text and no conversion reads an argument that is not there. */
static void say(glue *c, int status, const char *fmt, ...)
{
    va_list ap;
    size_t i, n = 0;
    char text[PCVG_MSG];            /* the arguments may be c->msg itself */
    char escaped[2 * PCVG_MSG];
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    memcpy(c->msg, text, sizeof text);
    for (i = 0; text[i] != '\0'; i++) {
        if (text[i] == '%')
            escaped[n++] = '%';
        escaped[n++] = text[i];
    }
    escaped[n] = '\0';
    if (c->cb.logger && (status != PCVG_OK || c->logging))
        c->cb.logger(c->cb.componentEnvironment, c->name, (fmi2Status)status, category(status), escaped);
}

static fmi2Status done(glue *c, int status)
{
    c->last_status = status;
    return (fmi2Status)status;
}

#define INSTANCE(c_, fn_)                                                                                 \
    glue *c_ = (glue *)(c);                                                                       \
    if (!c_)                                                                                              \
        return fmi2Error;

/* Flat index of element k of variable vr, or -1 (message set) if vr is not a variable of the wanted type. */
static int resolve(glue *c, fmi2ValueReference vr, int boolean, const char *fn)
{
    const pcvg_var *var;
    char name[64];
    if (vr >= PCVG_NVARS) {
        say(c, PCVG_ERROR, "%s: valueReference %u is not a variable of this FMU", fn, (unsigned)vr);
        return -1;
    }
    var = &pcvg_var_table[vr];
    if (var->type != (boolean ? PCVG_TYPE_BOOLEAN : PCVG_TYPE_REAL)) {
        pcvg_index_name(var->first, name, sizeof name);
        say(c, PCVG_ERROR, "%s: %s (valueReference %u) is a %s, not a %s", fn, name, (unsigned)vr,
            var->type == PCVG_TYPE_BOOLEAN ? "Boolean" : "Real", boolean ? "Boolean" : "Real");
        return -1;
    }
    return var->first;
}

/* ------------------------------------------------------------------ common functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    char msg[PCVG_MSG];
    INSTANCE(inst, "fmi2SetDebugLogging");
    if (pcvg_check_log_categories(nCategories, categories, "fmi2SetDebugLogging", msg)) {
        say(inst, PCVG_ERROR, "%s", msg);
        return done(inst, PCVG_ERROR);
    }
    inst->logging = loggingOn ? 1 : 0;
    return done(inst, PCVG_OK);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation; (void)visible;
    glue tmp, *c;
    const char *why = NULL;
    memset(&tmp, 0, sizeof tmp);
    if (functions)
        tmp.cb = *functions;
    tmp.name = (char *)(instanceName ? instanceName : "?");
    if (!instanceName || !instanceName[0])
        why = "the instance name must not be empty";
    else if (fmuType != fmi2CoSimulation)
        why = "this FMU supports co-simulation only (fmuType must be fmi2CoSimulation)";
    else if (!fmuGUID || strcmp(fmuGUID, PCVG_TOKEN) != 0)
        why = "the GUID does not match this FMU's modelDescription.xml (" PCVG_TOKEN ")";
    if (why) {
        say(&tmp, PCVG_ERROR, "fmi2Instantiate: %s", why);
        return NULL;
    }
    c = (glue *)alloc(functions, sizeof(glue));
    if (!c)
        return NULL;
    *c = tmp;
    c->name = (char *)alloc(functions, strlen(tmp.name) + 1);
    c->s = (pcvg_state *)alloc(functions, pcvg_state_bytes());
    c->scratch = alloc(functions, pcvg_core_bytes_needed());
    if (!c->name || !c->s || !c->scratch) {
        release(functions, c->name);
        release(functions, c->s);
        release(functions, c->scratch);
        release(functions, c);
        return NULL;
    }
    strcpy(c->name, tmp.name);
    c->logging = loggingOn ? 1 : 0;
    pcvg_state_reset(c->s);
    return c;
}

void fmi2FreeInstance(fmi2Component c)
{
    glue *inst = (glue *)c;
    fmi2CallbackFunctions cb;
    if (!inst)
        return;
    cb = inst->cb;
    release(&cb, inst->scratch);
    release(&cb, inst->s);
    release(&cb, inst->name);
    release(&cb, inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    INSTANCE(inst, "fmi2SetupExperiment");
    if (inst->s->v.phase != PCVG_INSTANTIATED) {
        say(inst, PCVG_ERROR, "fmi2SetupExperiment: only allowed before fmi2EnterInitializationMode");
        return done(inst, PCVG_ERROR);
    }
    if (!isfinite(startTime)) {
        say(inst, PCVG_ERROR, "fmi2SetupExperiment: startTime = %g must be finite", startTime);
        return done(inst, PCVG_ERROR);
    }
    pcvg_set_start_time(inst->s, startTime);
    return done(inst, PCVG_OK);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    INSTANCE(inst, "fmi2EnterInitializationMode");
    if (inst->s->v.phase != PCVG_INSTANTIATED) {
        say(inst, PCVG_ERROR, "fmi2EnterInitializationMode: only allowed once, after fmi2Instantiate");
        return done(inst, PCVG_ERROR);
    }
    inst->s->v.phase = PCVG_INITIALIZING;
    return done(inst, PCVG_OK);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    int status;
    INSTANCE(inst, "fmi2ExitInitializationMode");
    if (inst->s->v.phase != PCVG_INITIALIZING) {
        say(inst, PCVG_ERROR, "fmi2ExitInitializationMode: not in initialization mode");
        return done(inst, PCVG_ERROR);
    }
    status = pcvg_exit_initialization(inst->s, inst->msg);
    if (status != PCVG_OK)
        say(inst, status, "%s", inst->msg);
    return done(inst, status);
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    INSTANCE(inst, "fmi2Terminate");
    if (inst->s->v.phase == PCVG_TERMINATED) {
        say(inst, PCVG_ERROR, "fmi2Terminate: already terminated");
        return done(inst, PCVG_ERROR);
    }
    if (inst->s->v.phase != PCVG_STEPPING) {
        say(inst, PCVG_ERROR, "fmi2Terminate: only allowed after fmi2ExitInitializationMode");
        return done(inst, PCVG_ERROR);
    }
    inst->s->v.phase = PCVG_TERMINATED;
    return done(inst, PCVG_OK);
}

fmi2Status fmi2Reset(fmi2Component c)
{
    INSTANCE(inst, "fmi2Reset");
    pcvg_state_reset(inst->s);
    return done(inst, PCVG_OK);
}

/* NULL arrays where nvr > 0: Error with a message (never dereferenced). */
static int null_arrays(glue *c, const void *vr, size_t nvr, const void *value, const char *fn)
{
    if (nvr == 0 || (vr && value))
        return 0;
    say(c, PCVG_ERROR, "%s: the %s are NULL", fn, vr ? "values" : "value references");
    return 1;
}

/* ------------------------------------------------------------------ get and set */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    size_t k;
    INSTANCE(inst, "fmi2GetReal");
    if (null_arrays(inst, vr, nvr, value, "fmi2GetReal"))
        return done(inst, PCVG_ERROR);
    for (k = 0; k < nvr; k++) {
        int index = resolve(inst, vr[k], 0, "fmi2GetReal");
        if (index < 0)
            return done(inst, PCVG_ERROR);
        value[k] = pcvg_get(inst->s, index);
    }
    return done(inst, PCVG_OK);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    size_t k;
    INSTANCE(inst, "fmi2GetBoolean");
    if (null_arrays(inst, vr, nvr, value, "fmi2GetBoolean"))
        return done(inst, PCVG_ERROR);
    for (k = 0; k < nvr; k++) {
        int index = resolve(inst, vr[k], 1, "fmi2GetBoolean");
        if (index < 0)
            return done(inst, PCVG_ERROR);
        value[k] = pcvg_get(inst->s, index) != 0.0 ? fmi2True : fmi2False;
    }
    return done(inst, PCVG_OK);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    size_t k;
    INSTANCE(inst, "fmi2SetReal");
    if (null_arrays(inst, vr, nvr, value, "fmi2SetReal"))
        return done(inst, PCVG_ERROR);
    for (k = 0; k < nvr; k++) {
        int index = resolve(inst, vr[k], 0, "fmi2SetReal");
        if (index < 0)
            return done(inst, PCVG_ERROR);
        if (pcvg_set(inst->s, index, value[k], inst->msg) != PCVG_OK) {
            say(inst, PCVG_ERROR, "fmi2SetReal: %s", inst->msg);
            return done(inst, PCVG_ERROR);
        }
    }
    return done(inst, PCVG_OK);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    size_t k;
    INSTANCE(inst, "fmi2SetBoolean");
    if (null_arrays(inst, vr, nvr, value, "fmi2SetBoolean"))
        return done(inst, PCVG_ERROR);
    for (k = 0; k < nvr; k++) {
        int index = resolve(inst, vr[k], 1, "fmi2SetBoolean");
        if (index < 0)
            return done(inst, PCVG_ERROR);
        if (pcvg_set(inst->s, index, value[k] ? 1.0 : 0.0, inst->msg) != PCVG_OK) {
            say(inst, PCVG_ERROR, "fmi2SetBoolean: %s", inst->msg);
            return done(inst, PCVG_ERROR);
        }
    }
    return done(inst, PCVG_OK);
}

static fmi2Status no_variables(fmi2Component c, size_t nvr, const char *fn, const char *type)
{
    INSTANCE(inst, fn);
    if (nvr == 0)
        return done(inst, PCVG_OK);
    say(inst, PCVG_ERROR, "%s: this FMU has no %s variables", fn, type);
    return done(inst, PCVG_ERROR);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    (void)vr; (void)value;
    return no_variables(c, nvr, "fmi2GetInteger", "Integer");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    (void)vr; (void)value;
    return no_variables(c, nvr, "fmi2GetString", "String");
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    (void)vr; (void)value;
    return no_variables(c, nvr, "fmi2SetInteger", "Integer");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)vr; (void)value;
    return no_variables(c, nvr, "fmi2SetString", "String");
}

/* ------------------------------------------------------------------ FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    INSTANCE(inst, "fmi2GetFMUstate");
    if (!state) {
        say(inst, PCVG_ERROR, "fmi2GetFMUstate: FMUstate pointer is NULL");
        return done(inst, PCVG_ERROR);
    }
    if (*state == NULL) {
        *state = alloc(&inst->cb, pcvg_state_bytes());
        if (*state == NULL) {
            say(inst, PCVG_ERROR, "fmi2GetFMUstate: out of memory");
            return done(inst, PCVG_ERROR);
        }
    }
    memcpy(*state, inst->s, pcvg_state_bytes());
    return done(inst, PCVG_OK);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    INSTANCE(inst, "fmi2SetFMUstate");
    if (!state) {
        say(inst, PCVG_ERROR, "fmi2SetFMUstate: the FMUstate is NULL (freed or never taken)");
        return done(inst, PCVG_ERROR);
    }
    memcpy(inst->s, state, pcvg_state_bytes());
    return done(inst, PCVG_OK);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    INSTANCE(inst, "fmi2FreeFMUstate");
    if (state && *state) {
        release(&inst->cb, *state);
        *state = NULL;
    }
    return done(inst, PCVG_OK);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    (void)state;
    INSTANCE(inst, "fmi2SerializedFMUstateSize");
    if (!size) {
        say(inst, PCVG_ERROR, "fmi2SerializedFMUstateSize: the size pointer is NULL");
        return done(inst, PCVG_ERROR);
    }
    *size = pcvg_serialized_bytes();
    return done(inst, PCVG_OK);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    INSTANCE(inst, "fmi2SerializeFMUstate");
    if (state && !bytes) {
        say(inst, PCVG_ERROR, "fmi2SerializeFMUstate: the buffer is NULL");
        return done(inst, PCVG_ERROR);
    }
    if (!state || pcvg_serialize(state, (unsigned char *)bytes, size) != 0) {
        say(inst, PCVG_ERROR, "fmi2SerializeFMUstate: %s", state ? "buffer too small" : "the FMUstate is NULL");
        return done(inst, PCVG_ERROR);
    }
    return done(inst, PCVG_OK);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *state)
{
    void *mine = NULL;
    int status;
    INSTANCE(inst, "fmi2DeSerializeFMUstate");
    if (!state || !serializedState) {
        say(inst, PCVG_ERROR, "fmi2DeSerializeFMUstate: %s",
            state ? "the serialized state is NULL" : "the FMUstate pointer is NULL");
        return done(inst, PCVG_ERROR);
    }
    if (*state == NULL)
        *state = mine = alloc(&inst->cb, pcvg_state_bytes());
    if (*state == NULL) {
        say(inst, PCVG_ERROR, "fmi2DeSerializeFMUstate: out of memory");
        return done(inst, PCVG_ERROR);
    }
    status = pcvg_deserialize((const unsigned char *)serializedState, size, *state);
    if (status != 0) {
        if (mine != NULL) {
            release(&inst->cb, mine);
            *state = NULL;
        }
        say(inst, PCVG_ERROR, "fmi2DeSerializeFMUstate: %s", status == 1 ?
            "the size is not that of a state of this FMU" : "the bytes are not a state of this FMU");
        return done(inst, PCVG_ERROR);
    }
    return done(inst, PCVG_OK);
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    int status;
    INSTANCE(inst, "fmi2DoStep");
    status = pcvg_do_step(inst->s, inst->scratch, currentCommunicationPoint, communicationStepSize, inst->msg);
    if (status != PCVG_OK)
        say(inst, status, "fmi2DoStep: %s", inst->msg);
    return done(inst, status);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    INSTANCE(inst, "fmi2CancelStep");
    say(inst, PCVG_ERROR, "fmi2CancelStep: doStep always completes synchronously; there is nothing to cancel");
    return done(inst, PCVG_ERROR);
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    INSTANCE(inst, "fmi2GetStatus");
    if (s != fmi2DoStepStatus) {
        say(inst, PCVG_DISCARD, "fmi2GetStatus: only fmi2DoStepStatus is provided");
        return fmi2Discard;
    }
    *value = (fmi2Status)inst->last_status;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    INSTANCE(inst, "fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime) {
        say(inst, PCVG_DISCARD, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is provided");
        return fmi2Discard;
    }
    *value = inst->s->v.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s; (void)value;
    INSTANCE(inst, "fmi2GetIntegerStatus");
    say(inst, PCVG_DISCARD, "fmi2GetIntegerStatus: no integer status is provided");
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    INSTANCE(inst, "fmi2GetBooleanStatus");
    if (s != fmi2Terminated) {
        say(inst, PCVG_DISCARD, "fmi2GetBooleanStatus: only fmi2Terminated is provided");
        return fmi2Discard;
    }
    *value = fmi2False;      /* the FMU never asks to end the simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s; (void)value;
    INSTANCE(inst, "fmi2GetStringStatus");
    say(inst, PCVG_DISCARD, "fmi2GetStringStatus: no string status is provided (doStep never runs asynchronously)");
    return fmi2Discard;
}

/* ------------------------------------------------------------------ not supported by this FMU */
static fmi2Status unsupported(fmi2Component c, const char *fn, const char *why)
{
    INSTANCE(inst, fn);
    say(inst, PCVG_ERROR, "%s: %s", fn, why);
    return done(inst, PCVG_ERROR);
}

#define CS_ONLY "this is a co-simulation FMU; model exchange is not supported"

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative",
                       "not provided (providesDirectionalDerivative is false: the outputs are sampled, not smooth)");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives", "not provided (canInterpolateInputs is false: inputs are "
                       "sampled and held)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives", "not provided (maxOutputDerivativeOrder is 0: the "
                       "outputs are held between samples)");
}

fmi2Status fmi2EnterEventMode(fmi2Component c) { return unsupported(c, "fmi2EnterEventMode", CS_ONLY); }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *fmi2eventInfo)
{
    (void)fmi2eventInfo;
    return unsupported(c, "fmi2NewDiscreteStates", CS_ONLY);
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    return unsupported(c, "fmi2EnterContinuousTimeMode", CS_ONLY);
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return unsupported(c, "fmi2CompletedIntegratorStep", CS_ONLY);
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    (void)time;
    return unsupported(c, "fmi2SetTime", CS_ONLY);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    (void)x; (void)nx;
    return unsupported(c, "fmi2SetContinuousStates", CS_ONLY);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    (void)derivatives; (void)nx;
    return unsupported(c, "fmi2GetDerivatives", CS_ONLY);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    (void)eventIndicators; (void)ni;
    return unsupported(c, "fmi2GetEventIndicators", CS_ONLY);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    (void)x; (void)nx;
    return unsupported(c, "fmi2GetContinuousStates", CS_ONLY);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    (void)x_nominal; (void)nx;
    return unsupported(c, "fmi2GetNominalsOfContinuousStates", CS_ONLY);
}
