"""Lateral track irregularities: alignment and gauge along the track (model.md §1.3).

Pure numpy, no FMI. Two sources of the lateral displacement of each rail from its
nominal position (docs/model.md §0: ``+y`` to the left, a rail displacement is
positive toward ``+y``):

* :func:`read_geometry_csv`: a measured-geometry CSV (distance, alignment of the
  left rail, alignment of the right rail), checked line by line;
* :func:`psd_irregularity`: a seeded realisation of the US FRA track-class power
  spectral densities (Hamid, Rasmussen, Baluja & Yang, *Analytical descriptions of
  track geometry variations*, DOT/FRA/ORD-83/03.1, 1983; reproduced in Garg &
  Dukkipati, *Dynamics of Railway Vehicle Systems*, Academic Press, 1984, ch. 3):

      alignment   S_a(Ω) = k A_a Ω_c² / (Ω² (Ω² + Ω_c²))                (T-9)
      gauge       S_g(Ω) = 4 k A_v Ω_c² / ((Ω² + Ω_c²)(Ω² + Ω_s²))      (T-10)

  with ``Ω`` the spatial angular frequency [rad/m], ``k = 0.25``, and per class
  the coefficients of :data:`FRA_CLASSES`. The alignment is that of the track
  centreline, the gauge variation ``g`` widens the gauge when positive, and the
  rails move by ``y_L = a + g/2``, ``y_R = a − g/2`` (T-11).

Both give an :class:`Irregularity`: a vectorised, smooth function of the arc
length ``s`` returning both rails' displacements and their slopes ``d/ds``, with
a run-in window (zero up to ``run_in_length``, faired in over ``fade_length``;
T-13) so that a run starts on clean track.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .irregularity_terms import (
    alignment_gauge_rails,
    cosine_table,
    run_in_window,
    spline_value,
    windowed_rails,
)

#: The FRA PSDs' constant ``k`` (T-9, T-10).
K_FRA = 0.25
CM2 = 1.0e-4  #: m² per cm²

#: FRA track classes 1..6: (A_v, A_a) [cm²·rad/m], (Ω_s, Ω_c) [rad/m]
#: (Hamid et al. 1983; as tabulated in Garg & Dukkipati 1984). Class 6 is the best
#: track, class 1 the worst. A_v enters the gauge PSD (T-10), A_a the alignment (T-9).
FRA_CLASSES: dict[int, tuple[float, float, float, float]] = {
    1: (1.2107, 3.3634, 0.6046, 0.8245),
    2: (1.0181, 1.2107, 0.9308, 0.8245),
    3: (0.6816, 0.4128, 0.8520, 0.8245),
    4: (0.5376, 0.3027, 1.1312, 0.8245),
    5: (0.2095, 0.0762, 0.8209, 0.8245),
    6: (0.0339, 0.0339, 0.4380, 0.8245),
}

#: Columns of a measured-geometry CSV, in any order, with their allowed units.
CSV_COLUMNS = ("distance", "alignment_left", "alignment_right")
CSV_UNITS = {"m": 1.0, "mm": 1.0e-3}


class IrregularityError(ValueError):
    """A bad irregularity parameter or input file (the message names it)."""


# ---------------------------------------------------------------------- PSDs
def fra_coefficients(track_class: int) -> tuple[float, float, float, float]:
    """``(A_v, A_a, Ω_s, Ω_c)`` of an FRA class in SI: m²·rad/m and rad/m."""
    if track_class not in FRA_CLASSES:
        raise IrregularityError(
            f"track_class = {track_class!r}; allowed: an integer 1..6 (FRA track classes)"
        )
    a_v, a_a, om_s, om_c = FRA_CLASSES[track_class]
    return a_v * CM2, a_a * CM2, om_s, om_c


def _alignment_primitive(omega: np.ndarray, track_class: int) -> np.ndarray:
    # Ω_c²/(Ω²(Ω²+Ω_c²)) = 1/Ω² − 1/(Ω²+Ω_c²)
    _, a_a, _, om_c = fra_coefficients(track_class)
    return K_FRA * a_a * (-1.0 / omega - np.arctan(omega / om_c) / om_c)


def _gauge_primitive(omega: np.ndarray, track_class: int) -> np.ndarray:
    a_v, _, om_s, om_c = fra_coefficients(track_class)
    c = 4.0 * K_FRA * a_v * om_c**2
    if math.isclose(om_s, om_c):
        a = om_c
        return c * (omega / (2 * a**2 * (omega**2 + a**2)) + np.arctan(omega / a) / (2 * a**3))
    # 1/((Ω²+a²)(Ω²+b²)) = (1/(Ω²+a²) − 1/(Ω²+b²)) / (b² − a²)
    return c * (np.arctan(omega / om_c) / om_c - np.arctan(omega / om_s) / om_s) / (
        om_s**2 - om_c**2)


# ---------------------------------------------------------------------- run-in
@dataclass(frozen=True)
class RunIn:
    """Window ``w(s)``: 0 for ``s <= run_in_length``, faired up to 1 over ``fade_length`` (T-13).

    ``run_in_length`` is an arc length from ``s = 0`` here; the FMU adds the
    entry spiral's start when its ``run_in_origin`` is ``'spiral'``.

    The ramp is the spiral's faired ramp (T-4), so ``w`` and ``dw/ds`` are
    continuous; ``fade_length = 0`` makes ``w`` a step at ``run_in_length``.
    """

    run_in_length: float = 0.0
    fade_length: float = 10.0

    def __post_init__(self) -> None:
        for name in ("run_in_length", "fade_length"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise IrregularityError(f"{name} = {value!r} m; allowed: finite and >= 0")

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return run_in_window(np.asarray(s, dtype=float), self.run_in_length, self.fade_length)


# ---------------------------------------------------------------------- profiles
class CosineSum:
    """``a(s) = Σ A_k cos(Ω_k s + φ_k)`` and its slope at any ``s`` (T-12).

    For equally spaced ``Ω_k = Ω_0 + k ΔΩ`` (as generated) the sum is evaluated
    from a table: ``a(s) = Re(e^{iΩ_0 s} B(s))`` with ``B(s) = Σ c_k e^{ikΔΩ s}``,
    ``c_k = A_k e^{iφ_k}``, periodic in ``P = 2π/ΔΩ``; ``B`` and ``dB/ds`` are
    computed exactly at ``M`` nodes over one period by inverse FFT and
    interpolated by cubic Hermite polynomials, with at least 32 nodes per
    wavelength of the highest wavenumber in ``B`` (defaults: errors about 1e-7 of
    the RMS value and 3e-5 of the RMS slope). :meth:`exact` sums the cosines
    directly (the reference; cost proportional to ``len(s) × N``).
    """

    def __init__(self, omega: np.ndarray, amplitude: np.ndarray, phase: np.ndarray) -> None:
        self.omega = np.asarray(omega, dtype=float)
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.phase = np.asarray(phase, dtype=float)
        self._table: tuple | None = None
        d = np.diff(self.omega)
        if self.omega.size >= 2 and d[0] > 0 and np.allclose(d, d[0], rtol=1e-9, atol=0):
            self._table = self._tabulate(float(d[0]))

    def _tabulate(self, d_omega: float) -> tuple:
        n = self.omega.size
        period = 2 * math.pi / d_omega
        k_max = (n - 1) * d_omega  # highest wavenumber in B
        m = 1 << max(int(math.ceil(math.log2(max(32.0 * k_max * period / (2 * math.pi),
                                                      2.0 * n)))), 4)
        c = np.zeros(m, dtype=complex)
        c[:n] = self.amplitude * np.exp(1j * self.phase)
        k = np.arange(m) * d_omega
        b = np.fft.ifft(c) * m
        db = np.fft.ifft(c * 1j * k) * m
        b, db = np.append(b, b[0]), np.append(db, db[0])  # wrap the period
        return (self.omega[0], period, period / m, m, b, db)

    def exact(self, s: np.ndarray, chunk: int = 4096) -> tuple[np.ndarray, np.ndarray]:
        """Direct sum of the cosines and of their slopes (cost ∝ len(s) × N)."""
        s = np.asarray(s, dtype=float)
        flat = s.reshape(-1)
        value = np.empty_like(flat)
        slope = np.empty_like(flat)
        for i in range(0, flat.size, chunk):
            arg = np.multiply.outer(flat[i:i + chunk], self.omega) + self.phase
            value[i:i + chunk] = np.cos(arg) @ self.amplitude
            slope[i:i + chunk] = -(np.sin(arg) @ (self.amplitude * self.omega))
        return value.reshape(s.shape), slope.reshape(s.shape)

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self._table is None:
            return self.exact(s)
        return cosine_table(np.asarray(s, dtype=float), *self._table)

    @property
    def table(self) -> tuple | None:
        """``(omega0, period, ds, m, b, db)``: the arguments of :func:`cosine_table` after
        ``s`` (None: not equally spaced, summed directly)."""
        return self._table


class CubicSpline:
    """Natural cubic spline through ``(x_i, y_i)`` (C², vectorised evaluation).

    Outside ``[x_0, x_n]`` the end values are held (slope 0), so a station beyond
    the data sees the last measured displacement, not an extrapolation.
    """

    def __init__(self, x: np.ndarray, y: np.ndarray) -> None:
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        n = x.size
        h = np.diff(x)
        m = np.zeros(n)  # second derivatives; natural ends m_0 = m_n = 0
        if n > 2:
            # tridiagonal system for m_1..m_{n-2}: Thomas algorithm
            diag = 2.0 * (h[:-1] + h[1:])
            rhs = 6.0 * (np.diff(y[1:]) / h[1:] - np.diff(y[:-1]) / h[:-1])
            off = h[1:-1]
            c = np.zeros(n - 2)
            d = np.zeros(n - 2)
            c_prev, d_prev = 0.0, 0.0
            for i in range(n - 2):
                lower = off[i - 1] if i > 0 else 0.0
                denom = diag[i] - lower * c_prev
                c_prev = (off[i] / denom) if i < n - 3 else 0.0
                d_prev = (rhs[i] - lower * d_prev) / denom
                c[i], d[i] = c_prev, d_prev
            for i in range(n - 3, -1, -1):
                m[i + 1] = d[i] - (c[i] * m[i + 2] if i < n - 3 else 0.0)
        self.x, self.y, self.h, self.m = x, y, h, m

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return spline_value(np.asarray(s, dtype=float), self.x, self.y, self.h, self.m)


class Irregularity:
    """Lateral displacement of both rails from their nominal position at ``s``.

    ``profile`` is a callable ``s -> (y_L, y_R, dy_L/ds, dy_R/ds)`` (unwindowed);
    the result is multiplied by the run-in window and by ``scale`` (T-13, T-14).
    """

    def __init__(self, profile, run_in: RunIn, scale: float = 1.0, source: str = "") -> None:
        if not math.isfinite(scale):
            raise IrregularityError(f"irregularity_scale = {scale!r}; allowed: a finite number")
        self.profile, self.run_in, self.scale, self.source = profile, run_in, scale, source

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(y_L, y_R, dy_L/ds, dy_R/ds)`` [m, m, 1, 1] at positions ``s`` [m] (T-14)."""
        s = np.asarray(s, dtype=float)
        w, dw = self.run_in(s)
        return windowed_rails(w, dw, *self.profile(s), self.scale)


