/* railcosim FMU runtime: the FMI 2.0 co-simulation interface of a railcosim FMU,
 * driving the FMU's Python slave (a pythonfmu ``Fmi2Slave`` subclass) in an
 * embedded or the host's own CPython (docs/interfaces.md, "What a host needs").
 *
 * Design, in the order a host meets it:
 *
 * - Python: if the host already runs CPython (fmpy, our master) the slave runs in
 *   that interpreter; every call takes the GIL with PyGILState_Ensure. Otherwise
 *   the first fmi2Instantiate starts one with PyConfig (signal handlers NOT
 *   installed, so SIGINT stays the host's; a configuration error is logged, never
 *   a Py_FatalError abort) and releases the GIL. The interpreter is never
 *   finalized: process exit runs no Python teardown and this library has no
 *   static destructor, so nothing is freed twice at exit.
 * - Errors: the library checks the Python version it was compiled for, the
 *   resources folder and the slave module before anything else; every Python
 *   exception becomes an fmi2Error (fmi2Instantiate: NULL) with the exception's
 *   type, message and place sent to the host's logger, plus the variables and
 *   values for a setter. The instance stays valid: fmi2FreeInstance is always safe.
 * - The first error of an instance (load failures included) also goes to stderr as
 *   one line naming the FMU, the FMI function and the cause (fmu_report.c), unless
 *   RAILCOSIM_FMU_STDERR=0; the slave class is told so (RUNTIME_REPORTS_STDERR)
 *   and does not print it again. A GUID other than modelDescription.xml's is
 *   refused by fmi2Instantiate.
 * - Loading: the FMU's binary is railcosim_loader.c, which makes sure the process
 *   has the right libpython before it loads this library.
 * - Logging: the slave's log queue (``Fmi2Slave.log``) is drained after every
 *   call that entered Python; messages of status warning and above always reach
 *   the host's logger, the others when logging is on. The status a call returns is
 *   at least the worst status the slave logged during it.
 * - Data path (docs/interfaces.md, "The runtime's data path"): at an instance's
 *   first get, set or state call (again after fmi2Reset) the runtime asks a
 *   railcosim slave for its memory (``_runtime_tables``, fmus/common/slave_memory.py):
 *   the flat Real and Integer arrays, per value reference its position and kind
 *   bits, a flags array (staleness, mode, capabilities) and the state block of
 *   the model state the slave declares. It holds their buffers (Py_buffer) for the
 *   slave's life; the slave never rebinds them. Then, without the GIL:
 *   fmi2GetReal/Integer copy from memory, entering Python once, only when an
 *   output read is stale (the slave's _ensure_outputs or _ensure_state_outputs,
 *   the choice its _get_flat makes); fmi2SetReal/Integer write memory and set the
 *   staleness flag when every value reference is an input (or local) of the type,
 *   outside initialisation mode, with a finite value; anything else (each refusal:
 *   an output, a non-finite value, a parameter, an unknown value reference, a
 *   wrong type) takes the Python path, which words the error. fmi2GetFMUstate /
 *   SetFMUstate copy the flat arrays, the state block and three state flags (no
 *   Python) when the slave's whole state is there; a restore bumps a counter that
 *   drops the slave's Volatile caches. Such a state serialises as a header and its
 *   bytes, no pickle. A slave without that memory (pythonfmu's own, one that
 *   overrides model_state, String parameters before initialisation ends) and
 *   RAILCOSIM_FMU_DATA_PATH=python use the Python path for everything, as
 *   pythonfmu's binary does. Calls on one instance are serialised by the host
 *   (FMI 2.0), so the memory needs no lock; Python is entered with
 *   PyGILState_Ensure in a Python host and in one without, and a host thread
 *   keeps the Python thread state of its first call (gil_enter).
 */
#define PY_SSIZE_T_CLEAN
#define _GNU_SOURCE
#include <Python.h>

#include <dlfcn.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fmi2_cosim.h"
#include "fmu_report.h"
#include "site_paths.h"

#define RUNTIME_VERSION "1"
#define MSG_MAX 4096

/* ------------------------------------------------------------------ Python helpers */

/* Python side of the runtime: find the slave class, describe an exception. */
static const char HELPER_SOURCE[] =
    "import importlib, os, sys, traceback\n"
    "class FmuLoadError(Exception):\n"
    "    pass\n"
    "def load(resources):\n"
    "    if not os.path.isdir(resources):\n"
    "        raise FmuLoadError(f'resources folder {resources} does not exist: the FMU archive '\n"
    "                           'is incomplete (it must hold resources/ with the slave sources)')\n"
    "    path = os.path.join(resources, 'slavemodule.txt')\n"
    "    try:\n"
    "        with open(path, encoding='utf-8') as f:\n"
    "            name = f.readline().strip()\n"
    "    except OSError as exc:\n"
    "        raise FmuLoadError(f'cannot read {path} ({exc.strerror}): the FMU archive is '\n"
    "                           'incomplete') from None\n"
    "    if resources not in sys.path:\n"
    "        sys.path.insert(0, resources)\n"
    "    try:\n"
    "        module = importlib.import_module(name)\n"
    "    except Exception as exc:\n"
    "        raise FmuLoadError(f'cannot import the slave module {name!r} from {resources}: '\n"
    "                           f'{describe(exc)}; the host Python is {sys.version.split()[0]} '\n"
    "                           f'at {sys.prefix}, its sys.path must reach the packages the FMU '\n"
    "                           'imports (numpy; numba optional): put the environment\\'s '\n"
    "                           'site-packages on RAILCOSIM_PYTHONPATH (or PYTHONPATH)') from None\n"
    "    found = [c for c in vars(module).values() if isinstance(c, type)\n"
    "             and c.__module__ == module.__name__\n"
    "             and any(b.__name__ == 'Fmi2Slave' for b in c.__mro__[1:])]\n"
    "    if not found:\n"
    "        raise FmuLoadError(f'module {name!r} ({module.__file__}) defines no Fmi2Slave '\n"
    "                           'subclass')\n"
    "    return max(found, key=lambda c: len(c.__mro__))\n"
    "def describe(exc):\n"
    "    if isinstance(exc, FmuLoadError):\n"
    "        return str(exc)\n"
    "    text = f'{type(exc).__name__}: {exc}'\n"
    "    frames = traceback.extract_tb(exc.__traceback__)\n"
    "    if frames:\n"
    "        f = frames[-1]\n"
    "        text += f' ({os.path.basename(f.filename)}, line {f.lineno}, in {f.name})'\n"
    "    return text\n";

static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;
static PyObject *g_load;     /* helper load(resources) -> class */
static PyObject *g_describe; /* helper describe(exc) -> str */
/* the slave methods of the per-step path, as interned names (call_method) */
static PyObject *g_do_step, *g_ensure_outputs, *g_ensure_state_outputs;

/* ------------------------------------------------------------------ instance */

/* The slave's memory that the data path reads and writes without Python
 * (fmus/common/slave_memory.py: these constants mirror it; RC_TABLES_VERSION too). */
#define RC_TABLES_VERSION 1
enum { RC_DIRTY, RC_STATE_STALE, RC_CONFIGURED, RC_FAILED, RC_IN_INIT, RC_INITIALIZED,
       RC_RESTORES, RC_CAPS, RC_N_FLAGS };
#define RC_N_STATE_FLAGS 3 /* DIRTY, STATE_STALE, CONFIGURED: part of an FMU state */
#define RC_CAP_STATE_OUTPUTS 1
#define RC_CAP_MEMORY_STATE 2
#define RC_CAP_OTHER_ROWS 4
#define RC_VR_OUTPUT 1
#define RC_VR_PARAMETER 2
#define RC_VR_FEEDTHROUGH_INPUT 4
#define RC_VR_STATE_OUTPUT 8
enum { RC_REAL, RC_INTEGER, RC_OTHER };
/* _runtime_tables(): version, then these buffers in this order */
enum { RC_BUF_REAL, RC_BUF_INTEGER, RC_BUF_POS_REAL, RC_BUF_POS_INTEGER, RC_BUF_BITS,
       RC_BUF_FLAGS, RC_BUF_BLOCK, RC_N_BUFFERS };

typedef struct {
    int ready; /* 0: not asked yet; 1: the fields below; -1: the Python path only */
    int held;  /* buffers held in buf[] */
    Py_buffer buf[RC_N_BUFFERS];
    double *real;           /* the flat Real values */
    int64_t *integer;       /* the flat Integer values */
    size_t n[2];            /* values in each (RC_REAL, RC_INTEGER) */
    const int64_t *pos[2];  /* value reference -> position in its type's array, or -1 */
    const uint8_t *bits;    /* value reference -> RC_VR_* bits */
    size_t n_vr;
    int64_t *flags;         /* RC_N_FLAGS slots, shared with the slave's properties */
    uint8_t *block;         /* the declared model state (StateArray fields) */
    size_t n_block;
} Tables;

