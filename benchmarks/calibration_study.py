"""Calibration sensitivity study: what sets the leading outer wheel's steady force and work.

Issue 6 (docs/calibration.md). For the steady state in the body of the 10 deg curve
(575 ft, 45 ft/s, 6 in superelevation) the quasi-static equilibrium of the in-process
reference model is solved by the Newton solver of
``tests/integration/test_steady_curving.py::quasi_static`` (modes held, then updated
until the consistency procedure returns the held modes), for variants of the choices
the paper leaves open. Nothing in the source tree is modified: variant profiles are
built here and passed as a ``table_file`` (written under ``--work``), vehicle
parameters as the Vehicle's ``overrides`` string, and the two model readings that are
not parameters (interaxle bending reference; the printed steering law's lateral term)
are monkeypatches of ``eom`` and ``terms`` (the steering law the track
terms and the outputs call) inside this process.

Start points: the end state of a co-simulation run of each main case (the timeseries
of ``railcosim reproduce``, directory ``--runs``: ``<runs>/<case>/timeseries.parquet``);
a variant starts from the nearest solved one (continuation, with step halving for a
scaled stiffness).

Prints (markdown tables; forces in lb, work in ft*lb/ft = lb, the leading outer wheel
= right wheel of wheelset 1 of the left-hand curve):

* item 1: the six main cases at baseline, decomposed: tread (R1) and flange (R2)
  patch normal force, contact angle, rolling radius, creepages, longitudinal and
  lateral work (and the spin work the paper's index leaves out), the inner wheel's
  lateral creep force against mu*N, the primary lateral spring force and the loads;
* item 2: profile variants (rail gauge-corner radius, new AAR throat radius, flange
  angle), each refitted to the 0.32 in flange clearance (1:20 taper kept): the
  two-point onset geometry and the steady force/work;
* item 3: per-element readings of k_px and k_py (x0.25 ... x2);
* item 4: self-steered bending reference and k_b2 reading; forced-steered gain and
  lateral term of the printed law;
* item 5: a final table of the combined readings on all six cases against the paper;
* item 6: formulation hypotheses: the curving offsets of some element rows, or the
  forced-steering law's mid-ordinate, left out (continuation 1 -> 0).

Run (about 3-6 minutes, one process)::

    .venv/bin/python benchmarks/calibration_study.py [--runs results/reproduce/runs]
        [--items 1,2,3,4,5,6] [--work build/calibration_study]
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import hashlib
import importlib.util
import json
import math
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from scipy.optimize import brentq

from railcosim.fmus.common.units import FT, IN, LBF

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "scenarios" / "paper"
CASES = ("conventional_new_aar", "self_steered_new_aar", "forced_steered_new_aar",
         "conventional_heumann", "self_steered_heumann", "forced_steered_heumann")
#: published steady leading outer wheel force [lb] and work [ft*lb/ft] (targets csv;
#: Heumann conventional force: the steady reading 4950/1.22 of paper_targets.py)
PAPER_STEADY = {"conventional_new_aar": (4520, 87), "self_steered_new_aar": (4260, 67),
                "forced_steered_new_aar": (3680, 48), "conventional_heumann": (4057, 62),
                "self_steered_heumann": (3940, 56), "forced_steered_heumann": (1350, 6)}
CLEARANCE = 0.32 * IN  #: new AAR flange clearance (model.md §2.1), kept for every variant


def _import_path(name: str, path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


TSC = _import_path("test_steady_curving", REPO / "tests" / "integration"
                   / "test_steady_curving.py")

from railcosim.analysis.reference_solver import ReferenceModel  # noqa: E402
from railcosim.fmus.vehicle import eom, terms  # noqa: E402
from railcosim.fmus.vehicle.eom import N_STATES, SL_OMEGA  # noqa: E402
from railcosim.fmus.wheelrail.geometry_table import RuntimeTable  # noqa: E402
from railcosim.fmus.wheelrail.preprocessing.builtin_profiles import (  # noqa: E402
    heumann_wheel,
    new_aar_wheel,
    worn_rail,
)
from railcosim.fmus.wheelrail.preprocessing.geometry import build_table, centred_pair  # noqa: E402
from railcosim.fmus.wheelrail.preprocessing.prebuild import STEP, Y_MAX  # noqa: E402
from railcosim.fmus.wheelrail.preprocessing.profiles import ProfileError  # noqa: E402
from railcosim.orchestrator.engines.reference_system import model_inputs  # noqa: E402
from railcosim.orchestrator.study.runner import build_system  # noqa: E402
from railcosim.orchestrator.study.scenario import load_scenario  # noqa: E402


# ------------------------------------------------------------------------- variants
@dataclasses.dataclass(frozen=True)
class Variant:
    """One model reading: a main case plus the open choices (all made once per case).

    wheel / rail: keyword arguments of the profile constructors (inches for lengths,
    converted here); ``None`` = the built-in pair. scale: multipliers of vehicle
    parameters (``{"k_px": 0.5}``). radial_bending: measure the self-steered bending
    from radial alignment (track-local psi1 - psi2) instead of the physical relative
    yaw. lateral_term: factor on the printed steering law's lateral term (1 as printed).
    """

    label: str
    case: str
    wheel: tuple[tuple[str, float], ...] | None = None
    rail: tuple[tuple[str, float], ...] | None = None
    scale: tuple[tuple[str, float], ...] = ()
    radial_bending: bool = False
    lateral_term: float = 1.0

    @property
    def profile(self) -> str:
        return "heumann" if self.case.endswith("heumann") else "new_aar"

    def with_(self, **kw: Any) -> Variant:
        return dataclasses.replace(self, **kw)


_BASE_PARAMS: dict[str, dict[str, float]] = {}


def base_params(case: str) -> dict[str, float]:
    """Table 1 values (file units) of the case's vehicle parameter file."""
    if case not in _BASE_PARAMS:
        import tomllib

        sc = load_scenario(PAPER / f"{case}.toml")
        doc = tomllib.loads((REPO / "fmus" / "vehicle" / "params"
                             / f"{sc.truck}_{sc.profile}.toml").read_text())
        _BASE_PARAMS[case] = {k: v["value"] for sec in doc.values() if isinstance(sec, dict)
                              for k, v in sec.items() if isinstance(v, dict) and "value" in v
                              and isinstance(v["value"], float)}
    return _BASE_PARAMS[case]


