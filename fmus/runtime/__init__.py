"""The railcosim FMU runtime: the FMI 2.0 library packed into each FMU (C sources
here, compiled by ``railcosim build``) and the per-user kernel cache the FMUs'
Python code uses (docs/interfaces.md, "What a host needs")."""