typedef struct {
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    char *name;
    char *resources;
    int logging_on;
    int visible;
    int terminated; /* do_step returned False: the slave ended the simulation */
    double last_time;
    PyObject *cls;
    PyObject *slave;
    PyObject *queue;   /* the slave's log queue (a list) */
    PyObject *strings; /* bytes handed out by fmi2GetString, alive until the next call */
    const char *calling; /* the FMI function being run, for the stderr line */
    int reported;        /* the first error went to stderr */
    char model[128];     /* the model identifier (modelDescription.xml) */
    Tables tab;        /* the slave's shared memory (the data path) */
} Instance;

static void drop_tables(Instance *in);

static int g_started_python; /* this library started the interpreter: a non-Python host */

/* Send one message to the host's logger. The FMI logger takes a printf format;
 * in a host without Python of its own (a C/C++ host, which formats) '%' is
 * doubled so that a message is never read as one. A Python host (Python running
 * before this library started one: fmpy) prints the message as given, so it is
 * passed unchanged there, as pythonfmu does. */
static void emit(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *name,
                 fmi2Status status, const char *category, const char *message) {
    char escaped[MSG_MAX];
    size_t j = 0;
    if (logger == NULL)
        return;
    if (Py_IsInitialized() && !g_started_python) {
        logger(env, name ? name : "", status, category ? category : "logAll", message);
        return;
    }
    for (size_t i = 0; message[i] != '\0' && j + 2 < sizeof escaped; ++i) {
        escaped[j++] = message[i];
        if (message[i] == '%')
            escaped[j++] = '%';
    }
    escaped[j] = '\0';
    logger(env, name ? name : "", status, category ? category : "logAll", escaped);
}