UNITS = {"k_px": "lb/ft", "k_py": "lb/ft", "c_px": "lb*s/ft", "c_py": "lb*s/ft",
         "k_b2": "ft*lb/rad", "k_s2": "lb/ft", "G": ""}


def overrides_of(v: Variant) -> str:
    """The Vehicle's ``overrides`` string for the variant's scaled parameters."""
    base = base_params(v.case)
    out = []
    for key, f in v.scale:
        if key == "G":
            bl = base["b"] / base["l_s"]
            out.append(f"G = {bl * f!r} -")
        else:
            out.append(f"{key} = {base[key] * f!r} {UNITS[key]}")
    return "; ".join(out)


# ------------------------------------------------------------------------- profiles
def _si(kw: tuple[tuple[str, float], ...] | None, angles: tuple[str, ...] = ()) -> dict:
    return {k: (v if k in angles or k == "taper" else v * IN) for k, v in (kw or ())}


def make_rail(v: Variant) -> Any:
    return worn_rail(**_si(v.rail))


def fit_new_aar(wheel_kw: dict, rail: Any) -> tuple[Any, float]:
    """New AAR wheel with its flange thickness refitted to the 0.32 in clearance."""
    def err(t_in: float) -> float:
        try:
            w = new_aar_wheel(flange_thickness=t_in * IN, **wheel_kw)
        except ProfileError:
            return 1.0  # too thin to build: clearance larger than wanted
        tab = build_table(centred_pair(w, rail), y_max=Y_MAX, step=2e-4)
        fc = tab.meta["flange_clearance_m"]["left"]
        return (fc if fc is not None else 1.0) - CLEARANCE

    t = brentq(err, 1.05, 1.60, xtol=1e-6)
    return new_aar_wheel(flange_thickness=t * IN, **wheel_kw), t


def table_for(v: Variant, work: Path) -> tuple[Path | None, dict]:
    """Contact table of the variant's profile pair (``None``: the built-in pair)."""
    if v.wheel is None and v.rail is None:
        return None, {}
    key = json.dumps([v.profile, v.wheel, v.rail], sort_keys=True)
    path = work / f"table_{hashlib.sha1(key.encode()).hexdigest()[:12]}.csv"
    info_path = path.with_suffix(".json")
    if path.is_file() and info_path.is_file():
        return path, json.loads(info_path.read_text())
    rail = make_rail(v)
    wkw = _si(v.wheel, angles=("flange_angle_deg", "tread_end_slope_deg", "tape_slope"))
    info: dict[str, Any] = {}
    if v.profile == "new_aar":
        wheel, t = fit_new_aar(wkw, rail)
        info["flange_thickness_in"] = t
    else:
        wheel = heumann_wheel(**wkw)
    tab = build_table(centred_pair(wheel, rail), y_max=Y_MAX, step=STEP)
    info["equivalent_conicity_1mm"] = tab.meta["equivalent_conicity"].get("0.0010")
    work.mkdir(parents=True, exist_ok=True)
    tab.write_csv(path)
    info_path.write_text(json.dumps(info))
    return path, info


def onset_geometry(table: RuntimeTable) -> dict[str, float]:
    """Two-point onset of the right (outer) wheel: angles [deg], radii [in], clearance."""
    on = table.onset["right"]
    if on is None:
        d = table.values["right"][:, 0]
        return dict(onset=math.nan, d_tread=math.nan, d_flange=float(np.degrees(d.max())),
                    dr=math.nan, r_flange=math.nan)
    d, r = np.degrees(on["delta"]), on["r"] / IN
    return dict(onset=abs(table.onset_y["right"]) / IN, d_tread=float(d[0]),
                d_flange=float(d[1]), dr=float((r[1] - r[0]) * IN * 1e3),
                r_flange=float(r[1]))


