/* fmi3_glue.c: the FMI 3.0 co-simulation entry points of a native controller FMU, a thin layer over
 * pcvg_framework.c (the same life cycle, rules and state as fmi2_glue.c).
 *
 * Per-joint variables are arrays (Dimension n); value reference 0 is the independent variable time.
 * Every function of fmi3Functions.h is defined: those for model exchange, scheduled execution, clocks,
 * event mode, configuration mode and derivatives return fmi3Error with a message saying so.
 */
#include <stddef.h>

#include "fmi3Functions.h"
#include "pcvg_framework.h"

#define C ((pcvg_instance *)instance)
#define CHECK_INSTANCE()          \
    do {                          \
        if (instance == NULL)     \
            return fmi3Error;     \
    } while (0)

/* The FMI 3 logger takes the message as a plain string: it goes verbatim. */
static void fmi3_log(const pcvg_instance *c, int status, const char *category, const char *message)
{
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)c->host;
    if (logger != NULL)
        logger((fmi3InstanceEnvironment)c->env, (fmi3Status)status, category, message);
}

static void put_flag(void *values, size_t k, int flag) { ((fmi3Boolean *)values)[k] = flag != 0; }
static int take_flag(const void *values, size_t k) { return ((const fmi3Boolean *)values)[k] ? 1 : 0; }

/* ------------------------------------------------------------------ common functions */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_set_debug_logging(C, loggingOn, nCategories, categories, "fmi3SetDebugLogging");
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
    void (*host)(void) = (void (*)(void))logMessage;
    (void)resourcePath;
    (void)visible;
    /* earlyReturnAllowed and intermediateUpdate say what the importer can handle; this FMU never returns early
     * and never calls back (providesIntermediateUpdate = false), so both are accepted and unused. */
    (void)earlyReturnAllowed;
    (void)intermediateUpdate;
    /* FMI 3.0, fmi3InstantiateCoSimulation: eventModeUsed "may only be fmi3True, if hasEventMode = true,
     * otherwise the FMU must raise an error" (hasEventMode = false here) */
    if (eventModeUsed) {
        pcvg_fw_log_orphan(instanceName, fmi3_log, host, instanceEnvironment, PCVG_ERROR,
                           "fmi3InstantiateCoSimulation: event mode is not supported (hasEventMode is false)");
        return NULL;
    }
    /* FMI 3.0: "All variables referenced in this set [requiredIntermediateVariables] must be marked with the
     * attribute intermediateUpdate = "true""; none of this FMU's is. */
    if (nRequiredIntermediateVariables > 0) {
        if (requiredIntermediateVariables == NULL)
            pcvg_fw_log_orphan(instanceName, fmi3_log, host, instanceEnvironment, PCVG_ERROR,
                               "fmi3InstantiateCoSimulation: requiredIntermediateVariables is NULL "
                               "(nRequiredIntermediateVariables = %lu)", (unsigned long)nRequiredIntermediateVariables);
        else
            pcvg_fw_log_orphan(instanceName, fmi3_log, host, instanceEnvironment, PCVG_ERROR,
                               "fmi3InstantiateCoSimulation: requiredIntermediateVariables: valueReference %u is not "
                               "a variable with intermediateUpdate = \"true\" (this FMU has none: "
                               "providesIntermediateUpdate = false)", (unsigned)requiredIntermediateVariables[0]);
        return NULL;
    }
    return (fmi3Instance)pcvg_fw_new(instanceName, instantiationToken, fmi3_log, host, instanceEnvironment, NULL,
                                     NULL, "Float64", loggingOn, "fmi3InstantiateCoSimulation");
}

static fmi3Instance not_co_simulation(fmi3String name, fmi3InstanceEnvironment env, fmi3LogMessageCallback logger,
                                      const char *function, const char *why)
{
    pcvg_fw_log_orphan(name, fmi3_log, (void (*)(void))logger, env, PCVG_ERROR, "%s: %s", function, why);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    return not_co_simulation(instanceName, instanceEnvironment, logMessage, "fmi3InstantiateModelExchange",
                             "this is a co-simulation FMU; model exchange is not supported");
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn; (void)clockUpdate;
    (void)lockPreemption; (void)unlockPreemption;
    return not_co_simulation(instanceName, instanceEnvironment, logMessage, "fmi3InstantiateScheduledExecution",
                             "scheduled execution is not supported");
}

void fmi3FreeInstance(fmi3Instance instance) { pcvg_fw_free(C); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    int status;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK_INSTANCE();
    status = pcvg_fw_setup(C, startTime, "fmi3EnterInitializationMode");
    if (status != PCVG_OK)
        return (fmi3Status)status;
    return (fmi3Status)pcvg_fw_enter_initialization(C, "fmi3EnterInitializationMode");
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_exit_initialization(C, "fmi3ExitInitializationMode");
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_terminate(C, "fmi3Terminate");
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_reset(C, "fmi3Reset");
}

