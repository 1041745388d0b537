"""Exchange formats: a scenario's system written for other tools (SSP 1.0, a container FMU)."""
