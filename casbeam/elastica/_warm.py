"""The warm re-solve in one CasADi call: Newton, residual checks, estimate, Hessian, fields.

A warm solve (a study's or a sweep's next point, a re-solve near a known equilibrium) is
Newton from the initial solution, the error estimate with the initial solution's adjoint,
the stability test and the solution object.  Done step by step in NumPy, the glue between
the steps cost more than Newton itself (0.35 ms against 0.11 ms on the paper's rod).  Here
one CasADi function evaluates, from the start vector:

* up to ``k`` root-finder iterations (:meth:`Collocation.newton_graph`, the same MX graph as
  :meth:`Collocation.newton_steps`, so the same iterates bit for bit), the expansion, the full
  and the condensed residual and the distance to the initial solution;
* the state-dependent parts of the energy Hessian (the same function as ``newton_steps``);
* the adjoint-weighted defect estimate with the initial solution's adjoint at the quadrature
  points (the formula of :meth:`Collocation.estimate`, as SX);
* the tip force and the force fields on the grid (the formulas of ``CollocationImpl._fields``).

All of it is returned in one buffer.  The Python side only checks the flags, factors the
Hessian (LAPACK Cholesky) and builds the result objects.  Whenever anything is unusual (Newton
needs more iterations, a jump, a larger step whose adjoint is not reused, an estimate near
the tolerance, an unstable equilibrium) :func:`solve` returns no solution and the general
path (:func:`casbeam.elastica._solve._solve_collocation`) finishes the solve with its
warnings, from the Newton result already computed.
"""

from __future__ import annotations

import threading
import time

import casadi as ca
import numpy as np
import scipy.sparse as sp

from . import _store
from ._impl import CollocationImpl
from ._model import assemble_solution
from ._numeric import _Numeric
from ._results import _IDX, _LAM, _LEN, _NP, ElasticaState, ErrorEstimate

#: largest nondimensional step whose solution reuses the initial's adjoint (as _solve's)
ADJOINT_REUSE = 0.05
_LOCK = threading.Lock()


def _sparse_dm(M):
    """A CasADi DM with the structural nonzeros of the (dense or sparse) matrix M."""
    A = sp.csc_matrix(M)
    A.eliminate_zeros()
    A.sort_indices()
    spy = ca.Sparsity(A.shape[0], A.shape[1], A.indptr.tolist(), A.indices.tolist())
    return ca.DM(spy, A.data.tolist())


def _tip_force_hat(prob, tip, p, F0):
    """SX twin of :meth:`Collocation._tip_force_hat` (nondimensional tip force)."""
    L, lam = p[_LEN], p[_LAM]
    fx = p[_IDX["tip_force_x"]]
    fy = p[_IDX["tip_force_y"]] - p[_IDX["tip_mass"]] * p[_IDX["gravity"]]
    if prob.has_cable:
        vx, vy = p[_IDX["anchor_x"]] / L - tip[0], p[_IDX["anchor_y"]] / L - tip[1]
        dist = ca.hypot(vx, vy)
        fx = fx + p[_IDX["tension"]] * (vx / dist)
        fy = fy + p[_IDX["tension"]] * (vy / dist)
    return lam * fx / F0, lam * fy / F0


def _defect_function(prob):
    """SX function of the defect's nonlinear part and its adjoint-weighted sum per interval:
    ``(Xq, Rq, q_inv, span_q, p, tip, phi) -> (contrib (2 N: x then y), r (nq x 2))``, with
    Xq, Rq the values and derivatives of the collocation polynomials at the quadrature
    points (nq x 4) and ``r`` the x and y defects (for the in-interval maximum)."""
    N, m = prob.N, len(prob.xq)
    nq = N * m
    Xq, Rq = ca.SX.sym("Xq", nq, 4), ca.SX.sym("Rq", nq, 4)
    q_inv, span_q = ca.SX.sym("q_inv", nq), ca.SX.sym("span_q", nq)
    p, tip, phi = ca.SX.sym("p", _NP), ca.SX.sym("tip", 2), ca.SX.sym("phi", 8 * nq)
    L, E, d0, lam = p[_LEN], p[_IDX["E"]], p[_IDX["d_root"]], p[_LAM]
    F0 = (np.pi * d0 ** 4 / 64) * E / L ** 2
    fx, fyL = _tip_force_hat(prob, tip, p, F0)
    psi = Xq[:, 2]
    c, sn = ca.cos(psi), ca.sin(psi)
    r0 = Rq[:, 0] - c
    r1 = Rq[:, 1] - sn
    r2 = Rq[:, 2] - Xq[:, 3] * q_inv
    t = (span_q * (lam * p[_IDX["rho"]] * p[_IDX["gravity"]] / F0) - fyL) * c + fx * sn
    r3 = Rq[:, 3] - t
    flat = ca.vec(ca.horzcat(r0, r1, r2, r3).T)                # row-major (point, component)
    Phi = ca.reshape(phi, 2, 4 * nq)                          # phi[k, j, c] flattened C-order
    cx = ca.sum1(ca.reshape(Phi[0, :].T * flat, 4 * m, N)).T
    cy = ca.sum1(ca.reshape(Phi[1, :].T * flat, 4 * m, N)).T
    return ca.Function("warm_defect", [Xq, Rq, q_inv, span_q, p, tip, phi],
                       [ca.vertcat(cx, cy), ca.horzcat(r0, r1)])


