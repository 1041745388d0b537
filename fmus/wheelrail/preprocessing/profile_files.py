"""Profile files: SIMPACK and plain ``y z`` text readers, the writer (model.md §2.1).

In the profile coordinates of ``profiles`` (``y`` toward the field side, ``z`` the
rail's height or the wheel's radius increment). :func:`load_profile` gives a
built-in profile (``builtin_profiles``) by name or reads a file. Preprocessing only.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from .builtin_profiles import heumann_wheel, new_aar_wheel, worn_rail
from .profiles import Kind, Profile, ProfileError, single_valued

_KEY = re.compile(r"^\s*([A-Za-z][\w.]*)\s*=\s*([^!]*)")


def read_simpack(path: str | Path, max_slope_deg: float = 85.0) -> Profile:
    """Read a SIMPACK wheel (``.prw``) or rail (``.prr``) profile.

    Honours ``header.type`` (0 rail, 1 wheel), ``shift.y``/``shift.z``,
    ``rotate`` (about x), ``mirror.y``/``mirror.z``, ``inversion`` (point order)
    and ``units.len.f``/``units.ang.f`` (user units per SI unit). SIMPACK profile
    z points **down** (a wheel flange and the rail's underside have z > 0), so the
    surface height is ``-z_file`` for a rail and the radius increment ``+z_file``
    for a wheel. After mirroring, the flange (wheel) or gauge face (rail) must be
    at ``y < 0``: otherwise a :class:`ProfileError` names the file.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="latin-1").splitlines()
    except OSError as exc:
        raise ProfileError(f"{path}: cannot read profile ({exc})") from exc
    keys: dict[str, tuple[str, int]] = {}
    pts: list[tuple[float, float]] = []
    linenos: list[int] = []
    in_points = False
    section = ""
    for no, raw in enumerate(lines, start=1):
        s = raw.strip()
        if not s or s.startswith("!"):
            continue
        low = s.lower()
        if low.endswith(".begin") and not low.startswith("point."):
            section = low[: -len(".begin")]
            continue
        if low.endswith(".end") and not low.startswith("point."):
            section = ""
            continue
        if low.startswith("point.begin"):
            in_points = True
            continue
        if low.startswith("point.end"):
            in_points = False
            continue
        if in_points:
            fields = s.split("!")[0].replace(",", " ").split()
            if not fields:
                continue
            try:
                vals = [float(f) for f in fields]
            except ValueError as exc:
                raise ProfileError(f"{path}, line {no}: cannot parse point {s!r}") from exc
            if len(vals) < 2:
                raise ProfileError(f"{path}, line {no}: point needs y and z, got {s!r}")
            pts.append((vals[0], vals[1]))
            linenos.append(no)
            continue
        m = _KEY.match(s)
        if m:
            key = m.group(1).lower()
            if section == "header":
                key = "header." + key
            keys[key] = (m.group(2).strip().strip("'"), no)

    def num(key: str, default: float) -> float:
        if key not in keys:
            return default
        val, no = keys[key]
        try:
            return float(val)
        except ValueError as exc:
            raise ProfileError(f"{path}, line {no}: {key} = {val!r} is not a number") from exc

    if not pts:
        raise ProfileError(f"{path}: no profile points between point.begin and point.end")
    ptype = int(num("header.type", -1))
    if ptype not in (0, 1):
        line = keys.get("header.type", ("", 0))[1]
        raise ProfileError(
            f"{path}, line {line}: header type = {ptype}; allowed 0 (rail), 1 (wheel)")
    kind: Kind = "wheel" if ptype == 1 else "rail"
    flen = num("units.len.f", 1.0)
    fang = num("units.ang.f", 1.0)
    if flen <= 0 or fang <= 0:
        raise ProfileError(f"{path}: units.len.f = {flen}, units.ang.f = {fang}; allowed > 0")
    p = np.asarray(pts, dtype=float)
    if num("inversion", 0) == 1:
        p = p[::-1]
        linenos = linenos[::-1]
    if num("mirror.y", 0) == 1:
        p[:, 0] = -p[:, 0]
    if num("mirror.z", 0) == 1:
        p[:, 1] = -p[:, 1]
    p[:, 0] += num("shift.y", 0.0)
    p[:, 1] += num("shift.z", 0.0)
    rot = num("rotate", 0.0) / fang
    if rot:
        c, s_ = math.cos(rot), math.sin(rot)
        p = np.column_stack([c * p[:, 0] - s_ * p[:, 1], s_ * p[:, 0] + c * p[:, 1]])
    p = p / flen
    # lateral order must be monotone over the whole file (SIMPACK needs it too)
    dy = np.diff(p[:, 0])
    if not (np.all(dy > 0) or np.all(dy < 0)):
        sgn = np.sign(np.median(dy))
        k = int(np.nonzero(np.sign(dy) != sgn)[0][0]) + 1
        raise ProfileError(
            f"{path}, line {linenos[k]}: lateral coordinate not monotone "
            f"(y = {p[k, 0] * 1e3:.4f} mm after {p[k - 1, 0] * 1e3:.4f} mm)"
        )
    zz = p[:, 1] if kind == "wheel" else -p[:, 1]
    kept, _, _ = single_valued(np.column_stack([p[:, 0], zz]), max_slope_deg)
    prof = Profile(path.stem, kind, kept[:, 0], kept[:, 1], source=str(path))
    _check_orientation(prof, str(path))
    return prof


