"""The co-simulation master and what it drives: transfer plan, execution, algorithm,
step policies, manipulators, observers, FMU instances, the system and its wiring
(docs/orchestrator.md, "One communication step")."""
