/* libcosim's C library (libcosimc.so of the libcosimpy wheel) driven from a C program: an SSP
 * archive run to a stop time, then the last values of some Real variables of one component.
 *
 * usage: libcosim_host LIBCOSIMC SSP STOP STEP COMPONENT VR [VR ...]   (STOP, STEP in s)
 *
 * libcosimc is loaded with dlopen, and its functions declared here as libcosim's cosim.h
 * declares them (the wheel ships no header). Prints "vr=value ..."; exit codes: 0 done, 2
 * usage, 3 the library or a function not found, 4 a libcosim call returned its failure
 * status -1 (its last error message on stderr), 5 no such component.
 */
#include <dlfcn.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SLAVE_NAME_MAX_SIZE 1024

typedef struct cosim_execution_s cosim_execution;
typedef struct cosim_observer_s cosim_observer;
typedef struct { char name[SLAVE_NAME_MAX_SIZE]; int index; } cosim_slave_info;

#define FUNCTIONS(X) \
    X(cosim_execution *, cosim_ssp_fixed_step_execution_create, \
      (const char *, bool, int64_t, int64_t)) \
    X(int, cosim_execution_simulate_until, (cosim_execution *, int64_t)) \
    X(int, cosim_execution_destroy, (cosim_execution *)) \
    X(int, cosim_execution_get_num_slaves, (cosim_execution *)) \
    X(int, cosim_execution_get_slave_infos, (cosim_execution *, cosim_slave_info *, size_t)) \
    X(cosim_observer *, cosim_last_value_observer_create, (void)) \
    X(int, cosim_execution_add_observer, (cosim_execution *, cosim_observer *)) \
    X(int, cosim_observer_slave_get_real, \
      (cosim_observer *, int, const uint32_t *, size_t, double *)) \
    X(int, cosim_observer_destroy, (cosim_observer *)) \
    X(const char *, cosim_last_error_message, (void)) \
    X(void, cosim_log_set_output_level, (int))

#define POINTER(ret, name, args) static ret(*name) args;
FUNCTIONS(POINTER)

#define FAIL(what) { fprintf(stderr, "%s: %s\n", what, cosim_last_error_message()); return 4; }

int main(int argc, char **argv)
{
    if (argc < 7) {
        fprintf(stderr, "usage: %s LIBCOSIMC SSP STOP STEP COMPONENT VR [VR ...]\n", argv[0]);
        return 2;
    }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 3;
    }
#define FIND(ret, name, args) \
    if (!(name = (ret(*) args)dlsym(library, #name))) { fprintf(stderr, "no %s\n", #name); \
                                                       return 3; }
    FUNCTIONS(FIND)
    cosim_log_set_output_level(4); /* errors only */
    int64_t stop = (int64_t)(atof(argv[3]) * 1e9 + 0.5), step = (int64_t)(atof(argv[4]) * 1e9 + 0.5);
    cosim_execution *execution = cosim_ssp_fixed_step_execution_create(argv[2], false, 0, step);
    if (!execution) FAIL("cosim_ssp_fixed_step_execution_create")
    cosim_observer *observer = cosim_last_value_observer_create();
    if (!observer || cosim_execution_add_observer(execution, observer) < 0)
        FAIL("observer")
    int n = cosim_execution_get_num_slaves(execution), component = -1;
    cosim_slave_info *infos = calloc((size_t)n, sizeof *infos);
    if (cosim_execution_get_slave_infos(execution, infos, (size_t)n) < 0) FAIL("slave infos")
    for (int i = 0; i < n; i++)
        if (strcmp(infos[i].name, argv[5]) == 0) component = infos[i].index;
    free(infos);
    if (component < 0) {
        fprintf(stderr, "no component '%s'\n", argv[5]);
        return 5;
    }
    if (cosim_execution_simulate_until(execution, stop) < 0) FAIL("simulate_until")
    for (int i = 6; i < argc; i++) {
        uint32_t vr = (uint32_t)strtoul(argv[i], NULL, 10);
        double value;
        if (cosim_observer_slave_get_real(observer, component, &vr, 1, &value) < 0)
            FAIL("get_real")
        printf("%s%u=%.17g", i > 6 ? " " : "", vr, value);
    }
    printf("\n");
    fflush(stdout);
    cosim_execution_destroy(execution);
    cosim_observer_destroy(observer);
    return 0;
}
