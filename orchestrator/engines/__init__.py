"""Other ways to run the same system: the in-process reference solver, libcosim's own
master, the whole system as one container FMU (docs/orchestrator.md, "Engines")."""
