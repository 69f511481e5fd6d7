/* plant_fmi2.c: the FMI 2.0 co-simulation entry points of the plant FMUs, a thin layer over plant_core.c.
 *
 * Every function of fmi2Functions.h is defined.  What this FMU does not do fails with fmi2Error and a
 * message saying so: model exchange, directional derivatives, input and output derivatives
 * (canInterpolateInputs = false, maxOutputDerivativeOrder = 0) and cancelling a step (doStep never returns
 * fmi2Pending).  Only the fmi2 functions are exported (-fvisibility=hidden; FMI2_Export marks them).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "plant_core.h"

#define C ((plant_instance *)c)
#define CHECK_INSTANCE(c) \
    do {                  \
        if ((c) == NULL) return fmi2Error; \
    } while (0)


/* The FMI 2 logger is printf-like: the complete message goes as the format, '%' doubled. */
static void fmi2_log(const plant_instance *c, plant_status status, const char *category, const char *message)
{
    fmi2CallbackLogger logger = (fmi2CallbackLogger)c->host;
    char escaped[4 * PLANT_MESSAGE_SIZE];
    size_t i, n = 0;

    if (logger == NULL) return;
    for (i = 0; message[i] != '\0' && n + 2 < sizeof escaped; i++) {
        if (message[i] == '%') escaped[n++] = '%';
        escaped[n++] = message[i];
    }
    escaped[n] = '\0';
    logger((fmi2ComponentEnvironment)c->env, c->name, (fmi2Status)status, category, escaped);
}

/* ------------------------------------------------------------------------------------------ common */
const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_set_debug_logging(C, loggingOn != fmi2False, nCategories, categories,
                                                "fmi2SetDebugLogging");
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    fmi2CallbackLogger logger = functions != NULL ? functions->logger : NULL;
    void *env = functions != NULL ? functions->componentEnvironment : NULL;

    (void)fmuResourceLocation;
    (void)visible;
    if (fmuType != fmi2CoSimulation) {
        char message[200];
        snprintf(message, sizeof message, "fmi2Instantiate: %s is a co-simulation FMU only (fmuType %d asked)",
                 PLANT_MODEL_IDENTIFIER, (int)fmuType);
        if (logger != NULL) logger(env, instanceName ? instanceName : "", fmi2Error, "logStatusError", message);
        return NULL;
    }
    return (fmi2Component)plant_new(instanceName, fmuGUID, fmi2_log, (void (*)(void))logger, env,
                                    loggingOn != fmi2False, "fmi2Instantiate");
}

void fmi2FreeInstance(fmi2Component c)
{
    plant_free(C);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_setup(C, startTime, "fmi2SetupExperiment");
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_enter_initialization(C, "fmi2EnterInitializationMode");
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_exit_initialization(C, "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_terminate(C, "fmi2Terminate");
}

fmi2Status fmi2Reset(fmi2Component c)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_reset(C);
}

/* ---------------------------------------------------------------------------------------- get / set */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_get_real(C, vr, nvr, value, nvr, "fmi2GetReal");
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    (void)value;
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_refuse_type(C, vr, nvr, "Integer", "fmi2GetInteger");
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    (void)value;
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_refuse_type(C, vr, nvr, "Boolean", "fmi2GetBoolean");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    (void)value;
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_refuse_type(C, vr, nvr, "String", "fmi2GetString");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_set_real(C, vr, nvr, value, nvr, "fmi2SetReal");
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    (void)value;
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_refuse_type(C, vr, nvr, "Integer", "fmi2SetInteger");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    (void)value;
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_refuse_type(C, vr, nvr, "Boolean", "fmi2SetBoolean");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)value;
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_refuse_type(C, vr, nvr, "String", "fmi2SetString");
}

