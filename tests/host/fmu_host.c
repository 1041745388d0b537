/* A minimal FMI 2.0 co-simulation host in C, without Python of its own: what a
 * non-Python host does to run a railcosim FMU (docs/interfaces.md, "What a host
 * needs").
 *
 *   fmu_host UNPACKED_DIR MODEL_IDENTIFIER GUID STEPS [-f DIR ID GUID]... [-o VR,VR,...]
 *            [LIBPYTHON]
 *
 * Loads binaries/linux64/<id>.so (railcosim's loader finds libpython itself; with
 * LIBPYTHON given, that library is loaded with RTLD_GLOBAL first, as a host
 * preloading Python would); instantiates with a logger printing
 * "LOG <status> <category>: <message>" lines; sets up, initialises, does STEPS
 * steps of 1 ms, reads the Reals given with -o (printing "OUTPUT <vr> <value>"),
 * terminates, frees, and returns 0. Each -f names another unpacked FMU, loaded,
 * instantiated and initialised *before* the first one and stepped beside it (a
 * host with several FMUs in one process).
 * Exit codes: 2 usage or loading, 3 fmi2Instantiate returned NULL, 4 a call
 * returned fmi2Error or worse, 5 an output is not finite.
 * Environment: none needed; FMU_HOST_FINALIZE set: call the library's
 * finalizePythonInterpreter() after freeing the instance (needed by pythonfmu's
 * binary, a no-op for railcosim's); FMU_HOST_SCRIPT: calls made on the first FMU
 * after initialisation, before the STEPS steps (see run_script), each printing
 * "CALL <call> status=<s>[ value=<v>]". */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../../fmus/runtime/fmi2_cosim.h"

typedef fmi2Component (*instantiate_t)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                       const fmi2CallbackFunctions *, fmi2Boolean,
                                       fmi2Boolean);
typedef fmi2Status (*setup_t)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                              fmi2Real);
typedef fmi2Status (*simple_t)(fmi2Component);
typedef fmi2Status (*step_t)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef void (*free_t)(fmi2Component);
typedef fmi2Status (*real_t)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
typedef fmi2Status (*int_t)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
typedef fmi2Status (*state_t)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*set_state_t)(fmi2Component, fmi2FMUstate);
typedef fmi2Status (*size_t_)(fmi2Component, fmi2FMUstate, size_t *);
typedef fmi2Status (*ser_t)(fmi2Component, fmi2FMUstate, fmi2Byte[], size_t);
typedef fmi2Status (*deser_t)(fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate *);

#define MAX_OUTPUTS 512
#define MAX_OTHERS 7

/* Load an unpacked FMU's library and instantiate it (exit 2 or 3 on failure). */
static void *load_fmu(const char *dir, const char *id, const char *guid, fmi2Component *c,
                      const fmi2CallbackFunctions *cb);

static void *symbol(void *lib, const char *name);

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    char text[8192];
    va_list ap;
    (void)env;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    printf("LOG %d %s [%s]: %s\n", (int)status, category ? category : "", name ? name : "",
           text);
    fflush(stdout);
}

static void *symbol(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (f == NULL) {
        fprintf(stderr, "fmu_host: %s missing: %s\n", name, dlerror());
        exit(2);
    }
    return f;
}

static void check(fmi2Status s, const char *what) {
    if (s >= fmi2Error) {
        fprintf(stderr, "fmu_host: %s returned status %d\n", what, (int)s);
        exit(4);
    }
}

/* FMU_HOST_SCRIPT: space-separated calls: "sr:VR=X" fmi2SetReal (X by strtod: nan, inf
 * too), "si:VR=N" fmi2SetInteger, "gr:VR" fmi2GetReal, "gi:VR" fmi2GetInteger, "step"
 * one 1 ms fmi2DoStep (from t = 0), "save" fmi2GetFMUstate, "restore" fmi2SetFMUstate
 * (the next step from the saved time),
 * "ser" the saved state serialised, freed and deserialised again. */
