"""Multi-model fixed-order H-infinity synthesis by nonsmooth optimisation.

Minimise ``max_i ||F_l(P_i, K)||_inf`` over the matrices of a controller ``K`` of a chosen
order, for a set of generalized plants ``P_i`` (which may have different state dimensions):
the problem of MATLAB's ``hinfstruct``/``systune`` and of HIFOO.  It is nonconvex and
nonsmooth, so the answer is a local optimum; it is made good by many starts and made safe
by verifying every returned controller on every plant with the independent
:func:`casbeam.hinfnorm`.

Method (Apkarian & Noll 2006, "Nonsmooth H-infinity synthesis", IEEE TAC 51(1); Burke,
Henrion, Lewis & Overton 2006, "HIFOO", IFAC ROCOND; Lewis & Overton 2013, "Nonsmooth
optimization via quasi-Newton methods", Math. Program. 141):

* with ``D22 = 0`` the closed loop is affine in ``Om = [[Ak, Bk], [Ck, Dk]]``:
  ``Acl = A0 + Bb Om Cb``, ``Bcl = B0 + Bb Om D21b``, ``Ccl = C0 + D12b Om Cb``,
  ``Dcl = D11 + D12b Om D21b``;
* at a point where the peak frequency ``w*`` and the largest singular value of
  ``T(j w*)`` are unique, ``||T||_inf`` is differentiable with gradient
  ``Re(conj(L' u) (R v)^T)`` where ``u, v`` are the singular vectors,
  ``L = Ccl (j w* I - Acl)^-1 Bb + D12b`` and ``R = Cb (j w* I - Acl)^-1 Bcl + D21b``;
  the worst plant's gradient is a (Clarke) subgradient of the max;
* the spectral abscissa ``max_i max Re eig(Acl_i)`` is minimised first from an
  unstabilising start (gradient ``Re(conj(Bb' w) (Cb v)^T / (w' v))`` with ``v, w`` the right
  and left eigenvectors of the rightmost eigenvalue);
* both are minimised by BFGS with the weak Wolfe line search of Lewis & Overton, which
  converges on nonsmooth functions like these in practice (HIFOO's engine); when the line
  search fails at a kink, gradient-sampling steps (Burke, Lewis & Overton 2005: the
  least-norm convex combination of gradients sampled nearby) with shrinking radii get it
  moving again, and BFGS restarts.

Starts: the given controllers, single-model Riccati designs for (a selection of) the plants
reduced by balanced truncation to the chosen order, and seeded random low-gain controllers
(which keep the open-loop-stable plants stable).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from .. import _threads
from .._display import SummaryMixin
from ..errors import AssumptionError, InaccurateSolutionWarning, SynthesisError
from ..lti import LTISystem, as_lti, is_stable, lft, partition, static_gain
from .norm import hinfnorm

__all__ = ["StructuredResult", "balanced_truncation", "hinfstruct"]

#: relative tolerance of the Hamiltonian norm inside the optimisation (the returned gamma is
#: recomputed at hinfnorm's default 1e-10)
_NORM_TOL = 1e-9
#: Armijo and curvature constants of the weak Wolfe line search (Lewis & Overton 2013)
_C1, _C2 = 1e-4, 0.5


@dataclass(frozen=True, repr=False, eq=False)
class StructuredResult(SummaryMixin):
    """Result of :func:`hinfstruct`.

    Attributes
    ----------
    controller : LTISystem
        Fixed-order controller ``u = K y`` (``.A .B .C .D``), balanced realisation.
    gamma : float
        Verified worst closed-loop norm ``max_i ||F_l(P_i, K)||_inf``, each closed loop built
        with :func:`casbeam.lti.lft` and measured with :func:`casbeam.hinfnorm` (independent
        of the optimiser's own closed-loop formulas).
    norms : ndarray
        ``||F_l(P_i, K)||_inf`` of every plant (same order as the plants).
    order : int
        Controller order.
    start_labels : tuple of str
        Name of every start (``"given 0"``, ``"riccati plant 3"``, ``"random 1"``, ...).
    start_gammas : ndarray
        Worst norm of every start before optimisation (``inf`` if it destabilises a plant).
    final_gammas : ndarray
        Worst norm reached from every start (``inf`` if never stabilised).
    best_start : int
        Index of the start the returned controller came from.
    iterations : int
        BFGS iterations summed over the starts.
    function_evaluations : int
        Objective evaluations (one closed-loop norm per plant each).
    solve_time : float
        Wall time [s].
    diagnostics : dict
        ``peak_frequencies`` [rad/s] of every plant, ``active_plants`` (within 1e-3 of the
        worst), ``stabilisation_failures``, ``stop_reasons`` of every start (``"max_iter"``:
        more iterations may still improve; the answer is a local optimum in any case, while
        ``gamma`` is always the verified norm), ``optimiser_gamma``.

    Examples
    --------
    Get one from :func:`hinfstruct`:

    >>> from casbeam.hinf import hinfstruct
    >>> P = ([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...      [[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    >>> r = hinfstruct([P], 1, 1, 0, n_random=1)
    >>> r.order, bool(r.gamma == max(r.norms))
    (0, True)
    """

    controller: LTISystem
    gamma: float
    norms: np.ndarray
    order: int
    start_labels: tuple
    start_gammas: np.ndarray
    final_gammas: np.ndarray
    best_start: int
    iterations: int
    function_evaluations: int
    solve_time: float
    diagnostics: dict = field(default_factory=dict)

    def _summary(self):
        return [("gamma", self.gamma), ("order", self.order), ("plants", len(self.norms)),
                ("starts", len(self.start_labels)), ("best_start", self.start_labels[self.best_start]),
                ("solve_time_s", self.solve_time)]


# ---------------------------------------------------------------------------- fast norm
class _Resp:
    """``sigma_max(G(j w))`` through one eigendecomposition of ``A`` (cheap for many w)."""

    def __init__(self, A, B, C, D, lam, V):
        self.A, self.B, self.C, self.D = A, B, C, D
        self.lam = lam
        if V is not None and np.linalg.cond(V) > 1e8:
            V = None              # nearly defective: fall back to solves
        if V is not None:
            self.CV = C @ V
            self.VB = np.linalg.solve(V, B)
        self.V = V

    def __call__(self, w):
        w = np.asarray(w, dtype=float)
        fin = np.isfinite(w)
        G = np.empty((w.size,) + self.D.shape, dtype=complex)
        G[~fin] = self.D
        wf = w[fin]
        if self.V is not None:
            G[fin] = (self.CV[None] / (1j * wf[:, None] - self.lam)[:, None, :]) @ self.VB \
                + self.D
        else:
            n = self.A.shape[0]
            for i, wi in zip(np.flatnonzero(fin), wf):
                G[i] = self.C @ np.linalg.solve(1j * wi * np.eye(n) - self.A, self.B) + self.D
        return np.linalg.svd(G, compute_uv=False)[:, 0]


def _polish(sig, gl, wpk):
    """Refine a peak by parabolic steps in log frequency (the level-set crossings are
    accurate only to ~sqrt(eps), the gain near its maximum is quadratic)."""
    x0, h = np.log(wpk), 1e-4
    for _ in range(6):
        x = x0 + np.array([-h, 0.0, h])
        f = sig(np.exp(x))
        j = int(np.argmax(f))
        if f[j] > gl:
            gl, wpk = float(f[j]), float(np.exp(x[j]))
        den = f[0] - 2.0 * f[1] + f[2]
        if not den < 0:
            if j == 1:
                break             # flat to rounding at this scale
            x0 = x[j]             # not concave here: move uphill
            continue
        step = float(np.clip(0.5 * h * (f[0] - f[2]) / den, -h, h))
        x0 = x0 + step
        if abs(step) < 1e-10:
            break
        h = max(abs(step), 1e-9)
    fx = float(sig(np.array([np.exp(x0)]))[0])
    if fx > gl:
        gl, wpk = fx, float(np.exp(x0))
    return float(gl), float(wpk)


def _fast_norm(A, B, C, D, tol: float = _NORM_TOL, max_iter: int = 30, hint=()):
    """``(||G||_inf, peak frequency)`` by the plain level-set iteration; ``(inf, nan)`` if
    ``A`` has an eigenvalue with ``Re >= 0``.

    The optimiser's own norm (Bruinsma & Steinbuch 1990 without the certification of
    :func:`casbeam.hinfnorm`, which is several times slower): it only steers the search, and
    every returned controller is verified by :func:`casbeam.hinfnorm`.
    """
    try:
        p, V = np.linalg.eig(A)
    except np.linalg.LinAlgError:
        p, V = np.linalg.eigvals(A), None
    if p.size and np.max(p.real) >= -1e-12 * max(1.0, np.max(np.abs(p))):
        return float("inf"), float("nan")
    dn = float(np.linalg.norm(D, 2)) if D.size else 0.0
    sig = _Resp(A, B, C, D, p, V)
    # hint: the peak frequencies of nearby points (the optimiser's last iterates)
    cand = np.unique(np.concatenate([[0.0], np.abs(p.imag), np.abs(p), np.asarray(hint, float)]))
    vals = sig(cand)
    k = int(np.argmax(vals))
    gl, wpk = float(vals[k]), float(cand[k])
    if dn >= gl:
        gl, wpk = dn, float("inf")
    if gl == 0.0:
        return 0.0, 0.0
    m, q = D.shape[1], D.shape[0]
    for _ in range(max_iter):
        gam = (1.0 + 2.0 * tol) * gl
        R = D.T @ D - gam**2 * np.eye(m)
        S = D @ D.T - gam**2 * np.eye(q)
        H11 = A - B @ np.linalg.solve(R, D.T @ C)
        H = np.block([[H11, -gam * B @ np.linalg.solve(R, B.T)],
                      [gam * C.T @ np.linalg.solve(S, C), -H11.T]])
        lam = np.linalg.eigvals(H)
        # loose on purpose: at a sharp peak the crossing pair is nearly defective and its
        # computed real parts are ~sqrt(eps); a false positive only costs evaluations
        on = np.abs(lam.real) <= 1e-4 * np.maximum(np.abs(lam), 1e-8 * np.max(np.abs(lam)))
        w = np.unique(np.abs(lam[on].imag))
        if w.size == 0:
            break
        if w.size > 1:
            lo, hi = w[:-1], w[1:]
            w = np.concatenate([w, np.where(lo > 0, np.sqrt(lo * hi), 0.5 * (lo + hi))])
        vals = sig(w)
        k = int(np.argmax(vals))
        if vals[k] <= gl:
            break
        gl, wpk = float(vals[k]), float(w[k])
    if np.isfinite(wpk) and wpk > 0:
        gl, wpk = _polish(sig, gl, wpk)
    return gl, wpk


# ---------------------------------------------------------------------------- closed loop
class _Loop:
    """Closed loop of one plant as an affine map of ``Om`` (D22 = 0), with norm gradients."""

    def __init__(self, P: LTISystem, nmeas: int, ncon: int, order: int):
        A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, nmeas, ncon)
        n, k = A.shape[0], order
        m1, p1 = B1.shape[1], C1.shape[0]
        Z = np.zeros
        self.A0 = sla.block_diag(A, Z((k, k)))
        self.B0 = np.vstack([B1, Z((k, m1))])
        self.C0 = np.hstack([C1, Z((p1, k))])
        self.D11 = D11
        self.Bb = np.block([[Z((n, k)), B2], [np.eye(k), Z((k, ncon))]])
        self.Cb = np.block([[Z((k, n)), np.eye(k)], [C2, Z((nmeas, k))]])
        self.D12b = np.hstack([Z((p1, k)), D12])
        self.D21b = np.vstack([Z((k, m1)), D21])
        self.N = n + k
        self.peaks = []      # recent peak frequencies, candidates for the next evaluation

    def matrices(self, Om):
        Acl = self.A0 + self.Bb @ Om @ self.Cb
        Bcl = self.B0 + self.Bb @ Om @ self.D21b
        Ccl = self.C0 + self.D12b @ Om @ self.Cb
        Dcl = self.D11 + self.D12b @ Om @ self.D21b
        return Acl, Bcl, Ccl, Dcl

    def abscissa(self, Om):
        """Spectral abscissa of the closed loop and its gradient with respect to ``Om``."""
        Acl = self.A0 + self.Bb @ Om @ self.Cb
        lam, wl, vr = sla.eig(Acl, left=True, right=True)
        i = int(np.argmax(lam.real + 1e-12 * np.abs(lam.imag) * (lam.imag >= 0)))
        v, w = vr[:, i], wl[:, i]
        a, b = self.Bb.T @ w, self.Cb @ v
        den = np.vdot(w, v)
        if abs(den) < 1e-14 * np.linalg.norm(w) * np.linalg.norm(v):
            den = 1e-14 * np.linalg.norm(w) * np.linalg.norm(v)   # defective: a large step
        return float(lam[i].real), np.real(np.outer(a.conj(), b) / den)

    def norm(self, Om, need_grad: bool = True):
        """``(||T||_inf, gradient, peak frequency)``; ``(inf, None, nan)`` if unstable."""
        Acl, Bcl, Ccl, Dcl = self.matrices(Om)
        nrm, w = _fast_norm(Acl, Bcl, Ccl, Dcl, hint=self.peaks)
        if not np.isfinite(nrm):
            return float("inf"), None, float("nan")
        if not need_grad:
            return float(nrm), None, float(w)
        if np.isfinite(w):
            X = np.linalg.solve(1j * w * np.eye(self.N) - Acl, np.hstack([Bcl, self.Bb]))
            XB, XBb = X[:, :Bcl.shape[1]], X[:, Bcl.shape[1]:]
            T = Ccl @ XB + Dcl
            L = Ccl @ XBb + self.D12b
            R = self.Cb @ XB + self.D21b
        else:  # peak attained as w -> inf: T(j inf) = Dcl
            T, L, R = Dcl.astype(complex), self.D12b, self.D21b
        if np.isfinite(w) and w > 0:
            self.peaks = ([w] + [x for x in self.peaks if abs(x / w - 1) > 1e-3])[:4]
        U, s, Vh = np.linalg.svd(T)
        u, v = U[:, 0], Vh[0].conj()
        g = np.real(np.outer((L.conj().T @ u).conj(), R @ v))
        return float(nrm), g, float(w)


# ---------------------------------------------------------------------------- optimiser
def _linesearch(fun, x, f, g, d, max_steps: int = 40):
    """Weak Wolfe line search (Lewis & Overton 2013, bisection/doubling)."""
    gd = float(g @ d)
    lo, hi, t = 0.0, np.inf, 1.0
    for _ in range(max_steps):
        xt = x + t * d
        ft, gt = fun(xt)
        if not ft <= f + _C1 * t * gd:     # also catches inf (a destabilising step)
            hi = t
        elif gt is None or float(gt @ d) < _C2 * gd:
            lo = t
        else:
            return t, xt, ft, gt, True
        t = 0.5 * (lo + hi) if np.isfinite(hi) else 2.0 * t
        if np.isfinite(hi) and hi - lo < 1e-14 * max(1.0, hi):
            break
    if lo > 0:  # Armijo holds at lo: accept the sufficient decrease even without curvature
        xt = x + lo * d
        ft, gt = fun(xt)
        return lo, xt, ft, gt, gt is not None
    return 0.0, x, f, g, False


def _gs_step(fun, x, f, g, radius, rng, n_samples):
    """One gradient-sampling step (Burke, Lewis & Overton 2005): the least-norm element of
    the convex hull of gradients sampled in a ball of ``radius`` is a descent direction of a
    nonsmooth function near a kink where the single gradient is not.  Returns ``(x, f, g)``
    after an Armijo backtracking step, or None."""
    from scipy.optimize import nnls

    G = [g]
    for _ in range(n_samples):
        u = rng.standard_normal(x.size)
        _f, gs = fun(x + radius * u / np.linalg.norm(u))
        if gs is not None:
            G.append(gs)
    G = np.array(G).T
    # min |G lam|^2 s.t. lam >= 0, sum lam = 1: NNLS with a heavily weighted sum row
    rho = 1e3 * max(1.0, float(np.abs(G).max()))
    lam, _r = nnls(np.vstack([G, rho * np.ones((1, G.shape[1]))]),
                   np.concatenate([np.zeros(x.size), [rho]]))
    d = -G @ lam
    dn = float(np.linalg.norm(d))
    if dn <= 1e-14 * max(1.0, float(np.linalg.norm(g))):
        return None                           # (radius-)stationary: nothing to gain here
    t = radius / dn * 4.0
    for _ in range(30):
        ft, gt = fun(x + t * d)
        if ft <= f - _C1 * t * dn * dn and gt is not None:
            return x + t * d, ft, gt
        t *= 0.5
    return None


def _bfgs(fun, x0, *, max_iter: int, ftol: float, stop=None, why=None):
    """BFGS on a (nonsmooth) function ``fun(x) -> (f, g)``; returns ``(x, f, iterations)``
    and appends the reason it stopped to the list ``why``."""
    why = [] if why is None else why
    x = np.array(x0, dtype=float)
    f, g = fun(x)
    if g is None or not np.isfinite(f):
        why.append("no gradient at the start")
        return x, f, 0
    nx = x.size
    H = np.eye(nx) / max(np.linalg.norm(g), 1e-12) * max(np.linalg.norm(x), 1e-3)
    hist = [f]
    it = 0
    reason = "max_iter"
    for it in range(1, max_iter + 1):
        if stop is not None and stop(f):
            reason = "target reached"
            break
        d = -H @ g
        if not float(g @ d) < 0:
            H = np.eye(nx) * max(np.linalg.norm(x), 1e-3) / max(np.linalg.norm(g), 1e-12)
            d = -H @ g
        t, xn, fn, gn, ok = _linesearch(fun, x, f, g, d)
        if not ok or t == 0.0:
            # at a kink: gradient-sampling steps with shrinking radii, then BFGS again
            rng = np.random.default_rng(it)
            step = None
            for rad in (1e-2, 1e-3, 1e-4):
                step = _gs_step(fun, x, f, g, rad * max(np.linalg.norm(x), 1e-3), rng,
                                min(nx + 1, 12))
                if step is not None:
                    break
            if step is None:
                reason = "line search and gradient sampling failed (a local minimum)"
                break
            x, f, g = step
            H = np.eye(nx) * max(np.linalg.norm(x), 1e-3) / max(np.linalg.norm(g), 1e-12)
            hist.append(f)
            continue
        s, y = xn - x, gn - g
        x, f, g = xn, fn, gn
        sy = float(s @ y)
        if sy > 1e-16 * np.linalg.norm(s) * np.linalg.norm(y):
            rho = 1.0 / sy
            Hy = H @ y
            H = H - rho * (np.outer(s, Hy) + np.outer(Hy, s)) + \
                (rho * rho * float(y @ Hy) + rho) * np.outer(s, s)
        hist.append(f)
        # stalled: less than ftol relative decrease over the last 10 iterations
        if len(hist) > 10 and hist[-11] - f <= ftol * max(abs(f), 1e-12):
            reason = "stalled (ftol)"
            break
    why.append(reason)
    return x, f, it


# ---------------------------------------------------------------------------- reduction
def _gramian_factor(A, BB):
    P = sla.solve_continuous_lyapunov(A, -BB)
    P = 0.5 * (P + P.T)
    w, V = np.linalg.eigh(P)
    return V * np.sqrt(np.clip(w, 0.0, None))


def balanced_truncation(sys, order: int) -> LTISystem:
    """Reduce a system to ``order`` states by balanced truncation of its stable part.

    The unstable poles (if any) are kept exactly (block-diagonal Schur split); the stable part
    is reduced by the square-root balanced truncation (Laub et al. 1987), whose H-infinity
    error is at most twice the sum of the discarded Hankel singular values (Glover 1984).

    Parameters
    ----------
    sys : LTISystem, StateSpace or (A, B, C, D)
    order : int
        States kept, ``>= number of unstable poles``; ``>= sys.nstates`` returns ``sys``.

    Returns
    -------
    LTISystem

    Raises
    ------
    ValueError
        ``order`` negative or below the number of unstable poles.

    Examples
    --------
    >>> import numpy as np
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import dcgain
    >>> g = LTISystem(np.diag([-1.0, -100.0]), [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    >>> g1 = balanced_truncation(g, 1)                # drops the fast pole
    >>> g1.nstates, round(float(dcgain(g1)[0, 0]), 2)  # DC gain of g: 1.01
    (1, 1.0)
    """
    G = as_lti(sys)
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise ValueError(f"order must be a non-negative integer, got {order!r}")
    n = G.nstates
    if order >= n:
        return G
    A, B, C, D = G.matrices()
    T, Z, ns = sla.schur(A, output="real", sort="lhp")
    nu = n - ns
    if order < nu:
        raise ValueError(f"order = {order} is below the {nu} unstable poles of the system")
    Bt, Ct = Z.T @ B, C @ Z
    if nu:
        # decouple the stable block: T11 X - X T22 = -T12
        X = sla.solve_sylvester(T[:ns, :ns], -T[ns:, ns:], -T[:ns, ns:])
        Bs = Bt[:ns] - X @ Bt[ns:]
        Cs, Cu = Ct[:, :ns], Ct[:, :ns] @ X + Ct[:, ns:]
        As, Au, Bu = T[:ns, :ns], T[ns:, ns:], Bt[ns:]
    else:
        As, Bs, Cs = T, Bt, Ct
    r = order - nu
    Lp = _gramian_factor(As, Bs @ Bs.T)
    Lq = _gramian_factor(As.T, Cs.T @ Cs)
    U, hsv, Vh = np.linalg.svd(Lq.T @ Lp)
    hsv_r = np.maximum(hsv[:r], 1e-300)
    S = np.diag(hsv_r ** -0.5)
    W = Lq @ U[:, :r] @ S          # left projection
    V = Lp @ Vh[:r].T @ S          # right projection, W' V = I
    Ar, Br, Cr = W.T @ As @ V, W.T @ Bs, Cs @ V
    if nu:
        Ar = sla.block_diag(Ar, Au)
        Br = np.vstack([Br, Bu])
        Cr = np.hstack([Cr, Cu])
    return LTISystem(Ar, Br, Cr, D)


# ---------------------------------------------------------------------------- entry point
def _int(name, value, low):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def _pack(K: LTISystem):
    return np.block([[K.A, K.B], [K.C, K.D]])


def _unpack(Om, k):
    return LTISystem(Om[:k, :k], Om[:k, k:], Om[k:, :k], Om[k:, k:])


@_threads.limited
def hinfstruct(plants, nmeas: int, ncon: int, order: int, *, starts: Sequence | None = None,
               riccati_starts: int | None = 4, n_random: int = 3, seed: int = 0,
               max_iter: int = 400, ftol: float = 1e-6, strictly_proper: bool = False
               ) -> StructuredResult:
    """Fixed-order controller minimising the worst H-infinity norm over several plants.

    Minimises ``max_i ||F_l(P_i, K)||_inf`` (``u = K y``) over the state-space matrices of a
    controller of ``order`` states by nonsmooth BFGS (see the module docstring), from several
    starts, and returns the best controller after verifying it on every plant.

    Parameters
    ----------
    plants : sequence of LTISystem, StateSpace or (A, B, C, D)
        Generalized plants ``[w; u] -> [z; y]`` with the same numbers of ``w, u, z, y`` (the
        state dimensions may differ) and ``D22 = 0``.
    nmeas, ncon : int
        Numbers of measurements ``y`` (last outputs) and controls ``u`` (last inputs).
    order : int
        Controller order (0: static output feedback).
    starts : sequence of controllers, optional
        Initial controllers of ``order`` states (``nmeas`` inputs, ``ncon`` outputs).
    riccati_starts : int or None
        Number of plants (spread over the list, worst open-loop norm first) whose full-order
        Riccati controller, reduced to ``order`` by :func:`balanced_truncation`, is used as
        a start; ``None``: all plants; ``0``: none.
    n_random : int
        Seeded random low-gain starts (stable ``Ak``, so they keep open-loop-stable plants
        stable).
    seed : int
        Seed of the random starts.
    max_iter : int
        BFGS iterations per start and phase.
    ftol : float
        Stop when the worst norm decreased by less than this relative amount in 10 iterations.
    strictly_proper : bool
        Fix ``Dk = 0``.

    Returns
    -------
    StructuredResult
        ``controller``, verified ``gamma`` and per-plant ``norms``, and the record of starts.

    Raises
    ------
    ValueError, TypeError
        Bad plant partitions, ``D22 != 0``, a start of the wrong size, bad counts.
    SynthesisError
        No start led to a controller stabilising every plant (try a higher order, more
        starts, or fewer/closer plants).

    Examples
    --------
    Static output feedback ``u = k x`` on ``x' = -x + w + u``, ``z = [x; u]``: the optimum
    ``k = -1``, ``gamma = 1/sqrt(2)`` is known in closed form.

    >>> import numpy as np
    >>> P = ([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...      [[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    >>> r = hinfstruct([P], 1, 1, 0)
    >>> bool(abs(r.gamma - 1 / np.sqrt(2)) < 1e-6), round(float(r.controller.D[0, 0]), 4)
    (True, -1.0)
    """
    t0 = time.perf_counter()
    nmeas, ncon = _int("nmeas", nmeas, 1), _int("ncon", ncon, 1)
    k = _int("order", order, 0)
    n_random = _int("n_random", n_random, 0)
    max_iter = _int("max_iter", max_iter, 1)
    seed = _int("seed", seed, 0)
    ftol = float(ftol)
    if not 0.0 <= ftol < 1.0:
        raise ValueError(f"ftol must be in [0, 1), got {ftol!r}")
    if _is_single(plants):
        plants = [plants]
    Ps = []
    for i, P in enumerate(plants):
        try:
            Pl = as_lti(P)
        except TypeError as exc:
            raise TypeError(f"plants[{i}]: {exc}") from None
        parts = partition(Pl, nmeas, ncon)
        if np.any(parts[-1]):
            raise ValueError(f"plants[{i}] has D22 != 0 (max |D22| = "
                             f"{np.max(np.abs(parts[-1])):.3g}); hinfstruct needs D22 = 0 "
                             "(strictly proper measurement of u)")
        Ps.append(Pl)
    if not Ps:
        raise ValueError("plants must contain at least one generalized plant")
    sizes = {(P.ninputs, P.noutputs) for P in Ps}
    if len(sizes) > 1:
        raise ValueError(f"plants must all have the same inputs/outputs, got {sorted(sizes)}")
    loops = [_Loop(P, nmeas, ncon, k) for P in Ps]
    mask = np.ones((k + ncon, k + nmeas))
    if strictly_proper:
        mask[k:, k:] = 0.0
    shape = mask.shape
    nfev = [0]

    def worst_norm(x, need_grad=True):
        Om = x.reshape(shape) * mask
        nfev[0] += 1
        best, gbest = -1.0, None
        for lp in loops:
            f, g, _w = lp.norm(Om, need_grad)
            if not np.isfinite(f):
                return float("inf"), None
            if f > best:
                best, gbest = f, g
        return best, (None if gbest is None else (gbest * mask).ravel())

    def worst_abscissa(x):
        Om = x.reshape(shape) * mask
        nfev[0] += 1
        vals = [lp.abscissa(Om) for lp in loops]
        j = int(np.argmax([v[0] for v in vals]))
        return vals[j][0], (vals[j][1] * mask).ravel()

    # ---- starts
    labels, x0s = [], []
    for j, K in enumerate(starts or ()):
        try:
            K = as_lti(K)
        except TypeError as exc:
            raise TypeError(f"starts[{j}]: {exc}") from None
        if K.nstates != k or K.shape != (ncon, nmeas):
            raise ValueError(f"starts[{j}] must have {k} states, {nmeas} inputs and {ncon} "
                             f"outputs, got {K.nstates} states and shape {K.shape}")
        labels.append(f"given {j}")
        x0s.append(_pack(K).ravel())
    K0 = static_gain(np.zeros((ncon, nmeas)))
    open_norms = [_fast_norm(*lft(P, K0, nmeas, ncon).matrices())[0] for P in Ps]
    nr = len(Ps) if riccati_starts is None else _int("riccati_starts", riccati_starts, 0)
    for i in _spread(np.asarray(open_norms), min(nr, len(Ps))):
        K = _riccati_start(Ps[i], nmeas, ncon, k)
        if K is not None:
            labels.append(f"riccati plant {i}")
            x0s.append(_pack(K).ravel())
    rng = np.random.default_rng(seed)
    scale = _frequency_scale(Ps)
    gain = _gain_scale(Ps, nmeas, ncon)
    for j in range(n_random):
        Ak = scale * (-np.eye(k) + 0.3 * rng.standard_normal((k, k)))
        if k:
            Ak -= max(0.0, np.max(np.linalg.eigvals(Ak).real) + 0.1 * scale) * np.eye(k)
        Bk = rng.standard_normal((k, nmeas))
        Ck = rng.standard_normal((ncon, k)) * gain * scale
        Dk = 0.1 * gain * rng.standard_normal((ncon, nmeas))
        labels.append(f"random {j}")
        x0s.append(np.block([[Ak, Bk], [Ck, Dk]]).ravel())
    if not x0s:
        raise ValueError("no starts: give starts, riccati_starts > 0 or n_random > 0")

    # ---- optimise from every start
    start_g, final_g, finals, stops = [], [], [], []
    iters, stab_fail = 0, 0
    for x0 in x0s:
        x0 = x0 * mask.ravel()
        f0, _ = worst_norm(x0, need_grad=False)
        start_g.append(f0)
        x = x0
        if not np.isfinite(f0):
            # spectral abscissa first, to a margin (1 % of the plants' frequency scale)
            target = -0.01 * scale
            x, a, it = _bfgs(worst_abscissa, x, max_iter=max_iter, ftol=0.0,
                             stop=lambda a: a < target)
            iters += it
            if not a < 0:
                stab_fail += 1
                final_g.append(float("inf"))
                finals.append(x)
                stops.append("not stabilised")
                continue
        why = []
        x, f, it = _bfgs(worst_norm, x, max_iter=max_iter, ftol=ftol, why=why)
        stops.append(why[-1])
        iters += it
        final_g.append(f)
        finals.append(x)
    final_g = np.asarray(final_g, dtype=float)
    start_g = np.asarray(start_g, dtype=float)
    if not np.any(np.isfinite(final_g)):
        raise SynthesisError(
            f"hinfstruct: none of the {len(x0s)} starts gave an order-{k} controller that "
            f"stabilises all {len(Ps)} plants. Hint: raise the order, add starts (n_random), "
            "or split the plant set (a schedule)")
    best = int(np.argmin(final_g))
    K = _balanced_realisation(_unpack(finals[best].reshape(shape) * mask, k))
    # ---- independent verification on every plant
    norms, peaks = [], []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InaccurateSolutionWarning)
        for i, P in enumerate(Ps):
            cl = lft(P, K, nmeas, ncon)
            if not is_stable(cl):
                raise SynthesisError(f"hinfstruct: the returned controller does not stabilise "
                                     f"plants[{i}] on verification (numerically marginal "
                                     "loop). Hint: try another seed or order")
            nrm, w = hinfnorm(cl)
            norms.append(nrm)
            peaks.append(w)
    inexact = [str(c.message) for c in caught if issubclass(c.category, InaccurateSolutionWarning)]
    if inexact:
        # one summary instead of one warning per plant
        warnings.warn(f"hinfstruct: {len(inexact)} of the {len(Ps)} verified norms are not "
                      f"certified to hinfnorm's tolerance (first: {inexact[0]})",
                      InaccurateSolutionWarning, stacklevel=3)
    norms = np.asarray(norms, dtype=float)
    gam = float(norms.max())
    diag = {"peak_frequencies": np.asarray(peaks, dtype=float),
            "active_plants": tuple(int(i) for i in np.flatnonzero(norms >= gam * (1 - 1e-3))),
            "stabilisation_failures": int(stab_fail),
            # why each start's BFGS stopped ("max_iter": more iterations may still improve)
            "stop_reasons": tuple(stops),
            # the optimiser's own (uncertified) value of the returned controller's worst norm
            "optimiser_gamma": float(final_g[best]),
            "open_loop_norms": np.asarray(open_norms, dtype=float)}
    return StructuredResult(K, gam, norms, k, tuple(labels), start_g, final_g, best, int(iters),
                            int(nfev[0]), time.perf_counter() - t0, diag)


def _is_single(obj) -> bool:
    """One plant (LTISystem, StateSpace or an (A, B, C, D) tuple) rather than a list of them."""
    if hasattr(obj, "A") and hasattr(obj, "D"):
        return True
    if isinstance(obj, (tuple, list)) and len(obj) == 4:
        try:
            return all(np.asarray(m, dtype=float).ndim == 2 for m in obj)
        except (TypeError, ValueError):
            return False
    return False


def _spread(values: np.ndarray, m: int) -> list:
    """``m`` indices spread over the list, always including the worst (largest) value."""
    n = values.size
    if m <= 0:
        return []
    idx = {int(np.argmax(values))}
    for j in np.linspace(0, n - 1, m).round().astype(int):
        if len(idx) >= m:
            break
        idx.add(int(j))
    return sorted(idx)


def _riccati_start(P, nmeas, ncon, k):
    from .riccati import hinfsyn_riccati

    try:
        with warnings.catch_warnings():
            # its verification's accuracy warnings do not matter: the start is re-evaluated
            warnings.simplefilter("ignore", InaccurateSolutionWarning)
            K = hinfsyn_riccati(P, nmeas, ncon, gamma_tol=1e-3).controller
        # a little above the optimum: the central controller is better conditioned
        return balanced_truncation(K, k)
    except (SynthesisError, AssumptionError, ValueError, np.linalg.LinAlgError):
        return None


def _frequency_scale(Ps) -> float:
    mags = np.concatenate([np.abs(np.linalg.eigvals(P.A)) for P in Ps if P.nstates])
    mags = mags[mags > 0]
    return float(np.exp(np.mean(np.log(mags)))) if mags.size else 1.0


def _gain_scale(Ps, nmeas, ncon) -> float:
    """1 / (10 x the largest peak gain u -> y): a start that barely changes the loops."""
    g = 0.0
    for P in Ps:
        A, _B1, B2, _C1, C2, *_rest = partition(P, nmeas, ncon)
        g = max(g, _fast_norm(A, B2, C2, np.zeros((nmeas, ncon)))[0])
    return 0.1 / g if np.isfinite(g) and g > 0 else 1.0


def _balanced_realisation(K: LTISystem) -> LTISystem:
    from ..lti import balance

    if K.nstates == 0:
        return K
    return balance(K)[0]