static const char *status_category(fmi2Status s) {
    switch (s) {
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

/* The instance's first error, once, to stderr (fmu_report.c). */
static void report_first_error(Instance *in, fmi2Status status, const char *text) {
    if (status < fmi2Error || in->reported)
        return;
    in->reported = 1;
    fmu_report_stderr(in->model, in->name, in->calling, text);
}

static void say(Instance *in, fmi2Status status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static void say(Instance *in, fmi2Status status, const char *fmt, ...) {
    char text[MSG_MAX];
    va_list ap;
    if (status == fmi2OK && !in->logging_on)
        return;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    emit(in->logger, in->env, in->name, status, status_category(status), text);
    report_first_error(in, status, text);
}

static fmi2Status worse(fmi2Status a, fmi2Status b) { return a > b ? a : b; }

/* Forward the slave's queued log messages; returns the worst status among them. */
static fmi2Status drain_log(Instance *in) {
    fmi2Status worst = fmi2OK;
    Py_ssize_t n;
    if (in->queue == NULL || !PyList_Check(in->queue))
        return worst;
    n = PyList_GET_SIZE(in->queue);
    for (Py_ssize_t i = 0; i < n; ++i) {
        PyObject *item = PyList_GET_ITEM(in->queue, i);
        PyObject *msg = PyObject_GetAttrString(item, "msg");
        PyObject *cat = PyObject_GetAttrString(item, "category");
        PyObject *st = PyObject_GetAttrString(item, "status");
        long status = st ? PyLong_AsLong(st) : (long)fmi2Error;
        const char *text = msg ? PyUnicode_AsUTF8(msg) : NULL;
        const char *category = (cat && PyUnicode_Check(cat)) ? PyUnicode_AsUTF8(cat) : NULL;
        if (PyErr_Occurred())
            PyErr_Clear();
        if (status < fmi2OK || status > fmi2Pending)
            status = fmi2Error;
        worst = worse(worst, (fmi2Status)status);
        if (status != fmi2OK || in->logging_on)
            emit(in->logger, in->env, in->name, (fmi2Status)status,
                 category ? category : status_category((fmi2Status)status),
                 text ? text : "(unprintable log message)");
        report_first_error(in, (fmi2Status)status, text ? text : "(unprintable log message)");
        Py_XDECREF(msg);
        Py_XDECREF(cat);
        Py_XDECREF(st);
    }
    if (PyList_SetSlice(in->queue, 0, n, NULL) != 0)
        PyErr_Clear();
    return worst;
}

/* The pending Python exception as text (type: message (file, line, function)). */
static void exception_text(char *out, size_t size) {
    PyObject *type, *value, *tb, *text = NULL;
    PyErr_Fetch(&type, &value, &tb);
    PyErr_NormalizeException(&type, &value, &tb);
    if (value != NULL && tb != NULL)
        PyException_SetTraceback(value, tb);
    if (value != NULL && g_describe != NULL)
        text = PyObject_CallOneArg(g_describe, value);
    if (text == NULL && value != NULL) {
        PyErr_Clear();
        text = PyObject_Str(value);
    }
    if (text != NULL && PyUnicode_Check(text)) {
        const char *s = PyUnicode_AsUTF8(text);
        snprintf(out, size, "%s", s ? s : "(unprintable exception)");
    } else {
        snprintf(out, size, "(unknown Python error)");
    }
    PyErr_Clear();
    Py_XDECREF(text);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(tb);
}

/* Log the pending exception of ``what`` and return fmi2Error. */
static fmi2Status fail(Instance *in, const char *what, const char *context) {
    char text[MSG_MAX];
    exception_text(text, sizeof text);
    drain_log(in);
    say(in, fmi2Error, "%s: %s raised %s%s%s", in->name, what, text,
        context && *context ? "; " : "", context ? context : "");
    return fmi2Error;
}

/* ------------------------------------------------------------------ interpreter */

static const char *compiled_version(void) {
    return PY_VERSION;
}

/* Version check: the host's libpython must be the major.minor this library was
 * compiled against (the C API and object layout differ between them). */
static int version_matches(char *why, size_t size) {
    const char *running = Py_GetVersion();
    char want[16];
    size_t n;
    snprintf(want, sizeof want, "%d.%d.", PY_MAJOR_VERSION, PY_MINOR_VERSION);
    n = strlen(want);
    if (strncmp(running, want, n) == 0)
        return 1;
    snprintf(why, size, "this FMU's runtime was compiled for Python %s, but the process runs "
             "Python %.*s: load the libpython of Python %d.%d", compiled_version(),
             (int)strcspn(running, " "), running, PY_MAJOR_VERSION, PY_MINOR_VERSION);
    return 0;
}

static int is_dir(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

/* Start the interpreter in a host without one. Returns 0 and writes ``why`` on
 * failure. Called with g_lock held. */
static int start_python(char *why, size_t size) {
    PyConfig config;
    PyStatus status;
    const char *home = getenv("PYTHONHOME");
    char cfg[PATH_MAX];
    if (home != NULL && *home != '\0') {
        snprintf(cfg, sizeof cfg, "%s/pyvenv.cfg", home);
        if (access(cfg, F_OK) == 0) {
            snprintf(why, size, "PYTHONHOME=%s is a virtual environment; leave PYTHONHOME "
                     "unset (or set it to the base prefix); the environment's site-packages "
                     "recorded at build (or RAILCOSIM_PYTHONPATH) are put on sys.path", home);
            return 0;
        }
    }
    PyConfig_InitPythonConfig(&config);
    config.install_signal_handlers = 0; /* the host keeps SIGINT and friends */
    config.parse_argv = 0;
    if (home == NULL || *home == '\0') {
        /* the prefix of the libpython this process loaded (lib/libpythonX.Y.so) */
        Dl_info info;
        char lib[PATH_MAX], landmark[PATH_MAX + 32];
        if (dladdr((void *)&Py_GetVersion, &info) && info.dli_fname != NULL &&
            realpath(info.dli_fname, lib) != NULL) {
            char *slash = strrchr(lib, '/');
            if (slash != NULL) {
                *slash = '\0';
                slash = strrchr(lib, '/');
            }
            if (slash != NULL) {
                *slash = '\0';
                snprintf(landmark, sizeof landmark, "%s/lib/python%d.%d", lib,
                         PY_MAJOR_VERSION, PY_MINOR_VERSION);
                if (is_dir(landmark)) {
                    status = PyConfig_SetBytesString(&config, &config.home, lib);
                    if (PyStatus_Exception(status))
                        goto failed;
                }
            }
        }
    }
    status = Py_InitializeFromConfig(&config);
    if (PyStatus_Exception(status))
        goto failed;
    PyConfig_Clear(&config);
    g_started_python = 1;
    /* process-wide: another FMU's copy of this library learns the host formats */
    PySys_SetObject("_railcosim_started_python", Py_True);
    PyEval_SaveThread(); /* release the GIL: every call takes it with PyGILState_Ensure */
    return railcosim_add_site_packages(why, size);
failed:
    snprintf(why, size, "cannot start Python %s: %s%s%s", compiled_version(),
             status.func ? status.func : "", status.func ? ": " : "",
             status.err_msg ? status.err_msg : "unknown error");
    PyConfig_Clear(&config);
    return 0;
}

/* Compile the helper functions once (GIL held, which serialises callers). */
static int load_helper(char *why, size_t size) {
    PyObject *code, *globals, *result;
    if (g_load != NULL)
        return 1;
    globals = PyDict_New();
    if (globals == NULL)
        goto error;
    PyDict_SetItemString(globals, "__builtins__", PyEval_GetBuiltins());
    PyDict_SetItemString(globals, "__name__", PyUnicode_FromString("railcosim_fmu_runtime"));
    code = Py_CompileString(HELPER_SOURCE, "<railcosim FMU runtime>", Py_file_input);
    if (code == NULL) {
        Py_DECREF(globals);
        goto error;
    }
    result = PyEval_EvalCode(code, globals, globals);
    Py_DECREF(code);
    if (result == NULL) {
        Py_DECREF(globals);
        goto error;
    }
    Py_DECREF(result);
    g_load = PyDict_GetItemString(globals, "load");
    g_describe = PyDict_GetItemString(globals, "describe");
    Py_XINCREF(g_load);
    Py_XINCREF(g_describe);
    Py_DECREF(globals);
    g_do_step = PyUnicode_InternFromString("do_step");
    g_ensure_outputs = PyUnicode_InternFromString("_ensure_outputs");
    g_ensure_state_outputs = PyUnicode_InternFromString("_ensure_state_outputs");
    return g_load != NULL && g_describe != NULL && g_do_step != NULL &&
           g_ensure_outputs != NULL && g_ensure_state_outputs != NULL;
error:
    snprintf(why, size, "cannot set up the FMU runtime's Python helper");
    PyErr_Clear();
    return 0;
}

/* ------------------------------------------------------------------ resource URI */

static int hexval(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* ``file:///a/b%20c`` (or ``file:/a``, ``file://localhost/a``, a plain path) to a path. */
static char *uri_to_path(const char *uri) {
    const char *p = uri;
    char *out, *q;
    size_t len;
    if (strncmp(p, "file://localhost/", 17) == 0)
        p += 16;
    else if (strncmp(p, "file:///", 8) == 0)
        p += 7;
    else if (strncmp(p, "file:/", 6) == 0)
        p += 5;
    out = malloc(strlen(p) + 1);
    if (out == NULL)
        return NULL;
    for (q = out; *p; ++p) {
        if (p[0] == '%' && hexval(p[1]) >= 0 && hexval(p[2]) >= 0) {
            *q++ = (char)(hexval(p[1]) * 16 + hexval(p[2]));
            p += 2;
        } else {
            *q++ = *p;
        }
    }
    *q = '\0';
    len = strlen(out);
    while (len > 1 && out[len - 1] == '/')
        out[--len] = '\0';
    return out;
}

/* ------------------------------------------------------------------ FMI: common */

FMI2_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }

FMI2_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

/* Which runtime an FMU carries (tests and `railcosim validate` read it). */
FMI2_EXPORT const char *railcosimRuntimeInfo(void) {
    return "railcosim FMI 2.0 runtime " RUNTIME_VERSION " for Python " PY_VERSION;
}

/* Kept for hosts written for pythonfmu's binary, which need it to exit cleanly.
 * This runtime never finalizes an interpreter (numpy and numba cannot be started
 * twice in one process), so there is nothing to do. */
FMI2_EXPORT void finalizePythonInterpreter(void) {}

static int new_slave(Instance *in) {
    PyObject *args = PyTuple_New(0);
    PyObject *kwargs = Py_BuildValue("{s:s,s:s,s:O}", "instance_name", in->name, "resources",
                                     in->resources, "visible", in->visible ? Py_True : Py_False);
    PyObject *slave = NULL, *queue = NULL;
    if (args != NULL && kwargs != NULL)
        slave = PyObject_Call(in->cls, args, kwargs);
    Py_XDECREF(args);
    Py_XDECREF(kwargs);
    if (slave != NULL) {
        queue = PyObject_CallMethod(slave, "_get_log_queue", NULL);
        if (queue == NULL) {
            Py_DECREF(slave);
            slave = NULL;
        }
    }
    if (slave == NULL)
        return 0;
    Py_XDECREF(in->slave);
    Py_XDECREF(in->queue);
    in->slave = slave;
    in->queue = queue;
    return 1;
}

static void free_instance_memory(Instance *in) {
    free(in->name);
    free(in->resources);
    free(in);
}

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                          fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn) {
    char why[MSG_MAX] = "";
    PyGILState_STATE gil;
    char guid[128];
    Instance *in = calloc(1, sizeof *in);
    if (in == NULL)
        return NULL;
    in->calling = "fmi2Instantiate";
    in->logger = functions ? functions->logger : NULL;
    in->env = functions ? functions->componentEnvironment : NULL;
    in->name = strdup(instanceName ? instanceName : "");
    in->logging_on = loggingOn;
    in->visible = visible;
    in->last_time = 0.0;
    if (fmuType != fmi2CoSimulation) {
        say(in, fmi2Error, "%s: this FMU supports co-simulation only", in->name);
        free_instance_memory(in);
        return NULL;
    }
    if (fmuResourceLocation == NULL || *fmuResourceLocation == '\0') {
        say(in, fmi2Error, "%s: no fmuResourceLocation given: the slave's Python sources "
            "are in the FMU's resources/ folder", in->name);
        free_instance_memory(in);
        return NULL;
    }
    in->resources = uri_to_path(fmuResourceLocation);
    if (fmu_read_identity(in->resources, guid, sizeof guid, in->model, sizeof in->model) &&
        (fmuGUID == NULL || strcmp(fmuGUID, guid) != 0)) {
        say(in, fmi2Error, "%s: the host passed the GUID %s, but this FMU's GUID is %s "
            "(modelDescription.xml): the host read another FMU's modelDescription, or the "
            "FMU was rebuilt since", in->name, fmuGUID ? fmuGUID : "(null)", guid);
        free_instance_memory(in);
        return NULL;
    }
    if (!is_dir(in->resources)) {
        say(in, fmi2Error, "%s: resources folder %s does not exist: the FMU archive is "
            "incomplete (it must hold resources/ with the slave's Python sources)",
            in->name, in->resources);
        free_instance_memory(in);
        return NULL;
    }
    if (!version_matches(why, sizeof why)) {
        say(in, fmi2Error, "%s: %s", in->name, why);
        free_instance_memory(in);
        return NULL;
    }
    /* the lock only guards starting the interpreter; the GIL guards the rest (never
     * wait for the GIL while holding the lock: a host calling with the GIL held
     * would deadlock) */
    pthread_mutex_lock(&g_lock);
    if (!Py_IsInitialized() && !start_python(why, sizeof why)) {
        pthread_mutex_unlock(&g_lock);
        say(in, fmi2Error, "%s: %s", in->name, why);
        free_instance_memory(in);
        return NULL;
    }
    pthread_mutex_unlock(&g_lock);
    gil = PyGILState_Ensure();
    if (!g_started_python && PySys_GetObject("_railcosim_started_python") != NULL)
        g_started_python = 1; /* another FMU's runtime started it: a host without Python */
    if (!load_helper(why, sizeof why)) {
        PyGILState_Release(gil);
        say(in, fmi2Error, "%s: %s", in->name, why);
        free_instance_memory(in);
        return NULL;
    }
    in->cls = PyObject_CallFunction(g_load, "s", in->resources);
    if (in->cls == NULL) {
        fail(in, "loading the slave", NULL);
        PyGILState_Release(gil);
        free_instance_memory(in);
        return NULL;
    }
    /* this runtime writes the first error to stderr: the slave must not repeat it */
    if (PyObject_SetAttrString(in->cls, "RUNTIME_REPORTS_STDERR", Py_True) != 0)
        PyErr_Clear();
    in->strings = PyList_New(0);
    if (in->strings == NULL || !new_slave(in)) {
        fail(in, "instantiating the slave", NULL);
        Py_XDECREF(in->cls);
        Py_XDECREF(in->strings);
        PyGILState_Release(gil);
        free_instance_memory(in);
        return NULL;
    }
    if (drain_log(in) >= fmi2Error) {
        Py_XDECREF(in->slave);
        Py_XDECREF(in->queue);
        Py_XDECREF(in->cls);
        Py_XDECREF(in->strings);
        PyGILState_Release(gil);
        free_instance_memory(in);
        return NULL;
    }
    PyGILState_Release(gil);
    return in;
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) {
    Instance *in = c;
    if (in == NULL)
        return;
    if (Py_IsInitialized()) { /* a Python host may already be past its finalization */
        PyGILState_STATE gil = PyGILState_Ensure();
        in->calling = "fmi2FreeInstance";
        drain_log(in);
        drop_tables(in);
        Py_XDECREF(in->slave);
        Py_XDECREF(in->queue);
        Py_XDECREF(in->cls);
        Py_XDECREF(in->strings);
        PyGILState_Release(gil);
    }
    free_instance_memory(in);
}

FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                                           size_t nCategories, const fmi2String categories[]) {
    Instance *in = c;
    (void)nCategories;
    (void)categories;
    if (in == NULL)
        return fmi2Error;
    in->logging_on = loggingOn;
    return fmi2OK;
}

/* The end of a slave call: if it raised (``out`` NULL), the error of ``fmi_name
 * (method)`` with ``context``; else the slave's log forwarded and the result (new
 * reference) handed to ``*result`` when asked for, else released. */
static fmi2Status finish_call(Instance *in, const char *fmi_name, const char *method,
                              PyObject *out, PyObject **result, const char *context) {
    fmi2Status status;
    if (out == NULL) {
        char what[128];
        snprintf(what, sizeof what, "%s (%s)", fmi_name, method);
        return fail(in, what, context);
    }
    status = drain_log(in);
    if (result != NULL)
        *result = out;
    else
        Py_DECREF(out);
    return status;
}

/* Call a slave method: ``method(*args)`` built from ``format``; the result (new
 * reference) goes to ``*result`` when asked for, else is released. */
static fmi2Status call(Instance *in, const char *fmi_name, const char *method, PyObject **result,
                       const char *context, const char *format, ...) {
    PyObject *fn, *args = NULL, *out = NULL;
    va_list ap;
    if (in == NULL)
        return fmi2Error;
    in->calling = fmi_name;
    if (in->slave == NULL) {
        say(in, fmi2Error, "%s: %s on an instance without a slave", in->name, fmi_name);
        return fmi2Error;
    }
    fn = PyObject_GetAttrString(in->slave, method);
    if (fn != NULL) {
        va_start(ap, format);
        args = Py_VaBuildValue(format, ap);
        va_end(ap);
        if (args != NULL && !PyTuple_Check(args)) {
            PyObject *one = PyTuple_Pack(1, args);
            Py_DECREF(args);
            args = one;
        }
        if (args != NULL)
            out = PyObject_Call(fn, args, NULL);
    }
    Py_XDECREF(fn);
    Py_XDECREF(args);
    return finish_call(in, fmi_name, method, out, result, context);
}

/* What a failed call was given, for its message: formatted only when it failed. */
typedef void (*describe_fn)(char *out, size_t size, const void *arg);

/* The per-step calls: ``slave.<name>(*args[1:nargs])`` by vectorcall (``args[0]`` is
 * set to the slave; no bound method, no argument tuple), as call() otherwise: the
 * same checks, the same message on failure, whose context ``describe(arg)`` gives. */
static fmi2Status call_method(Instance *in, const char *fmi_name, const char *method,
                              PyObject *name, PyObject **args, size_t nargs, PyObject **result,
                              describe_fn describe, const void *arg) {
    PyObject *out;
    char context[512];
    in->calling = fmi_name;
    if (in->slave == NULL) {
        say(in, fmi2Error, "%s: %s on an instance without a slave", in->name, fmi_name);
        return fmi2Error;
    }
    args[0] = in->slave;
    out = PyObject_VectorcallMethod(name, args, nargs, NULL);
    if (out == NULL)
        describe(context, sizeof context, arg);
    return finish_call(in, fmi_name, method, out, result, out == NULL ? context : NULL);
}

/* Take the GIL on whatever thread the host calls from. On a thread the host made
 * itself (libcosim steps its slaves on a worker pool) there is no Python thread
 * state: PyGILState_Ensure creates one and the matching Release deletes it again,
 * at every call (measured: every Python entry under libcosim). The first entry on
 * a thread therefore takes one more reference, never released, so the thread keeps
 * its state; the interpreter frees it with the others. A host thread that ends
 * leaves its state behind (a few KiB): no thread-exit destructor deletes it,
 * since this library may be unloaded before the host's threads end. */
static PyGILState_STATE gil_enter(void) {
    static _Thread_local int thread_state_kept;
    PyGILState_STATE gil = PyGILState_Ensure();
    if (!thread_state_kept) {
        (void)PyGILState_Ensure();
        thread_state_kept = 1;
    }
    return gil;
}

#define GIL_ENTER PyGILState_STATE gil__ = gil_enter()
#define GIL_LEAVE PyGILState_Release(gil__)

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                                           fmi2Real tolerance, fmi2Real startTime,
                                           fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *in = c;
    fmi2Status s;
    PyObject *stop, *tol;
    if (in == NULL)
        return fmi2Error;
    GIL_ENTER;
    stop = stopTimeDefined ? PyFloat_FromDouble(stopTime) : Py_NewRef(Py_None);
    tol = toleranceDefined ? PyFloat_FromDouble(tolerance) : Py_NewRef(Py_None);
    s = call(in, "fmi2SetupExperiment", "setup_experiment", NULL, NULL, "(dOO)", startTime,
             stop, tol);
    Py_XDECREF(stop);
    Py_XDECREF(tol);
    in->last_time = startTime;
    GIL_LEAVE;
    return s;
}

#define SIMPLE_CALL(fmi_fn, method)                                            \
    FMI2_EXPORT fmi2Status fmi_fn(fmi2Component c) {                           \
        fmi2Status s;                                                          \
        if (c == NULL)                                                         \
            return fmi2Error;                                                  \
        GIL_ENTER;                                                             \
        s = call((Instance *)c, #fmi_fn, method, NULL, NULL, "()");            \
        GIL_LEAVE;                                                             \
        return s;                                                              \
    }

SIMPLE_CALL(fmi2EnterInitializationMode, "enter_initialization_mode")
SIMPLE_CALL(fmi2ExitInitializationMode, "exit_initialization_mode")
SIMPLE_CALL(fmi2Terminate, "terminate")

FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    Instance *in = c;
    fmi2Status s = fmi2OK;
    if (in == NULL)
        return fmi2Error;
    GIL_ENTER;
    in->calling = "fmi2Reset";
    drop_tables(in); /* asked again of the new slave */
    if (!new_slave(in))
        s = fail(in, "fmi2Reset (a new slave)", NULL);
    else
        s = drain_log(in);
    in->terminated = 0;
    GIL_LEAVE;
    return s;
}

/* ------------------------------------------------------------------ shared memory */

/* The buffer formats _runtime_tables() must give (the struct-module letter; numpy's
 * int64 is 'l' on LP64) and which ones the runtime writes. */
static int format_is(const Py_buffer *b, const char *letters, Py_ssize_t itemsize) {
    const char *f = b->format ? b->format : "B";
    size_t n = strlen(f);
    return b->itemsize == itemsize && n > 0 && strchr(letters, f[n - 1]) != NULL &&
           (n == 1 || strchr("@=<", f[0]) != NULL);
}

/* Release the tables (GIL held): before the slave they view is released or replaced. */
static void drop_tables(Instance *in) {
    for (int i = 0; i < in->tab.held; ++i)
        PyBuffer_Release(&in->tab.buf[i]);
    memset(&in->tab, 0, sizeof in->tab);
}

/* Ask the slave for its memory once (GIL held); a slave without it (not a railcosim
 * ModelSlave) or with another layout runs on the Python path. */
static void expose_tables(Instance *in) {
    static const char *const letters[RC_N_BUFFERS] = {"d", "lq", "lq", "lq", "B", "lq", "B"};
    static const Py_ssize_t sizes[RC_N_BUFFERS] = {8, 8, 8, 8, 1, 8, 1};
    static const int writable[RC_N_BUFFERS] = {1, 1, 0, 0, 0, 1, 1};
    Tables *t = &in->tab;
    PyObject *out = NULL, *seq = NULL;
    const char *why = NULL;
    const char *choice = getenv("RAILCOSIM_FMU_DATA_PATH");
    drop_tables(in);
    t->ready = -1;
    if (choice != NULL && strcmp(choice, "python") == 0)
        return; /* the Python path asked for (tests compare the two) */
    if (in->slave == NULL || !PyObject_HasAttrString(in->slave, "_runtime_tables"))
        return;
    out = PyObject_CallMethod(in->slave, "_runtime_tables", NULL);
    seq = out ? PySequence_Fast(out, "_runtime_tables must return a sequence") : NULL;
    if (seq == NULL || PySequence_Fast_GET_SIZE(seq) != RC_N_BUFFERS + 1 ||
        PyLong_AsLong(PySequence_Fast_GET_ITEM(seq, 0)) != RC_TABLES_VERSION) {
        why = "_runtime_tables gave no tables of this runtime's version";
        goto off;
    }
    for (int i = 0; i < RC_N_BUFFERS; ++i) {
        PyObject *obj = PySequence_Fast_GET_ITEM(seq, i + 1);
        int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable[i] ? PyBUF_WRITABLE : 0);
        if (PyObject_GetBuffer(obj, &t->buf[i], flags) != 0) {
            why = "a table without a contiguous buffer";
            goto off;
        }
        t->held = i + 1;
        if (!format_is(&t->buf[i], letters[i], sizes[i])) {
            why = "a table of another element type";
            goto off;
        }
    }
    t->real = t->buf[RC_BUF_REAL].buf;
    t->integer = t->buf[RC_BUF_INTEGER].buf;
    t->n[RC_REAL] = (size_t)(t->buf[RC_BUF_REAL].len / 8);
    t->n[RC_INTEGER] = (size_t)(t->buf[RC_BUF_INTEGER].len / 8);
    t->pos[RC_REAL] = t->buf[RC_BUF_POS_REAL].buf;
    t->pos[RC_INTEGER] = t->buf[RC_BUF_POS_INTEGER].buf;
    t->bits = t->buf[RC_BUF_BITS].buf;
    t->n_vr = (size_t)t->buf[RC_BUF_BITS].len;
    t->flags = t->buf[RC_BUF_FLAGS].buf;
    t->block = t->buf[RC_BUF_BLOCK].buf;
    t->n_block = (size_t)t->buf[RC_BUF_BLOCK].len;
    if ((size_t)t->buf[RC_BUF_POS_REAL].len != 8 * t->n_vr ||
        (size_t)t->buf[RC_BUF_POS_INTEGER].len != 8 * t->n_vr ||
        t->buf[RC_BUF_FLAGS].len != 8 * RC_N_FLAGS) {
        why = "tables of inconsistent lengths";
        goto off;
    }
    for (size_t vr = 0; vr < t->n_vr; ++vr) /* checked once: the data path trusts them */
        for (int k = RC_REAL; k <= RC_INTEGER; ++k)
            if (t->pos[k][vr] >= (int64_t)t->n[k]) {
                why = "a position outside its flat array";
                goto off;
            }
    Py_DECREF(seq);
    Py_DECREF(out);
    t->ready = 1;
    return;
off:
    if (PyErr_Occurred())
        PyErr_Clear();
    Py_XDECREF(seq);
    Py_XDECREF(out);
    drop_tables(in);
    t->ready = -1;
    say(in, fmi2OK, "%s: data path through Python only (%s)", in->name, why);
}