class AlignmentGauge:
    """Rails from centreline alignment ``a`` and gauge variation ``g``: ``a ± g/2`` (T-11)."""

    def __init__(self, alignment: CosineSum, gauge: CosineSum | None) -> None:
        self.alignment, self.gauge = alignment, gauge

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        a, da = self.alignment(s)
        if self.gauge is None:
            return a, a, da, da
        return alignment_gauge_rails(a, da, *self.gauge(s))


class TwoRails:
    """Each rail from its own interpolant (measured geometry)."""

    def __init__(self, left: CubicSpline, right: CubicSpline) -> None:
        self.left, self.right = left, right

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        y_l, d_l = self.left(s)
        y_r, d_r = self.right(s)
        return y_l, y_r, d_l, d_r


# ---------------------------------------------------------------------- PSD source
def check_band(wavelength_min: float, wavelength_max: float, n_components: int) -> None:
    """Validate the generation band and the number of cosines."""
    if not (math.isfinite(wavelength_min) and wavelength_min > 0.0):
        raise IrregularityError(f"wavelength_min = {wavelength_min!r} m; allowed: > 0")
    if not (math.isfinite(wavelength_max) and wavelength_max > wavelength_min):
        raise IrregularityError(
            f"wavelength_max = {wavelength_max!r} m; allowed: finite and > wavelength_min "
            f"= {wavelength_min!r} m"
        )
    if not (2 <= n_components <= 20_000):
        raise IrregularityError(f"n_components = {n_components!r}; allowed: 2..20000")


