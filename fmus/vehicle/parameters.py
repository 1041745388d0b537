"""Parameter table of Vehicle.fmu and the vehicle set-up built from its values (model.md §3).

:data:`PARAMETERS` gives each parameter's unit, default and allowed values (read
by the variable table, the scenario loader and :func:`vehicle_from_values`);
:func:`vehicle_from_values` is the pure function from parameter values to the
parameter set and run constants, used by the slave's ``configure`` and by the
in-process reference solver. The defaults are the study's runs (docs/model.md
§3.1): 45 ft/s, 420 ft*lbf of drive torque on every axle, the leading wheelset
at the start of the entry spiral (``common/operating_point.py``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..common.operating_point import SPEED, TANGENT_LENGTH
from ..common.parameters import Bounds, Param, ParameterError, check, plain
from ..common.profiles import PROFILES
from ..common.stations import N_STATIONS_PARAM, N_WHEELSETS_PARAM
from ..common.units import FT, LBF
from .band import band_step_limit
from .parameter_set import (
    TRUCK_DESIGNS,
    VehicleParameterError,
    VehicleParams,
    load_design,
    load_params,
    parse_override,
)

PARAMETERS: tuple[Param, ...] = (
    Param("truck_design", type="String", default=TRUCK_DESIGNS[0], choices=TRUCK_DESIGNS,
          description="'conventional', 'self_steered' or 'forced_steered' (model.md §3.1)"),
    Param("profile", type="String", default=PROFILES[0], choices=PROFILES,
          description="wheel profile of the built-in parameter set: 'new_aar' or 'heumann'"),
    Param("param_file", type="String", default="",
          description="TOML parameter set (model.md §3.1); empty: the built-in set for "
          "truck_design and profile"),
    Param("overrides", type="String", default="",
          description="individual overrides, 'key = value unit; ...' (e.g. "
          "'k_px = 1.2e5 lbf/ft')"),
    Param("allow_gain_override", type="Boolean", default=False,
          description="accept a steering gain G more than 1% away from b/l_s"),
    Param("speed", "m/s", SPEED, "constant forward speed; echoed as the output V",
          bounds=Bounds(0.0, 100.0)),
    Param("s0", "m", TANGENT_LENGTH, "along-track position of the leading wheelset at the "
          "start time (V-1); default: the start of Track.fmu's default entry spiral"),
    Param("axle_torque", "N.m", 420.0 * LBF * FT,
          "drive torque on every axle, positive accelerates the spin (V-18)",
          bounds=Bounds(-1.0e5, 1.0e5, low_open=False)),
    Param("h_sub", "s", 1.0e-4,
          "largest RK4 sub-step inside a communication step (V-22); also <= 2.785*I_Tz/c_o",
          bounds=Bounds(0.0)),
    Param("creep_f11_estimate", "N", 2.0e7,
          "upper estimate of the longitudinal creep coefficient per wheel, used to "
          "stabilise the spin-creep mode when dTspin_domega_ws is not connected (V-19b); "
          "0: hold the spin torque", bounds=Bounds(0.0, low_open=False)),
    N_WHEELSETS_PARAM,
    N_STATIONS_PARAM,
)


@dataclass(frozen=True)
class VehicleSetup:
    """What a run of the vehicle model needs from the FMU parameters (SI).

    ``spin_damping_estimate`` [N.m.s/rad]: the creep damping of each spin used when
    the contact gives no derivative, ``-2 f11 r_o² / V`` (V-19b).
    """

    params: VehicleParams
    speed: float
    s0: float
    axle_torque: float
    h_sub: float
    spin_damping_estimate: float


def vehicle_from_values(v: Mapping[str, Any]) -> VehicleSetup:
    """The vehicle set-up from Vehicle.fmu's parameter values (numbers, strings or 0-d
    arrays). Raises :class:`~..common.parameters.ParameterError` naming the parameter,
    the value and what is allowed (parameter-set problems included)."""
    check(PARAMETERS, v)

    def value(name: str) -> Any:
        return plain(v[name])

    speed, h_sub = float(value("speed")), float(value("h_sub"))
    design = str(value("truck_design"))
    file = str(value("param_file"))
    try:
        overrides = parse_override(str(value("overrides")))
        gain_ok = bool(value("allow_gain_override"))
        if file:
            params = load_params(file, overrides, allow_gain_override=gain_ok)
        else:
            params = load_design(design, str(value("profile")), overrides,
                                 allow_gain_override=gain_ok)
    except VehicleParameterError as exc:
        raise ParameterError(str(exc)) from exc
    if file and params.truck_design != design:
        raise ParameterError(
            f"param_file {file!r} is for truck_design = {params.truck_design!r}, "
            f"parameter truck_design = {design!r}; allowed: the same"
        )
    limit = band_step_limit(params)
    if h_sub > limit:
        raise ParameterError(
            f"h_sub = {h_sub!r} s; allowed: > 0 and <= {limit:.4g} s (RK4 stability in "
            "the yaw damper's viscous band, 2.785*I_Tz/c_o; model.md V-22)"
        )
    f11 = float(value("creep_f11_estimate"))
    return VehicleSetup(params=params, speed=speed, s0=float(value("s0")),
                        axle_torque=float(value("axle_torque")), h_sub=h_sub,
                        spin_damping_estimate=-2.0 * f11 * params.r_o**2 / speed)
