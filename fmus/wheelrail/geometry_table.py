"""Contact-geometry table: container, CSV file format, run-time interpolation (model.md §2.2).

Numpy + standard library only (bundled into WheelRail.fmu); the run-time lookup
(:func:`table_interval`, :func:`hermite_power`) is ``common/jit.py``'s
``jitable``, shared by the numpy path and the compiled kernel. The table is built
by ``preprocessing.geometry.build_table`` (never packed; this module does not
import it: the FMU only loads tables) and stored as a plain CSV
(a header row, then one row per lateral wheelset shift ``y_m``; readable by
``pandas.read_csv`` and spreadsheets as it is) with its metadata (setup and
placement, onsets, jumps, conicities) in a JSON file beside it, the CSV's name
with ``.json`` (:func:`meta_path`). Columns (SI; ``left`` = wheel on the
``+y`` side; contact positions in each profile's own coordinate, field side
positive):

``y_m, roll_rad, z_m`` and, for ``S`` in ``left, right``:
``S_n_contacts`` (1 or 2), ``S_carrying`` (which point carries the load in rigid
contact: 1 or 2), and for ``P`` in ``S`` (main, tread-side point) and ``S2``
(second, flange-side point, NaN when absent): ``P_contact_angle_rad``,
``P_rolling_radius_m``, ``P_rail_contact_y_m``, ``P_wheel_contact_y_m``,
``P_arm_m`` (lateral distance from the wheelset centre), ``P_rail_curv_1pm``,
``P_wheel_curv_1pm`` (profile curvatures, convex positive), ``P_gap_m``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..common.jit import jitable
from ..common.profiles import PROFILES
from .hertz import effective_modulus, hertz_shape
from .kalker import kalker_coefficients, pchip_slopes

SIDES = ("left", "right")
POINT_FIELDS = ("contact_angle_rad", "rolling_radius_m", "rail_contact_y_m",
                "wheel_contact_y_m", "arm_m", "rail_curv_1pm", "wheel_curv_1pm", "gap_m")


DATA_DIR = Path(__file__).resolve().parent / "data"
#: built-in profile pairs (tables generated at FMU build time into ``data/``)
BUILTIN_PAIRS = PROFILES


class TableError(ValueError):
    """A contact table that cannot be used (names the file and line or the column)."""


def load_table(profile_pair: str = "new_aar", table_file: str = "",
               data_dir: Path = DATA_DIR) -> ContactTable:
    """The contact table: ``table_file``, or a built-in pair from ``data_dir``.

    Only loads: the built-in tables are written into the FMU's ``data/`` by the
    build (``preprocessing/prebuild.py``); a source checkout has none (they are
    generated, not committed), so there a caller passes ``table_file``, as the
    in-process reference solver does with its cached copy of the built-in pair.
    """
    if table_file:
        p = Path(table_file)
        if not p.is_file():
            raise TableError(f"table_file = {table_file!r}: no such file")
        return ContactTable.read_csv(p)
    if profile_pair not in BUILTIN_PAIRS:
        raise TableError(f"profile_pair = {profile_pair!r}; allowed: "
                         f"{', '.join(BUILTIN_PAIRS)} (or set table_file)")
    p = Path(data_dir) / f"{profile_pair}.csv"
    if not p.is_file():
        raise TableError(
            f"profile_pair = {profile_pair!r}: its table {p} is missing (the FMU build writes "
            "the built-in tables into the FMU; outside a built FMU set table_file to a table "
            f"written by `railcosim contact-table --wheel {profile_pair} --rail worn_rail`)")
    return ContactTable.read_csv(p)


def columns() -> list[str]:
    """All CSV column names in order."""
    cols = ["y_m", "roll_rad", "z_m"]
    for s in SIDES:
        cols += [f"{s}_n_contacts", f"{s}_carrying"]
        for p in (s, f"{s}2"):
            cols += [f"{p}_{f}" for f in POINT_FIELDS]
    return cols


@dataclass
class ContactTable:
    """Rigid-profile contact geometry versus lateral wheelset shift.

    ``data`` maps column name -> 1-D array (rows sorted by ``y_m``); ``meta`` holds
    the setup (profiles, gauge, radii), the two-point ``onsets`` per side (or
    ``None``), the tread and equivalent conicities and the flange clearance.
    """

    data: dict[str, np.ndarray]
    meta: dict = field(default_factory=dict)

    @property
    def y(self) -> np.ndarray:
        return self.data["y_m"]

    def write_csv(self, path: str | Path) -> None:
        """Write the CSV and its metadata JSON (:func:`meta_path`); the CSV appears last.

        Both go to a temporary name first and are renamed into place, the CSV after
        the JSON, so a reader that finds the CSV finds its metadata.
        """
        path = Path(path)
        mpath = meta_path(path)
        if mpath == path:
            raise TableError(f"{path}: a table CSV may not end in .json (its metadata file "
                             "takes the name with .json); use e.g. .csv")
        cols = columns()
        arr = np.column_stack([self.data[c] for c in cols])
        tmp = mpath.with_name(mpath.name + ".part")
        tmp.write_text(json.dumps(self.meta, sort_keys=True, indent=1) + "\n")
        tmp.replace(mpath)
        tmp = path.with_name(path.name + ".part")
        with tmp.open("w") as fh:
            fh.write(",".join(cols) + "\n")
            for row in arr:
                fh.write(",".join("nan" if not np.isfinite(v) else repr(float(v))
                                  for v in row) + "\n")
        tmp.replace(path)

    @classmethod
    def read_csv(cls, path: str | Path) -> ContactTable:
        """Read a table written by :meth:`write_csv` (also the older form with a
        ``# meta: {json}`` comment line in the CSV)."""
        path = Path(path)
        try:
            lines = path.read_text().splitlines()
        except OSError as exc:
            raise TableError(f"{path}: cannot read contact table ({exc})") from exc
        meta: dict | None = None
        header: list[str] | None = None
        rows: list[list[float]] = []
        for no, line in enumerate(lines, start=1):
            if line.startswith("#"):
                if line.startswith("# meta: "):
                    try:
                        meta = json.loads(line[len("# meta: "):])
                    except json.JSONDecodeError as exc:
                        raise TableError(f"{path}, line {no}: bad meta JSON ({exc})") from exc
                continue
            if not line.strip():
                continue
            if header is None:
                header = [c.strip() for c in line.split(",")]
                missing = [c for c in columns() if c not in header]
                if missing:
                    raise TableError(f"{path}, line {no}: missing columns {missing[:5]}...")
                continue
            try:
                vals = [float(v) for v in line.split(",")]
            except ValueError as exc:
                raise TableError(f"{path}, line {no}: non-numeric value ({exc})") from exc
            if len(vals) != len(header):
                raise TableError(f"{path}, line {no}: {len(vals)} values, "
                                 f"header has {len(header)}")
            rows.append(vals)
        if header is None or len(rows) < 4:
            raise TableError(f"{path}: need a header and >= 4 rows")
        if meta is None:
            meta = _read_meta(path)
        arr = np.asarray(rows)
        data = {c: arr[:, header.index(c)] for c in columns()}
        y = data["y_m"]
        bad = np.nonzero(np.diff(y) <= 0)[0]
        if bad.size:
            raise TableError(f"{path}: y_m not strictly increasing at data row {bad[0] + 2}")
        return cls(data, meta)


def meta_path(csv_path: str | Path) -> Path:
    """The metadata JSON of a table CSV: same folder and stem, suffix ``.json``."""
    return Path(csv_path).with_suffix(".json")


def _read_meta(csv_path: Path) -> dict:
    mpath = meta_path(csv_path)
    try:
        meta = json.loads(mpath.read_text())
    except FileNotFoundError as exc:
        raise TableError(
            f"{csv_path}: its metadata {mpath.name} (onsets, placement; written beside the "
            "CSV by `railcosim contact-table`) is missing; keep the two files together"
        ) from exc
    except (OSError, json.JSONDecodeError) as exc:
        raise TableError(f"{mpath}: cannot read the table metadata ({exc})") from exc
    if not isinstance(meta, dict):
        raise TableError(f"{mpath}: table metadata must be a JSON object")
    return meta


# ---------------------------------------------------------------------- run time
@dataclass(frozen=True)
class Materials:
    """Material constants (steel on steel by default).

    young [Pa], poisson [-] (0..0.5), shear [Pa] (G_m of model.md §2.3);
    min_ratio_b: lower bound of B/A (conformal contacts), documented in model.md §2.3.
    """

    young: float = 2.1e11
    poisson: float = 0.28
    shear: float = 8.2e10
    min_ratio_b: float = 0.01


def patch_coefficients(r, delta, rail_curv, wheel_curv, mat: Materials) -> dict[str, np.ndarray]:
    """Hertz shape and Kalker coefficients per unit load power (model.md C-10..C-16).

    Returns arrays ``ca, cb`` (semi-axes per N^(1/3)), ``k11, k22`` (f per N^(2/3)),
    ``k23`` (f23 per N), ``k33`` (f33 per N^(4/3)), and ``clipped``.
    """
    A = 0.5 * np.cos(delta) / r
    B = 0.5 * (np.asarray(rail_curv) + np.asarray(wheel_curv))
    B = np.maximum(B, mat.min_ratio_b * A)
    ca, cb = hertz_shape(A, B, effective_modulus(mat.young, mat.poisson))
    c11, c22, c23, c33, clipped = kalker_coefficients(ca / cb, mat.poisson)
    ab = ca * cb
    g = mat.shear
    return dict(ca=ca, cb=cb, k11=g * ab * c11, k22=g * ab * c22,
                k23=g * ab ** 1.5 * c23, k33=g * ab ** 2 * c33,
                clipped=clipped.astype(float))


#: per-patch quantities the run time interpolates (geometry + coefficients)
RUN_FIELDS = ("delta", "r", "arm", "ca", "cb", "k11", "k22", "k23", "k33")


@jitable
def table_interval(y, e):
    """``(i, t)``: the interval ``y[i] <= e < y[i+1]`` of the nodes ``y`` holding the
    excursion ``e`` clipped to the table (the last interval at its end), and
    ``t = (e - y[i]) / (y[i+1] - y[i])`` (C-9). Counting the interior nodes up to
    ``e`` gives ``i`` within ``0 .. len(y) - 2`` without clipping it."""
    xq = np.minimum(np.maximum(e, y[0]), y[-1])
    i = np.searchsorted(y[1:-1], xq, side="right")
    return i, (xq - y[i]) / (y[i + 1] - y[i])


@jitable
def outside_table(y, e):
    """The excursion ``e`` lies outside the table's nodes ``y`` (evaluated at the edge, C-9)."""
    return (e < y[0]) | (e > y[-1])


@jitable
def hermite_power(c0, c1, c2, c3, t):
    """An interval's Hermite cubic in power form ``c0 + t (c1 + t (c2 + t c3))`` (C-9)."""
    return c0 + t * (c1 + t * (c2 + t * c3))


@dataclass
class RuntimeTable:
    """A contact table prepared for fast vectorised evaluation (model.md §2.2, C-9).

    Per side: node arrays of the load-carrying point's quantities (``RUN_FIELDS``)
    with monotone Hermite slopes; the two-point data at the onset (tread and
    flange points) when the profile pair has one.
    """

    y: np.ndarray
    values: dict[str, np.ndarray]   # side -> (n_nodes, n_fields)
    slopes: dict[str, np.ndarray]
    onset_y: dict[str, float | None]
    onset: dict[str, dict[str, np.ndarray] | None]  # side -> field -> array([tread, flange])
    y_range: tuple[float, float]
    max_angle: dict[str, float]
    meta: dict

    @classmethod
    def from_table(cls, table: ContactTable, mat: Materials | None = None) -> RuntimeTable:
        mat = mat or Materials()
        d = table.data
        y = d["y_m"]
        values, slopes, onset_y, onset, max_angle = {}, {}, {}, {}, {}
        for s in SIDES:
            carry2 = d[f"{s}_carrying"] == 2

            def pick(f: str, s: str = s, carry2: np.ndarray = carry2) -> np.ndarray:
                return np.where(carry2, d[f"{s}2_{f}"], d[f"{s}_{f}"])

            delta, r = pick("contact_angle_rad"), pick("rolling_radius_m")
            coef = patch_coefficients(r, delta, pick("rail_curv_1pm"), pick("wheel_curv_1pm"),
                                      mat)
            cols = dict(delta=delta, r=r, arm=pick("arm_m"), **coef)
            vals = np.column_stack([cols[f] for f in RUN_FIELDS])
            if not np.all(np.isfinite(vals)):
                k = int(np.nonzero(~np.all(np.isfinite(vals), axis=1))[0][0])
                raise TableError(f"contact table: non-finite {s} contact data at y = {y[k]!r} m")
            values[s] = vals
            slopes[s] = pchip_slopes(y, vals)
            max_angle[s] = float(np.max(delta))
            ons = (table.meta.get("onsets") or {}).get(s)
            if ons:
                yo = float(ons["y_m"])
                k = int(np.argmin(np.abs(y - yo)))
                if abs(y[k] - yo) > 1e-12:
                    raise TableError(f"contact table: no row at the {s} onset y = {yo!r} m")
                f1 = {f: d[f"{s}_{f}"][k] for f in POINT_FIELDS}
                f2 = {f: d[f"{s}2_{f}"][k] for f in POINT_FIELDS}
                dd = np.array([f1["contact_angle_rad"], f2["contact_angle_rad"]])
                rr = np.array([f1["rolling_radius_m"], f2["rolling_radius_m"]])
                cf = patch_coefficients(rr, dd, np.array([f1["rail_curv_1pm"],
                                                          f2["rail_curv_1pm"]]),
                                        np.array([f1["wheel_curv_1pm"], f2["wheel_curv_1pm"]]),
                                        mat)
                onset[s] = dict(delta=dd, r=rr,
                                arm=np.array([f1["arm_m"], f2["arm_m"]]), **cf)
                onset_y[s] = yo
            else:
                onset[s] = None
                onset_y[s] = None
        rt = cls(y=y, values=values, slopes=slopes, onset_y=onset_y, onset=onset,
                 y_range=(float(y[0]), float(y[-1])), max_angle=max_angle,
                 meta=table.meta)
        rt._prepare()
        return rt

    def _prepare(self) -> None:
        """Side-stacked arrays for :meth:`evaluate_both`, the onset points and excursions."""
        self.vals2 = np.stack([self.values["left"], self.values["right"]], axis=1)
        self.slopes2 = np.stack([self.slopes["left"], self.slopes["right"]], axis=1)
        k0 = int(np.argmin(np.abs(self.y)))
        on_t = np.empty((len(RUN_FIELDS), 2))
        on_f = np.empty((len(RUN_FIELDS), 2))
        for j, s in enumerate(SIDES):
            on = self.onset[s]
            for k, f in enumerate(RUN_FIELDS):
                # sides without a two-point onset never use these: centred values as filler
                on_t[k, j] = on[f][0] if on else self.values[s][k0, k]
                on_f[k, j] = on[f][1] if on else self.values[s][k0, k]
        self.on_tread, self.on_flange = on_t, on_f
        self._cols = np.arange(2)[:, None]
        # (C-9) per interval, the Hermite cubic in t = (y - y_j)/h_j as power
        # coefficients c0 + t (c1 + t (c2 + t c3)), stacked (interval, side, field, 4)
        h = np.diff(self.y)[:, None, None]
        y0, y1 = self.vals2[:-1], self.vals2[1:]
        m0, m1 = h * self.slopes2[:-1], h * self.slopes2[1:]
        self.coef = np.stack([y0, m0, 3.0 * (y1 - y0) - 2.0 * m0 - m1,
                              2.0 * (y0 - y1) + m0 + m1], axis=-1)
        # the two-point onset excursion per side (C-33): +inf / -inf where there is none
        # (the entry test never passes), and the same with 0 there (where it is an offset)
        yL, yR = self.onset_y["left"], self.onset_y["right"]
        self.has_onset = np.array([yL is not None, yR is not None])
        self.yfc = np.array([yL if yL is not None else np.inf,
                             yR if yR is not None else -np.inf])
        self.yfc0 = np.where(self.has_onset, self.yfc, 0.0)

    def evaluate_both(self, e: np.ndarray) -> np.ndarray:
        """Load-carrying point quantities, array ``(field, side, n)``, at ``e`` ``(side, n)``.

        Monotone cubic Hermite interpolation (C-9), clipped to the table range.
        """
        i, t = table_interval(self.y, e)
        c = self.coef[i, self._cols]                                    # (side, n, field, 4)
        out = hermite_power(c[..., 0], c[..., 1], c[..., 2], c[..., 3], t[..., None])
        return np.moveaxis(out, -1, 0)