def cosine_sum(kind: str, track_class: int, wavelength_min: float, wavelength_max: float,
               n_components: int, rng: np.random.Generator) -> CosineSum:
    """Seeded realisation of the PSD ``kind`` over the band (T-12).

    The band ``[2π/λ_max, 2π/λ_min]`` is cut into ``n_components`` equal bins; bin
    ``k`` contributes a cosine at its mid frequency with amplitude
    ``A_k = sqrt(2 ∫_bin S dΩ)`` (so ``Σ A_k²/2`` equals the band variance exactly)
    and a phase uniform in ``[0, 2π)`` drawn from ``rng``.
    """
    prim = {"alignment": _alignment_primitive, "gauge": _gauge_primitive}[kind]
    edges = np.linspace(2 * math.pi / wavelength_max, 2 * math.pi / wavelength_min,
                        n_components + 1)
    power = np.diff(prim(edges, track_class))
    omega = 0.5 * (edges[:-1] + edges[1:])
    phase = rng.uniform(0.0, 2 * math.pi, n_components)
    return CosineSum(omega, np.sqrt(2.0 * power), phase)


def psd_irregularity(track_class: int, seed: int, *, wavelength_min: float = 1.5,
                     wavelength_max: float = 100.0, n_components: int = 1000,
                     gauge_scale: float = 1.0, run_in: RunIn | None = None,
                     scale: float = 1.0) -> Irregularity:
    """Alignment and gauge of FRA class ``track_class``, reproducible for ``seed``.

    Alignment and gauge phases come from one ``numpy.random.default_rng(seed)``
    stream (alignment first): they are independent realisations. ``gauge_scale``
    multiplies the gauge variation (0: alignment only).
    """
    fra_coefficients(track_class)
    if not (isinstance(seed, int | np.integer) and seed >= 0):
        raise IrregularityError(f"seed = {seed!r}; allowed: an integer >= 0")
    check_band(wavelength_min, wavelength_max, n_components)
    if not (math.isfinite(gauge_scale) and gauge_scale >= 0.0):
        raise IrregularityError(f"gauge_scale = {gauge_scale!r}; allowed: finite and >= 0")
    rng = np.random.default_rng(int(seed))
    alignment = cosine_sum("alignment", track_class, wavelength_min, wavelength_max,
                           n_components, rng)
    gauge = cosine_sum("gauge", track_class, wavelength_min, wavelength_max, n_components, rng)
    if gauge_scale == 0.0:
        gauge_part = None
    else:
        gauge_part = CosineSum(gauge.omega, gauge_scale * gauge.amplitude, gauge.phase)
    return Irregularity(AlignmentGauge(alignment, gauge_part), run_in or RunIn(), scale,
                        source=f"FRA class {track_class} PSD, seed {seed}")


