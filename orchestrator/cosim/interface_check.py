"""Machine-readable role interfaces and the check of a loaded FMU against its role.

A role's interface is the list of rows it must provide: every row named by a
connection (outputs of the source role, inputs of the target role) plus the
rows the master and the results need (the ``wheelrail`` contact ``mode``, the
per-wheel lateral forces and contact work). Each :class:`RequiredRow` carries
name, causality, type, unit and minimum size; :func:`check_interface` compares
a modelDescription with it and raises one :class:`InterfaceError` naming every
missing or mismatched variable. ``docs/interfaces.md`` lists the same rows
(:func:`interface_table`).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from railcosim.fmus.buildtools.fmu_validate import archive_problem
from railcosim.fmus.common.stations import N_STATIONS, N_WHEELSETS

from ..errors import InterfaceError
from .connections import DEFAULT_CONNECTIONS, Connection
from .fmu_instance import Row

#: Unit and size of every coupling row (docs/model.md §0; SI).
ROW_INFO: Mapping[str, tuple[str, int]] = {
    "s_station": ("m", N_STATIONS),
    "kappa": ("1/m", N_STATIONS),
    "dkappa_ds": ("1/m2", N_STATIONS),
    "phi_se": ("rad", N_STATIONS),
    "dphi_se_ds": ("rad/m", N_STATIONS),
    "kappa_ws": ("1/m", N_WHEELSETS),
    "phi_se_ws": ("rad", N_WHEELSETS),
    "V": ("m/s", 1),
    "y_ws": ("m", N_WHEELSETS),
    "vy_ws": ("m/s", N_WHEELSETS),
    "psi_ws": ("rad", N_WHEELSETS),
    "dpsi_ws": ("rad/s", N_WHEELSETS),
    "omega_ws": ("rad/s", N_WHEELSETS),
    "Q_L": ("N", N_WHEELSETS),
    "Q_R": ("N", N_WHEELSETS),
    "k_rail_L": ("N/m", N_WHEELSETS),
    "k_rail_R": ("N/m", N_WHEELSETS),
    "c_rail_L": ("N.s/m", N_WHEELSETS),
    "c_rail_R": ("N.s/m", N_WHEELSETS),
    "Fy_ws": ("N", N_WHEELSETS),
    "Mz_ws": ("N.m", N_WHEELSETS),
    "Tspin_ws": ("N.m", N_WHEELSETS),
    "y_ws_eval": ("m", N_WHEELSETS),
    "vy_ws_eval": ("m/s", N_WHEELSETS),
    "dpsi_ws_eval": ("rad/s", N_WHEELSETS),
    "omega_ws_eval": ("rad/s", N_WHEELSETS),
    "y_irr_L": ("m", N_WHEELSETS),
    "y_irr_R": ("m", N_WHEELSETS),
    "v_irr_L": ("m/s", N_WHEELSETS),
    "v_irr_R": ("m/s", N_WHEELSETS),
    "dFy_dvy_ws": ("N.s/m", N_WHEELSETS),
    "dFy_dy_ws": ("N/m", N_WHEELSETS),
    "dMz_ddpsi_ws": ("N.m.s/rad", N_WHEELSETS),
    "dTspin_domega_ws": ("N.m.s/rad", N_WHEELSETS),
}


@dataclass(frozen=True)
class RequiredRow:
    """One row a role must provide."""

    name: str
    causality: str  # "input" | "output" | "parameter"
    type: str = "Real"
    unit: str | None = None  # None: not checked
    size: int = 1  # minimum number of elements
    why: str = ""


#: Rows required beyond the connections, per role (the master's and results' needs).
ROLE_EXTRAS: Mapping[str, tuple[RequiredRow, ...]] = {
    "wheelrail": (
        RequiredRow("mode", "output", "Integer", None, N_WHEELSETS,
                    "contact mode per wheelset (0 single-point, 1 two-point left, "
                    "2 two-point right); the master rejects steps across a change"),
    ),
    "vehicle": (),
    "track": (),
}


def role_interface(role: str, connections: Iterable[Connection] = DEFAULT_CONNECTIONS,
                   extras: Mapping[str, tuple[RequiredRow, ...]] = ROLE_EXTRAS,
                   include_optional: bool = False) -> list[RequiredRow]:
    """The rows ``role`` must provide, from the connections plus :data:`ROLE_EXTRAS`.

    Optional connections are not required of an FMU checked on its own. The master
    passes only the connections it makes (optional ones with a missing row dropped
    beforehand) with ``include_optional=True``, so the rows it does connect are
    checked for causality, type and unit too.
    """
    rows: dict[tuple[str, str], RequiredRow] = {}
    for c in connections:
        if getattr(c, "optional", False) and not include_optional:
            continue
        if c.source == role:
            unit, size = ROW_INFO.get(c.output, (None, 1))
            # a source row must have at least as many elements as the target uses
            tsize = ROW_INFO.get(c.input, (None, 1))[1]
            key = (c.output, "output")
            old = rows.get(key)
            size = max(tsize, old.size if old else 0)
            opt = " (optional: made when both FMUs have the rows)" if getattr(
                c, "optional", False) else ""
            rows[key] = RequiredRow(c.output, "output", "Real", unit, size,
                                    f"-> {c.target}.{c.input}{opt}")
        if c.target == role:
            unit, size = ROW_INFO.get(c.input, (None, 1))
            opt = " (optional)" if getattr(c, "optional", False) else ""
            rows[(c.input, "input")] = RequiredRow(c.input, "input", "Real", unit, size,
                                                   f"<- {c.source}.{c.output}{opt}")
    for extra in extras.get(role, ()):
        rows[(extra.name, extra.causality)] = extra
    return list(rows.values())


def fmu_file_problems(paths: Mapping[str, Path | str]) -> list[str]:
    """One line per role whose FMU file is missing or not a readable, undamaged FMU
    archive (``fmu_validate.archive_problem``), naming the role, the file and the cause;
    checked before any other check of the system, which would only blame the others."""
    problems = []
    for role, path in paths.items():
        if not Path(path).is_file():
            problems.append(f"{role}: FMU file {path} does not exist (run `railcosim build`, "
                            f"or set fmu.{role}.path)")
            continue
        problem = archive_problem(path)
        if problem is not None:
            problems.append(f"{role}: {problem}")
    return problems


def connections_made(connections: Iterable[Connection],
                     rows: Mapping[str, Mapping[str, Row]]) -> tuple[Connection, ...]:
    """The connections a master makes between the loaded FMUs (``rows``: role -> its
    rows): every required one, and an optional one only where both its FMUs loaded and
    have the rows. An FMU that failed to load has no rows to judge: an optional
    connection to it is dropped, not reported against the FMU at its other end."""
    return tuple(c for c in connections if not getattr(c, "optional", False)
                 or (c.source in rows and c.target in rows
                     and c.output in rows[c.source] and c.input in rows[c.target]))


def interface_problems(role: str, path: str, rows: Mapping[str, Row],
                       required: Iterable[RequiredRow]) -> list[str]:
    """Every mismatch between the FMU's rows and the role's required rows."""
    problems = []
    for req in required:
        got = rows.get(req.name)
        label = f"{role} ({path}): variable {req.name!r}"
        want = (f"{req.causality} {req.type}"
                + (f" [{req.unit}]" if req.unit else "")
                + (f" of size >= {req.size}" if req.size > 1 else ""))
        if got is None:
            problems.append(f"{label} missing; required: {want} ({req.why})")
            continue
        if got.causality != req.causality:
            problems.append(f"{label}: causality {got.causality!r}, required {req.causality!r}")
        if got.type != req.type:
            problems.append(f"{label}: type {got.type}, required {req.type}")
        if (req.unit is not None and req.type == "Real" == got.type
                and (got.unit or "") != req.unit):
            problems.append(f"{label}: unit {got.unit!r}, required {req.unit!r}")
        if len(got.vrs) < req.size:
            problems.append(f"{label}: {len(got.vrs)} element(s), required >= {req.size}")
    return problems


def check_interface(role: str, path: str, rows: Mapping[str, Row],
                    required: Iterable[RequiredRow]) -> None:
    """Raise one :class:`InterfaceError` listing every problem (none: return)."""
    problems = interface_problems(role, path, rows, required)
    if problems:
        raise InterfaceError(
            f"{role} FMU {path} does not provide the {role} interface "
            f"({len(problems)} problem(s)):\n  - " + "\n  - ".join(problems)
        )


def check_parameters(role: str, path: str, rows: Mapping[str, Row],
                     parameters: Iterable[str]) -> list[str]:
    """Problems with parameters the scenario wants to set on ``role``."""
    problems = []
    settable = sorted(n for n, r in rows.items() if r.causality in ("parameter", "input"))
    params = ", ".join(n for n in settable if rows[n].causality == "parameter")
    for name in parameters:
        if name not in rows or rows[name].causality not in ("parameter", "input"):
            near = difflib.get_close_matches(name, settable, n=1)
            problems.append(
                f"{role} ({path}): no parameter {name!r}"
                + (f"; did you mean {near[0]!r}?" if near else "")
                + f" (parameters: {params})"
            )
    return problems


def interface_table(connections: Iterable[Connection] = DEFAULT_CONNECTIONS) -> str:
    """The role interfaces as a Markdown table (for docs/interfaces.md)."""
    conns = tuple(connections)
    lines = ["| role | name | causality | type | unit | size | coupling |",
             "|---|---|---|---|---|---|---|"]
    for role in ("track", "wheelrail", "vehicle"):
        for r in role_interface(role, conns):
            lines.append(f"| {role} | `{r.name}` | {r.causality} | {r.type} | "
                         f"{r.unit or '-'} | {r.size} | {r.why} |")
    return "\n".join(lines) + "\n"
