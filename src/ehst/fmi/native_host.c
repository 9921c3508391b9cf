/* A minimal native FMI 2 co-simulation host: a C program, no Python in it but what an FMU
 * brings. ehst uses it to test its FMUs as Simulink, Dymola or OMSimulator load them.
 *
 * usage: native_host STEP STEPS FMU [FMU ...]
 *   FMU = LIBRARY,RESOURCE_URI,GUID[,VR...]
 *
 * For each FMU in turn: dlopen(LIBRARY, RTLD_NOW | RTLD_LOCAL), as FMI hosts load one;
 * instantiate a co-simulation slave; initialise at t = 0; take STEPS steps of STEP s; print
 * "t vr=value ..." for the Real value references VR after the last step; terminate and free
 * the instance. The libraries are closed after the last FMU, and main returns.
 *
 * Exit codes: 0 done and every value finite; 2 usage; 3 dlopen or dlsym failed; 4
 * fmi2Instantiate returned NULL; 5 an FMI call did not return fmi2OK; 6 a value not finite.
 * The FMUs' log messages go to stderr as "[status] category: message".
 */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MAX_FMUS 64

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    (void)instance;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%d] %s: ", (int)status, category ? category : "");
    vfprintf(stderr, message, args);
    fprintf(stderr, "\n");
    va_end(args);
}

#define LOOKUP(name) \
    name##TYPE *name = (name##TYPE *)dlsym(library, #name); \
    if (!name) { fprintf(stderr, "%s: no %s\n", path, #name); return 3; }
#define CHECK(call) \
    if ((call) != fmi2OK) { fprintf(stderr, "%s: %s did not return fmi2OK\n", path, #call); \
                            return 5; }

/* Run one FMU given as "LIBRARY,URI,GUID[,VR...]" (the string is cut in place). */
static int run(char *spec, double step, long steps, void **opened)
{
    char *path = strtok(spec, ","), *uri = strtok(NULL, ","), *guid = strtok(NULL, ",");
    if (!path || !uri || !guid) {
        fprintf(stderr, "an FMU is LIBRARY,RESOURCE_URI,GUID[,VR...]\n");
        return 2;
    }
    void *library = *opened = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 3;
    }
    LOOKUP(fmi2Instantiate) LOOKUP(fmi2SetupExperiment) LOOKUP(fmi2EnterInitializationMode)
    LOOKUP(fmi2ExitInitializationMode) LOOKUP(fmi2DoStep) LOOKUP(fmi2GetReal)
    LOOKUP(fmi2Terminate) LOOKUP(fmi2FreeInstance)
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("host", fmi2CoSimulation, guid, uri, &callbacks,
                                      fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "%s: fmi2Instantiate returned NULL\n", path);
        return 4;
    }
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0))
    CHECK(fmi2EnterInitializationMode(c))
    CHECK(fmi2ExitInitializationMode(c))
    for (long k = 0; k < steps; k++) CHECK(fmi2DoStep(c, k * step, step, fmi2True))
    int finite = 1;
    printf("%.9g", steps * step);
    for (char *vr_text; (vr_text = strtok(NULL, ",")) != NULL;) {
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(vr_text, NULL, 10);
        fmi2Real value;
        CHECK(fmi2GetReal(c, &vr, 1, &value))
        finite &= isfinite(value) != 0;
        printf(" %u=%.17g", vr, value);
    }
    printf("\n");
    fflush(stdout);
    CHECK(fmi2Terminate(c))
    fmi2FreeInstance(c);
    return finite ? 0 : 6;
}

int main(int argc, char **argv)
{
    if (argc < 4 || argc - 3 > MAX_FMUS) {
        fprintf(stderr, "usage: %s STEP STEPS LIBRARY,RESOURCE_URI,GUID[,VR...] ...\n",
                argv[0]);
        return 2;
    }
    double step = atof(argv[1]);
    long steps = atol(argv[2]);
    void *opened[MAX_FMUS] = {NULL};
    int status = 0;
    for (int i = 3; i < argc && status == 0; i++) status = run(argv[i], step, steps, &opened[i - 3]);
    for (int i = 0; i < MAX_FMUS; i++)
        if (opened[i]) dlclose(opened[i]);
    return status;
}