/* The tables, asked for at the first get, set or state call of a slave. */
static int tables_ready(Instance *in) {
    if (in->tab.ready == 0) {
        GIL_ENTER;
        expose_tables(in);
        GIL_LEAVE;
    }
    return in->tab.ready > 0;
}

/* Whether a read of outputs needs the slave's _ensure_outputs (``feedthrough``: some
 * output read has direct feedthrough) or _ensure_state_outputs: exactly when the one
 * that ModelSlave._get_flat calls would do anything (slave_base.py). */
static int refresh_due(const int64_t *f, int feedthrough) {
    int outputs_due = f[RC_IN_INIT] ? (!f[RC_CONFIGURED] || f[RC_DIRTY])
                                    : (f[RC_CONFIGURED] && f[RC_DIRTY]);
    if (f[RC_FAILED])
        return 0;
    if (feedthrough || !(f[RC_CAPS] & RC_CAP_STATE_OUTPUTS) || f[RC_IN_INIT])
        return outputs_due;
    return f[RC_CONFIGURED] && f[RC_STATE_STALE] && f[RC_DIRTY];
}

/* ------------------------------------------------------------------ get / set */

static PyObject *vr_list(const fmi2ValueReference vr[], size_t n) {
    PyObject *list = PyList_New((Py_ssize_t)n);
    for (size_t i = 0; list != NULL && i < n; ++i)
        PyList_SET_ITEM(list, (Py_ssize_t)i, PyLong_FromUnsignedLong(vr[i]));
    return list;
}