def _estimate_mx(prob, w, p, phi, q_inv, span_q):
    """MX of :meth:`Collocation.estimate` and of ``_solve._estimate``'s dimensional numbers:
    ``[vec_x, vec_y, tip, max, per_interval (N), contrib_x (N), contrib_y (N), local]``
    (lengths in m, contrib nondimensional).  The interpolation and integration matrices
    are sparse constants (a matrix product each); the nonlinear part is one SX function."""
    N, m = prob.N, len(prob.xq)
    nq = N * m
    both = ca.mtimes(_sparse_dm(prob.EDq), ca.reshape(w, 4, prob.n_points).T)
    tip = w[prob.n - 4:prob.n - 2]
    contrib, r = _defect_function(prob)(both[:nq, :], both[nq:, :], q_inv, span_q, p, tip,
                                        phi)
    loc = ca.mtimes(_sparse_dm(prob.hQ), r)
    local = ca.sqrt(ca.mmax(ca.sum2(loc * loc)))
    cx, cy = contrib[:N], contrib[N:]
    L = p[_LEN]
    vx, vy = ca.sum1(cx) * L, ca.sum1(cy) * L
    tip_err = ca.hypot(vx, vy)
    return ca.vertcat(vx, vy, tip_err, tip_err + local * L, ca.hypot(cx, cy) * L, contrib, local)


def _fields_sym(prob, w, p, span_grid):
    """SX of ``CollocationImpl._tip_force`` and ``_fields`` on the grid:
    ``[fx, fy(L), force_y, axial_force, shear_force]`` [N]."""
    L, lam = p[_LEN], p[_LAM]
    fx = p[_IDX["tip_force_x"]]
    fy = p[_IDX["tip_force_y"]] - p[_IDX["tip_mass"]] * p[_IDX["gravity"]]
    if prob.has_cable:
        P = p[_IDX["tension"]]
        vx = p[_IDX["anchor_x"]] - w[prob.n - 4] * L
        vy = p[_IDX["anchor_y"]] - w[prob.n - 3] * L
        dist = ca.hypot(vx, vy)
        fx, fy = fx + P * (vx / dist), fy + P * (vy / dist)
    fx, fyL = lam * fx, lam * fy
    force_y = span_grid * (-lam * p[_IDX["rho"]] * p[_IDX["gravity"]]) + fyL
    psi = w[2::4]
    c, sn = ca.cos(psi), ca.sin(psi)
    return ca.vertcat(fx, fyL, force_y, fx * c + force_y * sn, -fx * sn + force_y * c)


class _WarmFunction:
    """The one-call warm solve of a mesh and the layout of its output buffer."""

    def __init__(self, prob, k):
        n, npts, N = prob.n, prob.n_points, prob.N
        nq = N * len(prob.xq)
        wm, wref, pm = ca.MX.sym("w0", n), ca.MX.sym("w_initial", n), ca.MX.sym("p", _NP)
        phi, q_inv = ca.MX.sym("phi", 8 * nq), ca.MX.sym("q_inv", nq)
        span_q, span_g = ca.MX.sym("span_q", nq), ca.MX.sym("span_grid", npts)
        nc = N * prob.degree
        bending = ca.MX.sym("bending", nc, nc)
        ws, ps, sgs = ca.SX.sym("w", n), ca.SX.sym("p", _NP), ca.SX.sym("span_grid", npts)
        fields = ca.Function("warm_fields", [ws, ps, sgs], [_fields_sym(prob, ws, ps, sgs)])
        w, res, rz, its = prob.newton_graph(k, wm, pm, f"warm{k}_qr")
        parts = prob._hess_parts_fn(w, pm)
        # the reduced energy Hessian, as hessian_from_parts: k v v^T + bending + diag
        v = parts[:nc]
        H = parts[2 * nc] * ca.mtimes(v, v.T) + bending + ca.diag(parts[nc:2 * nc])
        out = ca.vertcat(w, res, rz, its, ca.norm_inf(w - wref), ca.vec(ca.densify(H)),
                         _estimate_mx(prob, w, pm, phi, q_inv, span_q), fields(w, pm, span_g))
        self.num = _Numeric(ca.Function(f"warm{k}", [wm, wref, pm, phi, q_inv, span_q, span_g,
                                                     bending], [out]))
        self.n, self.N, self.npts, self.nc = n, N, npts, nc
        self.o_hess = n + 4
        self.o_est = self.o_hess + nc * nc
        self.o_fields = self.o_est + 4 + 3 * N + 1
        self.compiled = False
        self._prob, self._name, self._next_check = prob, f"warm{k}", None
        if _store.enabled():
            self._next_check = 0.0
            self.try_compiled()

    def try_compiled(self):
        """Switch to the compiled library of this function once the opt-in cache
        (:mod:`._store`) holds one; re-checked at most every 2 s while a compile runs."""
        now = time.monotonic()
        if self._next_check is None or now < self._next_check:
            return
        ext = _store.load(self._prob, self._name, self.num.fn)
        if ext is None:
            self._next_check = now + 2.0
        else:
            self.num, self.compiled, self._next_check = _Numeric(ext), True, None