# ---------------------------------------------------------------------- CSV source
@dataclass(frozen=True)
class MeasuredGeometry:
    """A checked measured-geometry table (SI) and where it came from."""

    path: Path
    distance: np.ndarray
    alignment_left: np.ndarray
    alignment_right: np.ndarray


def _parse_header(path: Path, lineno: int, line: str) -> list[tuple[str, float]]:
    allowed = ", ".join(f"{c} [m]" for c in CSV_COLUMNS)
    fields = [f.strip() for f in line.split(",")]
    columns: list[tuple[str, float]] = []
    for field in fields:
        name, _, rest = field.partition("[")
        name, unit = name.strip(), rest.rstrip("]").strip()
        if name not in CSV_COLUMNS:
            raise IrregularityError(
                f"{path}, line {lineno}: unknown column {field!r} in header {line.strip()!r}; "
                f"allowed columns: {allowed} (units {' or '.join(CSV_UNITS)})"
            )
        if not rest or unit not in CSV_UNITS:
            raise IrregularityError(
                f"{path}, line {lineno}: column {name!r} has unit {unit or None!r}; "
                f"allowed: '{name} [m]' or '{name} [mm]'"
            )
        columns.append((name, CSV_UNITS[unit]))
    names = [n for n, _ in columns]
    missing = [c for c in CSV_COLUMNS if c not in names]
    duplicate = sorted({n for n in names if names.count(n) > 1})
    if missing or duplicate:
        what = (f"missing column(s) {missing}" if missing else
                f"duplicate column(s) {duplicate}")
        raise IrregularityError(
            f"{path}, line {lineno}: header {line.strip()!r}: {what}; required: {allowed}"
        )
    return columns


