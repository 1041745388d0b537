/* See fmu_report.h. */
#include "fmu_report.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void fmu_report_stderr(const char *model, const char *instance, const char *function,
                       const char *cause) {
    const char *quiet = getenv("RAILCOSIM_FMU_STDERR");
    size_t n = instance ? strlen(instance) : 0;
    if (quiet != NULL && strcmp(quiet, "0") == 0)
        return;
    if (n > 0 && strncmp(cause, instance, n) == 0 && strncmp(cause + n, ": ", 2) == 0)
        cause += n + 2;
    fprintf(stderr, "FMU error: %s (instance '%s') in %s: %s\n", model && *model ? model : "FMU",
            instance ? instance : "", function && *function ? function : "an FMI call", cause);
    fflush(stderr);
}

/* The value of attribute ``name`` (e.g. " guid=") in ``text`` into ``out``. */
static int attribute(const char *text, const char *name, char *out, size_t size) {
    const char *p = strstr(text, name);
    size_t len;
    out[0] = '\0';
    if (p == NULL)
        return 0;
    p += strlen(name);
    if (*p != '"' && *p != '\'')
        return 0;
    len = strcspn(p + 1, *p == '"' ? "\"" : "'");
    if (p[1 + len] == '\0' || len >= size)
        return 0;
    memcpy(out, p + 1, len);
    out[len] = '\0';
    return 1;
}

int fmu_read_identity(const char *resources, char *guid, size_t guid_size, char *model,
                      size_t model_size) {
    char path[4200];
    char head[16384]; /* both attributes come before the first ScalarVariable */
    size_t got;
    FILE *f;
    const char *slash = strrchr(resources, '/');
    guid[0] = model[0] = '\0';
    /* beside resources/, found textually: a missing resources/ still has a name */
    snprintf(path, sizeof path, "%.*s/modelDescription.xml",
             slash ? (int)(slash - resources) : 1, slash ? resources : ".");
    f = fopen(path, "rb");
    if (f == NULL)
        return 0;
    got = fread(head, 1, sizeof head - 1, f);
    fclose(f);
    head[got] = '\0';
    {
        int has_guid = attribute(head, " guid=", guid, guid_size);
        int has_model = attribute(head, " modelIdentifier=", model, model_size);
        return has_guid && has_model;
    }
}
