/*
 * single_track.c -- linear single-track (bicycle) model as an FMI 2.0 FMU
 * (Model Exchange and Co-Simulation in one binary, modelIdentifier "single_track").
 *
 * States    x = [beta, r]     side-slip angle at the CoG [rad], yaw rate [rad/s]
 * Inputs    swa [rad]         steering-wheel angle (road-wheel angle delta = swa / steering_ratio)
 *           vx  [m/s]         longitudinal velocity
 * Outputs   r, beta, ay = vx*(der(beta) + r) = (Fyf + Fyr)/m  [m/s^2]
 *
 *   alpha_f = delta - beta - lf*r/vx        Fyf = cf*alpha_f
 *   alpha_r =       - beta + lr*r/vx        Fyr = cr*alpha_r
 *   der(beta) = (Fyf + Fyr)/(m*vx) - r
 *   der(r)    = (lf*Fyf - lr*Fyr)/Iz
 *
 * Low speed: for vx < v_min (default 1 m/s, also for reversing) the model is "at rest": both state
 * derivatives are zero (the states are held), and ay = vx*r. The equations above are singular at
 * vx = 0, so this is a guard, not a low-speed tyre model.
 *
 * Co-Simulation: fmi2DoStep integrates with classic fixed-substep RK4, substep <= 1 ms
 * (n = ceil(h / 1 ms) equal substeps). Inputs are held over the step, unless the master gave
 * first-order input derivatives (fmi2SetRealInputDerivatives, canInterpolateInputs="true"): then
 * u(t) = u(tc) + du*(t - tc) inside the step. Setting an input value with fmi2SetReal clears its
 * derivative (set the value first, then the derivative, as FMPy does).
 *
 * See models/README.md for the build command and the parameter set.
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MODEL_GUID "{5e1c1a8e-7f0b-4d5a-9c1e-3a6b2f7d9e41}"
#define MAX_SUBSTEP 1e-3

/* value references (must match modelDescription.xml) */
enum {
    VR_SWA = 0, VR_VX = 1, VR_R = 2, VR_AY = 3, VR_BETA = 4, VR_DER_BETA = 5, VR_DER_R = 6,
    VR_M = 7, VR_IZ = 8, VR_LF = 9, VR_LR = 10, VR_CF = 11, VR_CR = 12, VR_RATIO = 13, VR_VMIN = 14,
    N_VR = 15
};

#define N_STATES 2
#define N_INPUTS 2

static const fmi2Real DEFAULT_VALUES[N_VR] = {
    0.0,      /* swa */
    20.0,     /* vx */
    0.0,      /* r (start of state) */
    0.0,      /* ay (calculated) */
    0.0,      /* beta (start of state) */
    0.0, 0.0, /* derivatives (calculated) */
    1300.0,   /* m */
    2000.0,   /* Iz */
    1.05,     /* lf */
    1.55,     /* lr */
    90000.0,  /* cf */
    100000.0, /* cr */
    16.0,     /* steering_ratio */
    1.0,      /* v_min */
};

static const char *VR_NAMES[N_VR] = {
    "swa", "vx", "r", "ay", "beta", "der(beta)", "der(r)",
    "m", "Iz", "lf", "lr", "cf", "cr", "steering_ratio", "v_min"
};

typedef enum {
    ST_INSTANTIATED = 1 << 0,
    ST_INIT_MODE = 1 << 1,
    ST_EVENT_MODE = 1 << 2,       /* ME */
    ST_CONT_TIME_MODE = 1 << 3,   /* ME */
    ST_STEP_COMPLETE = 1 << 4,    /* CS */
    ST_TERMINATED = 1 << 5,
    ST_ERROR = 1 << 6
} ModelState;

#define ST_ANY_ALIVE (ST_INSTANTIATED | ST_INIT_MODE | ST_EVENT_MODE | ST_CONT_TIME_MODE | ST_STEP_COMPLETE | ST_TERMINATED)
#define ST_SIMULATING (ST_EVENT_MODE | ST_CONT_TIME_MODE | ST_STEP_COMPLETE)

typedef struct {
    char *instanceName;
    fmi2Type type;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    fmi2Boolean loggingOn;
    fmi2Boolean logCalls;
    ModelState state;

    fmi2Real time;
    fmi2Real v[N_VR];        /* inputs, states (r, beta), parameters; outputs computed on demand */
    fmi2Real du[N_INPUTS];   /* first-order input derivatives (CS) */
} Instance;

