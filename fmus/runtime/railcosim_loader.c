/* railcosim FMU loader: the library a railcosim FMU carries as
 * binaries/linux64/<modelIdentifier>.so (docs/interfaces.md, "What a host needs").
 *
 * It has no Python symbols, so any process loads it. At the first fmi2Instantiate
 * it makes sure the process has the Python the FMU was built for, then loads the
 * real runtime (railcosim_fmi2.c, compiled to RUNTIME_FILE in the same folder) and
 * forwards every FMI function to it through pointers resolved once.
 *
 * - The process already has a Python (fmpy, libcosimpy, railcosim's master, a
 *   host that preloaded libpython): that one is used and nothing is loaded (two
 *   libpythons in one process corrupt each other). A libpython some plugin loaded
 *   privately (RTLD_LOCAL) is made global, not loaded again.
 * - It has none (a C or C++ tool): the libpython named by RAILCOSIM_LIBPYTHON,
 *   else the one of the virtual environment RAILCOSIM_PYTHONPATH points into,
 *   else the one recorded at build (BUILD_LIBPYTHON), is loaded with RTLD_GLOBAL
 *   before anything touches Python.
 * - The Python found must be the major.minor the FMU was built for; otherwise
 *   fmi2Instantiate returns NULL with an error naming both versions, never a crash.
 *
 * Every failure here goes to the host's logger and, as one line, to stderr
 * ("FMU error: <model> (instance '<name>') in fmi2Instantiate: <cause>"), unless
 * RAILCOSIM_FMU_STDERR=0.
 *
 * Compiled by fmus/runtime/native.py with BUILD_LIBPYTHON, BUILD_PY_VERSION
 * (e.g. "3.11.7") and BUILD_PY_MINOR (e.g. "3.11") defined. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <link.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_cosim.h"
#include "fmu_report.h"

#ifndef BUILD_LIBPYTHON
#error "BUILD_LIBPYTHON (the libpython recorded at build) must be defined"
#endif
#define RUNTIME_FILE "railcosim_fmi2.so"
#define MSG_MAX (2 * PATH_MAX + 1024)

/* ------------------------------------------------------------------ FMI functions */

