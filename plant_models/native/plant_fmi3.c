/* plant_fmi3.c: the FMI 3.0 co-simulation entry points of the plant FMUs, a thin layer over plant_core.c
 * (the same life cycle, rules and state as plant_fmi2.c; the per-joint variables are arrays).
 *
 * Every function of fmi3Functions.h is defined.  The FMU has Float64 variables only, no event mode, no
 * clocks, no intermediate update and no derivatives: those functions fail with fmi3Error and a message.
 * After fmi3ExitInitializationMode the instance is in Step Mode; eventModeUsed = true is refused at
 * instantiation (hasEventMode = false).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "plant_core.h"

#define C ((plant_instance *)instance)
#define CHECK_INSTANCE()                    \
    do {                                    \
        if (instance == NULL) return fmi3Error; \
    } while (0)


static void fmi3_log(const plant_instance *c, plant_status status, const char *category, const char *message)
{
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)c->host;
    if (logger != NULL) logger((fmi3InstanceEnvironment)c->env, (fmi3Status)status, category, message);
}

static fmi3Status unsupported(fmi3Instance instance, const char *function, const char *why)
{
    CHECK_INSTANCE();
    return (fmi3Status)plant_unsupported(C, function, why);
}

/* ------------------------------------------------------------------------------------------ common */
const char *fmi3GetVersion(void)
{
    return fmi3Version;
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    CHECK_INSTANCE();
    return (fmi3Status)plant_set_debug_logging(C, loggingOn != fmi3False, nCategories, categories,
                                                "fmi3SetDebugLogging");
}

static fmi3Instance not_co_simulation(fmi3String name, fmi3InstanceEnvironment env, fmi3LogMessageCallback logger,
                                      const char *function)
{
    char message[200];
    (void)name;
    snprintf(message, sizeof message, "%s: %s is a co-simulation FMU only", function, PLANT_MODEL_IDENTIFIER);
    if (logger != NULL) logger(env, fmi3Error, "logStatusError", message);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    return not_co_simulation(instanceName, instanceEnvironment, logMessage, "fmi3InstantiateModelExchange");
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
    (void)resourcePath;
    (void)visible;
    /* earlyReturnAllowed and intermediateUpdate say what the importer can handle; this FMU never returns early
     * and never calls back (providesIntermediateUpdate = false), so both are accepted and unused. */
    (void)earlyReturnAllowed;
    (void)intermediateUpdate;
    /* FMI 3.0, fmi3InstantiateCoSimulation: eventModeUsed "may only be fmi3True, if hasEventMode = true,
     * otherwise the FMU must raise an error" (hasEventMode = false here) */
    if (eventModeUsed) {
        if (logMessage != NULL)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: event mode is not supported (hasEventMode is false)");
        return NULL;
    }
    /* FMI 3.0: "All variables referenced in this set [requiredIntermediateVariables] must be marked with the
     * attribute intermediateUpdate = "true""; none of this FMU's is. */
    if (nRequiredIntermediateVariables > 0) {
        char message[300];
        if (requiredIntermediateVariables == NULL)
            snprintf(message, sizeof message, "fmi3InstantiateCoSimulation: requiredIntermediateVariables is NULL "
                     "(nRequiredIntermediateVariables = %lu)", (unsigned long)nRequiredIntermediateVariables);
        else
            snprintf(message, sizeof message, "fmi3InstantiateCoSimulation: requiredIntermediateVariables: "
                     "valueReference %u is not a variable with intermediateUpdate = \"true\" (this FMU has none: "
                     "providesIntermediateUpdate = false)", (unsigned)requiredIntermediateVariables[0]);
        if (logMessage != NULL) logMessage(instanceEnvironment, fmi3Error, "logStatusError", message);
        return NULL;
    }
    return (fmi3Instance)plant_new(instanceName, instantiationToken, fmi3_log, (void (*)(void))logMessage,
                                   instanceEnvironment, loggingOn != fmi3False, "fmi3InstantiateCoSimulation");
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    return not_co_simulation(instanceName, instanceEnvironment, logMessage, "fmi3InstantiateScheduledExecution");
}

