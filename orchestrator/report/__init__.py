"""Results and the reproduction report: a run's files and summary, plots, the paper's
targets, scoring against them and the report document (docs/orchestrator.md, "Results")."""