/* "vr 12 = nan, vr 13 = 0.5" (at most a few) for an error message. */
static void describe_reals(char *out, size_t size, const fmi2ValueReference vr[],
                           const fmi2Real value[], size_t n) {
    size_t used = 0;
    out[0] = '\0';
    for (size_t i = 0; i < n && i < 8 && used + 40 < size; ++i)
        used += (size_t)snprintf(out + used, size - used, "%svalue reference %u = %.17g",
                                 i ? ", " : "called with ", vr[i], value[i]);
    if (n > 8 && used + 8 < size)
        snprintf(out + used, size - used, ", ...");
}

static void describe_ints(char *out, size_t size, const fmi2ValueReference vr[],
                          const int value[], size_t n) {
    size_t used = 0;
    out[0] = '\0';
    for (size_t i = 0; i < n && i < 8 && used + 40 < size; ++i)
        used += (size_t)snprintf(out + used, size - used, "%svalue reference %u = %d",
                                 i ? ", " : "called with ", vr[i], value[i]);
    if (n > 8 && used + 8 < size)
        snprintf(out + used, size - used, ", ...");
}

static void describe_vrs(char *out, size_t size, const fmi2ValueReference vr[], size_t n) {
    size_t used = 0;
    out[0] = '\0';
    for (size_t i = 0; i < n && i < 16 && used + 16 < size; ++i)
        used += (size_t)snprintf(out + used, size - used, "%s%u", i ? ", " : "value references ",
                                 vr[i]);
    if (n > 16 && used + 8 < size)
        snprintf(out + used, size - used, ", ...");
}

/* describe_vrs of a VrList, as a describe_fn (call_method). */
typedef struct {
    const fmi2ValueReference *vr;
    size_t n;
} VrList;

static void describe_vr_list(char *out, size_t size, const void *arg) {
    const VrList *list = arg;
    describe_vrs(out, size, list->vr, list->n);
}

/* Get values: call ``method(vrs)`` and convert each element with ``convert``. */
typedef int (*convert_fn)(PyObject *item, void *values, size_t i);

static int to_real(PyObject *item, void *values, size_t i) {
    ((fmi2Real *)values)[i] = PyFloat_AsDouble(item);
    return !PyErr_Occurred();
}

static int to_int(PyObject *item, void *values, size_t i) {
    ((fmi2Integer *)values)[i] = (fmi2Integer)PyLong_AsLong(item);
    return !PyErr_Occurred();
}

static int to_bool(PyObject *item, void *values, size_t i) {
    int truth = PyObject_IsTrue(item);
    ((fmi2Boolean *)values)[i] = truth > 0 ? fmi2True : fmi2False;
    return truth >= 0;
}

