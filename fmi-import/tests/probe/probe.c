/* Probe FMU for the importer's tests: FMI 2.0 ME + CS, one state with a known solution.
 *
 *   dx/dt = -k (x - u),  x(0) = x0
 *   state event z = x - level: when x falls to `level`, x is reset to x_reset, crossings += 1
 *   time event at t_event: ticked becomes true
 *
 * With u = 0, k = 1, x0 = x_reset = 1, level = 0.5 the solution is a sawtooth of period ln 2.
 * The Integer parameter `fail` injects misbehaviour (see do_step / get_derivatives).
 * Written against the FMI 2.0 standard text, independent of the importer. */
#include <math.h>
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
typedef struct {
  fmi2Boolean newDiscreteStatesNeeded;
  fmi2Boolean terminateSimulation;
  fmi2Boolean nominalsOfContinuousStatesChanged;
  fmi2Boolean valuesOfContinuousStatesChanged;
  fmi2Boolean nextEventTimeDefined;
  fmi2Real nextEventTime;
} fmi2EventInfo;

#define EXPORT __attribute__((visibility("default")))
#define GUID "{probe-guid-1}"

enum { R_X, R_DER_X, R_U, R_K, R_LEVEL, R_XRESET, R_TEVENT, R_X0, N_REAL };
enum { I_CROSSINGS, I_FAIL, N_INT };
enum { B_TICKED, N_BOOL };

typedef struct {
  fmi2CallbackFunctions cb;
  char name[64];
  double r[N_REAL];
  int i[N_INT];
  int b[N_BOOL];
  double time;
} Probe;

static void derivative(Probe *p) { p->r[R_DER_X] = -p->r[R_K] * (p->r[R_X] - p->r[R_U]); }

/* Applies due events; returns whether x was re-initialised. */
static int events(Probe *p) {
  int changed = 0;
  if (p->r[R_X] <= p->r[R_LEVEL]) {
    p->r[R_X] = p->r[R_XRESET];
    p->i[I_CROSSINGS] += 1;
    changed = 1;
  }
  if (!p->b[B_TICKED] && p->time >= p->r[R_TEVENT] - 1e-12) p->b[B_TICKED] = 1;
  return changed;
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions *cb,
                                     fmi2Boolean visible, fmi2Boolean logging) {
  (void)type; (void)resources; (void)visible; (void)logging;
  if (cb == NULL || cb->logger == NULL) return NULL;
  if (guid == NULL || strcmp(guid, GUID) != 0) {
    cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
               "wrong GUID %s, expected %s", guid ? guid : "(null)", GUID);
    return NULL;
  }
  Probe *p = calloc(1, sizeof *p);
  p->cb = *cb;
  strncpy(p->name, name ? name : "", sizeof p->name - 1);
  p->r[R_K] = 1.0;
  p->r[R_LEVEL] = 0.5;
  p->r[R_XRESET] = 1.0;
  p->r[R_TEVENT] = 0.25;
  p->r[R_X0] = 1.0;
  return p;
}

EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol,
                                      fmi2Real start, fmi2Boolean stopDef, fmi2Real stop) {
  (void)tolDef; (void)tol; (void)stopDef; (void)stop;
  ((Probe *)c)->time = start;
  return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  Probe *p = c;
  p->r[R_X] = p->r[R_X0];
  derivative(p);
  return fmi2OK;
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

#define GETSET(T, NAME, FIELD, N)                                                                \
  EXPORT fmi2Status fmi2Get##NAME(fmi2Component c, const fmi2ValueReference *vr, size_t n,     \
                                  T *v) {                                                      \
    Probe *p = c;                                                                              \
    for (size_t k = 0; k < n; k++) {                                                           \
      if (vr[k] >= N) return fmi2Error;                                                        \
      v[k] = p->FIELD[vr[k]];                                                                  \
    }                                                                                          \
    return fmi2OK;                                                                             \
  }                                                                                            \
  EXPORT fmi2Status fmi2Set##NAME(fmi2Component c, const fmi2ValueReference *vr, size_t n,     \
                                  const T *v) {                                                \
    Probe *p = c;                                                                              \
    for (size_t k = 0; k < n; k++) {                                                           \
      if (vr[k] >= N) return fmi2Error;                                                        \
      p->FIELD[vr[k]] = v[k];                                                                  \
    }                                                                                          \
    return fmi2OK;                                                                             \
  }
GETSET(fmi2Real, Real, r, N_REAL)
GETSET(fmi2Integer, Integer, i, N_INT)
GETSET(fmi2Boolean, Boolean, b, N_BOOL)

/* ---- Co-Simulation: exact solution of the linear ODE, events checked at the step end. ---- */
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noPrior) {
  (void)noPrior;
  Probe *p = c;
  switch (p->i[I_FAIL]) {
  case 1: return fmi2Pending;
  case 2: return (fmi2Status)7;
  case 3:
    p->cb.logger(p->cb.componentEnvironment, p->name, fmi2Error, NULL, "step failed at t = %g", t);
    return fmi2Error;
  case 4: return fmi2Discard;
  case 6:
    p->cb.logger(p->cb.componentEnvironment, p->name, fmi2Warning, "logStatusWarning", "%s",
                 "just a warning");
    return fmi2Warning;
  case 8: return fmi2Fatal;
  }
  p->r[R_X] = p->r[R_U] + (p->r[R_X] - p->r[R_U]) * exp(-p->r[R_K] * h);
  p->time = t + h;
  events(p);
  derivative(p);
  return fmi2OK;
}

/* ---- Model Exchange ---- */
EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Probe *)c)->time = t; return fmi2OK; }
EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real *x, size_t n) {
  if (n != 1) return fmi2Error;
  ((Probe *)c)->r[R_X] = x[0];
  return fmi2OK;
}
EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real *x, size_t n) {
  if (n != 1) return fmi2Error;
  x[0] = ((Probe *)c)->r[R_X];
  return fmi2OK;
}
EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real *x, size_t n) {
  (void)c;
  if (n != 1) return fmi2Error;
  x[0] = 1.0;
  return fmi2OK;
}
EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real *dx, size_t n) {
  Probe *p = c;
  if (n != 1) return fmi2Error;
  if (p->i[I_FAIL] == 5 && p->time > 0.5) {
    p->cb.logger(p->cb.componentEnvironment, p->name, fmi2Error, "logStatusError",
                 "derivative blew up");
    return fmi2Error;
  }
  derivative(p);
  dx[0] = p->r[R_DER_X];
  return fmi2OK;
}
EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real *z, size_t n) {
  Probe *p = c;
  if (n != 1) return fmi2Error;
  z[0] = p->r[R_X] - p->r[R_LEVEL];
  return fmi2OK;
}
EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
  Probe *p = c;
  int changed = events(p);
  memset(info, 0, sizeof *info);
  info->valuesOfContinuousStatesChanged = changed;
  info->terminateSimulation = p->i[I_FAIL] == 7 && p->i[I_CROSSINGS] > 0;
  info->nextEventTimeDefined = !p->b[B_TICKED];
  info->nextEventTime = p->r[R_TEVENT];
  return fmi2OK;
}
EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noPrior,
                                              fmi2Boolean *enterEvent, fmi2Boolean *terminate) {
  (void)c; (void)noPrior;
  *enterEvent = 0;
  *terminate = 0;
  return fmi2OK;
}
