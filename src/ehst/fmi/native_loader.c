/* The native loader of an ehst FMU on Linux: the library a host loads as
 * binaries/linux64/<model>.so, in front of pythonfmu's export library (<model>_pythonfmu.so).
 *
 * pythonfmu's library calls the Python C API but links no libpython, so a program that holds no
 * Python (a C host, Ecos's CLI, OMSimulator, the FMU Compliance Checker) cannot load it. This
 * loader exports the FMI 2 functions and forwards each one. At the first fmi2Instantiate:
 *
 * - a process that already holds a started Python (fmpy, libcosimpy, any Python host) is left
 *   as it is: pythonfmu's library is loaded into it, and no second Python runtime ever is (a
 *   process linked with a runtime that nobody started gets it started only if it is the
 *   interpreter's own; another is refused);
 * - otherwise the loader asks the interpreter that built the FMU (or the one EHST_FMU_PYTHON
 *   names) for its libpython and the packages the FMU needs, by running it once; loads that
 *   libpython RTLD_GLOBAL (its extension modules resolve the C API from the global scope);
 *   starts it with that interpreter as its program name (so it finds its standard library and
 *   environment as that interpreter does) and without signal handlers; and releases the GIL,
 *   as a Python host would have.
 *
 * Where any of this fails, fmi2Instantiate returns NULL and the host's logger is told what is
 * missing and which setting fixes it; the process never dies of it. The interpreter is never
 * finalized: the process's exit ends it.
 *
 * Built per FMU by ehst.fmi.native (ehst_loader_config.h holds the building interpreter and the
 * probe script).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <stdarg.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>
#include <wchar.h>

#include "fmi2Functions.h"
#include "ehst_loader_config.h" /* EHST_EXECUTABLE, EHST_PROBE, EHST_INNER_SUFFIX */

extern char **environ;

#define MESSAGE_SIZE 2048
#define PROBE_SECONDS 60              /* the probe's answer, at most (a cold start is ~0.1 s) */
#define PROBE_OUTPUT_LIMIT (1 << 20)  /* bytes: more is no Python answering */
#define FIX "set EHST_FMU_PYTHON to a Python 3.10+ executable whose environment has " \
            EHST_REQUIRED " (docs/external-tools.md, 'Native hosts')"

/* every FMI 2 co-simulation function pythonfmu's library exports, but the two constants */
#define INNER_FUNCTIONS(X) \
    X(fmi2SetDebugLogging) X(fmi2Instantiate) X(fmi2FreeInstance) X(fmi2SetupExperiment) \
    X(fmi2EnterInitializationMode) X(fmi2ExitInitializationMode) X(fmi2Terminate) \
    X(fmi2Reset) X(fmi2GetReal) X(fmi2GetInteger) X(fmi2GetBoolean) X(fmi2GetString) \
    X(fmi2SetReal) X(fmi2SetInteger) X(fmi2SetBoolean) X(fmi2SetString) X(fmi2GetFMUstate) \
    X(fmi2SetFMUstate) X(fmi2FreeFMUstate) X(fmi2SerializedFMUstateSize) \
    X(fmi2SerializeFMUstate) X(fmi2DeSerializeFMUstate) X(fmi2GetDirectionalDerivative) \
    X(fmi2SetRealInputDerivatives) X(fmi2GetRealOutputDerivatives) X(fmi2DoStep) \
    X(fmi2CancelStep) X(fmi2GetStatus) X(fmi2GetRealStatus) X(fmi2GetIntegerStatus) \
    X(fmi2GetBooleanStatus) X(fmi2GetStringStatus)

#define POINTER(name) name##TYPE *name;
static struct { INNER_FUNCTIONS(POINTER) } inner;

static pthread_mutex_t start_lock = PTHREAD_MUTEX_INITIALIZER;
static int started = 0;               /* 1: inner library loaded, -1: failed for good */
static char failure[MESSAGE_SIZE];    /* why, when started == -1 */
static void *inner_library = NULL;    /* pythonfmu's library, while started == 1 */
static long live = 0;                 /* instances made and not freed (and one in the making) */

static int fail(const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vsnprintf(failure, sizeof failure, format, args);
    va_end(args);
    return -1;
}

/* The interpreter's answers to the probe: "key=value" lines. */
typedef struct { char libpython[1024]; char executable[1024]; char missing[256]; } facts_t;

