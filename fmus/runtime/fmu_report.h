/* Pure-C helpers shared by the railcosim FMU loader and runtime (no Python
 * symbols): the one-line stderr report of an instance's first error and the
 * FMU's identity read from its modelDescription.xml (docs/interfaces.md,
 * "What a host needs" and "Errors"). */
#ifndef RAILCOSIM_FMU_REPORT_H
#define RAILCOSIM_FMU_REPORT_H

#include <stddef.h>

/* "FMU error: <model> (instance '<instance>') in <function>: <cause>" on stderr,
 * unless RAILCOSIM_FMU_STDERR=0 (a host that reports the FMI log itself, such as
 * railcosim's master). A leading "<instance>: " of ``cause`` is not repeated. */
void fmu_report_stderr(const char *model, const char *instance, const char *function,
                       const char *cause);

/* The GUID and model identifier of the FMU whose resources folder is ``resources``,
 * from modelDescription.xml beside it. Returns 1, or 0 if the file is
 * missing or lacks them (``guid``/``model`` then empty). */
int fmu_read_identity(const char *resources, char *guid, size_t guid_size, char *model,
                      size_t model_size);

#endif