# ------------------------------------------------------------------------- model patches
_ORIG_FRAME_TERMS = eom.frame_terms
_ORIG_OFFSET = terms.steering_offset
_ORIG_GRAD = eom.steering_offset_gradient


@contextlib.contextmanager
def patched(v: Variant) -> Iterator[None]:
    """The variant's readings that are not parameters, as monkeypatches of eom
    and terms."""
    lead, trail, truck_of = eom._LEAD, eom._TRAIL, eom._TRUCK_OF

    def frame_terms_radial(u: Any, p: Any) -> Any:
        fr = _ORIG_FRAME_TERMS(u, p)
        if p.forced:
            return fr
        xw = np.array([p.b, -p.b, p.b, -p.b])
        k = np.asarray(u.kappa)
        dth_w = xw * (k[0:4] + k[4:6][truck_of]) / 2.0
        d0 = fr.d0.copy()
        d0[eom.ROW_B2] -= dth_w[lead] - dth_w[trail]  # bending from radial
        return dataclasses.replace(fr, d0=d0)

    lt = v.lateral_term

    def offset(Y_l: Any, Y_t: Any, y_T: Any, dth: Any, psi_c: Any, sign: Any, b: float,
               G: float) -> Any:
        lat = 2.0 * (G + 1.0) / b * (0.5 * (Y_l + Y_t) - y_T)
        return _ORIG_OFFSET(Y_l, Y_t, y_T, dth, psi_c, sign, b, G) + (lt - 1.0) * lat

    def grad(sign: Any, b: float, G: float) -> tuple[Any, Any, Any, Any]:
        g_l, g_t, g_T, g_c = _ORIG_GRAD(sign, b, G)
        d = (lt - 1.0) * (G + 1.0) / b
        return g_l + d, g_t + d, g_T - 2.0 * d, g_c

    eom._STRUCTURES.clear()
    try:
        if v.radial_bending:
            eom.frame_terms = frame_terms_radial
        if lt != 1.0:
            terms.steering_offset = offset
            eom.steering_offset_gradient = grad
        yield
    finally:
        eom.frame_terms = _ORIG_FRAME_TERMS
        terms.steering_offset = _ORIG_OFFSET
        eom.steering_offset_gradient = _ORIG_GRAD
        eom._STRUCTURES.clear()


# ------------------------------------------------------------------------- solving
@dataclasses.dataclass
class Solution:
    variant: Variant
    X: np.ndarray
    modes: np.ndarray
    row: dict[str, float]


def z_of(X: np.ndarray) -> np.ndarray:
    return np.concatenate([X[:15], X[SL_OMEGA], X[N_STATES:]])


def start_from_run(case: str, runs: Path) -> tuple[np.ndarray, np.ndarray]:
    """(z0, modes) from the end state of a co-simulation run of ``case``."""
    import pyarrow.parquet as pq

    path = runs / case / "timeseries.parquet"
    if not path.is_file():
        sys.exit(f"no start point: {path} missing (run `railcosim reproduce` and pass --runs)")
    tab = pq.read_table(path)
    cols = {n: tab.column(n).to_numpy() for n in tab.column_names}
    z0 = np.concatenate([[cols[c][-1] for c in TSC.POS],
                         [cols[f"vehicle.omega_ws[{i}]"][-1] for i in range(1, 5)],
                         [cols[f"wheelrail.y_rail_{s}[{i}]"][-1]
                          for s in "LR" for i in range(1, 5)]])
    modes = np.array([int(cols[f"wheelrail.mode[{i}]"][-1]) for i in range(1, 5)])
    return z0, modes


def model_for(v: Variant, work: Path) -> tuple[ReferenceModel, float, dict]:
    sc = load_scenario(PAPER / f"{v.case}.toml")
    system = build_system(sc)
    ov = overrides_of(v)
    if ov:
        system = system.with_parameters("vehicle", overrides=ov,
                                        allow_gain_override=any(k == "G" for k, _ in v.scale))
    path, info = table_for(v, work)
    if path is not None:
        system = system.with_parameters("wheelrail", table_file=str(path))
    model = ReferenceModel(model_inputs(system))
    # the rail-velocity loop's default tolerance (1e-7 m/s) is above the Newton's
    # residual floor (1e-8 on 1e3*v_rail): tighten it so Newton can converge
    model.loop_atol = 1e-12
    return model, sc.t_end_s, info


