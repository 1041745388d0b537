"""The scenario files, installed with railcosim as package data (``railcosim.scenarios``).

``paper/``: every run of the paper; ``variants/``: examples of changing a vehicle
parameter set and the track. ``orchestrator/study/locations.py`` finds them.
"""