static int read_value(const char *output, const char *key, char *out, size_t size)
{
    size_t n = strlen(key);
    for (const char *line = output; line && *line; line = strchr(line, '\n')) {
        if (*line == '\n') line++;
        if (strncmp(line, key, n) == 0 && line[n] == '=') {
            const char *end = strchr(line + n + 1, '\n');
            size_t len = end ? (size_t)(end - line - n - 1) : strlen(line + n + 1);
            if (len >= size) return 0;
            memcpy(out, line + n + 1, len);
            out[len] = '\0';
            return 1;
        }
    }
    return 0;
}

/* Run `python -c PROBE` once and read its facts; -1 (failure set) if that is impossible. */
static int probe(const char *python, const char *setting, facts_t *facts)
{
    char output[8192] = "", spill[4096];
    int pipe_fds[2];
    if (pipe2(pipe_fds, O_CLOEXEC) != 0) return fail("cannot make a pipe: %s", strerror(errno));
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], 1);
    posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], 2);
    char *argv[] = {(char *)python, "-c", (char *)EHST_PROBE, NULL};
    pid_t pid;
    int error = posix_spawnp(&pid, python, &actions, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&actions);
    close(pipe_fds[1]);
    if (error != 0) {
        close(pipe_fds[0]);
        return fail("cannot run the Python interpreter '%s' (%s): %s", python, setting,
                    strerror(error));
    }
    /* read to the end (what does not fit is drained), for PROBE_SECONDS at most */
    size_t used = 0, total = 0;
    int timed_out = 0;
    struct pollfd readable = {pipe_fds[0], POLLIN, 0};
    for (int waited_ms = 0;;) {
        int ready = poll(&readable, 1, 100);
        if (ready < 0 && errno == EINTR) continue;
        if (ready == 0 && (waited_ms += 100) >= PROBE_SECONDS * 1000) { timed_out = 1; break; }
        if (ready == 0) continue;
        char *into = used < sizeof output - 1 ? output + used : spill;
        size_t room = used < sizeof output - 1 ? sizeof output - 1 - used : sizeof spill;
        ssize_t got = read(pipe_fds[0], into, room);
        if (got <= 0) break;
        if (into == output + used) used += (size_t)got;
        if ((total += (size_t)got) > PROBE_OUTPUT_LIMIT) { timed_out = 2; break; }
    }
    output[used] = '\0';
    close(pipe_fds[0]);
    if (timed_out) kill(pid, SIGKILL);
    int status = 0;
    pid_t waited;
    do waited = waitpid(pid, &status, 0); while (waited < 0 && errno == EINTR);
    if (timed_out == 1)
        return fail("the Python interpreter '%s' (%s) did not answer within %d s", python,
                    setting, PROBE_SECONDS);
    if (timed_out == 2)
        return fail("the Python interpreter '%s' (%s) printed more than %d bytes instead of "
                    "answering", python, setting, PROBE_OUTPUT_LIMIT);
    int exited_ok = waited < 0 ? 1 : WIFEXITED(status) && WEXITSTATUS(status) == 0; /* ECHILD */
    if (!exited_ok || !read_value(output, "executable", facts->executable, sizeof facts->executable)
        || !read_value(output, "libpython", facts->libpython, sizeof facts->libpython)
        || !read_value(output, "missing", facts->missing, sizeof facts->missing))
        return fail("the Python interpreter '%s' (%s) did not answer as a Python 3.10+ does: "
                    "%.300s", python, setting, output);
    return 0;
}

