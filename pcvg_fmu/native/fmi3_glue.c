/* fmi3_glue.c: the FMI 3.0 co-simulation interface of a native controller FMU, over pcvg_model.
 *
 * Per-joint variables are arrays (Dimension n); value reference 0 is the independent variable time.
 * Every function of fmi3Functions.h is defined: those for model exchange, scheduled execution, clocks,
 * event mode, configuration mode and derivatives return fmi3Error with a message saying so.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "pcvg_model.h"


typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    char *name;
    int logging;
    pcvg_state *s;
    void *scratch;
    char msg[PCVG_MSG];
} glue;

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

static void say(glue *c, int status, const char *fmt, ...)
{
    va_list ap;
    char text[PCVG_MSG];            /* the arguments may be c->msg itself */
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    memcpy(c->msg, text, sizeof text);
    if (c->log && (status != PCVG_OK || c->logging))
        c->log(c->env, (fmi3Status)status, category(status), c->msg);
}

#define INSTANCE(c_)                                                                                      \
    glue *c_ = (glue *)(instance);                                                                \
    if (!c_)                                                                                              \
        return fmi3Error;

static const pcvg_var *variable(glue *c, fmi3ValueReference vr, int type, const char *fn)
{
    const pcvg_var *var;
    char name[64];
    static const char *const TYPES[] = {"Float64", "Boolean", "Float64"};
    if (vr >= PCVG_NVARS) {
        say(c, PCVG_ERROR, "%s: valueReference %u is not a variable of this FMU", fn, (unsigned)vr);
        return NULL;
    }
    var = &pcvg_var_table[vr];
    if ((type == PCVG_TYPE_BOOLEAN) != (var->type == PCVG_TYPE_BOOLEAN)) {
        if (var->first >= 0)
            pcvg_index_name(var->first, name, sizeof name);
        else
            snprintf(name, sizeof name, "time");
        say(c, PCVG_ERROR, "%s: %s (valueReference %u) is a %s, not a %s", fn, name, (unsigned)vr,
            TYPES[var->type], TYPES[type]);
        return NULL;
    }
    return var;
}

/* Number of values the variables of vr[] hold, or -1 (message set). */
static long count_values(glue *c, const fmi3ValueReference vr[], size_t nvr, int type, const void *values,
                         size_t nValues, const char *fn)
{
    size_t k, total = 0;
    if ((nvr > 0 && !vr) || (nValues > 0 && !values)) {     /* never dereferenced */
        say(c, PCVG_ERROR, "%s: the %s are NULL", fn, vr || nvr == 0 ? "values" : "value references");
        return -1;
    }
    for (k = 0; k < nvr; k++) {
        const pcvg_var *var = variable(c, vr[k], type, fn);
        if (!var)
            return -1;
        total += (size_t)var->count;
    }
    if (total != nValues) {
        say(c, PCVG_ERROR, "%s: the variables hold %zu values, nValues is %zu", fn, total, nValues);
        return -1;
    }
    return (long)total;
}

