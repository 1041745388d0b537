"""The vehicle equations over one communication step as an affine system (model.md V-24).

With the inputs held and linear element laws (no hardening breakpoints), every term
of V-14 ... V-19 is affine in the 34 states except the friction damper's clipped law
(V-7). So, once per step,

    xdot = A x + b + B m(W x + w0),    m(w) = clip(c_o w, -T_o, T_o)

with ``A``, ``b`` assembled from the same element rows (``D``, ``k_el``, ``c_el``)
and frame terms as :func:`eom.derivatives_prepared`, ``W x + w0`` the two
trucks' yaw rates relative to the carbody and ``B`` the generalized accelerations of
a unit friction moment. One derivative is then one 34x34 product plus the two
damper rows, a few microseconds, instead of rebuilding the element forces. The
result equals :func:`eom.derivatives_prepared` to rounding (tested). ``A``
and ``b`` are :func:`terms.affine_system`, which the compiled kernels run too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .eom import SL_PW, SL_YW, FrameTerms, structure
from .layout import N_POS, N_ROWS, N_STATES, N_TR, N_WS, ROW_FZ
from .parameter_set import VehicleParams
from .suspension import friction_damper_moment
from .terms import affine_system, damper_regime

_V = slice(N_POS, 2 * N_POS)


@dataclass(frozen=True)
class AffineStep:
    """``xdot = A x + b + B clip(c_o (W x + w0), -T_o, T_o)`` over one step (V-24)."""

    A: np.ndarray  # (34, 34)
    b: np.ndarray  # (34,)
    W: np.ndarray  # (2, 34) truck-carbody relative yaw rate rows (V-7)
    w0: np.ndarray  # (2,) their curving offset rates
    B: np.ndarray  # (34, 2) accelerations of a unit friction-row magnitude
    c_o: float
    T_o: float

    def derivative(self, x: np.ndarray) -> np.ndarray:
        """The state derivative at ``x`` (V-24): ``m = -M_fz``, the friction law (V-7)."""
        return self.A @ x + self.b - self.B @ friction_damper_moment(
            self.T_o, self.c_o, self.W @ x + self.w0)

    def regime(self, x: np.ndarray) -> tuple[int, ...]:
        """Each truck's damper regime at ``x``: 0 in the viscous band, +1 / -1 saturated
        at +T_o / -T_o (V-7)."""
        m = self.c_o * (self.W @ x + self.w0)
        return tuple(damper_regime(m[j], self.T_o) for j in range(N_TR))

    def rk4_map(self, regime: tuple[int, int], h: float) -> tuple[np.ndarray, np.ndarray]:
        """One classical RK4 step of size ``h`` on the system with the damper regime
        frozen, as the affine map ``x -> P x + q`` (V-25).

        Frozen, the system is ``xdot = A_r x + b_r`` (in the band the damper row adds
        ``c_o B_j W_j`` to A, saturated it adds ``+-T_o B_j`` to b), and RK4 of a
        linear system is exactly ``P = I + Z + Z^2/2 + Z^3/6 + Z^4/24``, ``Z = h A_r``,
        ``q = h (I + Z/2 + Z^2/6 + Z^3/24) b_r``.
        """
        A, b = self.A.copy(), self.b.copy()
        for j, r in enumerate(regime):
            if r == 0:
                A += self.c_o * np.outer(self.B[:, j], self.W[j])
                b += self.c_o * self.w0[j] * self.B[:, j]
            else:
                b += r * self.T_o * self.B[:, j]
        Z = h * A
        eye = np.eye(len(b))
        # Horner: P = I + Z (I + Z/2 (I + Z/3 (I + Z/4)))
        S = eye + Z @ (eye + Z @ (eye + Z / 4.0) / 3.0) / 2.0  # I + Z/2 + Z^2/6 + Z^3/24
        P = eye + Z @ S
        q = h * (S @ b)
        return P, q


@dataclass(frozen=True)
class ParameterMatrices:
    """The parts of V-24 fixed by the parameter set."""

    A_T: np.ndarray  # transposed state matrix of the linear element laws (friction rows
    # zeroed), C-contiguous
    W: np.ndarray
    B: np.ndarray
    K: np.ndarray  # (18,) linear stiffness of each row, friction rows zeroed
    C: np.ndarray  # (18,) linear damping of each row, friction rows zeroed


_MATRICES: dict[int, tuple[VehicleParams, ParameterMatrices]] = {}


def parameter_matrices(p: VehicleParams) -> ParameterMatrices:
    """State matrix of the linear element laws, W and B of one parameter set (cached)."""
    hit = _MATRICES.get(id(p))
    if hit is not None and hit[0] is p:
        return hit[1]
    st = structure(p)
    linear = np.ones(N_ROWS)
    linear[ROW_FZ] = 0.0  # the friction rows are the nonlinear part
    K = st.k_el * linear
    C = st.c_el * linear
    A = np.zeros((N_STATES, N_STATES))
    A[0:N_POS, _V] = np.eye(N_POS)
    A[_V, 0:N_POS] = st.inv_m[:, None] * (st.DT_neg @ (K[:, None] * st.D))
    A[_V, _V] = st.inv_m[:, None] * (st.DT_neg @ (C[:, None] * st.D))
    W = np.zeros((N_TR, N_STATES))
    W[:, _V] = st.D[ROW_FZ]
    B = np.zeros((N_STATES, N_TR))
    B[_V] = st.inv_m[:, None] * st.DT_neg[:, ROW_FZ]
    const = ParameterMatrices(A_T=np.ascontiguousarray(A.T), W=W, B=B, K=K, C=C)
    if len(_MATRICES) > 64:
        _MATRICES.clear()
    _MATRICES[id(p)] = (p, const)
    return const


def affine_step(fr: FrameTerms, p: VehicleParams) -> AffineStep:
    """Assemble the affine form of V-14 ... V-19 for the held frame terms (V-24).

    Only for linear element laws (``structure(p).hardening`` False).
    """
    st = structure(p)
    if st.hardening:
        raise ValueError("affine_step: the hardening primary springs are not affine")
    const = parameter_matrices(p)
    none = np.zeros(N_POS)
    j_in = none if fr.j_in is None else fr.j_in
    j_pos = none if fr.j_pos is None else fr.j_pos
    A_T, b = affine_system(const.A_T, const.K, const.C, st.DT_neg, st.inv_m, p.I_wy, fr.d0,
                           fr.dd0, fr.frame_acc, fr.pend, fr.q_in0, j_in[SL_YW], j_in[SL_PW],
                           j_pos[SL_YW], fr.spin0,
                           none[0:N_WS] if fr.j_spin is None else fr.j_spin)
    return AffineStep(A=np.ascontiguousarray(A_T.T), b=b, W=const.W,
                      w0=np.array(fr.dd0[ROW_FZ]), B=const.B, c_o=float(p.c_o),
                      T_o=float(p.T_o))