/* Load libpython into the global scope and start it as `facts->executable` would run. */
static int start_python(const facts_t *facts, const char *setting)
{
    if (facts->missing[0])
        return fail("the Python interpreter '%s' (%s) has no %s", facts->executable, setting,
                    facts->missing);
    if (!facts->libpython[0])
        return fail("the Python interpreter '%s' (%s) has no shared libpython (built without "
                    "--enable-shared)", facts->executable, setting);
    void *library = dlopen(facts->libpython, RTLD_NOW | RTLD_GLOBAL);
    if (!library) return fail("cannot load '%s' (%s): %s", facts->libpython, setting, dlerror());
    int (*is_initialized)(void) = (int (*)(void))dlsym(library, "Py_IsInitialized");
    wchar_t *(*decode)(const char *, size_t *) = (wchar_t *(*)(const char *, size_t *))
        dlsym(library, "Py_DecodeLocale");
    void (*set_program_name)(const wchar_t *) = (void (*)(const wchar_t *))
        dlsym(library, "Py_SetProgramName");
    void (*initialize)(int) = (void (*)(int))dlsym(library, "Py_InitializeEx");
    void *(*save_thread)(void) = (void *(*)(void))dlsym(library, "PyEval_SaveThread");
    if (!is_initialized || !decode || !set_program_name || !initialize || !save_thread)
        return fail("'%s' lacks the Python 3.10-3.13 initialization API", facts->libpython);
    if (is_initialized()) return 0;  /* loaded and started before, out of the global scope */
    wchar_t *program = decode(facts->executable, NULL);  /* kept: Python holds on to it */
    if (!program) return fail("cannot decode the path '%s'", facts->executable);
    set_program_name(program);
    initialize(0);     /* 0: the host keeps its own signal handlers */
    save_thread();     /* release the GIL: pythonfmu takes it for each call, as in a Python host */
    return 0;
}

/* Load pythonfmu's library from beside this one and find its functions. */
static int load_inner(void)
{
    Dl_info self;
    if (!dladdr((void *)&load_inner, &self) || !self.dli_fname)
        return fail("cannot tell where this FMU's library is");
    char path[4096];
    size_t len = strlen(self.dli_fname);
    if (len < 3 || len + sizeof EHST_INNER_SUFFIX > sizeof path)
        return fail("unexpected library path '%s'", self.dli_fname);
    memcpy(path, self.dli_fname, len - 3);  /* drop ".so" */
    strcpy(path + len - 3, EHST_INNER_SUFFIX);
    void *library = inner_library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) return fail("cannot load pythonfmu's library '%s': %s", path, dlerror());