def solve(v: Variant, z0: np.ndarray, modes0: np.ndarray, work: Path) -> Solution | None:
    """Quasi-static equilibrium of ``v`` from ``z0``; modes updated until consistent."""
    with patched(v):
        try:
            m, t, info = model_for(v, work)
        except Exception as exc:  # a variant the parameter checks refuse
            print(f"<!-- {v.label}: {type(exc).__name__}: {exc} -->")
            return None
        modes, z = modes0.copy(), z0.copy()
        for _ in range(6):
            try:
                with np.errstate(all="ignore"):
                    X = TSC.quasi_static(m, t, modes, z)
            except (AssertionError, np.linalg.LinAlgError):
                return None
            _, res = m.evaluate(t, X, modes)
            if np.array_equal(res.modes, modes):
                return Solution(v, X, modes, describe(m, t, X, modes, res, info))
            modes, z = res.modes.copy(), z_of(X)
    return None


def solve_chain(v: Variant, start: Solution, key: str, target: float, work: Path
                ) -> Solution | None:
    """Continuation in the multiplier of ``key`` from ``start`` (which has it at 1 or
    its own value) to ``target``, halving the step on a failed Newton."""
    cur = dict(start.variant.scale).get(key, 1.0)
    if abs(cur - target) < 1e-12:
        return None  # nothing to continue in: the start already has this reading
    sol = start
    step = (target - cur) / 2.0
    while abs(target - cur) > 1e-12:
        nxt = cur + step
        if (step > 0 and nxt > target) or (step < 0 and nxt < target):
            nxt = target
        scale = tuple(sorted({**dict(v.scale), key: nxt}.items()))
        trial = solve(v.with_(scale=scale), z_of(sol.X), sol.modes, work)
        if trial is None:
            step /= 2.0
            if abs(step) < 1e-3:
                return None
            continue
        sol, cur = trial, nxt
        step *= 1.5
    return dataclasses.replace(sol, variant=v)


def describe(m: ReferenceModel, t: float, X: np.ndarray, modes: np.ndarray, res: Any,
             info: dict) -> dict[str, float]:
    """The leading outer wheel's numbers and the wheelset's lateral balance."""
    u = m._inputs(t)
    u.Fy, u.Mz, u.Tspin = res.Fy_ws, res.Mz_ws, res.Tspin_ws
    ef = eom.element_forces(X[:N_STATES], u, m.p)
    j = 0  # leading wheelset; the outer wheel is the right one (left-hand curve)
    d_t, d_f = res.delta_R[j], None
    row: dict[str, float] = {}
    row["Y"] = res.Y_R[j] / LBF
    row["W"] = (res.work["R1"][j] + res.work["R2"][j]) / LBF
    for p, name in (("R1", "t"), ("R2", "f")):
        N, Fx, Ft, Mn = (res.N[p][j], res.Fx[p][j], res.Ft[p][j], res.Mn[p][j])
        row[f"N_{name}"] = N / LBF
        row[f"Wx_{name}"] = -Fx * res.xi_x[p][j] / LBF
        row[f"Wy_{name}"] = -Ft * res.xi_t[p][j] / LBF
        row[f"Wsp_{name}"] = -Mn * res.phi[p][j] / LBF
        row[f"xix_{name}"] = res.xi_x[p][j]
        row[f"xiy_{name}"] = res.xi_t[p][j]
        row[f"Fx_{name}"] = Fx / LBF
        row[f"Ft_{name}"] = Ft / LBF
        row[f"sat_{name}"] = math.hypot(Fx, Ft) / max(0.3 * N, 1e-9)
    if modes[j] == 2:
        on = m.contact.table.onset["right"]
        d_t, d_f = on["delta"][0], on["delta"][1]
        r_t, r_f = on["r"][0], on["r"][1]
    else:
        r_t, r_f = res.r_R[j], math.nan
    row["d_t"], row["d_f"] = math.degrees(d_t), (math.degrees(d_f) if d_f is not None
                                                 else math.nan)
    row["dr_mm"] = (r_f - r_t) * 1e3
    # lateral components (rail on wheel, toward the track centre) of each patch
    cdt = math.cos(d_t)
    row["Yt"] = (res.Ft["R1"][j] * cdt + res.N["R1"][j] * math.sin(d_t)) / LBF
    row["Yf"] = row["Y"] - row["Yt"]
    row["Y_inner"] = -res.Y_L[j] / LBF  # inner wheel's lateral force on the wheelset (+y)
    NL = res.N["L1"][j]
    row["inner_sat"] = math.hypot(res.Fx["L1"][j], res.Ft["L1"][j]) / (0.3 * NL)
    row["F_py"] = ef["F_py"][j] / LBF  # primary lateral spring force on the wheelset (+y)
    # generalized lateral force of every suspension row on the wheelset (V-14)
    st = eom.structure(m.p)
    fr = eom.frame_terms(u, m.p)
    _, _, f = eom._rates(X[:N_STATES], fr, m.p, st)
    q = st.DT_neg[j] * f
    row["susp"] = float(q.sum()) / LBF
    row["F_s2"] = float(q[eom.ROW_S2].sum()) / LBF
    row["F_link"] = float(q[eom.ROW_B2].sum()) / LBF
    row["inertia"] = -(row["Y"] + row["Y_inner"] + row["susp"])
    row["Q_R"], row["Q_L"] = ef["Q_R"][j] / LBF, ef["Q_L"][j] / LBF
    row["aoa1"] = -X[4] * 1e3  # mrad, positive = nose toward the outer rail
    row["aoa2"] = -X[5] * 1e3
    row["Y2"] = res.Y_R[1] / LBF
    row["W2"] = (res.work["R1"][1] + res.work["R2"][1]) / LBF
    row["M_b2"] = ef["M_b2"][0] / (LBF * FT)
    row["modes"] = float(int("".join(str(int(k)) for k in modes)))
    row["flange_t_in"] = info.get("flange_thickness_in", math.nan)
    row["conicity"] = info.get("equivalent_conicity_1mm") or math.nan
    row["y1_mm"] = (X[0] - X[N_STATES + 4]) * 1e3  # excursion at the outer rail
    return row


