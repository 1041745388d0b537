"""The engines, the ways to run a system over a scenario's run: one protocol
(:mod:`.base`), one registry (:mod:`.registry`): railcosim's master, the in-process
reference solver, libcosim's own master (docs/orchestrator.md, "Engines")."""