def _check_orientation(prof: Profile, where: str) -> None:
    """Flange (wheel) / gauge face (rail) must be on the y < 0 side."""
    if prof.kind == "wheel":
        k = int(np.argmax(prof.z))
        if prof.y[k] > 0.5 * (prof.y_min + prof.y_max):
            raise ProfileError(
                f"{where}: wheel flange (largest radius) at y = {prof.y[k] * 1e3:.1f} mm is on "
                "the field side; expected y < 0 (check mirror.y)"
            )
    else:
        k = int(np.argmax(prof.z))
        if not (prof.y_min < prof.y[k] < prof.y_max):
            raise ProfileError(f"{where}: rail head top at the profile end; not a rail head")


def read_xy(path: str | Path, kind: Kind, unit: str = "m") -> Profile:
    """Read plain two-column text ``y z`` in profile coordinates (see module doc).

    ``#`` starts a comment. A header line ``# unit: mm`` overrides ``unit``
    (``m`` or ``mm``).
    """
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise ProfileError(f"{path}: cannot read profile ({exc})") from exc
    pts, nos = [], []
    for no, raw in enumerate(lines, start=1):
        s = raw.strip()
        if s.startswith("#"):
            m = re.match(r"#\s*unit\s*[:=]\s*(\w+)", s)
            if m:
                unit = m.group(1)
            continue
        if not s:
            continue
        f = s.replace(",", " ").split()
        try:
            pts.append((float(f[0]), float(f[1])))
        except (ValueError, IndexError) as exc:
            raise ProfileError(f"{path}, line {no}: expected two numbers 'y z', got {s!r}") from exc
        nos.append(no)
    if unit not in ("m", "mm"):
        raise ProfileError(f"{path}: unit {unit!r}; allowed m, mm")
    p = np.asarray(pts, dtype=float) * (1e-3 if unit == "mm" else 1.0)
    if len(p) < 4:
        raise ProfileError(f"{path}: {len(p)} points; need >= 4")
    if p[-1, 0] < p[0, 0]:
        p, nos = p[::-1], nos[::-1]
    bad = np.nonzero(np.diff(p[:, 0]) <= 0)[0]
    if bad.size:
        k = int(bad[0]) + 1
        raise ProfileError(f"{path}, line {nos[k]}: lateral coordinate not strictly monotone")
    prof = Profile(path.stem, kind, p[:, 0], p[:, 1], source=str(path))
    _check_orientation(prof, str(path))
    return prof


def write_xy(profile: Profile, path: str | Path, step: float | None = None) -> None:
    """Write ``profile`` as plain two-column text (m), readable by :func:`read_xy`."""
    y, z = (profile.y, profile.z) if step is None else profile.resampled(step)
    head = (f"# railcosim {profile.kind} profile {profile.name}\n# source: {profile.source}\n"
            "# unit: m\n# y: lateral, field side positive; z: "
            + ("surface height" if profile.kind == "rail" else "rolling-radius increment"))
    np.savetxt(path, np.column_stack([y, z]), fmt="%.17g", header=head[2:], comments="# ")


def load_profile(spec: str, kind: Kind) -> Profile:
    """A built-in profile by name (``new_aar``, ``heumann``, ``worn_rail``) or a file."""
    builtins = {"wheel": {"new_aar": new_aar_wheel, "heumann": heumann_wheel},
                "rail": {"worn_rail": worn_rail}}[kind]
    if spec in builtins:
        return builtins[spec]()
    p = Path(spec)
    if not p.exists():
        raise ProfileError(
            f"{kind} profile {spec!r}: no such file and not a built-in "
            f"(built-ins: {', '.join(builtins)})"
        )
    if p.suffix.lower() in (".prw", ".prr"):
        prof = read_simpack(p)
        if prof.kind != kind:
            raise ProfileError(f"{p}: a {prof.kind} profile where a {kind} profile is needed")
        return prof
    return read_xy(p, kind)
