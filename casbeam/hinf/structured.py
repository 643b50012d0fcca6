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

Starts (every one seeded, so the result is deterministic): the given controllers,
single-model Riccati designs for (a selection of) the plants reduced by balanced truncation
to the chosen order, an order-0 multistart (zero, the Riccati controllers' DC gains and
seeded random static gains spread over three decades, each screened by a short BFGS run;
at order 0 the best three are starts, at higher order the best static optimum is embedded
with a fast, weakly coupled controller state), and seeded random low-gain controllers (which
keep the open-loop-stable plants stable).  Every start gets a short screening run
(``_SCREEN_ITER`` iterations) and the best ``n_finish`` are continued to ``max_iter``.

The norm that steers the search is the batched, sampled one of :mod:`._structnorm` (one
eigendecomposition per closed loop and step, all frequencies and plants in a few stacked
products); each run's optimum is re-measured on a dense sweep (a missed peak is fed back and
the run resumed), and the returned controller is verified by :func:`casbeam.hinfnorm`.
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
from ._structnorm import _NORM_TOL, _fast_norm, _Loop, _Norms  # noqa: F401  (tests use them)
from .norm import hinfnorm

__all__ = ["StructuredResult", "balanced_truncation", "hinfstruct"]

#: BFGS iterations of the screening run of every start; static gains kept from the order-0
#: multistart as starts at order 0
_SCREEN_ITER, _STATIC_KEEP = 40, 3
#: random static gains of the order-0 multistart whose optimum is embedded at order > 0
_STATIC_HIGHER = 4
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
        Name of every start (``"given 0"``, ``"riccati plant 3"``, ``"static 0 (random 4)"``,
        ``"static embedded (zero)"``, ``"random 1"``, ...).
    start_gammas : ndarray
        Worst norm of every start before optimisation (``inf`` if it destabilises a plant).
    final_gammas : ndarray
        Worst norm reached from every start (``inf`` if never stabilised; for a start not
        continued after its screening run, the norm reached there), measured on a dense
        frequency sweep.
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
        ``gamma`` is always the verified norm), ``continued`` (the starts run beyond the
        screening), ``optimiser_gamma``.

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


class _Problem:
    """Minimisation of the worst closed-loop norm over the controller matrices of one order.

    ``x`` is ``Om = [[Ak, Bk], [Ck, Dk]]`` raveled (entries fixed at 0 by ``mask``, e.g.
    ``Dk`` when strictly proper).  :meth:`run` optimises from one start: spectral abscissa
    first if the start destabilises a plant, then the worst norm by :func:`_bfgs` on the
    batched norm of :class:`._structnorm._Norms`; its optimum is re-measured by the
    dense sweep, and a peak the batched grid missed is fed back and the search resumed (at
    most twice).
    """

    def __init__(self, Ps, nmeas, ncon, k, strictly_proper, scale):
        self.k = k
        self.loops = [_Loop(P, nmeas, ncon, k) for P in Ps]
        self.norms = _Norms(self.loops)
        self.mask = np.ones((k + ncon, k + nmeas))
        if strictly_proper:
            self.mask[k:, k:] = 0.0
        self.scale = scale
        self.nfev = 0
        self.iters = 0

    def om(self, x):
        return x.reshape(self.mask.shape) * self.mask

    def worst_norm(self, x, need_grad=True):
        self.nfev += 1
        f, g = self.norms.worst(self.om(x), need_grad)
        return f, (None if g is None else (g * self.mask).ravel())

    def worst_abscissa(self, x):
        Om = self.om(x)
        self.nfev += 1
        vals = [lp.abscissa(Om) for lp in self.loops]
        j = int(np.argmax([v[0] for v in vals]))
        return vals[j][0], (vals[j][1] * self.mask).ravel()

    def run(self, x0, max_iter: int, ftol: float):
        """``(x, start norm, final norm (dense sweep), why it stopped)`` from ``x0``."""
        x = np.asarray(x0, dtype=float) * self.mask.ravel()
        f0, _ = self.worst_norm(x, need_grad=False)
        if not np.isfinite(f0):
            # spectral abscissa first, to a margin (1 % of the plants' frequency scale)
            target = -0.01 * self.scale
            x, a, it = _bfgs(self.worst_abscissa, x, max_iter=max_iter, ftol=0.0,
                             stop=lambda a: a < target)
            self.iters += it
            if not a < 0:
                return x, f0, float("inf"), "not stabilised"
        why = []
        for _ in range(3):
            x, f, it = _bfgs(self.worst_norm, x, max_iter=max_iter, ftol=ftol, why=why)
            self.iters += it
            Om = self.om(x)
            exact, peaks = self.norms.dense(Om)
            # the search's objective is the worst norm: a peak it missed matters only where
            # the dense sweep finds more than it had
            sampled = float(np.max(self.norms.all(Om)[0]))
            missed = np.flatnonzero(exact > sampled * (1.0 + 1e-6))
            if not missed.size:
                break
            for i in missed:                # a peak between the grid points: sample it now
                self.norms.missed(int(i), float(peaks[i]))
        return x, float(f0), float(np.max(exact)), why[-1]