def warm_function(prob, k):
    """The :class:`_WarmFunction` of ``prob`` for ``k`` iterations (built on first use)."""
    cache = prob.__dict__.get("_warm_fns")
    fn = cache.get(k) if cache is not None else None
    if fn is None:
        with _LOCK:
            cache = prob.__dict__.setdefault("_warm_fns", {})
            fn = cache.get(k)
            if fn is None:
                fn = cache[k] = _WarmFunction(prob, k)
    return fn


def solve(beam, cable, tip_mass, tip_force, tip_moment, gravity, prob, p, initial, predictor,
          o, t0, perf_counter):
    """The warm solve of ``initial`` at parameters ``p`` on its own mesh ``prob`` in one
    CasADi call: ``(solution, None)``, or ``(None, newton)`` where the general path must
    decide (see the module docstring).  ``newton`` is None when the one call did not run,
    else the Newton result ``(w, converged, iterations, residual, None)`` that the general
    path would have computed itself (the fixed iterations and, if needed, the root finder
    from there), so no Newton work is repeated."""
    src = initial._impl
    if type(src) is not CollocationImpl or src.prob is not prob or prob.solver != "newton":
        return None, None
    ps = src.p
    # the general path's conditions: the same problem, the same nondimensional scale,
    # changed parameters, and a Newton count of the initial step that makes the fixed
    # iterations worth it
    if initial.beam.length != beam.length or (initial.cable is None) != (cable is None) or \
            ps[_LEN] != p[_LEN] or ps[_IDX["E"]] != p[_IDX["E"]] or \
            ps[_IDX["d_root"]] != p[_IDX["d_root"]] or p.tobytes() == ps.tobytes():
        return None, None
    k, start = 2, src.w
    if predictor is not None and predictor[0] is prob:
        k, start = 1, predictor[1]
    if prob.max_iter < k + 1 or (src.iterations is not None and src.iterations > k + 1):
        return None, None
    fn = warm_function(prob, k)
    if fn._next_check is not None:
        fn.try_compiled()
    geo = prob._geometry(p)
    s, span = geo.get("grid") or prob.grid_span(p)
    phi = src.adjoint_points()
    out = fn.num(start, src.w, p, phi.reshape(-1), geo["q_inv"], geo["q"][1], span,
                 geo["bending"])[0]
    n, N = fn.n, fn.N
    w = out[:n]
    res, rz, its, step = out[n:n + 4].tolist()
    its = int(its)
    finite = bool(np.isfinite(w).all())
    if not (finite and rz <= prob.tol * 1e-2 and res <= prob.tol):
        # Newton needs more iterations: the root finder continues from the k-th iterate,
        # as newton_steps does, and the general path takes it from there
        w2, ok, its2, res = prob.newton(w if finite and res < np.inf else start, p)
        return None, (w2, ok, k + max(its2, 0), res, None)
    pre = (w.copy(), True, its, res, None)   # a converged Newton, for the general path
    if not (step <= ADJOINT_REUSE and step <= o["max_jump"]):
        return None, pre
    e = fn.o_est
    vx, vy, tip, emax = out[e:e + 4].tolist()
    if tip > 0.1 * o["tol_position"]:
        return None, pre     # near the tolerance: the general path computes a fresh adjoint
    impl = CollocationImpl(prob, w, p)
    nc = fn.nc
    impl._hess = out[fn.o_hess:e].reshape(nc, nc)      # symmetric: the order is immaterial
    if o["check_stability"] and not impl.is_stable():
        return None, pre     # the general path warns
    impl.iterations = its
    impl._adjoint, impl._phi, impl._adjoint_fresh = src.adjoint(), phi, False
    impl._post = (out[e + 4 + N:e + 4 + 3 * N].reshape(2, N).T, float(out[e + 4 + 3 * N]))
    f = fn.o_fields
    npts = fn.npts
    fx, fyL = out[f:f + 2].tolist()
    impl._tipf = (fx, fyL)
    est = ErrorEstimate(tip, np.array((vx, vy)), emax, float(o["tol_position"]), N, 0,
                        out[e + 4:e + 4 + N])
    X = impl.Xp.T
    st = ElasticaState(s, X[0], X[1], X[2], X[3], np.full(npts, fx), out[f + 2:f + 2 + npts],
                       out[f + 2 + npts:f + 2 + 2 * npts], out[f + 2 + 2 * npts:f + 2 + 3 * npts])
    stats = {"continuation_steps": 0, "iterations": its, "residual": res,
             "time": perf_counter() - t0, "n_unknowns": prob.n, "solver": o["solver"],
             "n_intervals": N, "degree": prob.degree, "scheme": prob.scheme, "refinements": 0}
    return assemble_solution(beam, cable, tip_mass, tip_force, tip_moment, gravity,
                             "collocation", st, stats, impl, est, initial.branch), None