void fmi3FreeInstance(fmi3Instance instance)
{
    plant_free(C);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    plant_status status;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    CHECK_INSTANCE();
    status = plant_setup(C, startTime, "fmi3EnterInitializationMode");
    if (status != PLANT_OK) return (fmi3Status)status;
    return (fmi3Status)plant_enter_initialization(C, "fmi3EnterInitializationMode");
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    CHECK_INSTANCE();
    return (fmi3Status)plant_exit_initialization(C, "fmi3ExitInitializationMode");
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterEventMode", "hasEventMode = false");
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    CHECK_INSTANCE();
    return (fmi3Status)plant_terminate(C, "fmi3Terminate");
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    CHECK_INSTANCE();
    return (fmi3Status)plant_reset(C);
}

/* ---------------------------------------------------------------------------------------- get / set */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues)
{
    CHECK_INSTANCE();
    return (fmi3Status)plant_get_real(C, valueReferences, nValueReferences, values, nValues, "fmi3GetFloat64");
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues)
{
    CHECK_INSTANCE();
    return (fmi3Status)plant_set_real(C, valueReferences, nValueReferences, values, nValues, "fmi3SetFloat64");
}

/* Every other type: this FMU has no variable of it. */
#define REFUSE_TYPE(function, type, direction, ctype)                                                            \
    fmi3Status function(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                        direction ctype values[], size_t nValues)                                                 \
    {                                                                                                             \
        (void)values;                                                                                             \
        (void)nValues;                                                                                            \
        CHECK_INSTANCE();                                                                                         \
        return (fmi3Status)plant_refuse_type(C, valueReferences, nValueReferences, type, #function);            \
    }

#define NOTHING
REFUSE_TYPE(fmi3GetFloat32, "Float32", NOTHING, fmi3Float32)
REFUSE_TYPE(fmi3GetInt8, "Int8", NOTHING, fmi3Int8)
REFUSE_TYPE(fmi3GetUInt8, "UInt8", NOTHING, fmi3UInt8)
REFUSE_TYPE(fmi3GetInt16, "Int16", NOTHING, fmi3Int16)
REFUSE_TYPE(fmi3GetUInt16, "UInt16", NOTHING, fmi3UInt16)
REFUSE_TYPE(fmi3GetInt32, "Int32", NOTHING, fmi3Int32)
REFUSE_TYPE(fmi3GetUInt32, "UInt32", NOTHING, fmi3UInt32)
REFUSE_TYPE(fmi3GetInt64, "Int64", NOTHING, fmi3Int64)
REFUSE_TYPE(fmi3GetUInt64, "UInt64", NOTHING, fmi3UInt64)
REFUSE_TYPE(fmi3GetBoolean, "Boolean", NOTHING, fmi3Boolean)
REFUSE_TYPE(fmi3GetString, "String", NOTHING, fmi3String)
REFUSE_TYPE(fmi3SetFloat32, "Float32", const, fmi3Float32)
REFUSE_TYPE(fmi3SetInt8, "Int8", const, fmi3Int8)
REFUSE_TYPE(fmi3SetUInt8, "UInt8", const, fmi3UInt8)
REFUSE_TYPE(fmi3SetInt16, "Int16", const, fmi3Int16)
REFUSE_TYPE(fmi3SetUInt16, "UInt16", const, fmi3UInt16)
REFUSE_TYPE(fmi3SetInt32, "Int32", const, fmi3Int32)
REFUSE_TYPE(fmi3SetUInt32, "UInt32", const, fmi3UInt32)
REFUSE_TYPE(fmi3SetInt64, "Int64", const, fmi3Int64)
REFUSE_TYPE(fmi3SetUInt64, "UInt64", const, fmi3UInt64)
REFUSE_TYPE(fmi3SetBoolean, "Boolean", const, fmi3Boolean)
REFUSE_TYPE(fmi3SetString, "String", const, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)valueSizes;
    (void)values;
    (void)nValues;
    CHECK_INSTANCE();
    return (fmi3Status)plant_refuse_type(C, valueReferences, nValueReferences, "Binary", "fmi3GetBinary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes;
    (void)values;
    (void)nValues;
    CHECK_INSTANCE();
    return (fmi3Status)plant_refuse_type(C, valueReferences, nValueReferences, "Binary", "fmi3SetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[])
{
    (void)values;
    CHECK_INSTANCE();
    return (fmi3Status)plant_refuse_type(C, valueReferences, nValueReferences, "Clock", "fmi3GetClock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[])
{
    (void)values;
    CHECK_INSTANCE();
    return (fmi3Status)plant_refuse_type(C, valueReferences, nValueReferences, "Clock", "fmi3SetClock");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference;
    (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies",
                       "providesPerElementDependencies = false (the model description holds the dependencies)");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies",
                       "providesPerElementDependencies = false (the model description holds the dependencies)");
}

/* ---------------------------------------------------------------------------------------- FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    CHECK_INSTANCE();
    return (fmi3Status)plant_get_state(C, FMUState, "fmi3GetFMUState");
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    CHECK_INSTANCE();
    return (fmi3Status)plant_set_state(C, FMUState, "fmi3SetFMUState");
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    CHECK_INSTANCE();
    return (fmi3Status)plant_free_state(C, FMUState, "fmi3FreeFMUState");
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    (void)FMUState;
    CHECK_INSTANCE();
    if (size == NULL) {
        plant_log(C, PLANT_ERROR, "fmi3SerializedFMUStateSize: the size pointer is NULL");
        return fmi3Error;
    }
    *size = plant_serialized_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size)
{
    CHECK_INSTANCE();
    return (fmi3Status)plant_serialize(C, FMUState, (char *)serializedState, size, "fmi3SerializeFMUState");
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    CHECK_INSTANCE();
    return (fmi3Status)plant_deserialize(C, (const char *)serializedState, size, FMUState, "fmi3DeserializeFMUState");
}

/* ------------------------------------------------------------------ derivatives, configuration, clocks */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, "fmi3GetDirectionalDerivative", "providesDirectionalDerivatives = false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, "fmi3GetAdjointDerivative", "providesAdjointDerivatives = false");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterConfigurationMode", "the FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3ExitConfigurationMode", "the FMU has no structural parameters");
}

#define NO_CLOCKS "the FMU has no clocks"

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)intervals;
    (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)shifts;
    return unsupported(instance, "fmi3GetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)counters;
    (void)resolutions;
    return unsupported(instance, "fmi3GetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)intervals;
    return unsupported(instance, "fmi3SetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)counters;
    (void)resolutions;
    return unsupported(instance, "fmi3SetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)shifts;
    return unsupported(instance, "fmi3SetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)counters;
    (void)resolutions;
    return unsupported(instance, "fmi3SetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EvaluateDiscreteStates", "hasEventMode = false");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate;
    (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined;
    (void)nextEventTime;
    return unsupported(instance, "fmi3UpdateDiscreteStates", "hasEventMode = false");
}

/* --------------------------------------------------------------------------- model exchange: not this FMU */
#define NOT_ME "this FMU is co-simulation only"

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterContinuousTimeMode", NOT_ME);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    return unsupported(instance, "fmi3CompletedIntegratorStep", NOT_ME);
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return unsupported(instance, "fmi3SetTime", NOT_ME);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates;
    (void)nContinuousStates;
    return unsupported(instance, "fmi3SetContinuousStates", NOT_ME);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    (void)derivatives;
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetContinuousStateDerivatives", NOT_ME);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators)
{
    (void)eventIndicators;
    (void)nEventIndicators;
    return unsupported(instance, "fmi3GetEventIndicators", NOT_ME);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    (void)continuousStates;
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetContinuousStates", NOT_ME);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates)
{
    (void)nominals;
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNominalsOfContinuousStates", NOT_ME);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)nEventIndicators;
    return unsupported(instance, "fmi3GetNumberOfEventIndicators", NOT_ME);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNumberOfContinuousStates", NOT_ME);
}

/* ------------------------------------------------------------------------------------- co-simulation */
fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterStepMode",
                       "hasEventMode = false: the instance is in Step Mode from fmi3ExitInitializationMode on");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)orders;
    (void)values;
    (void)nValues;
    return unsupported(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder = 0");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    plant_status status;
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_INSTANCE();
    status = plant_do_step(C, currentCommunicationPoint, communicationStepSize, "fmi3DoStep");
    if (eventHandlingNeeded != NULL) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation != NULL) *terminateSimulation = fmi3False;
    if (earlyReturn != NULL) *earlyReturn = fmi3False;
    if (lastSuccessfulTime != NULL) *lastSuccessfulTime = C->s.time;
    return (fmi3Status)status;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference;
    (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition", "this FMU is co-simulation only");
}
