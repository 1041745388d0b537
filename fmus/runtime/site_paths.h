/* See site_paths.c. */
#ifndef RAILCOSIM_SITE_PATHS_H
#define RAILCOSIM_SITE_PATHS_H

#include <stddef.h>

/* Put the recorded (or RAILCOSIM_PYTHONPATH's) site-packages on sys.path; takes the
 * GIL itself. Returns 1, or 0 with ``why`` written. */
int railcosim_add_site_packages(char *why, size_t size);

#endif