/* ------------------------------------------------------------------ common functions */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    char msg[PCVG_MSG];
    INSTANCE(c);
    if (pcvg_check_log_categories(nCategories, categories, "fmi3SetDebugLogging", msg)) {
        say(c, PCVG_ERROR, "%s", msg);
        return fmi3Error;
    }
    c->logging = loggingOn ? 1 : 0;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables; (void)intermediateUpdate;
    glue tmp, *c;
    const char *why = NULL;
    memset(&tmp, 0, sizeof tmp);
    tmp.env = instanceEnvironment;
    tmp.log = logMessage;
    if (!instanceName || !instanceName[0])
        why = "the instance name must not be empty";
    else if (!instantiationToken || strcmp(instantiationToken, PCVG_TOKEN) != 0)
        why = "the instantiationToken does not match this FMU's modelDescription.xml (" PCVG_TOKEN ")";
    else if (eventModeUsed)
        why = "event mode is not supported (hasEventMode is false)";
    else if (nRequiredIntermediateVariables > 0)
        why = "intermediate variable access is not supported";
    if (why) {
        say(&tmp, PCVG_ERROR, "fmi3InstantiateCoSimulation: %s", why);
        return NULL;
    }
    c = (glue *)calloc(1, sizeof(glue));
    if (!c)
        return NULL;
    *c = tmp;
    instanceName = instanceName ? instanceName : "?";
    c->name = (char *)malloc(strlen(instanceName) + 1);
    c->s = (pcvg_state *)calloc(1, pcvg_state_bytes());
    c->scratch = calloc(1, pcvg_core_bytes_needed());
    if (!c->name || !c->s || !c->scratch) {
        free(c->name);
        free(c->s);
        free(c->scratch);
        free(c);
        return NULL;
    }
    strcpy(c->name, instanceName);
    c->logging = loggingOn ? 1 : 0;
    pcvg_state_reset(c->s);
    return c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateModelExchange: this is a co-simulation FMU; model exchange is not supported");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: scheduled execution is not supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    glue *c = (glue *)instance;
    if (!c)
        return;
    free(c->scratch);
    free(c->s);
    free(c->name);
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    INSTANCE(c);
    if (c->s->v.phase != PCVG_INSTANTIATED) {
        say(c, PCVG_ERROR, "fmi3EnterInitializationMode: only allowed once, after instantiation or reset");
        return fmi3Error;
    }
    if (!isfinite(startTime)) {
        say(c, PCVG_ERROR, "fmi3EnterInitializationMode: startTime = %g must be finite", startTime);
        return fmi3Error;
    }
    pcvg_set_start_time(c->s, startTime);
    c->s->v.phase = PCVG_INITIALIZING;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    int status;
    INSTANCE(c);
    if (c->s->v.phase != PCVG_INITIALIZING) {
        say(c, PCVG_ERROR, "fmi3ExitInitializationMode: not in initialization mode");
        return fmi3Error;
    }
    status = pcvg_exit_initialization(c->s, c->msg);
    if (status != PCVG_OK)
        say(c, status, "%s", c->msg);
    return (fmi3Status)status;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    INSTANCE(c);
    if (c->s->v.phase == PCVG_TERMINATED) {
        say(c, PCVG_ERROR, "fmi3Terminate: already terminated");
        return fmi3Error;
    }
    if (c->s->v.phase != PCVG_STEPPING) {
        say(c, PCVG_ERROR, "fmi3Terminate: only allowed after fmi3ExitInitializationMode");
        return fmi3Error;
    }
    c->s->v.phase = PCVG_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    INSTANCE(c);
    pcvg_state_reset(c->s);
    return fmi3OK;
}

/* ------------------------------------------------------------------ Float64 and Boolean */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    size_t k, at = 0;
    int e;
    INSTANCE(c);
    if (count_values(c, vr, nvr, PCVG_TYPE_REAL, values, nValues, "fmi3GetFloat64") < 0)
        return fmi3Error;
    for (k = 0; k < nvr; k++) {
        const pcvg_var *var = &pcvg_var_table[vr[k]];
        if (var->first < 0) {
            values[at++] = c->s->v.time;
            continue;
        }
        for (e = 0; e < var->count; e++)
            values[at++] = pcvg_get(c->s, var->first + e * var->stride);
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues)
{
    size_t k, at = 0;
    int e;
    INSTANCE(c);
    if (count_values(c, vr, nvr, PCVG_TYPE_BOOLEAN, values, nValues, "fmi3GetBoolean") < 0)
        return fmi3Error;
    for (k = 0; k < nvr; k++) {
        const pcvg_var *var = &pcvg_var_table[vr[k]];
        for (e = 0; e < var->count; e++)
            values[at++] = pcvg_get(c->s, var->first + e * var->stride) != 0.0;
    }
    return fmi3OK;
}

