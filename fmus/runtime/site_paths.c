/* The site-packages recorded at build on sys.path of an interpreter the railcosim
 * runtime started itself (a host without Python of its own; docs/interfaces.md,
 * "What a host needs"). RAILCOSIM_PYTHONPATH, when set, replaces the recorded
 * list; entries of PYTHONPATH stay first, as Python puts them. Each folder is
 * added with site.addsitedir (its .pth files are read) before the base
 * interpreter's own site-packages, as the build's virtual environment orders them.
 *
 * Compiled into the runtime with BUILD_SITE_PACKAGES defined (os.pathsep-joined). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <stdio.h>
#include <stdlib.h>

#include "site_paths.h"

#ifndef BUILD_SITE_PACKAGES
#define BUILD_SITE_PACKAGES ""
#endif

static const char ADD_SOURCE[] =
    "import os, site, sys\n"
    "def add(paths):\n"
    "    before = list(sys.path)\n"
    "    for p in [p for p in paths.split(os.pathsep) if p]:\n"
    "        if os.path.isdir(p) and p not in sys.path:\n"
    "            site.addsitedir(p)\n"
    "    new = [p for p in sys.path if p not in before]\n"
    "    own = next((i for i, p in enumerate(before) if p.endswith('site-packages')\n"
    "                and p.startswith(sys.prefix)), len(before))\n"
    "    sys.path[:] = before[:own] + new + before[own:]\n";

int railcosim_add_site_packages(char *why, size_t size) {
    const char *env = getenv("RAILCOSIM_PYTHONPATH");
    const char *paths = env != NULL && *env != '\0' ? env : BUILD_SITE_PACKAGES;
    PyObject *globals, *result = NULL, *add;
    int ok;
    PyGILState_STATE gil = PyGILState_Ensure();
    globals = PyDict_New();
    if (globals != NULL) {
        PyDict_SetItemString(globals, "__builtins__", PyEval_GetBuiltins());
        result = PyRun_String(ADD_SOURCE, Py_file_input, globals, globals);
    }
    Py_XDECREF(result);
    add = globals != NULL ? PyDict_GetItemString(globals, "add") : NULL;
    result = add != NULL ? PyObject_CallFunction(add, "s", paths) : NULL;
    ok = result != NULL;
    if (!ok) {
        snprintf(why, size, "cannot put the site-packages %s (%s) on sys.path", paths,
                 env != NULL && *env != '\0' ? "RAILCOSIM_PYTHONPATH" : "recorded at build");
        PyErr_Clear();
    }
    Py_XDECREF(result);
    Py_XDECREF(globals);
    PyGILState_Release(gil);
    return ok;
}