/* Every forwarded function: X(name, return type, parameters, arguments). */
#define FMI2_FORWARDED(X)                                                                  \
    X(fmi2SetDebugLogging, fmi2Status, (fmi2Component c, fmi2Boolean on, size_t n,         \
      const fmi2String cat[]), (c, on, n, cat))                                            \
    X(fmi2SetupExperiment, fmi2Status, (fmi2Component c, fmi2Boolean td, fmi2Real tol,     \
      fmi2Real t0, fmi2Boolean sd, fmi2Real t1), (c, td, tol, t0, sd, t1))                 \
    X(fmi2EnterInitializationMode, fmi2Status, (fmi2Component c), (c))                     \
    X(fmi2ExitInitializationMode, fmi2Status, (fmi2Component c), (c))                      \
    X(fmi2Terminate, fmi2Status, (fmi2Component c), (c))                                   \
    X(fmi2Reset, fmi2Status, (fmi2Component c), (c))                                       \
    X(fmi2GetReal, fmi2Status, (fmi2Component c, const fmi2ValueReference vr[], size_t n,  \
      fmi2Real v[]), (c, vr, n, v))                                                        \
    X(fmi2GetInteger, fmi2Status, (fmi2Component c, const fmi2ValueReference vr[],         \
      size_t n, fmi2Integer v[]), (c, vr, n, v))                                           \
    X(fmi2GetBoolean, fmi2Status, (fmi2Component c, const fmi2ValueReference vr[],         \
      size_t n, fmi2Boolean v[]), (c, vr, n, v))                                           \
    X(fmi2GetString, fmi2Status, (fmi2Component c, const fmi2ValueReference vr[],          \
      size_t n, fmi2String v[]), (c, vr, n, v))                                            \
    X(fmi2SetReal, fmi2Status, (fmi2Component c, const fmi2ValueReference vr[], size_t n,  \
      const fmi2Real v[]), (c, vr, n, v))                                                  \
    X(fmi2SetInteger, fmi2Status, (fmi2Component c, const fmi2ValueReference vr[],         \
      size_t n, const fmi2Integer v[]), (c, vr, n, v))                                     \
    X(fmi2SetBoolean, fmi2Status, (fmi2Component c, const fmi2ValueReference vr[],         \
      size_t n, const fmi2Boolean v[]), (c, vr, n, v))                                     \
    X(fmi2SetString, fmi2Status, (fmi2Component c, const fmi2ValueReference vr[],          \
      size_t n, const fmi2String v[]), (c, vr, n, v))                                      \
    X(fmi2GetFMUstate, fmi2Status, (fmi2Component c, fmi2FMUstate *s), (c, s))            \
    X(fmi2SetFMUstate, fmi2Status, (fmi2Component c, fmi2FMUstate s), (c, s))             \
    X(fmi2FreeFMUstate, fmi2Status, (fmi2Component c, fmi2FMUstate *s), (c, s))           \
    X(fmi2SerializedFMUstateSize, fmi2Status, (fmi2Component c, fmi2FMUstate s,            \
      size_t *n), (c, s, n))                                                               \
    X(fmi2SerializeFMUstate, fmi2Status, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[],   \
      size_t n), (c, s, b, n))                                                             \
    X(fmi2DeSerializeFMUstate, fmi2Status, (fmi2Component c, const fmi2Byte b[],           \
      size_t n, fmi2FMUstate *s), (c, b, n, s))                                            \
    X(fmi2GetDirectionalDerivative, fmi2Status, (fmi2Component c,                          \
      const fmi2ValueReference u[], size_t nu, const fmi2ValueReference k[], size_t nk,    \
      const fmi2Real dk[], fmi2Real du[]), (c, u, nu, k, nk, dk, du))                      \
    X(fmi2SetRealInputDerivatives, fmi2Status, (fmi2Component c,                           \
      const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]), \
      (c, vr, n, o, v))                                                                    \
    X(fmi2GetRealOutputDerivatives, fmi2Status, (fmi2Component c,                          \
      const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]),       \
      (c, vr, n, o, v))                                                                    \
    X(fmi2DoStep, fmi2Status, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean nos),  \
      (c, t, h, nos))                                                                      \
    X(fmi2CancelStep, fmi2Status, (fmi2Component c), (c))                                  \
    X(fmi2GetStatus, fmi2Status, (fmi2Component c, const fmi2StatusKind k,                 \
      fmi2Status *v), (c, k, v))                                                           \
    X(fmi2GetRealStatus, fmi2Status, (fmi2Component c, const fmi2StatusKind k,             \
      fmi2Real *v), (c, k, v))                                                             \
    X(fmi2GetIntegerStatus, fmi2Status, (fmi2Component c, const fmi2StatusKind k,          \
      fmi2Integer *v), (c, k, v))                                                          \
    X(fmi2GetBooleanStatus, fmi2Status, (fmi2Component c, const fmi2StatusKind k,          \
      fmi2Boolean *v), (c, k, v))                                                          \
    X(fmi2GetStringStatus, fmi2Status, (fmi2Component c, const fmi2StatusKind k,           \
      fmi2String *v), (c, k, v))

typedef fmi2Component (*instantiate_fn)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                        const fmi2CallbackFunctions *, fmi2Boolean,
                                        fmi2Boolean);
typedef void (*free_instance_fn)(fmi2Component);

/* the runtime's functions, resolved once by load() */
static struct {
    instantiate_fn fmi2Instantiate;
    free_instance_fn fmi2FreeInstance;
#define FIELD(name, ret, params, args) ret(*name) params;
    FMI2_FORWARDED(FIELD)
#undef FIELD
} g_rt;

static pthread_once_t g_once = PTHREAD_ONCE_INIT;
static int g_loaded;             /* the runtime is loaded and every pointer resolved */
static int g_had_python;         /* the process had a Python before this library looked */
static char g_why[MSG_MAX];      /* why loading failed */
static char g_model[256] = "FMU"; /* the model identifier: this library's file name */

/* ------------------------------------------------------------------ finding Python */

/* A libpython already mapped into the process (loaded privately by a plugin, so
 * not in the global scope); its path goes to ``data``. */
static int find_mapped_libpython(struct dl_phdr_info *info, size_t size, void *data) {
    const char *base = strrchr(info->dlpi_name, '/');
    (void)size;
    base = base ? base + 1 : info->dlpi_name;
    if (strncmp(base, "libpython3", 10) == 0) {
        snprintf(data, PATH_MAX, "%s", info->dlpi_name);
        return 1;
    }
    return 0;
}

/* "3.12.1" from Py_GetVersion()'s "3.12.1 (main, ...) [GCC ...]". */
static void version_word(const char *full, char *out, size_t size) {
    snprintf(out, size, "%.*s", (int)strcspn(full, " "), full);
}

/* Length of "3.12" in "3.12.1". */
static int minor_length(const char *version) {
    const char *dot = strchr(version, '.');
    const char *second = dot ? strchr(dot + 1, '.') : NULL;
    return second ? (int)(second - version) : (int)strlen(version);
}