static fmi2Status get_values_locked(Instance *in, const char *fmi_name, const char *method,
                             const fmi2ValueReference vr[], size_t nvr, void *values,
                             convert_fn convert) {
    PyObject *vrs, *out = NULL, *seq;
    fmi2Status s;
    char context[512];
    if (in == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    describe_vrs(context, sizeof context, vr, nvr);
    vrs = vr_list(vr, nvr);
    if (vrs == NULL)
        return fail(in, fmi_name, context);
    s = call(in, fmi_name, method, &out, context, "(O)", vrs);
    Py_DECREF(vrs);
    if (out == NULL)
        return s;
    seq = PySequence_Fast(out, "the slave's getter must return a sequence");
    Py_DECREF(out);
    if (seq == NULL)
        return worse(s, fail(in, fmi_name, context));
    if ((size_t)PySequence_Fast_GET_SIZE(seq) != nvr) {
        say(in, fmi2Error, "%s: %s: the slave returned %zd values for %zu value references",
            in->name, fmi_name, PySequence_Fast_GET_SIZE(seq), nvr);
        Py_DECREF(seq);
        return fmi2Error;
    }
    for (size_t i = 0; i < nvr; ++i) {
        if (!convert(PySequence_Fast_GET_ITEM(seq, (Py_ssize_t)i), values, i)) {
            Py_DECREF(seq);
            return worse(s, fail(in, fmi_name, context));
        }
    }
    Py_DECREF(seq);
    return s;
}

/* fmi2GetReal / Integer from memory (``kind`` RC_REAL or RC_INTEGER); 0 (nothing done)
 * unless every value reference is one of this type, and the Python path reports it.
 * Python is entered once, and only when an output read is stale. */
static int fast_get(Instance *in, int kind, const char *fmi_name, const fmi2ValueReference vr[],
                    size_t nvr, void *values, fmi2Status *status) {
    const Tables *t = &in->tab;
    int outputs = 0, feedthrough = 0;
    if (!tables_ready(in))
        return 0;
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] >= t->n_vr || t->pos[kind][vr[i]] < 0)
            return 0;
        if (t->bits[vr[i]] & RC_VR_OUTPUT) {
            outputs = 1;
            feedthrough |= !(t->bits[vr[i]] & RC_VR_STATE_OUTPUT);
        }
    }
    *status = fmi2OK;
    if (outputs && refresh_due(t->flags, feedthrough)) {
        PyObject *args[1];
        const VrList read = {vr, nvr};
        GIL_ENTER;
        *status = call_method(in, fmi_name,
                              feedthrough ? "_ensure_outputs" : "_ensure_state_outputs",
                              feedthrough ? g_ensure_outputs : g_ensure_state_outputs, args, 1,
                              NULL, describe_vr_list, &read);
        GIL_LEAVE;
    }
    if (kind == RC_REAL) {
        fmi2Real *out = values;
        for (size_t i = 0; i < nvr; ++i)
            out[i] = t->real[t->pos[RC_REAL][vr[i]]];
    } else {
        fmi2Integer *out = values;
        for (size_t i = 0; i < nvr; ++i)
            out[i] = (fmi2Integer)t->integer[t->pos[RC_INTEGER][vr[i]]];
    }
    return 1;
}

/* fmi2GetReal / Integer / Boolean: from memory where fast_get can, else ``method(vrs)``
 * converted element by element. */
static fmi2Status get_values(Instance *in, int kind, const char *fmi_name, const char *method,
                             const fmi2ValueReference vr[], size_t nvr, void *values,
                             convert_fn convert) {
    fmi2Status s;
    if (in == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (kind != RC_OTHER && fast_get(in, kind, fmi_name, vr, nvr, values, &s))
        return s;
    GIL_ENTER;
    s = get_values_locked(in, fmi_name, method, vr, nvr, values, convert);
    GIL_LEAVE;
    return s;
}

FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                  fmi2Real value[]) {
    return get_values(c, RC_REAL, "fmi2GetReal", "get_real", vr, nvr, value, to_real);
}

FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                  fmi2Integer value[]) {
    return get_values(c, RC_INTEGER, "fmi2GetInteger", "get_integer", vr, nvr, value, to_int);
}

FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                  fmi2Boolean value[]) {
    return get_values(c, RC_OTHER, "fmi2GetBoolean", "get_boolean", vr, nvr, value, to_bool);
}

FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[],
                                     size_t nvr, fmi2String value[]) {
    Instance *in = c;
    PyObject *vrs, *out = NULL, *seq;
    fmi2Status s;
    char context[512];
    if (in == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    GIL_ENTER;
    describe_vrs(context, sizeof context, vr, nvr);
    PyList_SetSlice(in->strings, 0, PyList_GET_SIZE(in->strings), NULL);
    vrs = vr_list(vr, nvr);
    s = vrs ? call(in, "fmi2GetString", "get_string", &out, context, "(O)", vrs)
            : fail(in, "fmi2GetString", context);
    Py_XDECREF(vrs);
    seq = out ? PySequence_Fast(out, "the slave's get_string must return a sequence") : NULL;
    Py_XDECREF(out);
    if (out != NULL && seq == NULL)
        s = worse(s, fail(in, "fmi2GetString", context));
    if (seq != NULL && (size_t)PySequence_Fast_GET_SIZE(seq) != nvr) {
        say(in, fmi2Error, "%s: fmi2GetString: the slave returned %zd values for %zu value "
            "references", in->name, PySequence_Fast_GET_SIZE(seq), nvr);
        s = fmi2Error;
    } else if (seq != NULL) {
        for (size_t i = 0; i < nvr; ++i) {
            PyObject *str = PyObject_Str(PySequence_Fast_GET_ITEM(seq, (Py_ssize_t)i));
            PyObject *bytes = str ? PyUnicode_AsUTF8String(str) : NULL;
            Py_XDECREF(str);
            if (bytes == NULL) {
                s = worse(s, fail(in, "fmi2GetString", context));
                break;
            }
            PyList_Append(in->strings, bytes); /* keeps the text alive until the next call */
            value[i] = PyBytes_AS_STRING(bytes);
            Py_DECREF(bytes);
        }
    }
    Py_XDECREF(seq);
    GIL_LEAVE;
    return s;
}

static fmi2Status set_values(Instance *in, const char *fmi_name, const char *method,
                             const fmi2ValueReference vr[], size_t nvr, PyObject *values,
                             const char *context) {
    PyObject *vrs;
    fmi2Status s;
    if (values == NULL)
        return fail(in, fmi_name, context);
    vrs = vr_list(vr, nvr);
    if (vrs == NULL) {
        Py_DECREF(values);
        return fail(in, fmi_name, context);
    }
    s = call(in, fmi_name, method, NULL, context, "(OO)", vrs, values);
    Py_DECREF(vrs);
    Py_DECREF(values);
    return s;
}

/* One Python value from element ``i`` of a host's value array. */
typedef PyObject *(*item_fn)(const void *values, size_t i);

static PyObject *real_item(const void *v, size_t i) {
    return PyFloat_FromDouble(((const fmi2Real *)v)[i]);
}

static PyObject *int_item(const void *v, size_t i) {
    return PyLong_FromLong(((const fmi2Integer *)v)[i]);
}

static PyObject *bool_item(const void *v, size_t i) {
    return PyBool_FromLong(((const fmi2Boolean *)v)[i]);
}

/* fmi2SetReal / Integer into memory (``kind`` RC_REAL or RC_INTEGER), marking the
 * outputs stale as ModelSlave._set_flat does; 0 (nothing done) unless every value
 * reference is an input (or local) of this type, outside initialisation mode, with a
 * finite value: every other case, each refusal included, takes the Python path. */
static int fast_set(Instance *in, int kind, const fmi2ValueReference vr[], size_t nvr,
                    const void *values) {
    Tables *t = &in->tab;
    int stales = 0;
    if (!tables_ready(in) || t->flags[RC_IN_INIT])
        return 0;
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] >= t->n_vr || t->pos[kind][vr[i]] < 0 ||
            (t->bits[vr[i]] & (RC_VR_OUTPUT | RC_VR_PARAMETER)))
            return 0;
        stales |= t->bits[vr[i]] & RC_VR_FEEDTHROUGH_INPUT;
    }
    if (kind == RC_REAL) {
        const fmi2Real *v = values;
        for (size_t i = 0; i < nvr; ++i)
            if (!isfinite(v[i]))
                return 0;
        for (size_t i = 0; i < nvr; ++i)
            t->real[t->pos[RC_REAL][vr[i]]] = v[i];
    } else {
        const fmi2Integer *v = values;
        for (size_t i = 0; i < nvr; ++i)
            t->integer[t->pos[RC_INTEGER][vr[i]]] = v[i];
    }
    if (stales)
        t->flags[RC_DIRTY] = 1; /* the feedthrough outputs are stale */
    return 1;
}

/* fmi2SetReal / Integer / Boolean: into memory where fast_set can, else
 * ``method(vrs, values)``; the message of an exception names the value references
 * and values. */
static fmi2Status set_numbers(fmi2Component c, int kind, const char *fmi_name,
                              const char *method, const fmi2ValueReference vr[], size_t nvr,
                              const void *value, item_fn item) {
    Instance *in = c;
    fmi2Status s;
    PyObject *values;
    char context[1024];
    if (in == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (kind != RC_OTHER && fast_set(in, kind, vr, nvr, value))
        return fmi2OK;
    GIL_ENTER;
    if (item == real_item)
        describe_reals(context, sizeof context, vr, value, nvr);
    else
        describe_ints(context, sizeof context, vr, value, nvr);
    values = PyList_New((Py_ssize_t)nvr);
    for (size_t i = 0; values != NULL && i < nvr; ++i)
        PyList_SET_ITEM(values, (Py_ssize_t)i, item(value, i));
    s = set_values(in, fmi_name, method, vr, nvr, values, context);
    GIL_LEAVE;
    return s;
}

FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   const fmi2Real value[]) {
    return set_numbers(c, RC_REAL, "fmi2SetReal", "set_real", vr, nvr, value, real_item);
}

FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[],
                                      size_t nvr, const fmi2Integer value[]) {
    return set_numbers(c, RC_INTEGER, "fmi2SetInteger", "set_integer", vr, nvr, value,
                       int_item);
}

FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[],
                                      size_t nvr, const fmi2Boolean value[]) {
    return set_numbers(c, RC_OTHER, "fmi2SetBoolean", "set_boolean", vr, nvr, value,
                       bool_item);
}

FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[],
                                     size_t nvr, const fmi2String value[]) {
    Instance *in = c;
    fmi2Status s;
    PyObject *values;
    char context[512];
    if (in == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    GIL_ENTER;
    describe_vrs(context, sizeof context, vr, nvr);
    values = PyList_New((Py_ssize_t)nvr);
    for (size_t i = 0; values != NULL && i < nvr; ++i) {
        PyObject *text = PyUnicode_DecodeUTF8(value[i] ? value[i] : "",
                                              (Py_ssize_t)strlen(value[i] ? value[i] : ""),
                                              "replace");
        if (text == NULL) {
            Py_DECREF(values);
            values = NULL;
            break;
        }
        PyList_SET_ITEM(values, (Py_ssize_t)i, text);
    }
    s = set_values(in, "fmi2SetString", "set_string", vr, nvr, values, context);
    GIL_LEAVE;
    return s;
}

/* ------------------------------------------------------------------ stepping */

/* "t = ..., h = ..." of a failed step (a describe_fn; ``arg``: the two doubles). */
static void describe_step(char *out, size_t size, const void *arg) {
    const double *th = arg;
    snprintf(out, size, "t = %.17g s, h = %.17g s", th[0], th[1]);
}

FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize,
                                  fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *in = c;
    PyObject *out = NULL, *args[3];
    fmi2Status s;
    const double th[2] = {currentCommunicationPoint, communicationStepSize};
    (void)noSetFMUStatePriorToCurrentPoint;
    if (in == NULL)
        return fmi2Error;
    GIL_ENTER;
    args[1] = PyFloat_FromDouble(currentCommunicationPoint);
    args[2] = PyFloat_FromDouble(communicationStepSize);
    if (args[1] == NULL || args[2] == NULL) {
        in->calling = "fmi2DoStep";
        s = fail(in, "fmi2DoStep (do_step)", "the step's times");
    } else {
        s = call_method(in, "fmi2DoStep", "do_step", g_do_step, args, 3, &out, describe_step,
                        th);
    }
    Py_XDECREF(args[1]);
    Py_XDECREF(args[2]);
    if (out != NULL) {
        int ok = PyObject_IsTrue(out);
        Py_DECREF(out);
        if (ok < 0) {
            char context[128];
            describe_step(context, sizeof context, th);
            s = worse(s, fail(in, "fmi2DoStep (the result of do_step)", context));
        } else if (ok == 0) {
            in->terminated = 1; /* pythonfmu semantics: False ends the simulation */
            s = worse(s, fmi2Discard);
        } else {
            in->last_time = currentCommunicationPoint + communicationStepSize;
        }
    }
    GIL_LEAVE;
    return s;
}

FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    (void)c;
    return fmi2Error; /* steps are synchronous: there is never one to cancel */
}

static fmi2Status unsupported(fmi2Component c, const char *what) {
    Instance *in = c;
    if (in != NULL)
        say(in, fmi2Error, "%s: %s is not supported by this FMU", in->name, what);
    return fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c,
                                                   const fmi2ValueReference vr[], size_t nvr,
                                                   const fmi2Integer order[],
                                                   const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c,
                                                    const fmi2ValueReference vr[], size_t nvr,
                                                    const fmi2Integer order[],
                                                    fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(
    fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
    const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[],
    fmi2Real dvUnknown[]) {
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown,
        (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s,
                                     fmi2Status *value) {
    (void)s, (void)value;
    (void)c;
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s,
                                         fmi2Real *value) {
    Instance *in = c;
    if (in == NULL || value == NULL)
        return fmi2Error;
    if (s == fmi2LastSuccessfulTime) {
        *value = in->last_time;
        return fmi2OK;
    }
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Integer *value) {
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Boolean *value) {
    Instance *in = c;
    if (in == NULL || value == NULL)
        return fmi2Error;
    if (s == fmi2Terminated) {
        *value = in->terminated ? fmi2True : fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                           fmi2String *value) {
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}

/* ------------------------------------------------------------------ FMU state */

/* A state is a State: in memory (RC_STATE_MEMORY) the slave's flat arrays, state block
 * and state flags, copied without Python; otherwise (a slave that keeps state outside
 * that memory, or a String parameter that may still change before initialisation is
 * over) the object the slave's _get_fmu_state returns. Serialised, a memory state is
 * RC_SERIAL_MAGIC, its layout and its bytes; a Python state is the slave's pickle. */
#define RC_STATE_MAGIC 0x31534352u /* "RCS1" */
#define RC_SERIAL_MAGIC "RCFMUST1"
#define RC_SERIAL_HEADER (8 + 4 * 8)
enum { RC_STATE_MEMORY = 1, RC_STATE_PYTHON = 2 };

typedef struct {
    uint32_t magic;
    uint32_t kind;
    PyObject *py;       /* RC_STATE_PYTHON: one reference */
    uint64_t layout[4]; /* RC_STATE_MEMORY: Reals, Integers, block bytes, state flags */
    size_t size;        /* bytes of data */
    unsigned char data[];
} State;

static void state_layout(const Tables *t, uint64_t layout[4]) {
    layout[0] = t->n[RC_REAL];
    layout[1] = t->n[RC_INTEGER];
    layout[2] = t->n_block;
    layout[3] = RC_N_STATE_FLAGS;
}

static size_t layout_bytes(const uint64_t layout[4]) {
    return (size_t)(8 * (layout[0] + layout[1] + layout[3]) + layout[2]);
}

static State *state_new(uint32_t kind, const uint64_t layout[4]) {
    size_t size = layout ? layout_bytes(layout) : 0;
    State *st = calloc(1, sizeof *st + size);
    if (st == NULL)
        return NULL;
    st->magic = RC_STATE_MAGIC;
    st->kind = kind;
    st->size = size;
    if (layout)
        memcpy(st->layout, layout, sizeof st->layout);
    return st;
}

static void state_release(State *st) {
    if (st->py != NULL && Py_IsInitialized()) {
        GIL_ENTER;
        Py_DECREF(st->py);
        GIL_LEAVE;
    }
    st->magic = 0;
    free(st);
}

/* The memory path applies: the whole state is in the shared memory now. */
static int memory_state(Instance *in) {
    const int64_t *f;
    if (!tables_ready(in))
        return 0;
    f = in->tab.flags;
    return (f[RC_CAPS] & RC_CAP_MEMORY_STATE) &&
           (!(f[RC_CAPS] & RC_CAP_OTHER_ROWS) || f[RC_INITIALIZED]);
}

static void copy_out(const Tables *t, unsigned char *p) {
    memcpy(p, t->real, 8 * t->n[RC_REAL]);
    p += 8 * t->n[RC_REAL];
    memcpy(p, t->integer, 8 * t->n[RC_INTEGER]);
    p += 8 * t->n[RC_INTEGER];
    memcpy(p, t->block, t->n_block);
    p += t->n_block;
    memcpy(p, t->flags, 8 * RC_N_STATE_FLAGS);
}

static void copy_in(Tables *t, const unsigned char *p) {
    memcpy(t->real, p, 8 * t->n[RC_REAL]);
    p += 8 * t->n[RC_REAL];
    memcpy(t->integer, p, 8 * t->n[RC_INTEGER]);
    p += 8 * t->n[RC_INTEGER];
    memcpy(t->block, p, t->n_block);
    p += t->n_block;
    memcpy(t->flags, p, 8 * RC_N_STATE_FLAGS);
    t->flags[RC_RESTORES] += 1; /* drops the slave's Volatile caches */
}

/* ``st`` is a state of this runtime (0: error logged). */
static int valid_state(Instance *in, const char *fmi_name, const State *st) {
    if (st != NULL && st->magic == RC_STATE_MAGIC &&
        (st->kind == RC_STATE_MEMORY || st->kind == RC_STATE_PYTHON))
        return 1;
    say(in, fmi2Error, "%s: %s: not an FMU state of this FMU (freed already, or from "
        "another library)", in->name, fmi_name);
    return 0;
}

/* A memory state's layout matches this instance (0: error logged). */
static int same_layout(Instance *in, const char *fmi_name, const uint64_t layout[4]) {
    uint64_t mine[4];
    if (!tables_ready(in)) {
        say(in, fmi2Error, "%s: %s: a memory FMU state for an instance without the data "
            "path", in->name, fmi_name);
        return 0;
    }
    state_layout(&in->tab, mine);
    if (memcmp(mine, layout, sizeof mine) == 0)
        return 1;
    say(in, fmi2Error, "%s: %s: the FMU state is of another FMU or build (%llu Reals, %llu "
        "Integers, %llu bytes of model state; this instance has %llu, %llu, %llu)", in->name,
        fmi_name, (unsigned long long)layout[0], (unsigned long long)layout[1],
        (unsigned long long)layout[2], (unsigned long long)mine[0],
        (unsigned long long)mine[1], (unsigned long long)mine[2]);
    return 0;
}

FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Instance *in = c;
    State *old, *st;
    PyObject *out = NULL;
    fmi2Status s;
    if (in == NULL || state == NULL)
        return fmi2Error;
    old = *state; /* FMI: a given state is overwritten */
    if (old != NULL && !valid_state(in, "fmi2GetFMUstate", old))
        return fmi2Error;
    if (memory_state(in)) {
        uint64_t layout[4];
        state_layout(&in->tab, layout);
        st = old;
        if (st == NULL || st->kind != RC_STATE_MEMORY ||
            memcmp(st->layout, layout, sizeof layout) != 0) {
            st = state_new(RC_STATE_MEMORY, layout);
            if (st == NULL) {
                say(in, fmi2Error, "%s: fmi2GetFMUstate: out of memory", in->name);
                return fmi2Error;
            }
            if (old != NULL)
                state_release(old);
        }
        copy_out(&in->tab, st->data);
        *state = st;
        return fmi2OK;
    }
    GIL_ENTER;
    s = call(in, "fmi2GetFMUstate", "_get_fmu_state", &out, NULL, "()");
    if (out != NULL) {
        st = state_new(RC_STATE_PYTHON, NULL);
        if (st == NULL) {
            Py_DECREF(out);
            say(in, fmi2Error, "%s: fmi2GetFMUstate: out of memory", in->name);
            s = fmi2Error;
        } else {
            st->py = out;
            if (old != NULL)
                state_release(old);
            *state = st;
        }
    }
    GIL_LEAVE;
    return s;
}

FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    Instance *in = c;
    State *st = state;
    fmi2Status s;
    if (in == NULL || state == NULL)
        return fmi2Error;
    if (!valid_state(in, "fmi2SetFMUstate", st))
        return fmi2Error;
    if (st->kind == RC_STATE_MEMORY) {
        if (!same_layout(in, "fmi2SetFMUstate", st->layout))
            return fmi2Error;
        copy_in(&in->tab, st->data);
        return fmi2OK;
    }
    GIL_ENTER;
    s = call(in, "fmi2SetFMUstate", "_set_fmu_state", NULL, NULL, "(O)", st->py);
    GIL_LEAVE;
    return s;
}

FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Instance *in = c;
    if (state == NULL || *state == NULL)
        return fmi2OK;
    if (in != NULL && !valid_state(in, "fmi2FreeFMUstate", *state))
        return fmi2Error;
    state_release(*state);
    *state = NULL;
    return fmi2OK;
}

