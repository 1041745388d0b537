"""Index layouts of the Vehicle's arrays, derived from names (docs/model.md §3).

Every position in the state vector, the generalized coordinates, the stations,
the suspension element rows, the compiled kernels' input and output arrays and
their scalar parameter vector is computed here from a tuple of names, with the
sizes of the variable table (:mod:`interface`): no other module writes
a literal offset. The kernels read the integer constants below as compile-time
constants.
"""

from __future__ import annotations

from collections.abc import Iterable

from .interface import N_STATIONS, N_TRUCKS, N_WHEELSETS, VARIABLES

N_WS, N_TR = N_WHEELSETS, N_TRUCKS
#: wheelsets per truck: wheelset i is in truck i // WS_PER_TRUCK
WS_PER_TRUCK = N_WS // N_TR

_SIZE = {v.name: v.size or 1 for v in VARIABLES}


def blocks(rows: Iterable[tuple[str, int]]) -> dict[str, slice]:
    """``name -> slice`` of consecutive blocks of the given sizes."""
    out: dict[str, slice] = {}
    k = 0
    for name, n in rows:
        out[name] = slice(k, k + n)
        k += n
    return out


def _sized(names: Iterable[str]) -> tuple[tuple[str, int], ...]:
    """``(name, size)`` of outputs/inputs of the variable table."""
    return tuple((n, _SIZE[n]) for n in names)


def total(layout: dict[str, slice]) -> int:
    """Length of the array of a layout."""
    return max(s.stop for s in layout.values())


# ------------------------------------------------------------------- stations (V-1)
#: the stations: wheelsets 1..4, truck 1, truck 2, carbody (the inputs' order)
STATION = blocks((("ws", N_WS), ("T", N_TR), ("c", 1)))
ST_WS, ST_T = STATION["ws"], STATION["T"]
ST_C = STATION["c"].start
assert total(STATION) == N_STATIONS

# --------------------------------------------------- states and coordinates (§3.8)
#: the body coordinates in the order of the positions q, each (position, rate) an
#: output of the table of the same name
COORDINATES = (("y_ws", "vy_ws"), ("psi_ws", "dpsi_ws"), ("y_T", "vy_T"), ("psi_T", "dpsi_T"),
               ("y_c", "vy_c"), ("psi_c", "dpsi_c"), ("phi_c", "dphi_c"))
#: the state vector: the positions, their rates, the wheelset spin speeds
STATE_ROWS = _sized([q for q, _ in COORDINATES] + [v for _, v in COORDINATES] + ["omega_ws"])
STATE = blocks(STATE_ROWS)
N_STATES = total(STATE)
#: the positions q (the first block of the state) and the rates v (the second)
N_POS = STATE[COORDINATES[0][1]].start
Q = {q: STATE[q] for q, _ in COORDINATES}  #: slices of q (and of the state)
Q_YW, Q_PW, Q_YT, Q_PT = Q["y_ws"], Q["psi_ws"], Q["y_T"], Q["psi_T"]
Q_YC, Q_PC, Q_FC = Q["y_c"].start, Q["psi_c"].start, Q["phi_c"].start
X_OMEGA = STATE["omega_ws"]
#: the rates v of the positions (the second block of the state)
RATES = slice(N_POS, X_OMEGA.start)
#: a wheelset's own states: lateral displacement, yaw, their rates, the spin
WHEELSET_STATES = ("y_ws", "psi_ws", "vy_ws", "dpsi_ws", "omega_ws")


def wheelset_states(i: int) -> tuple[int, ...]:
    """The state rows of wheelset ``i`` (0 based) in :data:`WHEELSET_STATES`' order."""
    return tuple(STATE[name].start + i for name in WHEELSET_STATES)
#: the state's names: ``y_ws[1]`` ... (the slave writes each to its output)
STATE_NAMES: tuple[str, ...] = tuple(
    name if n == 1 and _SIZE[name] == 1 else f"{name}[{i}]"
    for name, n in STATE_ROWS for i in range(1, n + 1))

# ---------------------------------------------------------- element rows (§3.3-§3.5)
ELEMENT = blocks((("py", N_WS), ("pz", N_WS), ("sy", N_TR), ("sx", N_TR), ("fz", N_TR),
                  ("b2", N_TR), ("s2", N_TR)))
ROW_PY = ELEMENT["py"]  #: primary lateral, per wheelset (V-5)
ROW_PZ = ELEMENT["pz"]  #: primary yaw (longitudinal spring pair), per wheelset (V-6)
ROW_SY = ELEMENT["sy"]  #: secondary lateral, per truck (V-8)
ROW_SX = ELEMENT["sx"]  #: secondary vertical pair (roll), per truck (V-8)
ROW_FZ = ELEMENT["fz"]  #: centre-plate yaw friction damper, per truck (V-7)
ROW_B2 = ELEMENT["b2"]  #: interaxle bending in series with the steering offset (V-9, V-10)
ROW_S2 = ELEMENT["s2"]  #: interaxle shear (V-9)
N_ROWS = total(ELEMENT)

# ------------------------------------------------------------ the kernels' arrays
#: the held inputs the kernels read, one view of the slave's flat array (table order)
INPUT_ROWS = _sized(("Fy_ws", "Mz_ws", "Tspin_ws", "kappa", "dkappa_ds", "phi_se",
                     "dphi_se_ds", "dFy_dvy_ws", "dMz_ddpsi_ws", "dTspin_domega_ws",
                     "dFy_dy_ws"))
U = blocks(INPUT_ROWS)
N_INPUTS = total(U)
U_FY, U_MZ, U_TS = U["Fy_ws"].start, U["Mz_ws"].start, U["Tspin_ws"].start
U_K, U_DK = U["kappa"].start, U["dkappa_ds"].start
U_PH, U_DPH = U["phi_se"].start, U["dphi_se_ds"].start
U_JV, U_JP = U["dFy_dvy_ws"].start, U["dMz_ddpsi_ws"].start
U_JS, U_JY = U["dTspin_domega_ws"].start, U["dFy_dy_ws"].start

#: the outputs of the element forces and wheel loads, in the order of their array
OUTPUT_ROWS = _sized(("Q_L", "Q_R", "F_py", "M_pz", "F_sy", "M_sx", "M_fz", "M_b2", "F_s2",
                      "gamma_b", "w_rel_T"))
OUT = blocks(OUTPUT_ROWS)
N_OUTPUTS = total(OUT)
O_QL, O_QR, O_GAMMA, O_WREL = (OUT[n].start for n in ("Q_L", "Q_R", "gamma_b", "w_rel_T"))

#: the scalar parameters (``VehicleParams`` fields) of the shared formulas, in the
#: order of their vector ``pv`` (``eom.structure``)
PARAMETERS = ("b", "l_s", "h_cs", "z_T", "z_c", "z_s", "m_w", "m_T", "m_c", "I_wy", "I_wz",
              "G", "forced", "c_o", "T_o", "r_o", "a")
_P = {name: i for i, name in enumerate(PARAMETERS)}
P_B, P_LS, P_HCS, P_ZT, P_ZC, P_ZS = (_P[n] for n in ("b", "l_s", "h_cs", "z_T", "z_c", "z_s"))
P_MW, P_MT, P_MC, P_IWY, P_IWZ = (_P[n] for n in ("m_w", "m_T", "m_c", "I_wy", "I_wz"))
P_G, P_FORCED, P_CO, P_TO, P_RO, P_A = (_P[n] for n in ("G", "forced", "c_o", "T_o", "r_o",
                                                        "a"))
