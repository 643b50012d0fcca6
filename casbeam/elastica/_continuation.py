"""Load continuation of the nondimensional collocation system, with honest failure messages.

The path is ``p(t) = p_a + t (p_b - p_a)``, t from 0 to 1.  Every distance here is
nondimensional (lengths / L, moments / (E I_root / L)), so step control and ``max_jump``
do not depend on units or on the scale of E, rho and the loads.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import ConvergenceError, NoEquilibriumError
from ._results import _IDX, _LAM, _LEN

#: the tip closer than this (relative to L) to the anchor: the path has reached the anchor
_ANCHOR_GAP = 1e-3
_MAX_STEPS = 400
#: natural continuation halves its step down to this fraction of the load path before
#: switching to arclength (cheap steps; the anchor or a fold is then close ahead)
_MIN_NATURAL = 1.0 / 1024


def _gap(prob, w, p):
    """Tip-anchor distance / L of nondimensional state w (inf without a cable)."""
    if not prob.has_cable:
        return np.inf
    L = p[_LEN]
    return float(np.hypot(w[-4] - p[_IDX["anchor_x"]] / L, w[-3] - p[_IDX["anchor_y"]] / L))


def _effective_tension(p):
    return float(p[_LAM] * p[_IDX["tension"]])


def _anchor_error(prob, t, p_t, gap):
    T = _effective_tension(p_t)
    err = NoEquilibriumError(
        f"no equilibrium: the tip reaches the cable anchor at load factor {t:.4g} of the "
        f"requested load (tension {T:.4g} N, tip-anchor gap {gap * p_t[_LEN]:.2e} m); a "
        "constant-tension cable has no equilibrium beyond", load_factor=t,
        tension=T, hint="reduce the tension, or move the anchor farther from the rod")
    err.reason = "anchor"
    return err


def _fold_error(t_max, p_max, residual, why):
    err = NoEquilibriumError(
        f"no equilibrium: the load path from zero load turns back at a limit point at load "
        f"factor {t_max:.4g} of the requested load (tension {_effective_tension(p_max):.4g} "
        f"N) and {why}", load_factor=t_max, tension=_effective_tension(p_max),
        residual=residual, hint="reduce the load below the limit point")
    err.reason = "fold"
    return err


def path_anchor_check(prob, w, p_t, t):
    """Raise the anchor NoEquilibriumError when the tip is within 1e-3 L of the anchor."""
    gap = _gap(prob, w, p_t)
    if gap < _ANCHOR_GAP:
        raise _anchor_error(prob, t, p_t, gap)
    return gap


class _Path:
    """Bookkeeping shared by the natural and arclength phases."""

    def __init__(self, prob, p_a, p_b, stats, t0=0.0):
        self.prob, self.p_a, self.dp, self.stats = prob, p_a, p_b - p_a, stats
        self.steps = 0
        self.t0 = t0

    def g(self, t):
        """Load factor of the whole path (from zero load) at this path's t."""
        return self.t0 + t * (1.0 - self.t0)

    def p(self, t):
        return self.p_a + t * self.dp

    def check_anchor(self, w, t):
        return path_anchor_check(self.prob, w, self.p(t), self.g(t))

    def count(self):
        self.steps += 1
        if self.stats is not None:
            self.stats["continuation_steps"] = self.stats.get("continuation_steps", 0) + 1


def continuation(prob, w_a, p_a, p_b, max_jump, stats=None, first_step=1.0, min_step=1e-6,
                 t0=0.0):
    """Solution at p_b reached continuously from (w_a, p_a).

    Natural continuation in t with a tangent predictor (CasADi's Newton per step) while its
    steps stay large; where they shrink below 1/64 (a limit point or the anchor ahead),
    pseudo-arclength continuation, which follows the curve around folds.  Steps shrink
    by halving: the distance to the anchor or a fold sets the number of steps, not the
    magnitude of the requested load.  ``t0``: the load factor of p_a on a path that started
    at zero load (p_b is its full load), for the messages and ``stats["limit_points"]``.
    """
    path = _Path(prob, p_a, p_b, stats, t0)
    t, dt, w = 0.0, first_step, w_a
    while t < 1.0 and dt >= _MIN_NATURAL:
        dt = min(dt, 1.0 - t)
        w_pred = w + dt * prob.tangent(w, path.p(t), path.dp)
        w_new, ok, it, _ = prob.newton(w_pred, path.p(t + dt), short=True)
        path.count()
        if ok and np.max(np.abs(w_new - w_pred)) <= max_jump:
            path.check_anchor(w_new, t + dt)
            t, w = t + dt, w_new
            dt *= 2.0 if 0 <= it <= 4 else 1.0
        else:
            dt *= 0.5
    if t >= 1.0:
        return w
    return _arclength(path, w, t, max_jump, min_step)


def _splu(A):
    # lazy: scipy.sparse.linalg costs about 60 ms at import, and only arclength steps use it
    from scipy.sparse.linalg import splu
    return splu(A)


def _bordered(Jw, col, row):
    """Sparse [[Jw, col], [row^T]] of the arclength-augmented system."""
    n = Jw.shape[0]
    return sp.bmat([[Jw, sp.csc_matrix(col.reshape(n, 1))],
                    [sp.csc_matrix(row[:n].reshape(1, n)), sp.csc_matrix([[row[n]]])]],
                   format="csc")