#define FIND(name) \
    if (!(inner.name = (name##TYPE *)dlsym(library, #name))) \
        return fail("'%s' has no %s", path, #name);
    INNER_FUNCTIONS(FIND)
    return 0;
}

/* A runtime linked into the host but not started: only the interpreter's own may be started
 * (a second one beside it, or another version's started with this program name, could abort
 * the host). */
static int same_runtime(void *symbol, const facts_t *facts, const char *setting)
{
    Dl_info where;
    char linked[4096], wanted[4096];
    if (!dladdr(symbol, &where) || !where.dli_fname || !realpath(where.dli_fname, linked))
        return fail("this process holds a Python runtime that it has not started");
    if (!realpath(facts->libpython, wanted) || strcmp(linked, wanted) != 0)
        return fail("this process holds a Python runtime that it has not started (%s), not the "
                    "one of the Python interpreter '%s' (%s)", linked, facts->executable,
                    setting);
    return 0;
}

/* Start (once) and hold the inner library for one more instance; 1 if it is loaded. */
static int start_and_hold(void)
{
    pthread_mutex_lock(&start_lock);
    if (started == 0) {
        int (*is_initialized)(void) = (int (*)(void))dlsym(RTLD_DEFAULT, "Py_IsInitialized");
        int ok = 1;
        if (!is_initialized || !is_initialized()) {
            const char *python = getenv("EHST_FMU_PYTHON");
            const char *setting = python && *python ? "from EHST_FMU_PYTHON"
                                                    : "the interpreter that built this FMU";
            facts_t facts;
            if (!(python && *python)) python = EHST_EXECUTABLE;
            ok = probe(python, setting, &facts) == 0
                 && (!is_initialized || same_runtime((void *)is_initialized, &facts, setting) == 0)
                 && start_python(&facts, setting) == 0;
        }
        started = ok && load_inner() == 0 ? 1 : -1;
    }
    if (started == 1) live++;
    int result = started;
    pthread_mutex_unlock(&start_lock);
    return result;
}

/* One instance less: after the last one, pythonfmu's library is closed, as a host closes the
 * library of an FMU it has freed (it is loaded again by the next fmi2Instantiate). */
static void release(void)
{
    pthread_mutex_lock(&start_lock);
    if (--live == 0) {
        dlclose(inner_library);
        inner_library = NULL;
        started = 0;
    }
    pthread_mutex_unlock(&start_lock);
}

static void report(const fmi2CallbackFunctions *functions, fmi2String instance)
{
    char message[2 * MESSAGE_SIZE + 256];
    char *out = message;
    const char *text = failure;
    out += sprintf(out, "ehst: this FMU cannot start Python: ");
    for (; *text && out < message + sizeof message - sizeof FIX - 8; text++) {
        if (*text == '%') *out++ = '%';  /* the message is a format string */
        *out++ = *text;
    }
    sprintf(out, "; %s", FIX);
    if (functions && functions->logger)
        functions->logger(functions->componentEnvironment, instance, fmi2Error,
                          "logStatusError", message);
    else
        fprintf(stderr, "%s\n", message);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean logging)
{
    if (start_and_hold() != 1) {
        report(functions, name);
        return NULL;
    }
    fmi2Component c = inner.fmi2Instantiate(name, type, guid, resources, functions, visible,
                                            logging);
    if (!c) release();
    return c;
}

void fmi2FreeInstance(fmi2Component c)
{
    if (!c || started != 1) return;
    inner.fmi2FreeInstance(c);
    release();
}

/* the rest: a component exists only where fmi2Instantiate loaded the inner library */
#define FORWARD(name, params, args) \
    fmi2Status name params { return started == 1 ? inner.name args : fmi2Error; }

FORWARD(fmi2SetDebugLogging, (fmi2Component c, fmi2Boolean on, size_t n,
                              const fmi2String categories[]), (c, on, n, categories))
FORWARD(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean tolerance_defined,
                              fmi2Real tolerance, fmi2Real start, fmi2Boolean stop_defined,
                              fmi2Real stop),
        (c, tolerance_defined, tolerance, start, stop_defined, stop))
FORWARD(fmi2EnterInitializationMode, (fmi2Component c), (c))
FORWARD(fmi2ExitInitializationMode, (fmi2Component c), (c))
FORWARD(fmi2Terminate, (fmi2Component c), (c))
FORWARD(fmi2Reset, (fmi2Component c), (c))
#define FORWARD_VALUES(name, type) \
    FORWARD(name, (fmi2Component c, const fmi2ValueReference vr[], size_t n, type value[]), \
            (c, vr, n, value))
FORWARD_VALUES(fmi2GetReal, fmi2Real)
FORWARD_VALUES(fmi2GetInteger, fmi2Integer)
FORWARD_VALUES(fmi2GetBoolean, fmi2Boolean)
FORWARD_VALUES(fmi2GetString, fmi2String)
FORWARD_VALUES(fmi2SetReal, const fmi2Real)
FORWARD_VALUES(fmi2SetInteger, const fmi2Integer)
FORWARD_VALUES(fmi2SetBoolean, const fmi2Boolean)
FORWARD_VALUES(fmi2SetString, const fmi2String)
FORWARD(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *state), (c, state))
FORWARD(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate state), (c, state))
FORWARD(fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *state), (c, state))
FORWARD(fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate state, size_t *size),
        (c, state, size))
FORWARD(fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                size_t size), (c, state, bytes, size))
FORWARD(fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte bytes[], size_t size,
                                  fmi2FMUstate *state), (c, bytes, size, state))
FORWARD(fmi2GetDirectionalDerivative,
        (fmi2Component c, const fmi2ValueReference unknowns[], size_t n_unknowns,
         const fmi2ValueReference knowns[], size_t n_knowns, const fmi2Real seed[],
         fmi2Real sensitivity[]), (c, unknowns, n_unknowns, knowns, n_knowns, seed, sensitivity))
FORWARD(fmi2SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Integer order[], const fmi2Real value[]),
        (c, vr, n, order, value))
FORWARD(fmi2GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference vr[],
                                       size_t n, const fmi2Integer order[], fmi2Real value[]),
        (c, vr, n, order, value))
FORWARD(fmi2DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior_state),
        (c, t, h, no_prior_state))
FORWARD(fmi2CancelStep, (fmi2Component c), (c))
FORWARD(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind kind, fmi2Status *value),
        (c, kind, value))
FORWARD(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind kind, fmi2Real *value),
        (c, kind, value))
FORWARD(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind kind, fmi2Integer *value),
        (c, kind, value))
FORWARD(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind kind, fmi2Boolean *value),
        (c, kind, value))
FORWARD(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind kind, fmi2String *value),
        (c, kind, value))