# ------------------------------------------------------------------------- printing
def table(title: str, sols: list[tuple[str, Solution | None]], cols: list[tuple[str, str, str]]
          ) -> None:
    print(f"\n### {title}\n")
    print("| variant | " + " | ".join(h for h, _, _ in cols) + " |")
    print("|---|" + "---|" * len(cols))
    for label, s in sols:
        if s is None:
            print(f"| {label} | " + " | ".join("n.c." for _ in cols) + " |")
            continue
        cells = []
        for _, key, fmt in cols:
            val = s.row.get(key, math.nan)
            cells.append("-" if isinstance(val, float) and math.isnan(val) else format(val, fmt))
        print(f"| {label} | " + " | ".join(cells) + " |")
    sys.stdout.flush()


MAIN = [("Y [lb]", "Y", ".0f"), ("W [ft·lb/ft]", "W", ".1f"), ("δ_f [°]", "d_f", ".1f"),
        ("Δr [mm]", "dr_mm", ".1f"), ("N_f [lb]", "N_f", ".0f"), ("AoA1 [mrad]", "aoa1", ".2f"),
        ("Y2 [lb]", "Y2", ".0f"), ("modes", "modes", ".0f")]
DECOMP = [("Y", "Y", ".0f"), ("Y tread", "Yt", ".0f"), ("Y flange", "Yf", ".0f"),
          ("inner lat.", "Y_inner", ".0f"), ("inner F/μN", "inner_sat", ".2f"),
          ("F_py", "F_py", ".0f"), ("shear k_s2", "F_s2", ".0f"),
          ("linkage k_b2", "F_link", ".0f"), ("rest", "inertia", ".0f"),
          ("Q_R", "Q_R", ".0f"), ("Q_L", "Q_L", ".0f"),
          ("N_t", "N_t", ".0f"), ("N_f", "N_f", ".0f"), ("AoA1 [mrad]", "aoa1", ".2f"),
          ("W", "W", ".1f"), ("W_t long", "Wx_t", ".1f"), ("W_t lat", "Wy_t", ".1f"),
          ("W_f long", "Wx_f", ".1f"), ("W_f lat", "Wy_f", ".1f"),
          ("spin (not in W) t/f", "Wsp_t", ".1f"), ("", "Wsp_f", ".1f"),
          ("ξx_f", "xix_f", ".4f"), ("ξy_f", "xiy_f", ".4f"), ("flange F/μN", "sat_f", ".2f"),
          ("δ_t/δ_f [°]", "d_t", ".1f"), ("", "d_f", ".1f"), ("Δr [mm]", "dr_mm", ".1f")]
PROFILE = [("t_fl [in]", "flange_t_in", ".3f"), ("δ_t [°]", "d_t", ".2f"),
           ("δ_f [°]", "d_f", ".1f"), ("Δr [mm]", "dr_mm", ".2f"), ("Y [lb]", "Y", ".0f"),
           ("Y flange", "Yf", ".0f"), ("W", "W", ".1f"), ("W_f long", "Wx_f", ".1f"),
           ("W_f lat", "Wy_f", ".1f"), ("W_t", "Wx_t", ".1f"), ("AoA1", "aoa1", ".2f"),
           ("Y2", "Y2", ".0f"), ("modes", "modes", ".0f")]