def _arclength(path, w, t, max_jump, min_step):
    """Pseudo-arclength continuation in (w, t) from t to 1."""
    prob = path.prob
    n = prob.n

    def tangent(w, t, v_prev):
        Jw, Jp = prob.jacobians(w, path.p(t))
        A = _bordered(Jw, Jp @ path.dp, v_prev)
        rhs = np.zeros(n + 1)
        rhs[n] = 1.0
        v = _splu(A).solve(rhs)
        return v / np.linalg.norm(v)

    v = np.zeros(n + 1)
    v[n] = 1.0
    v = tangent(w, t, v)
    if v[n] < 0:
        v = -v
    ds, steps, last_res, t_max, back = 1.0, 0, np.inf, t, 0
    folds = []
    gaps = [_gap(prob, w, path.p(t))]
    while True:
        steps += 1
        path.count()
        if steps > _MAX_STEPS:
            if folds:
                raise _fold_error(path.g(t_max), path.p(t_max), last_res,
                                  f"the path did not come back to the requested load within "
                                  f"{_MAX_STEPS} arclength steps (now at load factor "
                                  f"{path.g(t):.4g})")
            raise ConvergenceError(
                f"load continuation exceeded its budget of {_MAX_STEPS} steps at load factor "
                f"{path.g(t):.4g} (smallest step {ds:.1e})", residual=last_res,
                hint="increase n_intervals, or follow the load with solve_elastica_sweep and "
                     "intermediate values")
        z_pred = np.concatenate([w, [t]]) + ds * v
        z, ok, it, last_res = _corrector(prob, path, z_pred, v)
        jump = np.max(np.abs(z - z_pred)) if ok else np.inf
        if not ok or jump > max_jump:
            ds *= 0.5
            if ds < min_step:
                gap = min(gaps)
                if prob.has_cable and gap < 0.05 and gaps[-1] <= gaps[0]:
                    err = NoEquilibriumError(
                        f"no equilibrium: the tip approaches the cable anchor (gap "
                        f"{gap * path.p(t)[_LEN]:.2e} m) at load factor {path.g(t):.4g} of the "
                        f"requested load (tension {_effective_tension(path.p(t)):.4g} N) and the "
                        "load path ends there", load_factor=path.g(t),
                        tension=_effective_tension(path.p(t)),
                        residual=last_res,
                        hint="reduce the tension, or move the anchor farther from the rod")
                    err.reason = "anchor"
                    raise err
                raise ConvergenceError(
                    f"load continuation stalled at load factor {path.g(t):.4g} (arclength step "
                    f"{ds:.1e})", residual=last_res,
                    hint="the rod may be touching itself or the mesh too coarse for this "
                         "shape: increase n_intervals, or follow the load with "
                         "solve_elastica_sweep")
            continue
        w_new, t_new = z[:n], z[n]
        gaps.append(path.check_anchor(w_new, t_new))
        back = back + 1 if t_new < t else 0
        t_max = max(t_max, t_new)
        if (back >= 3 and t_new < t_max - 0.02 * max(t_max, 1e-3)) or path.g(t_new) < 0.0:
            # turned back with the tip close to the anchor: the anchor ends the path
            gap = min(gaps)
            if prob.has_cable and gap < 0.05:
                raise _anchor_error(prob, path.g(t_max), path.p(t_max), gap)
        if path.g(t_new) < 0.0:
            # followed through the fold, the path returns below zero load: the requested
            # load is beyond the limit point
            raise _fold_error(path.g(t_max), path.p(t_max), last_res,
                              "the requested load is beyond it (the path returns to zero "
                              "load)")
        if t_new >= 1.0:
            # land exactly on t = 1 from the bracketing pair (secant guess, plain Newton)
            frac = (1.0 - t) / (t_new - t)
            w_guess = w + frac * (w_new - w)
            w_fin, ok1, _, _ = prob.newton(w_guess, path.p(1.0))
            if ok1 and np.max(np.abs(w_fin - w_guess)) <= max_jump:
                path.check_anchor(w_fin, 1.0)
                if path.stats is not None and folds:
                    path.stats.setdefault("limit_points", []).extend(
                        path.g(f) for f in folds)
                return w_fin
            ds *= 0.5
            continue
        v_new = tangent(w_new, t_new, v)
        if v_new @ v < 0:
            v_new = -v_new
        if (v_new[n] < 0) != (v[n] < 0):
            folds.append(t_new)       # the load factor turns: a limit point
        w, t, v = w_new, t_new, v_new
        ds = min(ds * (1.6 if it <= 4 else 1.0), 1.0)


def _corrector(prob, path, z0, v, max_iter=12):
    n = prob.n
    z = z0.copy()
    res = np.inf
    for it in range(1, max_iter + 1):
        w, t = z[:n], z[n]
        p = path.p(t)
        g = np.asarray(prob.g(w, p)).ravel()
        F = np.concatenate([g, [v @ (z - z0)]])
        res = float(np.max(np.abs(g)))
        if not np.all(np.isfinite(F)):
            return z, False, it, np.inf
        if res <= prob.rf_abstol:
            return z, True, it, res
        Jw, Jp = prob.jacobians(w, p)
        A = _bordered(Jw, Jp @ path.dp, v)
        try:
            z = z - _splu(A).solve(F)
        except RuntimeError:  # singular augmented Jacobian
            return z, False, it, res
    w, t = z[:n], z[n]
    res = prob.residual_norm(w, path.p(t))
    return z, res <= prob.tol, max_iter, res