/* ------------------------------------------------------------------------------------------ */
/* logging                                                                                     */

static void logMessage(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...) {
    char buf[1024];
    va_list args;
    if (!inst || !inst->logger) return;
    if (status < fmi2Error && !inst->loggingOn) return; /* errors are always reported */
    va_start(args, fmt);
    vsnprintf(buf, sizeof buf, fmt, args);
    va_end(args);
    /* pass the formatted text as an argument so that '%' in it is harmless */
    inst->logger(inst->env, inst->instanceName, status, category, "%s", buf);
}

#define LOG_CALL(inst, name) \
    do { if ((inst)->logCalls) logMessage((inst), fmi2OK, "logCalls", "%s", name); } while (0)

static fmi2Status fail(Instance *inst, const char *fmt, ...) {
    char buf[1024];
    va_list args;
    va_start(args, fmt);
    vsnprintf(buf, sizeof buf, fmt, args);
    va_end(args);
    logMessage(inst, fmi2Error, "logStatusError", "%s", buf);
    return fmi2Error;
}

static int allowed(Instance *inst, const char *fname, int states) {
    if (!inst) return 0;
    if (inst->state & states) return 1;
    logMessage(inst, fmi2Error, "logStatusError", "%s: not allowed in the current state (%d)", fname,
               (int)inst->state);
    inst->state = ST_ERROR;
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* the model                                                                                   */

typedef struct {
    fmi2Real der_beta, der_r, ay;
} Eval;

static void evaluate(const fmi2Real *p, fmi2Real swa, fmi2Real vx, fmi2Real beta, fmi2Real r, Eval *e) {
    const fmi2Real m = p[VR_M], Iz = p[VR_IZ], lf = p[VR_LF], lr = p[VR_LR];
    const fmi2Real cf = p[VR_CF], cr = p[VR_CR], ratio = p[VR_RATIO], vmin = p[VR_VMIN];
    if (!(vx >= vmin)) {  /* also catches NaN speed: at rest */
        e->der_beta = 0.0;
        e->der_r = 0.0;
        e->ay = vx * r;
        return;
    }
    {
        const fmi2Real delta = swa / ratio;
        const fmi2Real alpha_f = delta - beta - lf * r / vx;
        const fmi2Real alpha_r = -beta + lr * r / vx;
        const fmi2Real fyf = cf * alpha_f;
        const fmi2Real fyr = cr * alpha_r;
        e->ay = (fyf + fyr) / m;
        e->der_beta = e->ay / vx - r;
        e->der_r = (lf * fyf - lr * fyr) / Iz;
    }
}

static void evaluateNow(Instance *inst, Eval *e) {
    evaluate(inst->v, inst->v[VR_SWA], inst->v[VR_VX], inst->v[VR_BETA], inst->v[VR_R], e);
}

static fmi2Status checkParameters(Instance *inst) {
    int i;
    const int positive[] = {VR_M, VR_IZ, VR_CF, VR_CR, VR_RATIO, VR_VMIN};
    for (i = VR_M; i <= VR_VMIN; i++) {
        if (!isfinite(inst->v[i])) return fail(inst, "parameter %s = %g is not finite", VR_NAMES[i], inst->v[i]);
    }
    for (i = 0; i < (int)(sizeof positive / sizeof positive[0]); i++) {
        if (!(inst->v[positive[i]] > 0.0))
            return fail(inst, "parameter %s = %g must be > 0", VR_NAMES[positive[i]], inst->v[positive[i]]);
    }
    if (inst->v[VR_LF] < 0.0) return fail(inst, "parameter lf = %g must be >= 0", inst->v[VR_LF]);
    if (inst->v[VR_LR] < 0.0) return fail(inst, "parameter lr = %g must be >= 0", inst->v[VR_LR]);
    if (!(inst->v[VR_LF] + inst->v[VR_LR] > 0.0)) return fail(inst, "wheelbase lf + lr must be > 0");
    return fmi2OK;
}

/* one RK4 step of length h from time t0 (relative time s0 since the communication point) */
static void rk4Step(Instance *inst, fmi2Real s0, fmi2Real h) {
    const fmi2Real *p = inst->v;
    const fmi2Real u0 = inst->v[VR_SWA], v0 = inst->v[VR_VX];
    const fmi2Real du0 = inst->du[0], dv0 = inst->du[1];
    fmi2Real b = inst->v[VR_BETA], r = inst->v[VR_R];
    Eval k1, k2, k3, k4;
    const fmi2Real sa = s0, sm = s0 + 0.5 * h, se = s0 + h;

    evaluate(p, u0 + du0 * sa, v0 + dv0 * sa, b, r, &k1);
    evaluate(p, u0 + du0 * sm, v0 + dv0 * sm, b + 0.5 * h * k1.der_beta, r + 0.5 * h * k1.der_r, &k2);
    evaluate(p, u0 + du0 * sm, v0 + dv0 * sm, b + 0.5 * h * k2.der_beta, r + 0.5 * h * k2.der_r, &k3);
    evaluate(p, u0 + du0 * se, v0 + dv0 * se, b + h * k3.der_beta, r + h * k3.der_r, &k4);

    inst->v[VR_BETA] = b + h / 6.0 * (k1.der_beta + 2.0 * k2.der_beta + 2.0 * k3.der_beta + k4.der_beta);
    inst->v[VR_R] = r + h / 6.0 * (k1.der_r + 2.0 * k2.der_r + 2.0 * k3.der_r + k4.der_r);
}

static void resetValues(Instance *inst) {
    memcpy(inst->v, DEFAULT_VALUES, sizeof inst->v);
    inst->du[0] = inst->du[1] = 0.0;
    inst->time = 0.0;
}

/* ------------------------------------------------------------------------------------------ */
/* common functions                                                                            */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (!allowed(inst, "fmi2SetDebugLogging", ST_ANY_ALIVE)) return fmi2Error;
    inst->loggingOn = loggingOn;
    inst->logCalls = fmi2False;
    for (i = 0; i < nCategories; i++) {
        if (categories[i] && strcmp(categories[i], "logCalls") == 0) inst->logCalls = loggingOn;
        else if (!categories[i] || (strcmp(categories[i], "logStatusError") != 0 &&
                                    strcmp(categories[i], "logStatusWarning") != 0))
            return fail(inst, "fmi2SetDebugLogging: unknown log category '%s'", categories[i] ? categories[i] : "(null)");
    }
    if (nCategories == 0) inst->logCalls = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *inst;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL; /* FMI 2.0: the logger is mandatory */
    if (!instanceName || !instanceName[0]) {
        functions->logger(functions->componentEnvironment, "single_track", fmi2Error, "logStatusError",
                          "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: wrong GUID %s, expected %s", fmuGUID ? fmuGUID : "(null)", MODEL_GUID);
        return NULL;
    }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: unknown FMU type %d", (int)fmuType);
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->instanceName = (char *)malloc(strlen(instanceName) + 1);
    if (!inst->instanceName) {
        free(inst);
        return NULL;
    }
    strcpy(inst->instanceName, instanceName);
    inst->type = fmuType;
    inst->logger = functions->logger;
    inst->env = functions->componentEnvironment;
    inst->loggingOn = loggingOn;
    inst->logCalls = fmi2False;
    inst->state = ST_INSTANTIATED;
    resetValues(inst);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst) return;
    free(inst->instanceName);
    free(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = (Instance *)c;
    (void)toleranceDefined;
    (void)tolerance;
    if (!allowed(inst, "fmi2SetupExperiment", ST_INSTANTIATED)) return fmi2Error;
    LOG_CALL(inst, "fmi2SetupExperiment");
    if (!isfinite(startTime)) return fail(inst, "fmi2SetupExperiment: start time is not finite");
    if (stopTimeDefined && stopTime < startTime)
        return fail(inst, "fmi2SetupExperiment: stop time %g < start time %g", stopTime, startTime);
    inst->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2EnterInitializationMode", ST_INSTANTIATED)) return fmi2Error;
    LOG_CALL(inst, "fmi2EnterInitializationMode");
    inst->state = ST_INIT_MODE;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2ExitInitializationMode", ST_INIT_MODE)) return fmi2Error;
    LOG_CALL(inst, "fmi2ExitInitializationMode");
    if (checkParameters(inst) != fmi2OK) {
        inst->state = ST_ERROR;
        return fmi2Error;
    }
    inst->state = inst->type == fmi2ModelExchange ? ST_EVENT_MODE : ST_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2Terminate", ST_SIMULATING)) return fmi2Error;
    LOG_CALL(inst, "fmi2Terminate");
    inst->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!allowed(inst, "fmi2Reset", ST_ANY_ALIVE | ST_ERROR)) return fmi2Error;
    LOG_CALL(inst, "fmi2Reset");
    resetValues(inst);
    inst->state = ST_INSTANTIATED;
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------ */
/* getting and setting values                                                                  */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    Eval e;
    if (!allowed(inst, "fmi2GetReal", ST_ANY_ALIVE | ST_ERROR)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return fail(inst, "fmi2GetReal: NULL argument");
    evaluateNow(inst, &e);
    for (i = 0; i < nvr; i++) {
        switch (vr[i]) {
        case VR_AY: value[i] = e.ay; break;
        case VR_DER_BETA: value[i] = e.der_beta; break;
        case VR_DER_R: value[i] = e.der_r; break;
        default:
            if (vr[i] >= N_VR) return fail(inst, "fmi2GetReal: unknown value reference %u", (unsigned)vr[i]);
            value[i] = inst->v[vr[i]];
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (!allowed(inst, "fmi2SetReal", ST_INSTANTIATED | ST_INIT_MODE | ST_SIMULATING)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return fail(inst, "fmi2SetReal: NULL argument");
    for (i = 0; i < nvr; i++) {
        const fmi2ValueReference r = vr[i];
        if (r >= N_VR) return fail(inst, "fmi2SetReal: unknown value reference %u", (unsigned)r);
        if (r == VR_AY || r == VR_DER_BETA || r == VR_DER_R)
            return fail(inst, "fmi2SetReal: %s is calculated and cannot be set", VR_NAMES[r]);
        if ((r == VR_R || r == VR_BETA || r >= VR_M) && !(inst->state & (ST_INSTANTIATED | ST_INIT_MODE)))
            return fail(inst, "fmi2SetReal: %s can only be set before fmi2ExitInitializationMode", VR_NAMES[r]);
        inst->v[r] = value[i];
        if (r == VR_SWA || r == VR_VX) inst->du[r] = 0.0; /* a new value starts a new polynomial */
    }
    return fmi2OK;
}

static fmi2Status noVariables(Instance *inst, const char *fname, size_t nvr) {
    if (!allowed(inst, fname, ST_ANY_ALIVE | ST_ERROR)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    return fail(inst, "%s: the model has no variables of this type", fname);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    (void)vr; (void)value;
    return noVariables((Instance *)c, "fmi2GetInteger", nvr);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)vr; (void)value;
    return noVariables((Instance *)c, "fmi2GetBoolean", nvr);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr; (void)value;
    return noVariables((Instance *)c, "fmi2GetString", nvr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)vr; (void)value;
    return noVariables((Instance *)c, "fmi2SetInteger", nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)vr; (void)value;
    return noVariables((Instance *)c, "fmi2SetBoolean", nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr; (void)value;
    return noVariables((Instance *)c, "fmi2SetString", nvr);
}

/* ------------------------------------------------------------------------------------------ */
/* FMU state and directional derivatives: not supported (see capability flags)                  */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return fail((Instance *)c, "fmi2GetFMUstate is not supported (canGetAndSetFMUstate=false)");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    (void)FMUstate;
    return fail((Instance *)c, "fmi2SetFMUstate is not supported (canGetAndSetFMUstate=false)");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return fail((Instance *)c, "fmi2FreeFMUstate is not supported (canGetAndSetFMUstate=false)");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate; (void)size;
    return fail((Instance *)c, "fmi2SerializedFMUstateSize is not supported (canSerializeFMUstate=false)");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    (void)FMUstate; (void)serializedState; (void)size;
    return fail((Instance *)c, "fmi2SerializeFMUstate is not supported (canSerializeFMUstate=false)");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    (void)serializedState; (void)size; (void)FMUstate;
    return fail((Instance *)c, "fmi2DeSerializeFMUstate is not supported (canSerializeFMUstate=false)");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return fail((Instance *)c, "fmi2GetDirectionalDerivative is not supported (providesDirectionalDerivative=false)");
}

/* ------------------------------------------------------------------------------------------ */
/* Model Exchange                                                                              */

static int isME(Instance *inst, const char *fname) {
    if (!inst) return 0;
    if (inst->type == fmi2ModelExchange) return 1;
    logMessage(inst, fmi2Error, "logStatusError", "%s: only available for Model Exchange", fname);
    return 0;
}

static int isCS(Instance *inst, const char *fname) {
    if (!inst) return 0;
    if (inst->type == fmi2CoSimulation) return 1;
    logMessage(inst, fmi2Error, "logStatusError", "%s: only available for Co-Simulation", fname);
    return 0;
}

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!isME(inst, "fmi2EnterEventMode")) return fmi2Error;
    if (!allowed(inst, "fmi2EnterEventMode", ST_EVENT_MODE | ST_CONT_TIME_MODE)) return fmi2Error;
    inst->state = ST_EVENT_MODE;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    Instance *inst = (Instance *)c;
    if (!isME(inst, "fmi2NewDiscreteStates")) return fmi2Error;
    if (!allowed(inst, "fmi2NewDiscreteStates", ST_EVENT_MODE)) return fmi2Error;
    if (!eventInfo) return fail(inst, "fmi2NewDiscreteStates: NULL eventInfo");
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!isME(inst, "fmi2EnterContinuousTimeMode")) return fmi2Error;
    if (!allowed(inst, "fmi2EnterContinuousTimeMode", ST_EVENT_MODE)) return fmi2Error;
    inst->state = ST_CONT_TIME_MODE;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    Instance *inst = (Instance *)c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!isME(inst, "fmi2CompletedIntegratorStep")) return fmi2Error;
    if (!allowed(inst, "fmi2CompletedIntegratorStep", ST_CONT_TIME_MODE)) return fmi2Error;
    if (!enterEventMode || !terminateSimulation) return fail(inst, "fmi2CompletedIntegratorStep: NULL argument");
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    Instance *inst = (Instance *)c;
    if (!isME(inst, "fmi2SetTime")) return fmi2Error;
    if (!allowed(inst, "fmi2SetTime", ST_EVENT_MODE | ST_CONT_TIME_MODE)) return fmi2Error;
    inst->time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Instance *inst = (Instance *)c;
    if (!isME(inst, "fmi2SetContinuousStates")) return fmi2Error;
    if (!allowed(inst, "fmi2SetContinuousStates", ST_CONT_TIME_MODE)) return fmi2Error;
    if (nx != N_STATES || !x) return fail(inst, "fmi2SetContinuousStates: expected %d states, got %u", N_STATES, (unsigned)nx);
    inst->v[VR_BETA] = x[0];
    inst->v[VR_R] = x[1];
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    Instance *inst = (Instance *)c;
    Eval e;
    if (!isME(inst, "fmi2GetDerivatives")) return fmi2Error;
    if (!allowed(inst, "fmi2GetDerivatives", ST_INIT_MODE | ST_EVENT_MODE | ST_CONT_TIME_MODE | ST_TERMINATED | ST_ERROR))
        return fmi2Error;
    if (nx != N_STATES || !derivatives) return fail(inst, "fmi2GetDerivatives: expected %d states, got %u", N_STATES, (unsigned)nx);
    evaluateNow(inst, &e);
    derivatives[0] = e.der_beta;
    derivatives[1] = e.der_r;
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    Instance *inst = (Instance *)c;
    (void)eventIndicators;
    if (!isME(inst, "fmi2GetEventIndicators")) return fmi2Error;
    if (!allowed(inst, "fmi2GetEventIndicators", ST_INIT_MODE | ST_EVENT_MODE | ST_CONT_TIME_MODE | ST_TERMINATED | ST_ERROR))
        return fmi2Error;
    if (ni != 0) return fail(inst, "fmi2GetEventIndicators: the model has no event indicators, got ni = %u", (unsigned)ni);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Instance *inst = (Instance *)c;
    if (!isME(inst, "fmi2GetContinuousStates")) return fmi2Error;
    if (!allowed(inst, "fmi2GetContinuousStates", ST_INIT_MODE | ST_EVENT_MODE | ST_CONT_TIME_MODE | ST_TERMINATED | ST_ERROR))
        return fmi2Error;
    if (nx != N_STATES || !x) return fail(inst, "fmi2GetContinuousStates: expected %d states, got %u", N_STATES, (unsigned)nx);
    x[0] = inst->v[VR_BETA];
    x[1] = inst->v[VR_R];
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    Instance *inst = (Instance *)c;
    if (!isME(inst, "fmi2GetNominalsOfContinuousStates")) return fmi2Error;
    if (!allowed(inst, "fmi2GetNominalsOfContinuousStates", ST_ANY_ALIVE | ST_ERROR)) return fmi2Error;
    if (nx != N_STATES || !x_nominal) return fail(inst, "fmi2GetNominalsOfContinuousStates: expected %d states", N_STATES);
    x_nominal[0] = 1.0;
    x_nominal[1] = 1.0;
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------ */
/* Co-Simulation                                                                               */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    size_t i;
    if (!isCS(inst, "fmi2SetRealInputDerivatives")) return fmi2Error;
    if (!allowed(inst, "fmi2SetRealInputDerivatives", ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    if (!vr || !order || !value) return fail(inst, "fmi2SetRealInputDerivatives: NULL argument");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_SWA && vr[i] != VR_VX)
            return fail(inst, "fmi2SetRealInputDerivatives: value reference %u is not an input", (unsigned)vr[i]);
        if (order[i] != 1)
            return fail(inst, "fmi2SetRealInputDerivatives: only order 1 is supported, got %d", (int)order[i]);
        if (!isfinite(value[i]))
            return fail(inst, "fmi2SetRealInputDerivatives: derivative of %s is not finite", VR_NAMES[vr[i]]);
        inst->du[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    if (nvr == 0) return fmi2OK;
    return fail((Instance *)c, "fmi2GetRealOutputDerivatives is not supported (maxOutputDerivativeOrder=0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = (Instance *)c;
    const fmi2Real tc = currentCommunicationPoint, h = communicationStepSize;
    long n, k;
    fmi2Real hs;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!isCS(inst, "fmi2DoStep")) return fmi2Error;
    if (!allowed(inst, "fmi2DoStep", ST_STEP_COMPLETE)) return fmi2Error;
    if (!(h >= 0.0) || !isfinite(h)) return fail(inst, "fmi2DoStep: invalid communication step size %g", h);
    if (fabs(tc - inst->time) > 1e-9 * fmax(1.0, fabs(tc)))
        return fail(inst, "fmi2DoStep: communication point %.17g does not match the FMU time %.17g", tc, inst->time);
    if (h == 0.0) return fmi2OK;
    n = (long)ceil(h / MAX_SUBSTEP - 1e-9);
    if (n < 1) n = 1;
    hs = h / (fmi2Real)n;
    for (k = 0; k < n; k++) rk4Step(inst, (fmi2Real)k * hs, hs);
    /* the inputs follow their polynomial to the end of the step */
    inst->v[VR_SWA] += inst->du[0] * h;
    inst->v[VR_VX] += inst->du[1] * h;
    inst->time = tc + h;
    if (!isfinite(inst->v[VR_BETA]) || !isfinite(inst->v[VR_R])) {
        inst->state = ST_ERROR;
        return fail(inst, "fmi2DoStep: state became non-finite at t = %g (beta = %g, r = %g)", inst->time,
                    inst->v[VR_BETA], inst->v[VR_R]);
    }
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return fail((Instance *)c, "fmi2CancelStep: fmi2DoStep is always synchronous (canRunAsynchronuously=false)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    return fail((Instance *)c, "fmi2GetStatus: no asynchronous step is pending");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *inst = (Instance *)c;
    if (!isCS(inst, "fmi2GetRealStatus")) return fmi2Error;
    if (s == fmi2LastSuccessfulTime && value) {
        *value = inst->time;
        return fmi2OK;
    }
    return fail(inst, "fmi2GetRealStatus: unsupported status kind %d", (int)s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    return fail((Instance *)c, "fmi2GetIntegerStatus: no integer status is defined");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *inst = (Instance *)c;
    if (!isCS(inst, "fmi2GetBooleanStatus")) return fmi2Error;
    if (s == fmi2Terminated && value) {
        *value = fmi2False;
        return fmi2OK;
    }
    return fail(inst, "fmi2GetBooleanStatus: unsupported status kind %d", (int)s);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    return fail((Instance *)c, "fmi2GetStringStatus: no string status is defined");
}
