"""The paper's published Tables 3 and 4, the two misprints and their consistent readings.

The 24 published numbers (steady and peak flanging-wheel lateral force and
contact work, 3 truck designs x 2 profiles) are facts of the paper; they are
encoded here, so the report needs nothing outside the repository.
:func:`cross_check_csv` compares them with the project's CSV copy of the targets
(``targets_tables_3_4.csv``, kept outside the repository); a test does the same
where that copy is available.

Units are the paper's: force in lb (pound force), work in ft*lb/ft. The
summaries are SI: 1 lb = 4.4482216152605 N; work in J/m = N, so J/m -> ft*lb/ft
is a division by the same factor (the ft cancels).

Misprints (docs/reproduce.md), and the reading used to judge our results:

* Heumann / conventional / force, printed 4950 / 4950 / +22 %: the steady cell
  repeats the peak cell beside it, the typical copy error. Chosen reading: peak
  4950 as printed, steady = 4950 / 1.22 = 4057 lb. (The other reading, steady
  4950 and peak 6039, would make the Heumann conventional peak the largest of
  the whole table, against the paper's finding that Heumann reduces forces.)
* new AAR / forced-steered / force, printed 3680 / 4310 / +24 %: 4310/3680 is
  +17 %. The +24 % is confirmed by the paper's conclusion that forced-steered
  trucks have the largest peak-to-steady ratio (self-steered: +20 %), so one of
  steady/peak is wrong. Chosen reading: peak 4310 as printed, steady =
  4310 / 1.24 = 3476 lb, i.e. about 3480, one digit (4 -> 6) away from the
  printed 3680; the alternative, steady 3680 and peak 3680 * 1.24 = 4563 lb,
  needs two wrong digits in 4310. Both are shown in the report.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

from railcosim.fmus.common import units
from railcosim.fmus.common.profiles import PROFILES as PROFILES
from railcosim.fmus.vehicle.parameter_set import TRUCK_DESIGNS

LBF_N = units.LBF  #: N per lb (pound force)
FT_M = units.FT  #: m per ft
TRUCKS = TRUCK_DESIGNS  #: the three truck designs (Vehicle.fmu's truck_design)
PASS_TOLERANCE = 0.20  #: a target passes within 20 % of the paper's value (issue 6)

QUANTITIES = ("flanging_wheel_lateral_force", "flanging_wheel_work")
TRUCK_LABEL = {"conventional": "conventional", "self_steered": "self-steered",
               "forced_steered": "forced-steered"}
PROFILE_LABEL = {"new_aar": "new AAR", "heumann": "Heumann"}
QUANTITY_LABEL = {"flanging_wheel_lateral_force": "lateral force",
                  "flanging_wheel_work": "contact work"}
UNIT = {"flanging_wheel_lateral_force": "lb", "flanging_wheel_work": "ft*lb/ft"}
#: path of the targets CSV relative to the repository root
CSV_RELATIVE = Path("..") / "shared" / "spec" / "targets_tables_3_4.csv"


@dataclass(frozen=True)
class PaperRow:
    """One printed row of Tables 3/4: steady, peak [lb or ft*lb/ft], increase [%]."""

    truck: str
    profile: str
    quantity: str
    steady: float
    peak: float
    percent_increase: float
    note: str = ""

    @property
    def unit(self) -> str:
        return UNIT[self.quantity]

    @property
    def key(self) -> tuple[str, str, str]:
        return (self.truck, self.profile, self.quantity)


@dataclass(frozen=True)
class Reading:
    """A self-consistent reading of a misprinted row; ``chosen`` is the one judged."""

    label: str
    steady: float
    peak: float
    chosen: bool
    why: str


_F, _W = QUANTITIES
#: The paper's Tables 3 and 4 as printed (targets_tables_3_4.csv).
PAPER_TABLE: tuple[PaperRow, ...] = (
    PaperRow("conventional", "new_aar", _F, 4520, 5270, 17),
    PaperRow("conventional", "new_aar", _W, 87, 93, 7),
    PaperRow("self_steered", "new_aar", _F, 4260, 5090, 20),
    PaperRow("self_steered", "new_aar", _W, 67, 75, 12),
    PaperRow("forced_steered", "new_aar", _F, 3680, 4310, 24,
             "printed values inconsistent: 4310/3680 is +17%"),
    PaperRow("forced_steered", "new_aar", _W, 48, 55, 15),
    PaperRow("conventional", "heumann", _F, 4950, 4950, 22,
             "printed values inconsistent: one of steady/peak misprinted"),
    PaperRow("conventional", "heumann", _W, 62, 72, 16),
    PaperRow("self_steered", "heumann", _F, 3940, 4800, 22),
    PaperRow("self_steered", "heumann", _W, 56, 64, 14),
    PaperRow("forced_steered", "heumann", _F, 1350, 1820, 35),
    PaperRow("forced_steered", "heumann", _W, 6, 7, 17),
)

#: Consistent readings of the two misprinted rows (module docstring), chosen first.
MISPRINT_READINGS: dict[tuple[str, str, str], tuple[Reading, ...]] = {
    ("conventional", "heumann", _F): (
        Reading("peak as printed, steady = 4950/1.22", 4950 / 1.22, 4950.0, True,
                "the printed steady cell repeats the peak cell (copy error)"),
        Reading("steady as printed, peak = 4950*1.22", 4950.0, 4950 * 1.22, False,
                "would make this the largest peak of the table, against the paper's "
                "finding that Heumann reduces forces"),
    ),
    ("forced_steered", "new_aar", _F): (
        Reading("peak as printed, steady = 4310/1.24", 4310 / 1.24, 4310.0, True,
                "3476 ~ 3480 is one digit (4 -> 6) from the printed 3680; +24% is "
                "confirmed by the paper's largest-increase conclusion"),
        Reading("steady as printed, peak = 3680*1.24", 3680.0, 3680 * 1.24, False,
                "needs two wrong digits in the printed 4310"),
    ),
}


def paper_row(truck: str, profile: str, quantity: str) -> PaperRow:
    for row in PAPER_TABLE:
        if row.key == (truck, profile, quantity):
            return row
    raise KeyError(f"no paper row for {truck}/{profile}/{quantity}")


def judged_values(row: PaperRow) -> tuple[float, float]:
    """(steady, peak) the result is judged against: printed, or the chosen reading."""
    for r in MISPRINT_READINGS.get(row.key, ()):
        if r.chosen:
            return r.steady, r.peak
    return float(row.steady), float(row.peak)


def n_to_lb(x: float | None) -> float | None:
    """Force [N] -> [lb]."""
    return None if x is None else x / LBF_N


def work_si_to_paper(x: float | None) -> float | None:
    """Contact work per distance [J/m] -> [ft*lb/ft] (= lb)."""
    return None if x is None else x / LBF_N


def percent_difference(ours: float | None, paper: float | None) -> float | None:
    """100 (ours - paper) / paper [%]."""
    if ours is None or paper is None or paper == 0:
        return None
    return 100.0 * (ours - paper) / paper


def percent_increase(steady: float | None, peak: float | None) -> float | None:
    """100 (peak - steady) / steady [%]."""
    if steady is None or peak is None or steady == 0:
        return None
    return 100.0 * (peak - steady) / steady


def within_tolerance(ours: float | None, paper: float | None,
                     tol: float = PASS_TOLERANCE) -> bool | None:
    d = percent_difference(ours, paper)
    return None if d is None else abs(d) <= 100.0 * tol + 1e-9


def csv_path(repo_root: Path | None = None) -> Path:
    if repo_root is None:
        repo_root = Path(__file__).resolve().parents[2]
    return (repo_root / CSV_RELATIVE).resolve()


def read_csv(path: Path) -> list[PaperRow]:
    """Rows of ``targets_tables_3_4.csv``."""
    with open(path, newline="", encoding="utf-8") as f:
        return [PaperRow(r["truck"], r["profile"], r["quantity"], float(r["steady"]),
                         float(r["peak"]), float(r["percent_increase"]), r.get("note") or "")
                for r in csv.DictReader(f)]


def cross_check_csv(path: Path | None = None) -> tuple[str, list[str]]:
    """``(status, problems)``: status 'absent', 'identical' or 'differs'."""
    path = csv_path() if path is None else Path(path)
    if not path.is_file():
        return "absent", []
    problems = []
    try:
        rows = {r.key: r for r in read_csv(path)}
    except (OSError, KeyError, ValueError) as exc:
        return "differs", [f"{path}: cannot read: {exc}"]
    ours = {r.key: r for r in PAPER_TABLE}
    for key in sorted(set(rows) | set(ours)):
        a, b = ours.get(key), rows.get(key)
        if a is None or b is None:
            problems.append(f"{'/'.join(key)}: only in {'the CSV' if a is None else 'the code'}")
            continue
        for field in ("steady", "peak", "percent_increase"):
            if float(getattr(a, field)) != float(getattr(b, field)):
                problems.append(f"{'/'.join(key)}.{field}: code {getattr(a, field)}, "
                                f"CSV {getattr(b, field)}")
    return ("identical" if not problems else "differs"), problems