# ------------------------------------------------------------------------- the study
class Study:
    def __init__(self, runs: Path, work: Path) -> None:
        self.runs, self.work = runs, work
        self.base: dict[str, Solution] = {}

    def baseline(self, case: str) -> Solution:
        if case not in self.base:
            z0, modes = start_from_run(case, self.runs)
            sol = solve(Variant("as built", case), z0, modes, self.work)
            if sol is None:
                sys.exit(f"baseline {case}: Newton did not converge from the run's end state")
            self.base[case] = sol
        return self.base[case]

    def near(self, v: Variant, start: Solution | None = None) -> Solution | None:
        """Solve ``v`` from ``start`` (default its case's baseline); for a scaled
        parameter, by continuation if the direct Newton fails."""
        s0 = start or self.baseline(v.case)
        sol = solve(v, z_of(s0.X), s0.modes, self.work)
        if sol is None and v.scale:
            sol = s0
            for i, (key, target) in enumerate(v.scale):
                part = v.with_(scale=v.scale[:i + 1])
                sol = solve_chain(part, sol, key, target, self.work)
                if sol is None:
                    break
        return sol

    # ---- item 1
    def item1(self) -> None:
        sols = [(c, self.baseline(c)) for c in CASES]
        table("Item 1a. Baseline, six main cases (paper steady Y/W: "
              + ", ".join(f"{c.split('_')[0][:4]}/{c.split('_')[-1][:3]} "
                          f"{PAPER_STEADY[c][0]}/{PAPER_STEADY[c][1]}" for c in CASES)
              + ")", sols, MAIN)
        table("Item 1b. Decomposition of the leading outer wheel (lb, ft·lb/ft)", sols, DECOMP)

    # ---- item 2
    def profile_variants(self) -> list[Variant]:
        c = "conventional_new_aar"
        vs = []
        for rc in (0.5, 0.625, 0.6875, 0.75, 0.875, 1.0, 1.25):
            vs.append(Variant(f"rail corner {rc} in", c, wheel=(), rail=(("corner_radius", rc),)))
        for rt in (0.5, 0.5625, 0.6875, 0.75):
            vs.append(Variant(f"throat {rt} in (corner 3/4)", c,
                              wheel=(("throat_radius", rt),), rail=()))
        for fa in (65.0, 68.0, 70.0, 72.0):
            vs.append(Variant(f"flange angle {fa:g}°", c,
                              wheel=(("flange_angle_deg", fa),), rail=()))
        for rc, rt in ((1.0, 0.75), (1.0, 0.875), (1.25, 1.0)):
            vs.append(Variant(f"corner {rc} + throat {rt}", c, wheel=(("throat_radius", rt),),
                              rail=(("corner_radius", rc),)))
        for rc, fa in ((1.0, 70.0), (0.75, 70.0)):
            vs.append(Variant(f"corner {rc} + 70°", c,
                              wheel=(("flange_angle_deg", fa),), rail=(("corner_radius", rc),)))
        return vs

    def item2(self) -> None:
        base = self.baseline("conventional_new_aar")
        sols: list[tuple[str, Solution | None]] = [("as built (corner 3/4, throat 5/8, 75°)",
                                                    base)]
        for v in self.profile_variants():
            sols.append((v.label, self.near(v)))
        table("Item 2a. Profile variants, conventional new AAR (clearance 0.32 in, taper 1:20)",
              sols, PROFILE)
        # Heumann on the same rail variants (its throat kept 0.1 in above the corner)
        hs: list[tuple[str, Solution | None]] = [("as built (corner 3/4, throat 0.85)",
                                                  self.baseline("conventional_heumann"))]
        for rc in (0.5, 0.625, 1.0):
            hs.append((f"rail corner {rc} in, throat {max(0.85, rc + 0.1):g}", self.near(
                Variant("h", "conventional_heumann",
                        wheel=(("throat_radius", max(0.85, rc + 0.1)),),
                        rail=(("corner_radius", rc),)))))
        table("Item 2b. The same rail under the Heumann wheel, conventional truck "
              "(single-point; tread radius/cone not refitted: conicity shown)", hs,
              [("Y", "Y", ".0f"), ("W", "W", ".1f"), ("δ_contact [°]", "d_t", ".1f"),
               ("λ_e(1 mm)", "conicity", ".3f"), ("AoA1", "aoa1", ".2f"), ("Y2", "Y2", ".0f"),
               ("modes", "modes", ".0f")])

    # ---- item 3
    def item3(self) -> None:
        out: list[tuple[str, Solution | None]] = []
        c = "conventional_new_aar"
        out.append(("k_px ×1, k_py ×1 (per axlebox)", self.baseline(c)))
        for key in ("k_px", "k_py"):
            facs = (2.0, 0.75, 0.6, 0.5, 0.4, 0.25) if key == "k_px" else (2.0, 0.5, 0.25)
            got: dict[float, Solution | None] = {}
            for f in facs:
                got[f] = self.near(Variant(f"{key}x{f}", c, scale=((key, f),)))
            # failed ones: continuation back up from the softest solved reading (the
            # trailing wheelset's flange branch is not reached from the stiff side)
            soft = [f for f in sorted(got) if got[f] is not None and f < 1.0]
            for f in sorted((f for f in got if got[f] is None), reverse=False):
                start = next((got[g] for g in soft if g < f), None)
                if start is not None:
                    got[f] = self.near(Variant(f"{key}x{f}", c, scale=((key, f),)), start)
                    if got[f] is not None:
                        soft = sorted({*soft, f})
            out += [(f"{key} ×{f:g}", got[f]) for f in facs]
        out.append(("k_px ×0.5, k_py ×0.5 (both per wheelset)", self.near(Variant(
            "both", c, scale=(("k_px", 0.5), ("k_py", 0.5))))))
        table("Item 3a. Primary stiffness reading, conventional new AAR", out,
              MAIN + [("F_py", "F_py", ".0f"), ("W_f", "Wx_f", ".1f")])
        rows: list[tuple[str, Solution | None]] = []
        for case in CASES:
            rows.append((f"{case} k_px ×1", self.baseline(case)))
            rows.append((f"{case} k_px ×0.5", self.near(Variant("kpx", case,
                                                               scale=(("k_px", 0.5),)))))
        table("Item 3b. k_px per wheelset (×0.5) on the six cases", rows, MAIN)

    # ---- item 4
    def item4(self) -> None:
        rows: list[tuple[str, Solution | None]] = []
        for case in ("self_steered_new_aar", "self_steered_heumann"):
            b = self.baseline(case)
            rows.append((f"{case}: physical bending ref, k_b2 ×1", b))
            rad = self.near(Variant("rad", case, radial_bending=True))
            rows.append((f"{case}: radial bending ref, k_b2 ×1", rad))
            if case.endswith("new_aar"):
                for f in (0.5, 0.25, 2.0):
                    for radial in (False, True):
                        start = rad if radial else b
                        rows.append((f"{case}: {'radial' if radial else 'physical'} ref, "
                                     f"k_b2 ×{f:g}", self.near(Variant(
                                         "kb2", case, scale=(("k_b2", f),),
                                         radial_bending=radial), start)))
                rows.append((f"{case}: k_b2 = 1e3 (Heumann design value)", self.near(
                    Variant("kb2", case, scale=(("k_b2", 1e-3),)), b)))
                rows.append((f"{case}: radial ref, k_px ×0.5", self.near(Variant(
                    "kpx", case, scale=(("k_px", 0.5),), radial_bending=True), rad)))
        table("Item 4a. Self-steered truck: interaxle bending reference and k_b2 reading",
              rows, MAIN + [("M_b2 [ft·lb]", "M_b2", ".0f"), ("AoA2", "aoa2", ".2f")])
        fr: list[tuple[str, Solution | None]] = []
        for case in ("forced_steered_heumann", "forced_steered_new_aar"):
            b = self.baseline(case)
            fr.append((f"{case}: as built (G = b/l_s, law as printed)", b))
            for g in (0.9, 0.75, 0.5):
                fr.append((f"{case}: G ×{g:g}", self.near(Variant("G", case,
                                                                 scale=(("G", g),)), b)))
            for lt in (0.0, -1.0):
                fr.append((f"{case}: lateral term ×{lt:g}", self.near(Variant(
                    "lt", case, lateral_term=lt), b)))
            fr.append((f"{case}: k_b2 ×0.1", self.near(Variant("kb2", case,
                                                              scale=(("k_b2", 0.1),)), b)))
        table("Item 4b. Forced-steered truck: steering gain and the printed lateral term",
              fr, MAIN + [("M_b2 [ft·lb]", "M_b2", ".0f"), ("AoA2", "aoa2", ".2f"),
                          ("W2", "W2", ".1f")])

    # ---- item 5: summary
    def item5(self) -> None:
        def cell(s: Solution | None, py: float, pw: float) -> str:
            if s is None:
                return "n.c. | n.c."
            return (f"{s.row['Y']:.0f} ({s.row['Y'] / py - 1:+.0%}) | "
                    f"{s.row['W']:.1f} ({s.row['W'] / pw - 1:+.0%})")

        print("\n### Item 5. Paper vs readings (steady leading outer wheel; Y [lb], W)\n")
        print("| case | paper Y / W | as built Y | W | k_px ×0.5 Y | W | + radial bending "
              "(self) Y | W | + flange 65° (new AAR) Y | W |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for c in CASES:
            py, pw = PAPER_STEADY[c]
            b = self.baseline(c)
            k = self.near(Variant("kpx", c, scale=(("k_px", 0.5),)))
            rad = k
            if c.startswith("self"):
                r1 = self.near(Variant("rad", c, radial_bending=True))
                rad = self.near(Variant("rad", c, scale=(("k_px", 0.5),),
                                        radial_bending=True), r1) if r1 else None
            fl = None
            if c.endswith("new_aar") and rad is not None:
                fl = self.near(Variant("fl", c, scale=(("k_px", 0.5),),
                                       radial_bending=c.startswith("self"),
                                       wheel=(("flange_angle_deg", 65.0),), rail=()), rad)
            print(f"| {c} | {py} / {pw} | {cell(b, py, pw)} | {cell(k, py, pw)} | "
                  f"{cell(rad, py, pw)} | {cell(fl, py, pw) if fl else '- | -'} |")


    # ---- item 6: formulation hypotheses (curving offsets left out)
    def item6(self) -> None:
        """Readings of the paper's formulation that are not parameters: the curving
        offsets (model.md V-2, V-3) of some element rows left out, or the forced-steering
        law's lateral term without the primary mid-ordinate b^2 kappa/2
        (model.md §3.5). Each is reached by continuation in a factor alpha on the
        offsets, 1 (as built) -> 0 (left out)."""
        rows = eom
        hypotheses: list[tuple[str, tuple[slice, ...] | None]] = [
            ("every curving offset (PY, PZ, SY, FZ, B2, S2)",
             (rows.ROW_PY, rows.ROW_PZ, rows.ROW_SY, rows.ROW_FZ, rows.ROW_B2, rows.ROW_S2)),
            ("primary yaw offsets +-b kappa (PZ)", (rows.ROW_PZ,)),
            ("primary lateral mid-ordinate b^2 kappa/2 (PY, also in the steering law)",
             (rows.ROW_PY,)),
            ("secondary lateral offset (SY)", (rows.ROW_SY,)),
            ("the steering law's mid-ordinate only (forced-steered)", None),
        ]
        print("\n### Item 6. Curving offsets left out (steady Y [lb] / W [ft·lb/ft])\n")
        print("| offsets left out | " + " | ".join(CASES) + " |")
        print("|---|" + "---|" * len(CASES))
        print("| none (as built) | " + " | ".join(
            f"{self.baseline(c).row['Y']:.0f} / {self.baseline(c).row['W']:.1f}"
            for c in CASES) + " |")
        print("| paper | " + " | ".join(f"{PAPER_STEADY[c][0]} / {PAPER_STEADY[c][1]}"
                                        for c in CASES) + " |")
        for label, which in hypotheses:
            cells = []
            for c in CASES:
                if which is None and not c.startswith("forced"):
                    cells.append("–")
                    continue
                sol = self._without_offsets(c, which)
                cells.append("n.c." if sol is None else
                             f"{sol.row['Y']:.0f} / {sol.row['W']:.1f}")
            print(f"| {label} | " + " | ".join(cells) + " |")

    def _without_offsets(self, case: str, which: tuple[slice, ...] | None
                         ) -> Solution | None:
        """Continuation alpha 1 -> 0 on the offsets of ``which`` (None: on the steering
        law's mid-ordinate), from the case's baseline."""
        alpha = {"a": 1.0}
        base_frame_terms, base_offset = _ORIG_FRAME_TERMS, _ORIG_OFFSET

        def frame_terms(u: Any, p: Any) -> Any:
            fr = base_frame_terms(u, p)
            if which is None:
                return fr
            d0, dd0 = fr.d0.copy(), fr.dd0.copy()
            for r in which:
                d0[r] *= alpha["a"]
                dd0[r] *= alpha["a"]
            return dataclasses.replace(fr, d0=d0, dd0=dd0)

        def offset(Y_l: Any, Y_t: Any, *rest: Any) -> Any:
            a = alpha["a"] if which is None else 1.0
            return base_offset(a * np.asarray(Y_l), a * np.asarray(Y_t), *rest)

        sol: Solution | None = self.baseline(case)
        with _replaced(frame_terms, offset):
            a, step = 1.0, 0.25
            while a > 0.0 and step > 1e-3 and sol is not None:
                nxt = max(0.0, a - step)
                alpha["a"] = nxt
                trial = solve(Variant("offsets", case), z_of(sol.X), sol.modes, self.work)
                if trial is None:
                    step /= 2.0
                    continue
                sol, a = trial, nxt
            if a > 0.0:
                return None
        return sol


@contextlib.contextmanager
def _replaced(frame_terms: Callable[..., Any], offset: Callable[..., Any]) -> Iterator[None]:
    """eom.frame_terms and terms.steering_offset replaced while the block
    runs (the variants' own patching restores the module's originals after each solve,
    so the originals kept in this module are swapped too)."""
    global _ORIG_FRAME_TERMS, _ORIG_OFFSET
    keep = (_ORIG_FRAME_TERMS, _ORIG_OFFSET)
    _ORIG_FRAME_TERMS, _ORIG_OFFSET = frame_terms, offset
    eom.frame_terms, terms.steering_offset = frame_terms, offset
    try:
        yield
    finally:
        _ORIG_FRAME_TERMS, _ORIG_OFFSET = keep
        eom.frame_terms, terms.steering_offset = keep


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=REPO / "results" / "reproduce" / "runs",
                    help="directory of <case>/timeseries.parquet (start points): the runs "
                         "of `railcosim reproduce` (default: its default --out)")
    ap.add_argument("--work", type=Path, default=REPO / "build" / "calibration_study",
                    help="where variant contact tables are written")
    ap.add_argument("--items", default="1,2,3,4,5,6")
    args = ap.parse_args(argv)
    study = Study(args.runs, args.work)
    items: dict[str, Callable[[], None]] = {"1": study.item1, "2": study.item2,
                                            "3": study.item3, "4": study.item4,
                                            "5": study.item5, "6": study.item6}
    for k in args.items.split(","):
        items[k.strip()]()


if __name__ == "__main__":
    main()