@_threads.limited
def hinfstruct(plants, nmeas: int, ncon: int, order: int, *, starts: Sequence | None = None,
               riccati_starts: int | None = 4, n_random: int = 3, static_starts: int = 12,
               n_finish: int = 3, seed: int = 0, max_iter: int = 400, ftol: float = 1e-6,
               strictly_proper: bool = False) -> StructuredResult:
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
        a start (and whose DC gain is a candidate of the static multistart); ``None``: all
        plants; ``0``: none.
    n_random : int
        Seeded random low-gain starts (stable ``Ak``, so they keep open-loop-stable plants
        stable).
    static_starts : int
        Seeded random static gains of the order-0 multistart (besides zero and the Riccati
        DC gains; at ``order > 0`` at most 4 are used, for the embedded start); ``0``: no
        static multistart.  Ignored with ``strictly_proper``.
    n_finish : int
        Starts continued to ``max_iter`` after every start's screening run (the best by
        their screened worst norm), >= 1.
    seed : int
        Seed of the random starts.
    max_iter : int
        BFGS iterations per start and phase (screening included).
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
    static_starts = _int("static_starts", static_starts, 0)
    n_finish = _int("n_finish", n_finish, 1)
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
    scale = _frequency_scale(Ps)
    prob = _Problem(Ps, nmeas, ncon, k, strictly_proper, scale)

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
    statics = []                       # static-gain candidates of the order-0 multistart
    for i in _spread(np.asarray(open_norms), min(nr, len(Ps))):
        Kf, K = _riccati_start(Ps[i], nmeas, ncon, k)
        if K is not None:
            labels.append(f"riccati plant {i}")
            x0s.append(_pack(K).ravel())
        if Kf is not None:
            statics.append((f"riccati plant {i} DC gain", _dc_gain(Kf)))
    rng = np.random.default_rng(seed)
    gain = _gain_scale(Ps, nmeas, ncon)
    if static_starts and not strictly_proper:
        # at higher order the static optimum is one start among several: fewer candidates
        nst = static_starts if k == 0 else min(static_starts, _STATIC_HIGHER)
        Dk, lab = _static_multistart(Ps, nmeas, ncon, scale, statics, nst, gain,
                                     np.random.default_rng([seed, 1]), max_iter, ftol,
                                     _STATIC_KEEP if k == 0 else 1, prob if k == 0 else None)
        for j, (D, why) in enumerate(zip(Dk, lab)):
            if k == 0:
                labels.append(f"static {j} ({why})")
                x0s.append(D.ravel())
            else:
                # the static optimum with a fast, weakly coupled controller state around it
                # (Bk = Ck = 0 would be a saddle: the gradient in Bk is Ck' (...) = 0)
                Ak = -scale * np.eye(k)
                Bk = 1e-2 * rng.standard_normal((k, nmeas))
                Ck = 1e-2 * gain * scale * rng.standard_normal((ncon, k))
                labels.append(f"static embedded ({why})")
                x0s.append(np.block([[Ak, Bk], [Ck, D]]).ravel())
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
        raise ValueError("no starts: give starts, riccati_starts > 0, static_starts > 0 or "
                         "n_random > 0")

    # ---- optimise from every start: a short screening run each, then the best n_finish
    # continued to max_iter (most starts of a nonconvex problem lead to worse local optima)
    start_g, final_g, finals, stops = [], [], [], []
    for x0 in x0s:
        x, f0, f, why = prob.run(x0, min(max_iter, _SCREEN_ITER), ftol)
        start_g.append(f0)
        final_g.append(f)
        finals.append(x)
        stops.append(why)
    order_ = np.argsort(final_g, kind="stable")
    continued = []
    for j in order_[:n_finish]:
        if np.isfinite(final_g[j]) and stops[j] == "max_iter" and max_iter > _SCREEN_ITER:
            x, _f0, f, why = prob.run(finals[j], max_iter - _SCREEN_ITER, ftol)
            continued.append(int(j))
            if f <= final_g[j]:
                final_g[j], finals[j], stops[j] = f, x, why
    iters, stab_fail = prob.iters, sum(s == "not stabilised" for s in stops)
    final_g = np.asarray(final_g, dtype=float)
    start_g = np.asarray(start_g, dtype=float)
    if not np.any(np.isfinite(final_g)):
        raise SynthesisError(
            f"hinfstruct: none of the {len(x0s)} starts gave an order-{k} controller that "
            f"stabilises all {len(Ps)} plants. Hint: raise the order, add starts (n_random), "
            "or split the plant set (a schedule)")
    best = int(np.argmin(final_g))
    K = _balanced_realisation(_unpack(prob.om(finals[best]), k))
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
            # starts run beyond the screening iterations
            "continued": tuple(continued),
            # the optimiser's own (uncertified) value of the returned controller's worst norm
            "optimiser_gamma": float(final_g[best]),
            "open_loop_norms": np.asarray(open_norms, dtype=float)}
    return StructuredResult(K, gam, norms, k, tuple(labels), start_g, final_g, best, int(iters),
                            int(prob.nfev), time.perf_counter() - t0, diag)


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
    """``(full-order Riccati controller, reduced to k states)``, None where it fails."""
    from .riccati import hinfsyn_riccati

    try:
        with warnings.catch_warnings():
            # its verification's accuracy warnings do not matter: the start is re-evaluated
            warnings.simplefilter("ignore", InaccurateSolutionWarning)
            # a little above the optimum: the central controller is better conditioned
            K = hinfsyn_riccati(P, nmeas, ncon, gamma_tol=1e-3).controller
    except (SynthesisError, AssumptionError, ValueError, np.linalg.LinAlgError):
        return None, None
    try:
        return K, balanced_truncation(K, k)
    except (ValueError, np.linalg.LinAlgError):
        return K, None


