"""Private numerical helpers shared by the control modules (no public names)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .. import _validate as _v
from ..errors import CasbeamError
from .components import _OUT_OF_PLANE, ModalDamping, RayleighDamping


def _abcd(obj) -> tuple:
    if isinstance(obj, (tuple, list)) and len(obj) == 4:
        mats = obj
    elif all(hasattr(obj, k) for k in "ABCD"):
        mats = (obj.A, obj.B, obj.C, obj.D)
    else:
        raise TypeError(f"expected a state-space object or an (A, B, C, D) tuple, got "
                        f"{type(obj).__name__}")
    A, B, C, D = (np.atleast_2d(np.array(m, dtype=float)) for m in mats)
    n = A.shape[0]
    if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n or D.shape != (C.shape[0],
                                                                              B.shape[1]):
        if n == 0 and A.size == 0:
            pass
        else:
            raise ValueError(f"inconsistent state-space shapes A{A.shape} B{B.shape} C{C.shape} "
                             f"D{D.shape}")
    for name, m in zip("ABCD", (A, B, C, D)):
        if not np.all(np.isfinite(m)):
            raise ValueError(f"{name} must contain only finite numbers")
    return A, B, C, D


def _dense(name, a) -> np.ndarray:
    if hasattr(a, "toarray"):
        a = a.toarray()
    arr = _v.finite_array(name, a)
    return np.atleast_2d(arr)


def _sym(a):
    return 0.5 * (a + a.T)


def _eig(M, K):
    """Generalised symmetric eigenproblem; mass-normalised modes, ascending frequency."""
    try:
        lam, phi = sla.eigh(_sym(K), _sym(M))
    except np.linalg.LinAlgError as exc:
        raise CasbeamError(f"eigen-decomposition of (K, M) failed ({exc}); check that M is "
                           "positive definite and the model is clamped") from None
    if lam[0] <= 0:
        raise CasbeamError(f"stiffness matrix is not positive definite (lowest eigenvalue "
                           f"{lam[0]:.3e}); a free-floating or buckled model has no static plant")
    return np.sqrt(lam), phi


def _damping_matrix(M, K, damping):
    if isinstance(damping, RayleighDamping):
        return damping.sigma * M + damping.tau * K
    if isinstance(damping, ModalDamping):
        w, phi = _eig(M, K)
        zeta = damping.ratios(w.size)
        MP = M @ phi
        return _sym(MP @ np.diag(2.0 * zeta * w) @ MP.T)
    raise TypeError(f"damping must be RayleighDamping or ModalDamping, got "
                    f"{type(damping).__name__}")


def _dof(model, node, comp):
    try:
        idx = model.dof_index(node, comp)
    except (KeyError, ValueError, IndexError):
        return None
    if idx is None or int(idx) < 0:
        return None
    return int(idx)


def _classify_planes(model, phi, n):
    """'in-plane' when the mode's kinetic energy lies in the XY DOFs (ux, uy, rz)."""
    nodes = np.asarray(getattr(model, "node_coords", np.zeros((0, 3))))
    mask = np.zeros(n, dtype=bool)
    for node in range(nodes.shape[0]):
        for comp in _OUT_OF_PLANE:
            i = _dof(model, node, comp)
            if i is not None:
                mask[i] = True
    M = _dense("model.M", model.M)
    out_frac = np.einsum("ij,ij->j", phi * mask[:, None], M @ (phi * mask[:, None]))
    return np.where(out_frac > 0.5, "out-of-plane", "in-plane")


def _select_modes(omega, planes_all, modes, planes, n_modes):
    if modes is not None:
        if planes is not None:
            raise ValueError("give either modes or planes, not both")
        idx = np.unique(np.asarray(modes, dtype=int))
        if idx.size == 0 or idx[0] < 0 or idx[-1] >= omega.size:
            raise ValueError(f"modes must be indices in [0, {omega.size - 1}], got {modes!r}")
        return idx
    if planes is not None and planes not in ("in-plane", "out-of-plane"):
        raise ValueError(f"planes must be 'in-plane' or 'out-of-plane', got {planes!r}")
    cand = np.arange(omega.size) if planes is None else np.flatnonzero(planes_all == planes)
    if n_modes is None:
        raise ValueError("n_modes is required when selecting modes by plane")
    k = int(n_modes)
    if k < 1 or k > cand.size:
        raise ValueError(f"n_modes = {n_modes!r} out of range [1, {cand.size}]")
    return cand[:k]