static int same_minor(const char *full) {
    size_t n = strlen(BUILD_PY_MINOR);
    return strncmp(full, BUILD_PY_MINOR, n) == 0 && full[n] == '.';
}

/* The process's own Python, made global if a plugin loaded it privately; NULL if none. */
static const char *(*process_python(void))(void) {
    char mapped[PATH_MAX] = "";
    void *fn = dlsym(RTLD_DEFAULT, "Py_GetVersion");
    if (fn == NULL && dl_iterate_phdr(find_mapped_libpython, mapped) &&
        dlopen(mapped, RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL) != NULL)
        fn = dlsym(RTLD_DEFAULT, "Py_GetVersion");
    return (const char *(*)(void))fn;
}

/* The libpython of the virtual environment whose site-packages RAILCOSIM_PYTHONPATH
 * names first (<venv>/lib/pythonX.Y/site-packages; pyvenv.cfg's ``home`` is the base
 * interpreter's bin folder, its libpython in <base>/lib), so that on another machine
 * RAILCOSIM_PYTHONPATH alone suffices. Returns 1 with ``out`` written if found. */
static int venv_libpython(char *out, size_t size) {
    const char *env = getenv("RAILCOSIM_PYTHONPATH");
    char prefix[PATH_MAX], line[PATH_MAX + 16], home[PATH_MAX] = "";
    FILE *cfg;
    if (env == NULL || *env == '\0')
        return 0;
    snprintf(prefix, sizeof prefix, "%.*s", (int)strcspn(env, ":"), env);
    for (int up = 0; up < 3; ++up) { /* site-packages -> pythonX.Y -> lib -> prefix */
        char *slash = strrchr(prefix, '/');
        if (slash == NULL || slash == prefix)
            return 0;
        *slash = '\0';
    }
    snprintf(line, sizeof line, "%s/pyvenv.cfg", prefix);
    cfg = fopen(line, "r");
    if (cfg == NULL)
        return 0;
    while (fgets(line, sizeof line, cfg) != NULL)
        if (sscanf(line, " home = %4095[^\n]", home) == 1)
            break;
    fclose(cfg);
    if (*home == '\0' || strrchr(home, '/') == NULL)
        return 0;
    *strrchr(home, '/') = '\0'; /* <base>/bin -> <base> */
    snprintf(out, size, "%s/lib/libpython%s.so.1.0", home, BUILD_PY_MINOR);
    return 1;
}

/* Load the recorded (or RAILCOSIM_LIBPYTHON's) libpython with global symbols, after
 * checking its version with a private load (a wrong one never enters the global
 * scope). Returns 1, or 0 with g_why written. */
static int load_libpython(void) {
    const char *env = getenv("RAILCOSIM_LIBPYTHON");
    const char *path = BUILD_LIBPYTHON, *source = "recorded at build";
    const char *(*version)(void);
    char found[64], venv[PATH_MAX + 32];
    void *lib;
    if (env != NULL && *env != '\0') {
        path = env;
        source = "RAILCOSIM_LIBPYTHON";
    } else if (venv_libpython(venv, sizeof venv)) {
        path = venv;
        source = "the base of the virtual environment of RAILCOSIM_PYTHONPATH";
    }
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        snprintf(g_why, sizeof g_why, "this process has no Python and the libpython %s (%s) "
                 "does not load: %s; set RAILCOSIM_LIBPYTHON to the libpython of a Python %s "
                 "with numpy (python%s -c \"import sysconfig as s; print(s.get_config_var("
                 "'LIBDIR') + '/' + s.get_config_var('INSTSONAME'))\")", path, source,
                 dlerror(), BUILD_PY_MINOR, BUILD_PY_MINOR);
        return 0;
    }
    version = (const char *(*)(void))dlsym(lib, "Py_GetVersion");
    if (version == NULL) {
        snprintf(g_why, sizeof g_why, "%s (%s) is not a libpython (no Py_GetVersion)", path,
                 source);
        dlclose(lib);
        return 0;
    }
    version_word(version(), found, sizeof found);
    if (!same_minor(version())) {
        snprintf(g_why, sizeof g_why, "this FMU was built for Python %s, but the libpython "
                 "%s (%s) is Python %s: set RAILCOSIM_LIBPYTHON to the libpython of a Python "
                 "%s", BUILD_PY_VERSION, path, source, found, BUILD_PY_MINOR);
        dlclose(lib);
        return 0;
    }
    if (dlopen(path, RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL) == NULL) {
        snprintf(g_why, sizeof g_why, "cannot make %s global: %s", path, dlerror());
        return 0;
    }
    return 1;
}

/* ------------------------------------------------------------------ loading the runtime */