static void run_script(void *lib, fmi2Component c, const char *script) {
    char buf[8192], *save_ptr = NULL;
    fmi2FMUstate state = NULL;
    double t = 0.0, t_saved = 0.0;
    snprintf(buf, sizeof buf, "%s", script);
    for (char *tok = strtok_r(buf, " ", &save_ptr); tok; tok = strtok_r(NULL, " ", &save_ptr)) {
        fmi2Status s = fmi2Error;
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(tok + 3, NULL, 10);
        const char *eq = strchr(tok, '=');
        char value[64] = "";
        if (strncmp(tok, "sr:", 3) == 0 && eq) {
            fmi2Real x = strtod(eq + 1, NULL);
            s = ((real_t)symbol(lib, "fmi2SetReal"))(c, &vr, 1, &x);
        } else if (strncmp(tok, "si:", 3) == 0 && eq) {
            fmi2Integer n = atoi(eq + 1);
            s = ((int_t)symbol(lib, "fmi2SetInteger"))(c, &vr, 1, &n);
        } else if (strncmp(tok, "gr:", 3) == 0) {
            fmi2Real x = 0.0;
            s = ((real_t)symbol(lib, "fmi2GetReal"))(c, &vr, 1, &x);
            snprintf(value, sizeof value, " value=%.17g", x);
        } else if (strncmp(tok, "gi:", 3) == 0) {
            fmi2Integer n = 0;
            s = ((int_t)symbol(lib, "fmi2GetInteger"))(c, &vr, 1, &n);
            snprintf(value, sizeof value, " value=%d", n);
        } else if (strcmp(tok, "step") == 0) {
            s = ((step_t)symbol(lib, "fmi2DoStep"))(c, t, 1e-3, fmi2False);
            t += 1e-3;
        } else if (strcmp(tok, "save") == 0) {
            s = ((state_t)symbol(lib, "fmi2GetFMUstate"))(c, &state);
            t_saved = t;
        } else if (strcmp(tok, "restore") == 0) {
            s = ((set_state_t)symbol(lib, "fmi2SetFMUstate"))(c, state);
            t = t_saved; /* the next step starts at the state's time */
        } else if (strcmp(tok, "ser") == 0) {
            size_t n = 0;
            fmi2Byte *bytes;
            s = ((size_t_)symbol(lib, "fmi2SerializedFMUstateSize"))(c, state, &n);
            bytes = malloc(n ? n : 1);
            if (s == fmi2OK)
                s = ((ser_t)symbol(lib, "fmi2SerializeFMUstate"))(c, state, bytes, n);
            if (s == fmi2OK)
                s = ((state_t)symbol(lib, "fmi2FreeFMUstate"))(c, &state);
            if (s == fmi2OK)
                s = ((deser_t)symbol(lib, "fmi2DeSerializeFMUstate"))(c, bytes, n, &state);
            free(bytes);
        }
        printf("CALL %s status=%d%s\n", tok, (int)s, value);
        fflush(stdout);
    }
    if (state != NULL)
        ((state_t)symbol(lib, "fmi2FreeFMUstate"))(c, &state);
}

static void *load_fmu(const char *dir, const char *id, const char *guid, fmi2Component *c,
                      const fmi2CallbackFunctions *cb) {
    char path[4096], uri[4200];
    void *lib;
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, id);
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "fmu_host: cannot load %s: %s\n", path, dlerror());
        exit(2);
    }
    snprintf(uri, sizeof uri, "file://%s/resources", dir);
    *c = ((instantiate_t)symbol(lib, "fmi2Instantiate"))("host", fmi2CoSimulation, guid, uri,
                                                          cb, fmi2False, fmi2True);
    if (*c == NULL) {
        fprintf(stderr, "fmu_host: fmi2Instantiate returned NULL\n");
        exit(3);
    }
    check(((setup_t)symbol(lib, "fmi2SetupExperiment"))(*c, fmi2False, 0.0, 0.0, fmi2False,
                                                        0.0), "fmi2SetupExperiment");
    check(((simple_t)symbol(lib, "fmi2EnterInitializationMode"))(*c),
          "fmi2EnterInitializationMode");
    check(((simple_t)symbol(lib, "fmi2ExitInitializationMode"))(*c),
          "fmi2ExitInitializationMode");
    return lib;
}