def _count(name: str, value, low: int) -> int:
    """``value`` as an int >= ``low``; integral floats (``100.0``) are accepted as before."""
    if isinstance(value, bool):
        raise TypeError(f"{name} must be an integer >= {low}, got {value!r}")
    try:
        v = int(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an integer >= {low}, got {value!r}") from None
    if v != value:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if v < low:
        raise ValueError(f"{name} must be >= {low}, got {value!r}")
    return v


def _uniform_time(name, t) -> np.ndarray:
    t = _v.finite_array(name, t, ndim=1)
    if t.size < 1:
        raise ValueError(f"{name} must have at least one sample")
    if t.size > 1:
        d = np.diff(t)
        if np.any(d <= 0) or np.ptp(d) > 1e-9 * max(d[0], 1e-300) * t.size:
            raise ValueError(f"{name} must be a uniform, strictly increasing time grid")
    return t


def _dc(sys):
    A, B, C, D = sys
    return D - C @ np.linalg.solve(A, B)


def _reachable(A, B) -> np.ndarray:
    """Mask of the states reachable from the columns of ``B`` through the nonzero pattern of A.

    Structural (exact zeros, no tolerance): a state outside the mask has ``B[i] == 0`` and
    ``A[i, j] == 0`` for every state ``j`` inside, so started at zero it stays exactly zero
    whatever the input.  The full-order plant of a planar rod is the case in point: the tip
    forces and the cable act in the plane, and the out-of-plane half of the FE states is never
    driven (the in-plane and out-of-plane DOFs decouple exactly).
    """
    nz = np.asarray(A) != 0
    seen = np.any(np.asarray(B) != 0, axis=1)
    front = seen.copy()
    while front.any():
        front = np.any(nz[:, front], axis=1) & ~seen
        seen |= front
    return seen


def _poles(A, B) -> np.ndarray:
    """``eig(A)`` from two smaller eigenproblems: the states reachable from ``B`` and the rest.

    Ordered (reachable, rest), ``A`` is block triangular (:func:`_reachable`: the rest is
    not fed by the reachable states), so its eigenvalues are those of the two diagonal
    blocks (the full-order loop of a planar rod: in-plane with controller, out-of-plane).
    """
    A = np.asarray(A, dtype=float)
    live = _reachable(A, B)
    if live.all() or not live.any():
        return np.linalg.eigvals(A)
    return np.concatenate([np.linalg.eigvals(A[np.ix_(live, live)]),
                           np.linalg.eigvals(A[np.ix_(~live, ~live)])])


def _structural(A, B, C):
    """States that are reachable from ``B`` and observable from ``C`` (:func:`_reachable`).

    The dropped states do not enter the transfer function ``C (sI - A)^-1 B + D``: ordered
    (kept, dropped) the matrices are block triangular, so the transfer of the kept block
    alone is the same function, and ``eig(A)`` is ``eig`` of the kept block together with
    ``eig`` of the dropped one.
    """
    return _reachable(A, B) & _reachable(np.asarray(A).T, np.asarray(C).T)


def _reduced(sys):
    """``(A, B, C, D)`` on the states of :func:`_structural` and the eigenvalues of the dropped
    block (empty when nothing is dropped)."""
    A, B, C, D = _abcd(sys)
    keep = _structural(A, B, C)
    if keep.all():
        return (A, B, C, D), np.zeros(0, complex)
    drop = ~keep
    lam = np.linalg.eigvals(A[np.ix_(drop, drop)])
    return (A[np.ix_(keep, keep)], B[keep], C[:, keep], D), lam


def _hinf(sys) -> float:
    """H-infinity norm by casbeam.hinf's level-set algorithm (inf for an unstable loop: the
    callers report instability themselves, so no warning).

    The level set is computed on the structurally reachable and observable states only
    (:func:`_reduced`: the same transfer function on about half the states of the planar
    rod's full-order loops, 4x less CPU for the report's norms) when the dropped states are
    clearly stable; when one of them is not (or is nearly marginal), the whole system goes
    to ``hinfnorm``, which then returns inf as before.
    """
    from ..hinf import hinfnorm

    red, lam = _reduced(sys)
    # 1e-8 relative: four decades beyond hinfnorm's own on-axis test (1e-12 |p|), so a pole
    # hinfnorm would call marginal is never dropped
    if lam.size and not np.all(lam.real < -1e-8 * np.maximum(np.abs(lam), 1e-300)):
        red = sys
    if np.shape(red[0])[0] == 0:
        D = np.asarray(red[3], dtype=float)
        return float(np.linalg.norm(D, 2)) if D.size else 0.0
    return float(hinfnorm(red, unstable="ignore")[0])


def _freq_eig(A, B, C, D, w):
    """``C (jw I - A)^-1 B + D`` on a grid via an eigen-decomposition (fast for long grids).

    On the structurally reachable and observable states (:func:`_structural`): the same
    transfer function from a smaller eigenproblem.
    """
    A, B, C, D = (np.asarray(m, dtype=float) for m in (A, B, C, D))
    w = np.asarray(w, dtype=float)
    keep = _structural(A, B, C)
    if not keep.any():       # no state is both driven and seen: the transfer is D
        return np.broadcast_to(D.astype(complex), (w.size,) + D.shape).copy()
    if not keep.all():
        A, B, C = A[np.ix_(keep, keep)], B[keep], C[:, keep]
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) > 1e10:  # defective / ill-conditioned: fall back to solves
        eye = np.eye(A.shape[0])
        return np.array([C @ np.linalg.solve(1j * wi * eye - A, B) + D for wi in w])
    CV = C @ V
    WB = np.linalg.solve(V, B)
    return np.einsum("pi,wi,im->wpm", CV, 1.0 / (1j * w[:, None] - lam[None, :]), WB) + D