/* ------------------------------------------------------------------ Float64 and Boolean */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_get_real(C, vr, nvr, values, nValues, "fmi3GetFloat64");
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_get_boolean(C, vr, nvr, values, nValues, put_flag, "fmi3GetBoolean");
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_set_real(C, vr, nvr, values, nValues, "fmi3SetFloat64");
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_set_boolean(C, vr, nvr, values, nValues, take_flag, "fmi3SetBoolean");
}

/* ------------------------------------------------------------------ types this FMU has no variables of */
#define NO_VARIABLES(fn, type, constness, ctype)                                                                \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, constness ctype values[],  \
                  size_t nValues)                                                                               \
    {                                                                                                           \
        (void)vr; (void)values; (void)nValues;                                                                  \
        CHECK_INSTANCE();                                                                                       \
        return (fmi3Status)pcvg_fw_refuse_type(C, nvr, type, #fn);                                             \
    }
#define NOTHING
NO_VARIABLES(fmi3GetFloat32, "Float32", NOTHING, fmi3Float32)
NO_VARIABLES(fmi3GetInt8, "Int8", NOTHING, fmi3Int8)
NO_VARIABLES(fmi3GetUInt8, "UInt8", NOTHING, fmi3UInt8)
NO_VARIABLES(fmi3GetInt16, "Int16", NOTHING, fmi3Int16)
NO_VARIABLES(fmi3GetUInt16, "UInt16", NOTHING, fmi3UInt16)
NO_VARIABLES(fmi3GetInt32, "Int32", NOTHING, fmi3Int32)
NO_VARIABLES(fmi3GetUInt32, "UInt32", NOTHING, fmi3UInt32)
NO_VARIABLES(fmi3GetInt64, "Int64", NOTHING, fmi3Int64)
NO_VARIABLES(fmi3GetUInt64, "UInt64", NOTHING, fmi3UInt64)
NO_VARIABLES(fmi3GetString, "String", NOTHING, fmi3String)
NO_VARIABLES(fmi3SetFloat32, "Float32", const, fmi3Float32)
NO_VARIABLES(fmi3SetInt8, "Int8", const, fmi3Int8)
NO_VARIABLES(fmi3SetUInt8, "UInt8", const, fmi3UInt8)
NO_VARIABLES(fmi3SetInt16, "Int16", const, fmi3Int16)
NO_VARIABLES(fmi3SetUInt16, "UInt16", const, fmi3UInt16)
NO_VARIABLES(fmi3SetInt32, "Int32", const, fmi3Int32)
NO_VARIABLES(fmi3SetUInt32, "UInt32", const, fmi3UInt32)
NO_VARIABLES(fmi3SetInt64, "Int64", const, fmi3Int64)
NO_VARIABLES(fmi3SetUInt64, "UInt64", const, fmi3UInt64)
NO_VARIABLES(fmi3SetString, "String", const, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_refuse_type(C, nvr, "Binary", "fmi3GetBinary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)valueSizes; (void)values; (void)nValues;
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_refuse_type(C, nvr, "Binary", "fmi3SetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{
    (void)vr; (void)values;
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_refuse_type(C, nvr, "Clock", "fmi3GetClock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{
    (void)vr; (void)values;
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_refuse_type(C, nvr, "Clock", "fmi3SetClock");
}

/* ------------------------------------------------------------------ FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_get_state(C, state, "fmi3GetFMUState");
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_set_state(C, state, "fmi3SetFMUState");
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_free_state(C, state, "fmi3FreeFMUState");
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t *size)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_serialized_size(C, state, size, "fmi3SerializedFMUStateSize");
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte serializedState[], size_t size)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_serialize(C, state, (unsigned char *)serializedState, size, "fmi3SerializeFMUState");
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *state)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_deserialize(C, (const unsigned char *)serializedState, size, state,
                                           "fmi3DeserializeFMUState");
}

/* ------------------------------------------------------------------ co-simulation */
fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    int status;
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_INSTANCE();
    status = pcvg_fw_do_step(C, currentCommunicationPoint, communicationStepSize, "fmi3DoStep");
    if (eventHandlingNeeded)
        *eventHandlingNeeded = fmi3False;
    if (terminateSimulation)
        *terminateSimulation = fmi3False;
    if (earlyReturn)
        *earlyReturn = fmi3False;
    if (lastSuccessfulTime)
        *lastSuccessfulTime = pcvg_fw_time(C);
    return (fmi3Status)status;
}

/* ------------------------------------------------------------------ not supported by this FMU */
static fmi3Status unsupported(fmi3Instance instance, const char *function, const char *why)
{
    CHECK_INSTANCE();
    return (fmi3Status)pcvg_fw_unsupported(C, function, why);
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
