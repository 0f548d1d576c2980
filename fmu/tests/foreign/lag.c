/* A foreign FMI 2.0 co-simulation FMU for percussim's import tests: a first-order lag written in
 * plain C, with no percussim code in it.
 *
 *   tau * dy/dt = k * u - y,   y(0) = y0
 *
 * stepped exactly over each communication step h with u held (zero-order hold):
 *   y(t + h) = k*u + (y(t) - k*u) * exp(-h / tau).
 *
 * Value references: 0 k (parameter), 1 tau (parameter), 2 y0 (parameter), 3 fail_after (parameter:
 * fmi2DoStep answers fmi2Error once t >= fail_after, fmi2Fatal once t >= -fail_after for a
 * negative one; 0 = never), 4 u (input), 5 y (output).
 * The few FMI 2.0 types it needs are declared here; the standard's headers are not needed. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define GUID "{percussim-test-lag-1}"
#define N 6

typedef struct {
    double v[N];
    double time;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    char name[64];
} Lag;

static const double START[N] = {2.0, 0.01, 0.0, 0.0, 1.0, 0.0};

static fmi2Status fail(Lag *m, fmi2Status status, const char *message) {
    if (m->logger) m->logger(m->env, m->name, status, "logStatusError", "%s", message);
    return status;
}

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean logging) {
    (void)resources; (void)visible; (void)logging;
    if (type != fmi2CoSimulation || guid == NULL || strcmp(guid, GUID) != 0) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "%s", "lag: wrong fmuType or GUID");
        return NULL;
    }
    Lag *m = calloc(1, sizeof(Lag));
    memcpy(m->v, START, sizeof START);
    m->v[5] = m->v[2];
    if (functions) { m->logger = functions->logger; m->env = functions->componentEnvironment; }
    snprintf(m->name, sizeof m->name, "%s", name ? name : "lag");
    return m;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c; (void)on; (void)n; (void)cat;
    return fmi2OK;
}
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    ((Lag *)c)->time = start;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Lag *m = c;
    if (!(m->v[1] > 0.0)) return fail(m, fmi2Error, "lag: tau must be positive");
    m->v[5] = m->v[2];
    return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) {
    Lag *m = c;
    memcpy(m->v, START, sizeof START);
    m->v[5] = m->v[2];
    m->time = 0.0;
    return fmi2OK;
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Lag *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N) return fail(m, fmi2Error, "lag: unknown value reference");
        value[i] = m->v[vr[i]];
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    Lag *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N || vr[i] == 5) return fail(m, fmi2Error, "lag: cannot set that variable");
        m->v[vr[i]] = value[i];
    }
    return fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    Lag *m = c;
    (void)no_prior;
    if (m->v[3] > 0.0 && t >= m->v[3]) return fail(m, fmi2Error, "lag: failing as asked (fail_after)");
    if (m->v[3] < 0.0 && t >= -m->v[3])
        return fail(m, fmi2Fatal, "lag: failing fatally as asked (fail_after < 0)");
    double target = m->v[0] * m->v[4];
    m->v[5] = target + (m->v[5] - target) * exp(-h / m->v[1]);
    m->time = t + h;
    return fmi2OK;
}

/* What percussim does not call answers fmi2Error. */
#define UNSUPPORTED(name, ...) \
    fmi2Status name(fmi2Component c, __VA_ARGS__) { return fail(c, fmi2Error, "lag: " #name " is not supported"); }
UNSUPPORTED(fmi2GetInteger, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
UNSUPPORTED(fmi2GetBoolean, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
UNSUPPORTED(fmi2GetString, const fmi2ValueReference vr[], size_t n, fmi2String v[])
UNSUPPORTED(fmi2SetInteger, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
UNSUPPORTED(fmi2SetBoolean, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[])
UNSUPPORTED(fmi2SetString, const fmi2ValueReference vr[], size_t n, const fmi2String v[])
UNSUPPORTED(fmi2GetFMUstate, void **state)
UNSUPPORTED(fmi2SetFMUstate, void *state)
UNSUPPORTED(fmi2FreeFMUstate, void **state)
UNSUPPORTED(fmi2SerializedFMUstateSize, void *state, size_t *size)
UNSUPPORTED(fmi2SerializeFMUstate, void *state, char bytes[], size_t size)
UNSUPPORTED(fmi2DeSerializeFMUstate, const char bytes[], size_t size, void **state)
UNSUPPORTED(fmi2GetDirectionalDerivative, const fmi2ValueReference u[], size_t nu,
            const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[])
UNSUPPORTED(fmi2SetRealInputDerivatives, const fmi2ValueReference vr[], size_t n,
            const fmi2Integer order[], const fmi2Real v[])
UNSUPPORTED(fmi2GetRealOutputDerivatives, const fmi2ValueReference vr[], size_t n,
            const fmi2Integer order[], fmi2Real v[])
UNSUPPORTED(fmi2GetStatus, int kind, fmi2Status *v)
UNSUPPORTED(fmi2GetRealStatus, int kind, fmi2Real *v)
UNSUPPORTED(fmi2GetIntegerStatus, int kind, fmi2Integer *v)
UNSUPPORTED(fmi2GetBooleanStatus, int kind, fmi2Boolean *v)
UNSUPPORTED(fmi2GetStringStatus, int kind, fmi2String *v)
fmi2Status fmi2CancelStep(fmi2Component c) { return fail(c, fmi2Error, "lag: no asynchronous steps"); }
