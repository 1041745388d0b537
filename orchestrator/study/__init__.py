"""From scenario files to results: scenarios, the run of one, sweeps and batches, the
paper's reproduction, SSP packages, linear and nonlinear stability (docs/orchestrator.md)."""
