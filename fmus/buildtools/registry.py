"""The FMUs railcosim builds: one entry per FMU folder under ``fmus/``.

The build (``railcosim.fmus.buildtools.fmu_build``) packs, for each entry, the folder
``fmus/<package>/`` (without its ``preprocessing/``) and ``fmus/common/`` into the
FMU's resources as the package ``railcosim_<identifier>_<digest>`` (so module names
are unique across FMUs loaded in one process), writes a one-line pythonfmu script
that exposes ``slave_class``, and then rewrites the modelDescription from the
slave's variable table.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FmuSpec:
    """How to build one FMU.

    identifier : modelIdentifier and file stem (``Track`` -> ``Track.fmu``)
    package : folder under ``fmus/``
    slave_module, slave_class : the pythonfmu slave inside the package
    description : one line for the modelDescription
    default_step : DefaultExperiment stepSize [s]
    prebuild : optional ``module:function`` inside the package (``preprocessing.prebuild:
        prebuild``), imported from the source tree and called as
        ``function(stage_package_dir: pathlib.Path)`` before packing, to generate
        data (e.g. contact-geometry tables) into the staged copy of the package.
    """

    identifier: str
    package: str
    slave_module: str
    slave_class: str
    description: str
    default_step: float = 5.0e-4
    prebuild: str | None = None


FMUS: tuple[FmuSpec, ...] = (
    FmuSpec(
        identifier="Track",
        package="track",
        slave_module="slave",
        slave_class="TrackSlave",
        description="Smooth curved track (tangent, faired spirals, curve) with laterally "
        "flexible rails: one massless spring-damper per wheel",
    ),
    FmuSpec(
        identifier="TrackIrregular",
        package="track",
        slave_module="irregular_slave",
        slave_class="TrackIrregularSlave",
        description="Track.fmu with lateral alignment and gauge irregularities, generated "
        "from the FRA track-class PSDs (seeded) or read from a measured-geometry CSV",
    ),
    FmuSpec(
        identifier="WheelRail",
        package="wheelrail",
        slave_module="slave",
        slave_class="WheelRailSlave",
        description="Wheel/rail contact from profile geometry tables: Hertz, Kalker creep "
        "with cubic saturation, two-point tread+flange contact logic, wear indices",
        prebuild="preprocessing.prebuild:prebuild",
    ),
    FmuSpec(
        identifier="Vehicle",
        package="vehicle",
        slave_module="slave",
        slave_class="VehicleSlave",
        description="Four-axle transit car: carbody, two trucks, four wheelsets with spin; "
        "conventional, self-steered and forced-steered trucks",
    ),
)


def spec(identifier: str) -> FmuSpec:
    """The entry for ``identifier``; ValueError naming the valid ones otherwise."""
    for s in FMUS:
        if s.identifier == identifier:
            return s
    raise ValueError(
        f"unknown FMU {identifier!r}; allowed: {', '.join(s.identifier for s in FMUS)}"
    )