int main(int argc, char **argv) {
    void *lib, *other_lib[MAX_OTHERS];
    fmi2Component c, other[MAX_OTHERS];
    int steps, arg = 5, bad = 0, n_others = 0;
    const char *libpython = NULL;
    fmi2ValueReference outputs[MAX_OUTPUTS];
    fmi2Real values[MAX_OUTPUTS];
    size_t n_outputs = 0;
    const fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    if (argc < 5) {
        fprintf(stderr, "usage: fmu_host UNPACKED_DIR MODEL_IDENTIFIER GUID STEPS "
                "[-o VR,VR,...] [LIBPYTHON]\n");
        return 2;
    }
    while (argc > arg + 3 && strcmp(argv[arg], "-f") == 0 && n_others < MAX_OTHERS)
        arg += 4; /* loaded below, after the libpython argument is known */
    if (argc > arg + 1 && strcmp(argv[arg], "-o") == 0) {
        for (char *p = argv[arg + 1]; *p && n_outputs < MAX_OUTPUTS; ++p) {
            outputs[n_outputs++] = (fmi2ValueReference)strtoul(p, &p, 10);
            if (*p != ',')
                break;
        }
        arg += 2;
    }
    if (argc > arg)
        libpython = argv[arg];
    if (libpython != NULL && dlopen(libpython, RTLD_NOW | RTLD_GLOBAL) == NULL) {
        fprintf(stderr, "fmu_host: cannot load %s: %s\n", libpython, dlerror());
        return 2;
    }
    for (int a = 5; a + 3 < argc && strcmp(argv[a], "-f") == 0 && n_others < MAX_OTHERS;
         a += 4, ++n_others)
        other_lib[n_others] = load_fmu(argv[a + 1], argv[a + 2], argv[a + 3], &other[n_others],
                                       &cb);
    steps = atoi(argv[4]);
    lib = load_fmu(argv[1], argv[2], argv[3], &c, &cb);
    if (getenv("FMU_HOST_SCRIPT") != NULL)
        run_script(lib, c, getenv("FMU_HOST_SCRIPT"));
    for (int k = 0; k < steps; ++k) {
        check(((step_t)symbol(lib, "fmi2DoStep"))(c, k * 1e-3, 1e-3, fmi2True), "fmi2DoStep");
        for (int j = 0; j < n_others; ++j)
            check(((step_t)symbol(other_lib[j], "fmi2DoStep"))(other[j], k * 1e-3, 1e-3,
                                                               fmi2True), "fmi2DoStep");
    }
    for (int j = 0; j < n_others; ++j)
        ((free_t)symbol(other_lib[j], "fmi2FreeInstance"))(other[j]);
    if (n_outputs > 0) {
        check(((real_t)symbol(lib, "fmi2GetReal"))(c, outputs, n_outputs, values),
              "fmi2GetReal");
        for (size_t i = 0; i < n_outputs; ++i) {
            printf("OUTPUT %u %.17g\n", outputs[i], values[i]);
            bad += !isfinite(values[i]);
        }
    }
    check(((simple_t)symbol(lib, "fmi2Terminate"))(c), "fmi2Terminate");
    ((free_t)symbol(lib, "fmi2FreeInstance"))(c);
    if (getenv("FMU_HOST_FINALIZE") != NULL) { /* the host step pythonfmu's binary needs */
        void (*finalize)(void) = (void (*)(void))dlsym(lib, "finalizePythonInterpreter");
        if (finalize != NULL)
            finalize();
    }
    if (bad) {
        fprintf(stderr, "fmu_host: %d of %zu outputs not finite\n", bad, n_outputs);
        return 5;
    }
    printf("fmu_host: %d steps done\n", steps);
    return 0;
}
