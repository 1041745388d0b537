"""The grid of a sweep and the identity of a run: keys, values, run ids, input digests.

:func:`build_grid` turns ``--vary key=v1,v2`` options into
:class:`~railcosim.orchestrator.study.sweep.RunTask` s,
validating every key and value (unknown key with the nearest valid one, empty range,
repeated value, value rejected by the scenario schema) before anything runs. A task's
:func:`run_id` and :func:`inputs_digest` are what a batch
(:mod:`~railcosim.orchestrator.study.sweep`) resumes by.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..cosim.system import DEFAULT_FMU_FILES
from ..errors import ScenarioError, SweepError
from .locations import default_fmu_dir
from .scenario import load_scenario
from .scenario_schema import SCHEMA
from .sweep import RunTask

#: Shorthands accepted by ``--vary`` besides ``section.key`` and unique bare keys.
KEY_ALIASES = {
    "spiral_length": "track.spiral",
    "exit_spiral_length": "track.exit_spiral",
    "tangent_length": "track.tangent",
    "curvature": "track.degrees",
    "curve_degrees": "track.degrees",
    "curve_radius": "track.radius",
    "mu": "contact.friction",
}


def valid_keys() -> list[str]:
    """Every ``section.key`` a scenario accepts (the ``--set`` keys)."""
    return [f"{s}.{k}" for s, keys in SCHEMA.items() for k in keys]


def resolve_key(key: str) -> tuple[str | None, str | None]:
    """``(dotted key, None)`` or ``(None, problem with the nearest valid key)``."""
    key = key.strip()
    keys = valid_keys()
    if key in keys:
        return key, None
    if key in KEY_ALIASES:
        return KEY_ALIASES[key], None
    if re.fullmatch(r"fmu\.(track|wheelrail|vehicle)\.parameters\.[A-Za-z_][\w\[\]]*", key):
        return key, None  # an FMU parameter: its value is checked by the FMU at setup
    bare = [k for k in keys if k.split(".", 1)[1] == key]
    if len(bare) == 1:
        return bare[0], None
    if not key:
        return None, "empty key"
    candidates = keys + list(KEY_ALIASES)
    near = difflib.get_close_matches(key, candidates, n=1, cutoff=0.5)
    if not near:
        near = difflib.get_close_matches(key, [k.split(".", 1)[1] for k in keys], n=1,
                                         cutoff=0.5)
        near = [next(k for k in keys if k.endswith("." + near[0]))] if near else []
    hint = f"; did you mean {near[0]!r}?" if near else ""
    return None, (f"unknown key {key!r}{hint} (valid: section.key as for --set, e.g. "
                  f"track.spiral, vehicle.speed, contact.friction; "
                  f"or fmu.<role>.parameters.<name>)")


def parse_vary(items: Sequence[str]) -> list[tuple[str, list[str]]]:
    """``["track.spiral=25ft,50ft"]`` -> ``[("track.spiral", ["25ft", "50ft"])]``.

    Raises :class:`SweepError` listing every problem (missing ``=``, unknown key,
    empty range or value, repeated value or key).
    """
    problems: list[str] = []
    out: list[tuple[str, list[str]]] = []
    seen: dict[str, str] = {}
    if not items:
        raise SweepError("no --vary given: a sweep needs at least one --vary key=v1,v2,...")
    for item in items:
        if "=" not in item:
            problems.append(f"--vary {item!r}: expected key=v1,v2,... "
                            "(e.g. --vary track.spiral=25ft,50ft)")
            continue
        key, err = resolve_key(item.split("=", 1)[0])
        if err:
            problems.append(f"--vary {item!r}: {err}")
            continue
        values, err = axis_values(item, key, seen)
        if err:
            problems.append(err)
            continue
        out.append((key, values))
    if problems:
        raise SweepError(f"{len(problems)} problem(s) in the sweep definition:\n  - "
                         + "\n  - ".join(problems))
    return out


def axis_values(item: str, key: str, seen: dict[str, str]) -> tuple[list[str], str | None]:
    """The values of ``--vary key=v1,v2,...`` or ``([], problem)``: an empty range or
    value, a range ``a..b`` instead of a list, a repeated value, a ``key`` already in
    ``seen`` (resolved key -> its item; the item is added)."""
    raw_key, text = item.split("=", 1)
    values = [v.strip() for v in text.split(",")]
    if not any(values):
        return [], (f"--vary {item!r}: empty range (give at least one value, "
                    f"e.g. {raw_key.strip()}=v1,v2)")
    if not all(values):
        return [], f"--vary {item!r}: empty value in the list {text!r}"
    ranged = [v for v in values if ".." in v]
    if ranged:
        return [], (f"--vary {item!r}: {ranged[0]!r} is not a value (a sweep takes "
                    f"a list, not a range): list the values, e.g. "
                    f"{raw_key.strip()}=50ft,100ft,150ft")
    dup = sorted({v for v in values if values.count(v) > 1})
    if dup:
        return [], f"--vary {item!r}: repeated value(s) {', '.join(dup)}"
    if key in seen:
        return [], f"--vary {item!r}: key {key} already varied by --vary {seen[key]!r}"
    seen[key] = item
    return values, None


def _slug(text: str) -> str:
    s = re.sub(r"[^A-Za-z0-9.+-]+", "", text.replace(" ", ""))
    return s[:24] or "v"


def run_id(params: Mapping[str, str]) -> str:
    """Deterministic, readable id of a parameter point: ``spiral=25ft-1a2b3c4d``."""
    canon = json.dumps(sorted(params.items()), separators=(",", ":"))
    digest = hashlib.sha1(canon.encode("utf-8")).hexdigest()[:8]
    readable = "_".join(f"{k.rsplit('.', 1)[-1]}={_slug(v)}" for k, v in params.items())
    return f"{readable[:80]}-{digest}" if readable else digest


def inputs_digest(scenario_path: Path | str, overrides: Mapping[str, str]) -> str:
    """SHA-1 over what a run depends on: scenario file, overrides, the FMU files it uses.

    A kept result whose digest differs (scenario edited, FMUs rebuilt) is run again.
    """
    h = hashlib.sha1()
    path = Path(scenario_path)
    h.update(path.read_bytes())
    h.update(json.dumps(sorted(overrides.items())).encode("utf-8"))
    sc = load_scenario(path, dict(overrides))
    base = default_fmu_dir()
    for role in sorted(DEFAULT_FMU_FILES):
        fmu = Path(sc.fmu_paths.get(role, base / DEFAULT_FMU_FILES[role]))
        h.update(role.encode("utf-8"))
        try:
            h.update(hashlib.sha1(fmu.read_bytes()).digest())
        except OSError:
            h.update(b"missing")
    return h.hexdigest()


def build_grid(scenario: Path | str, vary: Sequence[str], out_dir: Path | str,
               sets: Mapping[str, str] | None = None) -> list[RunTask]:
    """The tasks of a grid sweep, every key and value validated first.

    Each value is checked alone against the scenario (so the message names the
    ``--vary`` item), then every grid point is loaded; all problems are raised
    together as one :class:`SweepError` before anything runs.
    """
    path = Path(scenario).resolve()
    sets = dict(sets or {})
    try:
        load_scenario(path, sets)
    except ScenarioError as exc:
        raise SweepError(f"the base scenario does not load: {exc}") from exc
    axes = parse_vary(vary)
    problems: list[str] = []
    for key, values in axes:
        for v in values:
            try:
                load_scenario(path, {**sets, key: v})
            except ScenarioError as exc:
                lines = [ln.strip(" -") for ln in str(exc).splitlines()[1:]] or [str(exc)]
                problems.extend(f"--vary {key}={v}: {ln}" for ln in lines)
    if problems:
        raise SweepError(f"{len(problems)} problem(s) in the sweep values (nothing was run):"
                         "\n  - " + "\n  - ".join(problems))
    tasks = []
    keys = [k for k, _ in axes]
    for combo in itertools.product(*(vals for _, vals in axes)):
        params = dict(zip(keys, combo, strict=True))
        try:
            load_scenario(path, {**sets, **params})
        except ScenarioError as exc:
            problems.append(f"grid point {params}: {exc}")
            continue
        rid = run_id(params)
        overrides = {**sets, **params}
        tasks.append(RunTask(run_id=rid, scenario_path=str(path),
                             out_dir=str(Path(out_dir).resolve() / "runs" / rid),
                             overrides=tuple(overrides.items()),
                             params=tuple(params.items()),
                             inputs_digest=inputs_digest(path, overrides)))
    if problems:
        raise SweepError(f"{len(problems)} grid point(s) are invalid (nothing was run):\n  - "
                         + "\n  - ".join(problems))
    return tasks