def _dc_gain(K: LTISystem):
    """Static gain ``K(0)`` [controller units], ``K(j w)`` at the smallest pole magnitude
    (real part) if ``K`` has a pole at 0, None if not finite."""
    A, B, C, D = K.matrices()
    if not A.size:
        return D
    lam = np.abs(np.linalg.eigvals(A))
    s = 0.0 if lam.min() > 1e-9 * max(1.0, lam.max()) else 1j * float(np.min(lam[lam > 0]))
    try:
        G = C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D
    except np.linalg.LinAlgError:
        return None
    G = np.real(G)
    return G if np.all(np.isfinite(G)) else None


def _static_multistart(Ps, nmeas, ncon, scale, given, n, gain, rng, max_iter, ftol, keep,
                       prob=None):
    """Best ``keep`` static gains ``Dk`` (``ncon x nmeas``) by an order-0 multistart, and
    where each came from.

    Candidates: zero (when every plant is open-loop stable), the ``given`` ``(label, Dk)``
    (the DC gains of the Riccati controllers), and ``n`` seeded random gains
    ``10^U(-0.5, 2) * gain * N(0, 1)`` (``gain``: 1/10 of the inverse peak gain ``u -> y``,
    so the scales span ~0.03x to 10x that inverse; good static gains are typically large).
    Each is screened by a short BFGS run at order 0 (``10 + 4 ncon nmeas`` iterations, at most
    ``_SCREEN_ITER``), and the best ``keep`` are continued to
    ``max_iter`` iterations (with ``keep = 1`` for an embedded start at higher order).
    ``prob``: the order-0 problem of the caller (shares the peak tracking), else its own.
    """
    if prob is None:
        prob = _Problem(Ps, nmeas, ncon, 0, False, scale)
    cands = [("zero", np.zeros((ncon, nmeas)))]
    cands += [(lab, D) for lab, D in given if D is not None]
    for j in range(n):
        cands.append((f"random {j}", 10.0 ** rng.uniform(-0.5, 2.0) * gain
                      * rng.standard_normal((ncon, nmeas))))
    runs = []
    # a short screen: the order-0 problem has few parameters (one for a SISO loop)
    screen = min(max_iter, _SCREEN_ITER, 10 + 4 * ncon * nmeas)
    for lab, D in cands:
        x, _f0, f, why = prob.run(D.ravel(), screen, ftol)
        if np.isfinite(f):
            runs.append((f, lab, x, why))
    runs.sort(key=lambda r: r[0])
    out = []
    for f, lab, x, why in runs[:keep]:
        if keep == 1 and why == "max_iter" and max_iter > screen:
            x = prob.run(x, max_iter - screen, ftol)[0]
        out.append((x.reshape(ncon, nmeas), lab))
    return [o[0] for o in out], [o[1] for o in out]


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