/* A Python state's bytes (new reference) from the class's _fmu_state_to_bytes. */
static PyObject *state_bytes(Instance *in, const char *fmi_name, PyObject *state) {
    PyObject *out = PyObject_CallMethod(in->cls, "_fmu_state_to_bytes", "(O)", state);
    if (out != NULL && !PyBytes_Check(out)) {
        Py_DECREF(out);
        PyErr_SetString(PyExc_TypeError, "_fmu_state_to_bytes must return bytes");
        out = NULL;
    }
    if (out == NULL)
        fail(in, fmi_name, NULL);
    return out;
}

FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state,
                                                  size_t *size) {
    Instance *in = c;
    State *st = state;
    PyObject *bytes;
    if (in == NULL || state == NULL || size == NULL)
        return fmi2Error;
    if (!valid_state(in, "fmi2SerializedFMUstateSize", st))
        return fmi2Error;
    if (st->kind == RC_STATE_MEMORY) {
        *size = RC_SERIAL_HEADER + st->size;
        return fmi2OK;
    }
    GIL_ENTER;
    bytes = state_bytes(in, "fmi2SerializedFMUstateSize", st->py);
    if (bytes != NULL)
        *size = (size_t)PyBytes_GET_SIZE(bytes);
    Py_XDECREF(bytes);
    GIL_LEAVE;
    return bytes ? fmi2OK : fmi2Error;
}

static fmi2Status size_mismatch(Instance *in, size_t given, size_t needed) {
    say(in, fmi2Error, "%s: fmi2SerializeFMUstate: buffer of %zu bytes for a state of "
        "%zu bytes (ask fmi2SerializedFMUstateSize first)", in->name, given, needed);
    return fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state,
                                             fmi2Byte serializedState[], size_t size) {
    Instance *in = c;
    State *st = state;
    PyObject *bytes;
    fmi2Status s = fmi2OK;
    if (in == NULL || state == NULL)
        return fmi2Error;
    if (!valid_state(in, "fmi2SerializeFMUstate", st))
        return fmi2Error;
    if (st->kind == RC_STATE_MEMORY) {
        if (size != RC_SERIAL_HEADER + st->size)
            return size_mismatch(in, size, RC_SERIAL_HEADER + st->size);
        memcpy(serializedState, RC_SERIAL_MAGIC, 8);
        memcpy(serializedState + 8, st->layout, sizeof st->layout);
        memcpy(serializedState + RC_SERIAL_HEADER, st->data, st->size);
        return fmi2OK;
    }
    GIL_ENTER;
    bytes = state_bytes(in, "fmi2SerializeFMUstate", st->py);
    if (bytes == NULL)
        s = fmi2Error;
    else if ((size_t)PyBytes_GET_SIZE(bytes) != size)
        s = size_mismatch(in, size, (size_t)PyBytes_GET_SIZE(bytes));
    else
        memcpy(serializedState, PyBytes_AS_STRING(bytes), size);
    Py_XDECREF(bytes);
    GIL_LEAVE;
    return s;
}

FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c,
                                               const fmi2Byte serializedState[], size_t size,
                                               fmi2FMUstate *state) {
    Instance *in = c;
    State *st = NULL, *old;
    PyObject *bytes, *out = NULL;
    if (in == NULL || state == NULL || (serializedState == NULL && size > 0))
        return fmi2Error;
    old = *state;
    if (old != NULL && !valid_state(in, "fmi2DeSerializeFMUstate", old))
        return fmi2Error;
    if (size >= RC_SERIAL_HEADER && memcmp(serializedState, RC_SERIAL_MAGIC, 8) == 0) {
        uint64_t layout[4];
        memcpy(layout, serializedState + 8, sizeof layout);
        if (!same_layout(in, "fmi2DeSerializeFMUstate", layout))
            return fmi2Error;
        if (size != RC_SERIAL_HEADER + layout_bytes(layout)) {
            say(in, fmi2Error, "%s: fmi2DeSerializeFMUstate: %zu bytes for a state of %zu "
                "bytes (truncated?)", in->name, size, RC_SERIAL_HEADER + layout_bytes(layout));
            return fmi2Error;
        }
        st = state_new(RC_STATE_MEMORY, layout);
        if (st == NULL)
            return fmi2Error;
        memcpy(st->data, serializedState + RC_SERIAL_HEADER, st->size);
    } else {
        GIL_ENTER;
        bytes = PyBytes_FromStringAndSize(serializedState, (Py_ssize_t)size);
        if (bytes != NULL)
            out = PyObject_CallMethod(in->cls, "_fmu_state_from_bytes", "(O)", bytes);
        Py_XDECREF(bytes);
        if (out == NULL)
            fail(in, "fmi2DeSerializeFMUstate", NULL);
        else if ((st = state_new(RC_STATE_PYTHON, NULL)) == NULL)
            Py_DECREF(out);
        else
            st->py = out;
        GIL_LEAVE;
        if (st == NULL)
            return fmi2Error;
    }
    if (old != NULL)
        state_release(old);
    *state = st;
    return fmi2OK;
}
