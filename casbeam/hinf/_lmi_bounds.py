"""Riccati-side helpers of the LMI synthesis: the regular side's bound, frequency scaling, and
the regularised plant of the reconstruction (:func:`regularised`).

:mod:`casbeam.hinf.lmi` certifies a verified loop by a lower bound on the LMI optimum.  On a
singular plant of which one channel is regular, that bound is the optimum of the regular side's
projected LMI alone (``R >= 0`` instead of the coupling).  For D12 of full column rank the
R-LMI is the full-information problem (Gahinet & Apkarian 1994, sec. 5; Zhou, Doyle & Glover
1996, thm 16.9): it is feasible at gamma exactly when the X-Hamiltonian has a stabilising
solution ``X >= 0``, and dually the S-LMI (D21 of full row rank) with the Y-Hamiltonian.  The
bisection on that test, :func:`regular_side_bound`, is the same number as the decoupled SDP
bound (COMPleib DLR3, n = 40: 82.6819731762 against the SDP's 82.68197325) at the cost of
~60 Schur decompositions instead of one interior-point solve of a (n + p1 - m2 + m1)-order cone
(CSE2, n = 60: the SDP ran 16 iterations of ~3 CPU-s and ended in NumericalError; the
bisection takes 0.4 CPU-s).  It is a lower bound only where the test is exact: a bracket
whose upper end does not pass (imaginary-axis zeros of the channel, where the infimum is not
attained) gives no bound, and the caller falls back to the SDP.

Frequency scaling (:func:`freq_scaled`): ``s = alpha s'`` maps ``(A, B, C, D)`` to
``(A / alpha, B / sqrt(alpha), C / sqrt(alpha), D)`` with the same H-infinity norm.  A plant
whose A has a norm of 1e2 - 1e3 against unit-norm channels (COMPleib JE2: balanced ||A|| 522,
D12 ~ 0.03 - 0.06 next to B2 ~ 1; CM1: ||A|| 279) gives Clarabel a cone program it cannot
solve (NumericalError at iteration 1 on JE2, after 19 on CM1); at ``alpha`` = ||A|| rounded to
a power of two (JE2 512, CM1 256) it is solved in 36 and 26 iterations.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..lti import LTISystem
from ._common import Plant

__all__: list[str] = []

#: relative width at which the bisection of :func:`regular_side_bound` stops (far below the
#: certificate's 1e-4; each step is two Schur decompositions of order 2n)
_BISECT_RTOL = 1e-8
#: frequency scaling is applied only when the balanced ||A|| is beyond this (a factor of 16
#: was not enough on CM1, 256 was: the retry is for data spanning decades, not for O(1) ones)
_FREQ_MIN = 64.0


def _side_test(pl: Plant, side: str):
    """``feasible(g) -> bool``: the X- (side "R") or Y-Hamiltonian (side "S") test at g."""
    from .riccati import _GammaTest
    if side == "S":
        # the S-LMI of the plant is the R-LMI of its dual (A', C', B', D')
        pl = Plant(pl.A.T, pl.C1.T, pl.C2.T, pl.B1.T, pl.B2.T, pl.D11.T, pl.D21.T, pl.D12.T,
                   pl.D22.T)
    n, _m1, m2, _p1, _p2 = pl.dims
    test = _GammaTest(pl)
    # the part of D11 that no control reaches: gamma must exceed its norm (and then the
    # Hamiltonian's R(gamma) is invertible)
    Q = np.linalg.qr(pl.D12, mode="complete")[0][:, m2:] if m2 else np.eye(pl.D11.shape[0])
    d0 = np.linalg.norm(Q.T @ pl.D11, 2) if pl.D11.size and Q.size else 0.0

    def feasible(g: float) -> bool:
        if not g > d0:
            return False
        d: dict = {}
        try:
            X, _why = test._solve("X", g, d)
        except np.linalg.LinAlgError:
            return False
        if X is None:
            return False
        if n == 0:
            return True
        e = np.linalg.eigvalsh(X)
        return bool(e[0] >= -1e-9 * max(1.0, abs(e[-1])))      # the Riccati path's tolerance
    return feasible, d0


def regular_side_bound(pl: Plant, side: str, top: float = 1e12) -> float | None:
    """Optimum of one side's projected LMI (a lower bound on gamma_opt), by bisection.

    Parameters
    ----------
    pl : Plant
        The (scaled) plant, D22 = 0; for ``side="R"`` D12 of full column rank, for ``"S"``
        D21 of full row rank.
    side : {"R", "S"}
        Which projected LMI (see the module docstring).
    top : float
        Largest gamma tried for the upper end of the bracket.

    Returns
    -------
    float or None
        The largest gamma found where the Hamiltonian test fails (within 1e-8 relative of the
        one where it passes), or None when no gamma up to ``top`` passes.

    Examples
    --------
    Scalar plant a = 0, ``z = [x; u]``, ``y = x + w2``: the R-LMI alone needs g >= 1.

    >>> pl = Plant(np.zeros((1, 1)), np.array([[1.0, 0.0]]), np.array([[1.0]]),
    ...            np.array([[1.0], [0.0]]), np.array([[1.0]]), np.zeros((2, 2)),
    ...            np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), np.zeros((1, 1)))
    >>> round(regular_side_bound(pl, "R"), 6)
    1.0
    """
    feasible, d0 = _side_test(pl, side)
    hi = max(1.0, 2.0 * d0)
    while not feasible(hi):
        hi *= 4.0
        if hi > top:
            return None
    lo = d0 if d0 > 0 else hi
    while lo > 0 and feasible(lo):
        lo *= 0.25
        if lo < 1e-14 * hi:
            return 0.0                       # feasible down to rounding: the bound is 0
    while hi / max(lo, 1e-300) - 1.0 > _BISECT_RTOL:
        mid = np.sqrt(lo * hi) if lo > 0 else 0.5 * hi
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return float(lo)


def freq_factors(pl: Plant, balanced_A: np.ndarray) -> tuple[float, ...]:
    """Frequency scalings to retry with: ||A||_2 rounded to a power of two, of the balanced
    and of the user's A, where beyond _FREQ_MIN (none when both are O(1)).

    The projected LMIs are the same for any alpha (a congruence maps one into the other, with
    the same R and S); what changes is the orthonormal basis of the projections, hence the
    cone program's data.  Which alpha works was measured, not derived: JE2 (balanced ||A||
    522) at 64 and 1024; CM1 (balanced 19, user 279) at 256, not at 16.
    """
    out = []
    for A in (balanced_A, pl.A):
        a = float(np.linalg.norm(A, 2)) if A.size else 0.0
        f = float(2.0 ** np.round(np.log2(a))) if a > _FREQ_MIN else 1.0
        if f != 1.0 and f not in out:
            out.append(f)
    return tuple(out)


def freq_scaled(pl: Plant, alpha: float) -> Plant:
    """The plant in the frequency variable ``s' = s / alpha`` (same norm for any controller
    mapped by :func:`freq_unscaled`)."""
    if alpha == 1.0:
        return pl
    r = np.sqrt(alpha)
    return Plant(pl.A / alpha, pl.B1 / r, pl.B2 / r, pl.C1 / r, pl.C2 / r, pl.D11, pl.D12,
                 pl.D21, pl.D22)


def freq_unscaled(K: LTISystem, alpha: float) -> LTISystem:
    """A controller of :func:`freq_scaled`'s plant as one of the original plant.

    Examples
    --------
    >>> K = freq_unscaled(LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.5]]), 4.0)
    >>> K.A.tolist(), K.B.tolist(), K.D.tolist()
    ([[-4.0]], [[2.0]], [[0.5]])
    """
    if alpha == 1.0:
        return K
    r = np.sqrt(alpha)
    Ak, Bk, Ck, Dk = K.matrices()
    return LTISystem(alpha * Ak, r * Bk, r * Ck, Dk)


def regularised(pl: Plant, eps: float, eps_x: float = 0.0) -> Plant:
    """``z_aug = [z; eps u]``, ``y = C2 x + D21 w + eps v_y`` (D12, D21 of full rank); with
    ``eps_x > 0`` also ``eps_x x`` in z and ``eps_x v_x`` in the state equation (removes
    imaginary-axis zeros of the two channels)."""
    n, m1, m2, p1, p2 = pl.dims
    Z, I = np.zeros, np.eye
    k = n if eps_x > 0 else 0
    return Plant(pl.A, np.hstack([pl.B1, eps_x * I(n)[:, :k], Z((n, p2))]), pl.B2,
                 np.vstack([pl.C1, eps_x * I(n)[:k], Z((m2, n))]), pl.C2,
                 sla.block_diag(pl.D11, Z((k, k)), Z((m2, p2))),
                 np.vstack([pl.D12, Z((k, m2)), eps * I(m2)]),
                 np.hstack([pl.D21, Z((p2, k)), eps * I(p2)]), pl.D22)