/* This library's folder (binaries/linux64) into ``dir`` and its stem into g_model. */
static int own_folder(char *dir, size_t size) {
    Dl_info info;
    const char *slash;
    if (!dladdr((void *)&own_folder, &info) || info.dli_fname == NULL)
        return 0;
    slash = strrchr(info.dli_fname, '/');
    if (slash == NULL)
        return 0;
    snprintf(dir, size, "%.*s", (int)(slash - info.dli_fname), info.dli_fname);
    snprintf(g_model, sizeof g_model, "%.*s", (int)strcspn(slash + 1, "."), slash + 1);
    return 1;
}

static int load_runtime(const char *dir) {
    char path[PATH_MAX + 32];
    void *rt;
    snprintf(path, sizeof path, "%s/%s", dir, RUNTIME_FILE);
    rt = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (rt == NULL) {
        snprintf(g_why, sizeof g_why, "cannot load the FMU runtime %s: %s", path, dlerror());
        return 0;
    }
#define RESOLVE(name, ...)                                                                 \
    if ((*(void **)&g_rt.name = dlsym(rt, #name)) == NULL) {                               \
        snprintf(g_why, sizeof g_why, "the FMU runtime %s lacks %s", path, #name);         \
        return 0;                                                                          \
    }
    RESOLVE(fmi2Instantiate)
    RESOLVE(fmi2FreeInstance)
    FMI2_FORWARDED(RESOLVE)
#undef RESOLVE
    return 1;
}

static void load(void) {
    char dir[PATH_MAX];
    const char *(*version)(void);
    if (!own_folder(dir, sizeof dir)) {
        snprintf(g_why, sizeof g_why, "cannot find the folder of this library (dladdr)");
        return;
    }
    version = process_python();
    g_had_python = version != NULL;
    if (version != NULL && !same_minor(version())) {
        char found[64];
        version_word(version(), found, sizeof found);
        snprintf(g_why, sizeof g_why, "this FMU was built for Python %s, but the process "
                 "runs Python %s: run it in a Python %s process (or a tool without Python "
                 "of its own), or rebuild it with `railcosim build` under Python %.*s",
                 BUILD_PY_VERSION, found, BUILD_PY_MINOR, minor_length(found), found);
        return;
    }
    if (version == NULL && !load_libpython())
        return;
    g_loaded = load_runtime(dir);
}

/* ------------------------------------------------------------------ reporting */

/* One failure of fmi2Instantiate: to the host's logger (status fmi2Error) and to
 * stderr. A host without Python of its own formats the message as printf does, so
 * '%' is doubled there (as the runtime does). */
static void report(const fmi2CallbackFunctions *functions, const char *instance,
                   const char *cause) {
    if (functions != NULL && functions->logger != NULL) {
        char escaped[2 * MSG_MAX];
        size_t j = 0;
        for (size_t i = 0; cause[i] != '\0' && j + 2 < sizeof escaped; ++i) {
            escaped[j++] = cause[i];
            if (cause[i] == '%' && !g_had_python)
                escaped[j++] = '%';
        }
        escaped[j] = '\0';
        functions->logger(functions->componentEnvironment, instance, fmi2Error,
                          "logStatusError", escaped);
    }
    fmu_report_stderr(g_model, instance, "fmi2Instantiate", cause);
}

/* ------------------------------------------------------------------ exported */

FMI2_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }

FMI2_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

/* Which runtime an FMU carries (tests and `railcosim validate` read it). */
FMI2_EXPORT const char *railcosimRuntimeInfo(void) {
    return "railcosim FMI 2.0 runtime (loader) for Python " BUILD_PY_VERSION
           ", libpython " BUILD_LIBPYTHON;
}

/* Kept for hosts written for pythonfmu's binary; the runtime never finalizes. */
FMI2_EXPORT void finalizePythonInterpreter(void) {}

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                          fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn) {
    pthread_once(&g_once, load);
    if (!g_loaded) {
        report(functions, instanceName ? instanceName : "", g_why);
        return NULL;
    }
    return g_rt.fmi2Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation,
                                functions, visible, loggingOn);
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) {
    if (c != NULL && g_loaded)
        g_rt.fmi2FreeInstance(c);
}

/* An instance exists only if the runtime loaded, so c != NULL implies g_loaded. */
#define FORWARD(name, ret, params, args)                                                   \
    FMI2_EXPORT ret name params {                                                          \
        if (c == NULL || !g_loaded)                                                        \
            return fmi2Error;                                                              \
        return g_rt.name args;                                                             \
    }
FMI2_FORWARDED(FORWARD)
#undef FORWARD
