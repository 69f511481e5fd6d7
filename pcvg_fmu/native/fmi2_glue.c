/* fmi2_glue.c: the FMI 2.0 co-simulation entry points of a native controller FMU, a thin layer over
 * pcvg_framework.c (the life cycle, checked get/set, FMU state and doStep, written once for FMI 2 and 3).
 *
 * Every function of fmi2Functions.h is defined.  Model-exchange functions, directional derivatives, input and
 * output derivatives and cancelling a step (doStep never returns fmi2Pending) are not supported by this
 * co-simulation FMU: they return fmi2Error with a message.  Error and discard messages are always logged (the
 * host's logger decides what to show); debug logging adds nothing.  Memory comes from the host's
 * allocateMemory / freeMemory when it gives them.
 */
#include <stddef.h>

#include "fmi2Functions.h"
#include "pcvg_framework.h"

#define C ((pcvg_instance *)c)
#define CHECK_INSTANCE(c)      \
    do {                       \
        if ((c) == NULL)       \
            return fmi2Error;  \
    } while (0)

/* The FMI 2 logger is printf-like: the complete message goes as the format, every '%' doubled, so that the
 * host prints the text and no conversion reads an argument that is not there. */
static void fmi2_log(const pcvg_instance *c, int status, const char *category, const char *message)
{
    fmi2CallbackLogger logger = (fmi2CallbackLogger)c->host;
    char escaped[2 * PCVG_MSG];
    size_t i, n = 0;
    if (logger == NULL)
        return;
    for (i = 0; message[i] != '\0' && n + 2 < sizeof escaped; i++) {
        if (message[i] == '%')
            escaped[n++] = '%';
        escaped[n++] = message[i];
    }
    escaped[n] = '\0';
    logger((fmi2ComponentEnvironment)c->env, c->name, (fmi2Status)status, category, escaped);
}

static void put_flag(void *values, size_t k, int flag) { ((fmi2Boolean *)values)[k] = flag ? fmi2True : fmi2False; }
static int take_flag(const void *values, size_t k) { return ((const fmi2Boolean *)values)[k] != fmi2False; }

/* ------------------------------------------------------------------ common functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_set_debug_logging(C, loggingOn != fmi2False, nCategories, categories,
                                                 "fmi2SetDebugLogging");
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    void (*host)(void) = functions ? (void (*)(void))functions->logger : NULL;
    void *env = functions ? functions->componentEnvironment : NULL;
    (void)fmuResourceLocation;
    (void)visible;
    if (fmuType != fmi2CoSimulation) {
        pcvg_fw_log_orphan(instanceName, fmi2_log, host, env, PCVG_ERROR, "fmi2Instantiate: this FMU supports "
                           "co-simulation only (fmuType must be fmi2CoSimulation)");
        return NULL;
    }
    return (fmi2Component)pcvg_fw_new(instanceName, fmuGUID, fmi2_log, host, env,
                                      functions ? functions->allocateMemory : NULL,
                                      functions ? functions->freeMemory : NULL, "Real", loggingOn != fmi2False,
                                      "fmi2Instantiate");
}

void fmi2FreeInstance(fmi2Component c) { pcvg_fw_free(C); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_setup(C, startTime, "fmi2SetupExperiment");
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_enter_initialization(C, "fmi2EnterInitializationMode");
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_exit_initialization(C, "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_terminate(C, "fmi2Terminate");
}

fmi2Status fmi2Reset(fmi2Component c)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_reset(C, "fmi2Reset");
}

/* ------------------------------------------------------------------ get and set */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_get_real(C, vr, nvr, value, nvr, "fmi2GetReal");
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_get_boolean(C, vr, nvr, value, nvr, put_flag, "fmi2GetBoolean");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_set_real(C, vr, nvr, value, nvr, "fmi2SetReal");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_set_boolean(C, vr, nvr, value, nvr, take_flag, "fmi2SetBoolean");
}

#define NO_VARIABLES(fn, type, constness, ctype)                                                             \
    fmi2Status fn(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, constness ctype value[])    \
    {                                                                                                        \
        (void)vr; (void)value;                                                                               \
        CHECK_INSTANCE(c);                                                                                   \
        return (fmi2Status)pcvg_fw_refuse_type(C, nvr, type, #fn);                                          \
    }
#define NOTHING
NO_VARIABLES(fmi2GetInteger, "Integer", NOTHING, fmi2Integer)
NO_VARIABLES(fmi2GetString, "String", NOTHING, fmi2String)
NO_VARIABLES(fmi2SetInteger, "Integer", const, fmi2Integer)
NO_VARIABLES(fmi2SetString, "String", const, fmi2String)

/* ------------------------------------------------------------------ FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_get_state(C, state, "fmi2GetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_set_state(C, state, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_free_state(C, state, "fmi2FreeFMUstate");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_serialized_size(C, state, size, "fmi2SerializedFMUstateSize");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_serialize(C, state, (unsigned char *)bytes, size, "fmi2SerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *state)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_deserialize(C, (const unsigned char *)serializedState, size, state,
                                           "fmi2DeSerializeFMUstate");
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_do_step(C, currentCommunicationPoint, communicationStepSize, "fmi2DoStep");
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_unsupported(C, "fmi2CancelStep", "no step to cancel: fmi2DoStep always completes "
                                           "synchronously and never returns fmi2Pending");
}

/* FMI 2.0, fmi2Get*Status: "If a status is required which cannot be retrieved by the slave it returns
 * fmi2Discard."  fmi2DoStepStatus and fmi2PendingStatus "can be called when the fmi2DoStep function returned
 * fmi2Pending", which it never does here: both are Discard, as every kind not provided. */
static fmi2Status no_status(fmi2Component c, const char *function, fmi2StatusKind s)
{
    pcvg_fw_log(C, PCVG_DISCARD, "%s: status kind %d is not provided (no asynchronous step: fmi2DoStep never "
                "returns fmi2Pending)", function, (int)s);
    return fmi2Discard;
}

#define CHECK_VALUE(function)                                                        \
    do {                                                                             \
        if (value == NULL) {                                                         \
            pcvg_fw_log(C, PCVG_ERROR, "%s: the value pointer is NULL", function);  \
            return fmi2Error;                                                        \
        }                                                                            \
    } while (0)

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    CHECK_INSTANCE(c);
    CHECK_VALUE("fmi2GetStatus");
    return no_status(c, "fmi2GetStatus", s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    CHECK_INSTANCE(c);
    CHECK_VALUE("fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime)
        return no_status(c, "fmi2GetRealStatus", s);
    *value = pcvg_fw_time(C);
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    CHECK_INSTANCE(c);
    CHECK_VALUE("fmi2GetIntegerStatus");
    return no_status(c, "fmi2GetIntegerStatus", s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    CHECK_INSTANCE(c);
    CHECK_VALUE("fmi2GetBooleanStatus");
    if (s != fmi2Terminated)
        return no_status(c, "fmi2GetBooleanStatus", s);
    *value = fmi2False;      /* the FMU never asks to end the simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    CHECK_INSTANCE(c);
    CHECK_VALUE("fmi2GetStringStatus");
    return no_status(c, "fmi2GetStringStatus", s);
}

/* ------------------------------------------------------------------ not supported by this FMU */
static fmi2Status unsupported(fmi2Component c, const char *function, const char *why)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)pcvg_fw_unsupported(C, function, why);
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