static fmi3Status set_values(glue *c, const fmi3ValueReference vr[], size_t nvr, const double *reals,
                             const fmi3Boolean *flags, size_t nValues, const char *fn)
{
    size_t k, at = 0;
    int e, type = flags ? PCVG_TYPE_BOOLEAN : PCVG_TYPE_REAL;
    if (count_values(c, vr, nvr, type, flags ? (const void *)flags : (const void *)reals, nValues, fn) < 0)
        return fmi3Error;
    for (k = 0; k < nvr; k++) {
        const pcvg_var *var = &pcvg_var_table[vr[k]];
        if (var->first < 0) {
            say(c, PCVG_ERROR, "%s: time (valueReference %u) is the independent variable: it cannot be set", fn,
                (unsigned)vr[k]);
            return fmi3Error;
        }
        for (e = 0; e < var->count; e++, at++) {
            double v = flags ? (flags[at] ? 1.0 : 0.0) : reals[at];
            if (pcvg_set(c->s, var->first + e * var->stride, v, c->msg) != PCVG_OK) {
                say(c, PCVG_ERROR, "%s: %s", fn, c->msg);
                return fmi3Error;
            }
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    INSTANCE(c);
    return set_values(c, vr, nvr, values, NULL, nValues, "fmi3SetFloat64");
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues)
{
    INSTANCE(c);
    return set_values(c, vr, nvr, NULL, values, nValues, "fmi3SetBoolean");
}

/* ------------------------------------------------------------------ types this FMU has no variables of */
static fmi3Status none_of(fmi3Instance instance, size_t nvr, const char *fn)
{
    INSTANCE(c);
    if (nvr == 0)
        return fmi3OK;
    say(c, PCVG_ERROR, "%s: this FMU has no variables of that type", fn);
    return fmi3Error;
}

#define NO_GET(fn, T)                                                                                       \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, T values[], size_t nValues) \
    {                                                                                                       \
        (void)vr; (void)values; (void)nValues;                                                              \
        return none_of(instance, nvr, #fn);                                                                 \
    }
#define NO_SET(fn, T)                                                                                       \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const T values[],       \
                  size_t nValues)                                                                           \
    {                                                                                                       \
        (void)vr; (void)values; (void)nValues;                                                              \
        return none_of(instance, nvr, #fn);                                                                 \
    }

NO_GET(fmi3GetFloat32, fmi3Float32)
NO_GET(fmi3GetInt8, fmi3Int8)
NO_GET(fmi3GetUInt8, fmi3UInt8)
NO_GET(fmi3GetInt16, fmi3Int16)
NO_GET(fmi3GetUInt16, fmi3UInt16)
NO_GET(fmi3GetInt32, fmi3Int32)
NO_GET(fmi3GetUInt32, fmi3UInt32)
NO_GET(fmi3GetInt64, fmi3Int64)
NO_GET(fmi3GetUInt64, fmi3UInt64)
NO_GET(fmi3GetString, fmi3String)
NO_SET(fmi3SetFloat32, fmi3Float32)
NO_SET(fmi3SetInt8, fmi3Int8)
NO_SET(fmi3SetUInt8, fmi3UInt8)
NO_SET(fmi3SetInt16, fmi3Int16)
NO_SET(fmi3SetUInt16, fmi3UInt16)
NO_SET(fmi3SetInt32, fmi3Int32)
NO_SET(fmi3SetUInt32, fmi3UInt32)
NO_SET(fmi3SetInt64, fmi3Int64)
NO_SET(fmi3SetUInt64, fmi3UInt64)
NO_SET(fmi3SetString, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    return none_of(instance, nvr, "fmi3GetBinary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    return none_of(instance, nvr, "fmi3SetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{
    (void)vr; (void)values;
    return none_of(instance, nvr, "fmi3GetClock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{
    (void)vr; (void)values;
    return none_of(instance, nvr, "fmi3SetClock");
}

/* ------------------------------------------------------------------ FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state)
{
    INSTANCE(c);
    if (!state) {
        say(c, PCVG_ERROR, "fmi3GetFMUState: FMUState pointer is NULL");
        return fmi3Error;
    }
    if (*state == NULL)
        *state = malloc(pcvg_state_bytes());
    if (*state == NULL) {
        say(c, PCVG_ERROR, "fmi3GetFMUState: out of memory");
        return fmi3Error;
    }
    memcpy(*state, c->s, pcvg_state_bytes());
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state)
{
    INSTANCE(c);
    if (!state) {
        say(c, PCVG_ERROR, "fmi3SetFMUState: the FMUState is NULL (freed or never taken)");
        return fmi3Error;
    }
    memcpy(c->s, state, pcvg_state_bytes());
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state)
{
    INSTANCE(c);
    if (state && *state) {
        free(*state);
        *state = NULL;
    }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t *size)
{
    (void)state;
    INSTANCE(c);
    if (!size) {
        say(c, PCVG_ERROR, "fmi3SerializedFMUStateSize: the size pointer is NULL");
        return fmi3Error;
    }
    *size = pcvg_serialized_bytes();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte serializedState[], size_t size)
{
    INSTANCE(c);
    if (state && !serializedState) {
        say(c, PCVG_ERROR, "fmi3SerializeFMUState: the buffer is NULL");
        return fmi3Error;
    }
    if (!state || pcvg_serialize(state, (unsigned char *)serializedState, size) != 0) {
        say(c, PCVG_ERROR, "fmi3SerializeFMUState: %s", state ? "buffer too small" : "the FMUState is NULL");
        return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *state)
{
    void *mine = NULL;
    int status;
    INSTANCE(c);
    if (!state || !serializedState) {
        say(c, PCVG_ERROR, "fmi3DeserializeFMUState: %s",
            state ? "the serialized state is NULL" : "the FMUState pointer is NULL");
        return fmi3Error;
    }
    if (*state == NULL)
        *state = mine = malloc(pcvg_state_bytes());
    if (*state == NULL) {
        say(c, PCVG_ERROR, "fmi3DeserializeFMUState: out of memory");
        return fmi3Error;
    }
    status = pcvg_deserialize((const unsigned char *)serializedState, size, *state);
    if (status != 0) {
        if (mine != NULL) {
            free(mine);
            *state = NULL;
        }
        say(c, PCVG_ERROR, "fmi3DeserializeFMUState: %s", status == 1 ?
            "the size is not that of a state of this FMU" : "the bytes are not a state of this FMU");
        return fmi3Error;
    }
    return fmi3OK;
}

/* ------------------------------------------------------------------ co-simulation */
fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    int status;
    INSTANCE(c);
    status = pcvg_do_step(c->s, c->scratch, currentCommunicationPoint, communicationStepSize, c->msg);
    if (status != PCVG_OK)
        say(c, status, "fmi3DoStep: %s", c->msg);
    if (eventHandlingNeeded)
        *eventHandlingNeeded = fmi3False;
    if (terminateSimulation)
        *terminateSimulation = fmi3False;
    if (earlyReturn)
        *earlyReturn = fmi3False;
    if (lastSuccessfulTime)
        *lastSuccessfulTime = c->s->v.time;
    return (fmi3Status)status;
}

/* ------------------------------------------------------------------ not supported by this FMU */
static fmi3Status unsupported(fmi3Instance instance, const char *fn, const char *why)
{
    INSTANCE(c);
    say(c, PCVG_ERROR, "%s: %s", fn, why);
    return fmi3Error;
}

#define CS_ONLY "this is a co-simulation FMU without event mode; model exchange is not supported"
#define NO_CLOCKS "this FMU has no clocks"

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return unsupported(instance, "fmi3EnterEventMode", CS_ONLY); }

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterStepMode", "the FMU enters step mode at fmi3ExitInitializationMode "
                       "(it has no event mode)");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterConfigurationMode", "this FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3ExitConfigurationMode", "this FMU has no structural parameters");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference; (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies",
                       "not provided (providesPerElementDependencies is false; see ModelStructure)");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies",
                       "not provided (providesPerElementDependencies is false; see ModelStructure)");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity; (void)nSensitivity;
    return unsupported(instance, "fmi3GetDirectionalDerivative", "not provided (the outputs are sampled)");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity; (void)nSensitivity;
    return unsupported(instance, "fmi3GetAdjointDerivative", "not provided (the outputs are sampled)");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    return unsupported(instance, "fmi3GetOutputDerivatives", "not provided (maxOutputDerivativeOrder is 0)");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[])
{
    (void)vr; (void)nvr; (void)shifts;
    return unsupported(instance, "fmi3GetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3GetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[])
{
    (void)vr; (void)nvr; (void)intervals;
    return unsupported(instance, "fmi3SetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[])
{
    (void)vr; (void)nvr; (void)shifts;
    return unsupported(instance, "fmi3SetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EvaluateDiscreteStates", CS_ONLY);
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged; (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    return unsupported(instance, "fmi3UpdateDiscreteStates", CS_ONLY);
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterContinuousTimeMode", CS_ONLY);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return unsupported(instance, "fmi3CompletedIntegratorStep", CS_ONLY);
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return unsupported(instance, "fmi3SetTime", CS_ONLY);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates; (void)nContinuousStates;
    return unsupported(instance, "fmi3SetContinuousStates", CS_ONLY);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    (void)derivatives; (void)nContinuousStates;
    return unsupported(instance, "fmi3GetContinuousStateDerivatives", CS_ONLY);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators)
{
    (void)eventIndicators; (void)nEventIndicators;
    return unsupported(instance, "fmi3GetEventIndicators", CS_ONLY);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    (void)continuousStates; (void)nContinuousStates;
    return unsupported(instance, "fmi3GetContinuousStates", CS_ONLY);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates)
{
    (void)nominals; (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNominalsOfContinuousStates", CS_ONLY);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)nEventIndicators;
    return unsupported(instance, "fmi3GetNumberOfEventIndicators", CS_ONLY);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNumberOfContinuousStates", CS_ONLY);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition", "scheduled execution is not supported");
}