/* ---------------------------------------------------------------------------------------- FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_get_state(C, FMUstate, "fmi2GetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_set_state(C, FMUstate, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_free_state(C, FMUstate, "fmi2FreeFMUstate");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    CHECK_INSTANCE(c);
    (void)FMUstate;
    if (size == NULL) {
        plant_log(C, PLANT_ERROR, "fmi2SerializedFMUstateSize: the size pointer is NULL");
        return fmi2Error;
    }
    *size = plant_serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_serialize(C, FMUstate, serializedState, size, "fmi2SerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_deserialize(C, serializedState, size, FMUstate, "fmi2DeSerializeFMUstate");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_unsupported(C, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative = false");
}

/* --------------------------------------------------------------------------- model exchange: not this FMU */
#define NOT_MODEL_EXCHANGE(name) \
    CHECK_INSTANCE(c);           \
    return (fmi2Status)plant_unsupported(C, name, "this FMU is co-simulation only")

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    NOT_MODEL_EXCHANGE("fmi2EnterEventMode");
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *fmi2eventInfo)
{
    (void)fmi2eventInfo;
    NOT_MODEL_EXCHANGE("fmi2NewDiscreteStates");
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    NOT_MODEL_EXCHANGE("fmi2EnterContinuousTimeMode");
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    NOT_MODEL_EXCHANGE("fmi2CompletedIntegratorStep");
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    (void)time;
    NOT_MODEL_EXCHANGE("fmi2SetTime");
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    (void)x;
    (void)nx;
    NOT_MODEL_EXCHANGE("fmi2SetContinuousStates");
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    (void)derivatives;
    (void)nx;
    NOT_MODEL_EXCHANGE("fmi2GetDerivatives");
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    (void)eventIndicators;
    (void)ni;
    NOT_MODEL_EXCHANGE("fmi2GetEventIndicators");
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    (void)x;
    (void)nx;
    NOT_MODEL_EXCHANGE("fmi2GetContinuousStates");
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    (void)x_nominal;
    (void)nx;
    NOT_MODEL_EXCHANGE("fmi2GetNominalsOfContinuousStates");
}

/* ------------------------------------------------------------------------------------- co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_unsupported(C, "fmi2SetRealInputDerivatives",
                                         "canInterpolateInputs = false: the inputs are held over a step");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_unsupported(C, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder = 0");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_INSTANCE(c);
    return (fmi2Status)plant_do_step(C, currentCommunicationPoint, communicationStepSize, "fmi2DoStep");
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    CHECK_INSTANCE(c);
    plant_log(C, PLANT_ERROR, "fmi2CancelStep: no step to cancel: fmi2DoStep never returns fmi2Pending");
    return fmi2Error;
}

/* FMI 2.0, fmi2Get*Status: "If a status is required which cannot be retrieved by the slave it returns
 * fmi2Discard."  fmi2DoStepStatus and fmi2PendingStatus "can be called when the fmi2DoStep function returned
 * fmi2Pending", which it never does here: both are Discard, as every kind not provided. */
static fmi2Status no_status(fmi2Component c, const char *function, fmi2StatusKind s)
{
    plant_log(C, PLANT_DISCARD, "%s: status kind %d is not provided (no asynchronous step: doStep never returns "
              "fmi2Pending)", function, (int)s);
    return fmi2Discard;
}

#define CHECK_VALUE(function)                                                       \
    do {                                                                            \
        if (value == NULL) {                                                        \
            plant_log(C, PLANT_ERROR, "%s: the value pointer is NULL", function);   \
            return fmi2Error;                                                       \
        }                                                                           \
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
    if (s != fmi2LastSuccessfulTime) return no_status(c, "fmi2GetRealStatus", s);
    *value = C->s.time;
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
    if (s != fmi2Terminated) return no_status(c, "fmi2GetBooleanStatus", s);
    *value = fmi2False;     /* the plant never asks the master to end the simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    CHECK_INSTANCE(c);
    CHECK_VALUE("fmi2GetStringStatus");
    return no_status(c, "fmi2GetStringStatus", s);
}
