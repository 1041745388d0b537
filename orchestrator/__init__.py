"""railcosim: the orchestrator (docs/orchestrator.md, "Layout").

Sub-packages: ``engine`` (the co-simulation master), ``engines`` (reference
solver, libcosim, container FMU), ``study`` (scenarios, runs, sweeps, reproduce,
SSP, stability), ``report`` (result files, scoring, the report), ``cli``. The
flat module paths of 0.1.0 still import, with a warning (:mod:`.moved`).
"""

from . import moved

moved.install()