def read_geometry_csv(path: str | Path, max_gap: float = 1.0) -> MeasuredGeometry:
    """Read and check a measured-geometry CSV (model.md §1.3).

    Format: optional comment lines starting with ``#`` and blank lines anywhere;
    one header row naming the columns ``distance``, ``alignment_left``,
    ``alignment_right`` (any order) each with its unit in brackets, ``[m]`` or
    ``[mm]``; then comma-separated rows. ``alignment_left``/``_right`` are the
    lateral displacements of the left/right rail, positive toward ``+y`` (left).

    Checks, each failing with :class:`IrregularityError` naming file, line, value
    and what is allowed: at least 2 rows; every value a finite number; distance
    strictly increasing; no step in distance larger than ``max_gap`` [m].
    """
    path = Path(path)
    if not (math.isfinite(max_gap) and max_gap > 0.0):
        raise IrregularityError(f"csv_max_gap = {max_gap!r} m; allowed: finite and > 0")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise IrregularityError(f"irregularity file {path}: cannot be read ({exc})") from exc
    columns: list[tuple[str, float]] | None = None
    rows: list[tuple[int, list[float]]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        if columns is None:
            columns = _parse_header(path, lineno, stripped)
            continue
        fields = [f.strip() for f in stripped.split(",")]
        if len(fields) != len(columns):
            raise IrregularityError(
                f"{path}, line {lineno}: {len(fields)} field(s) in {stripped!r}; "
                f"allowed: {len(columns)} comma-separated numbers"
            )
        values = []
        for (name, factor), field in zip(columns, fields, strict=True):
            try:
                value = float(field)
            except ValueError:
                value = None
            if value is None or not math.isfinite(value):
                raise IrregularityError(
                    f"{path}, line {lineno}: {name} = {field!r} is not a finite number; "
                    "allowed: a finite number"
                )
            values.append(value * factor)
        rows.append((lineno, values))
    if columns is None:
        raise IrregularityError(
            f"{path}: no header row; required: "
            + ", ".join(f"{c} [m]" for c in CSV_COLUMNS)
        )
    if len(rows) < 2:
        raise IrregularityError(
            f"{path}: {len(rows)} data row(s); allowed: at least 2"
        )
    index = {name: k for k, (name, _) in enumerate(columns)}
    data = np.array([v for _, v in rows])
    distance = data[:, index["distance"]]
    step = np.diff(distance)
    d = distance.tolist()  # Python floats for the messages
    for k in np.flatnonzero(step <= 0.0)[:1]:
        raise IrregularityError(
            f"{path}, line {rows[k + 1][0]}: distance = {d[k + 1]!r} m is not greater "
            f"than {d[k]!r} m on line {rows[k][0]}; allowed: strictly increasing distance"
        )
    for k in np.flatnonzero(step > max_gap)[:1]:
        raise IrregularityError(
            f"{path}, line {rows[k + 1][0]}: distance = {d[k + 1]!r} m leaves a gap of "
            f"{step[k]:.6g} m after {d[k]!r} m on line {rows[k][0]}; allowed: gaps "
            f"<= csv_max_gap = {max_gap!r} m"
        )
    return MeasuredGeometry(path, distance, data[:, index["alignment_left"]],
                            data[:, index["alignment_right"]])


def csv_irregularity(path: str | Path, *, max_gap: float = 1.0, run_in: RunIn | None = None,
                     scale: float = 1.0) -> Irregularity:
    """The measured geometry of ``path`` as an :class:`Irregularity` (cubic splines)."""
    geo = read_geometry_csv(path, max_gap)
    return Irregularity(TwoRails(CubicSpline(geo.distance, geo.alignment_left),
                                 CubicSpline(geo.distance, geo.alignment_right)),
                        run_in or RunIn(), scale, source=f"measured geometry {geo.path}")


def resolve_csv_path(name: str, resources: str | Path | None,
                     search: Sequence[Path] = ()) -> Path:
    """An absolute ``name`` as is; a relative one under the FMU ``resources`` folder."""
    if not name:
        raise IrregularityError(
            "csv_file = ''; allowed: the path of a measured-geometry CSV (absolute, or "
            "relative to the FMU's resources folder) when irregularity_source = 'csv'"
        )
    p = Path(name)
    if p.is_absolute():
        candidates = [p]
    else:
        bases = ([Path(resources)] if resources else []) + list(search)
        candidates = [b / p for b in bases]
    for c in candidates:
        if c.is_file():
            return c
    tried = ", ".join(str(c) for c in candidates) or "(no resources folder given)"
    raise IrregularityError(
        f"csv_file = {name!r}: no such file (tried {tried}); allowed: an absolute path or "
        "one relative to the FMU's resources folder"
    )
