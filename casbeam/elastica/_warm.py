"""The warm re-solve in one CasADi call: Newton, residual checks, estimate, Hessian, fields.

A warm solve (a study's or a sweep's next point, a re-solve near a known equilibrium) is
Newton from the initial solution, the error estimate with the initial solution's adjoint,
the stability test and the solution object.  Done step by step in NumPy, the glue between
the steps cost more than Newton itself (0.35 ms against 0.11 ms on the paper's rod).  Here
one CasADi function evaluates, from the start vector:

* up to ``k`` root-finder iterations (:meth:`Collocation.newton_graph`, the same MX graph as
  :meth:`Collocation.newton_steps`, so the same iterates bit for bit), the expansion, the full
  and the condensed residual, the distance to the initial solution, the physical states
  (``CollocationImpl.Xp``) and a finiteness flag (the sum of the vector);
* the state-dependent parts of the energy Hessian (the same function as ``newton_steps``)
  and three dot products and a maximum against the initial solution's parts, from which
  :func:`_stable_near` certifies stability by Weyl's inequality when the initial's lowest
  eigenvalue is known (the Hessian and its Cholesky test are then never formed);
* the adjoint-weighted defect estimate with the initial solution's adjoint at the quadrature
  points (the formula of :meth:`Collocation.estimate`, as SX);
* the tip force and the force fields on the grid (the formulas of ``CollocationImpl._fields``).

All of it is returned in one buffer, the scalars Python reads first (:data:`_HEAD`, one
``tolist``).  The Python side only checks the flags, runs the Cholesky test where the
certificate does not decide, and builds the result objects (with the dataclasses' fields
set at once, :func:`_constructor`); the call checks each input array once and sets only
the inputs that changed (:meth:`_WarmFunction.call`).  With the opt-in cache
(:mod:`._store`) the function is loaded from its compiled library without being built, so
that a mesh served by the cached cold path (:mod:`._cold`) stays without its SX problem.
Whenever anything is unusual (Newton needs more iterations, a jump, a larger step whose
adjoint is not reused, an estimate near the tolerance, an unstable equilibrium)
:func:`solve` returns no solution and the general path
(:func:`casbeam.elastica._solve._solve_collocation`) finishes the solve with its warnings,
from the Newton result already computed.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time

import casadi as ca
import numpy as np
import scipy.sparse as sp

from . import _store
from ._impl import CollocationImpl
from ._numeric import _F64, _Numeric, _set_arg, _set_res
from ._results import _IDX, _LAM, _LEN, _NP, ElasticaSolution, ErrorEstimate

#: largest nondimensional step whose solution reuses the initial's adjoint (as _solve's)
ADJOINT_REUSE = 0.05
_E, _D0 = _IDX["E"], _IDX["d_root"]
_LOCK = threading.Lock()
_ret = getattr(ca._casadi, "FunctionBuffer_ret", None) or ca.FunctionBuffer.ret
#: the scalars at the head of the one call's output, in order
_HEAD = ("res", "rz", "its", "step", "total", "k", "vv", "v0v0", "vv0", "dd", "vx", "vy",
         "tip", "emax", "local", "fx", "fyL", "fy0", "tx", "ty", "psi_tip", "m_root")
_H = len(_HEAD)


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
    """The one-call warm solve of a mesh and the layout of its output buffer.

    Inputs: the start vector, the initial solution's vector, the parameters, the state
    scale (one nondimensional unit per component, the initial's: the warm path keeps L, E
    and d_root) and one constant vector per initial solution and rod geometry (see
    :func:`_constants`), so that a call sets six buffers instead of eight, and the
    initial's Hessian parts (:func:`_stable_near`).
    """

    def __init__(self, prob, k):
        n, npts, N = prob.n, prob.n_points, prob.N
        nq = N * len(prob.xq)
        nc = N * prob.degree
        # the output's layout from the mesh's dimensions alone: a library loaded from the
        # cache is checked against it and used without building the SX problem
        self.n, self.N, self.npts, self.nc = n, N, npts, nc
        self.sizes = (8 * nq, nq, nq, npts)                # phi, q_inv, span_q, span_grid
        # the buffer: the scalars first (_HEAD, one ``tolist``), then w, Xp, the Hessian's
        # parts, the estimate's per-interval numbers and the force fields on the grid
        self.o_xp = _H + n
        self.o_parts = _H + 2 * n
        self.o_post = self.o_parts + 2 * nc + 1
        self.o_fields = self.o_post + 3 * N
        self.size = self.o_fields + 3 * npts
        self._local = threading.local()     # this thread's buffer and its last inputs
        self.no_ref = np.zeros(2 * nc + 1)         # the parts input where no test uses it
        self._parts_num = None       # the parts at an initial solution (_stable_near)
        self.compiled = False
        self._prob, self._name, self._next_check = prob, f"warm{k}", None
        self.num = None
        if _store.enabled():
            self._next_check = 0.0
            self.try_compiled()
        if self.num is None:
            self.num = _Numeric(self._build(prob, k))

    def expected(self):
        """The sizes (:func:`._store.layout`) of this function's library: the one-call
        function and the energy Hessian's parts (:func:`_reference`), from the mesh's
        dimensions (checked against the built functions by the tests)."""
        n, nc = self.n, self.nc
        return {self._name: [[n, n, _NP, 4, sum(self.sizes), 2 * nc + 1], [self.size]],
                "hess_parts": [[n, _NP], [2 * nc + 1]]}

    def _build(self, prob, k):
        """The one-call function (CasADi MX over the mesh's SX functions)."""
        n, npts, nc = self.n, self.npts, self.nc
        wm, wref, pm = ca.MX.sym("w0", n), ca.MX.sym("w_initial", n), ca.MX.sym("p", _NP)
        scale, ref = ca.MX.sym("scale", 4), ca.MX.sym("parts_initial", 2 * nc + 1)
        const = ca.MX.sym("const", sum(self.sizes))
        parts, o = [], 0
        for m in self.sizes:
            parts.append(const[o:o + m])
            o += m
        phi, q_inv, span_q, span_g = parts
        ws, ps, sgs = ca.SX.sym("w", n), ca.SX.sym("p", _NP), ca.SX.sym("span_grid", npts)
        fields = ca.Function("warm_fields", [ws, ps, sgs], [_fields_sym(prob, ws, ps, sgs)])
        w, res, rz, its = prob.newton_graph(k, wm, pm, f"warm{k}_qr")
        # the state-dependent parts of the energy Hessian (Collocation.hessian_from_parts:
        # H = k v v^T + bending + diag), 2 N d + 1 numbers: the stability test needs the
        # matrix only when the initial's lowest eigenvalue does not decide it (_stable_near)
        hp = prob._hess_parts_fn(w, pm)
        # what _stable_near needs of H - H0 (H0: the initial's, from its parts ``ref``):
        # v.v, v0.v0, v.v0 and max |d - d0|
        v, v0 = hp[:nc], ref[:nc]
        weyl = ca.vertcat(ca.dot(v, v), ca.dot(v0, v0), ca.dot(v, v0),
                          ca.norm_inf(hp[nc:2 * nc] - ref[nc:2 * nc]))
        # the physical states (CollocationImpl.Xp: the same products), and the sum of w:
        # finite exactly when every entry is (or, harmlessly, an overflow sends the solve
        # to the general path), one number for Python to test instead of a NumPy pass
        Xp = ca.vec(ca.reshape(w, 4, npts) * ca.repmat(scale, 1, npts))
        est = _estimate_mx(prob, w, pm, phi, q_inv, span_q)
        fl = fields(w, pm, span_g)
        N = self.N
        # the scalars of _HEAD (copies of entries computed once: the same bits)
        head = ca.vertcat(res, rz, its, ca.norm_inf(w - wref), ca.sum1(w), hp[2 * nc], weyl,
                          est[:4], est[4 + 3 * N], fl[:3], Xp[n - 4], Xp[n - 3], Xp[n - 2],
                          Xp[3])
        out = ca.vertcat(head, w, Xp, hp, est[4:4 + 3 * N], fl[2:])
        if out.numel() != self.size:      # the layout a cached library is checked against
            raise RuntimeError(f"{self._name}: {out.numel()} outputs, layout {self.size}")
        return ca.Function(self._name, [wm, wref, pm, scale, const, ref], [out])

    def call(self, *args):
        """The output buffer of ``num(*args)`` (a new array; raises RuntimeError where the
        evaluation fails, as ``_Numeric`` does).

        ``_Numeric``'s call checks and sets every input and splits its outputs; a warm
        re-solve passes the same arrays (the initial's vector, scale, constants and
        Hessian parts) call after call.  Each input array is checked once and kept here,
        so that the buffer's pointer to it stays valid; an input that is the last call's
        object is not set again (the evaluation reads its memory as it is now, so the
        result is the same as setting it).  The output is one new NaN-filled array
        (unwritten entries fail the callers' checks), set on every call."""
        num = self.num
        st = getattr(self._local, "st", None)
        if st is None or st[0] is not num:
            buf, ev = num._buffer()
            st = self._local.st = (num, buf, ev, [None] * len(num.nnz_in))
        _, buf, ev, last = st
        for i, a in enumerate(args):
            if a is last[i]:
                continue
            if not (type(a) is np.ndarray and a.dtype == _F64 and a.flags.c_contiguous):
                a = np.ascontiguousarray(a, dtype=float)    # a copy, held until the next call
            if a.size != num.nnz_in[i]:
                last[i] = None
                raise ValueError(f"argument {i} of {num.fn.name()} has {a.size} entries, "
                                 f"expected {num.nnz_in[i]}")
            # held (the buffer points into it); a converted copy is never the caller's
            # next object, so it is set again on every call
            last[i] = a
            _set_arg(buf, i, memoryview(a))
        out = np.empty(self.size)
        out.fill(np.nan)
        _set_res(buf, 0, memoryview(out))
        ev()
        if _ret(buf):
            raise RuntimeError(f"CasADi evaluation of {num.fn.name()!r} failed "
                               f"(return code {_ret(buf)})")
        return out

    def parts_num(self):
        """The evaluator of the energy Hessian's parts at an initial solution (the
        library's compiled one when loaded, else the mesh's, built on first use)."""
        if self._parts_num is None:
            self._parts_num = _Numeric(self._prob._hess_parts_fn)
        return self._parts_num

    def try_compiled(self):
        """Switch to the compiled library of this function once the opt-in cache
        (:mod:`._store`) holds one; re-checked at most every 2 s while a compile runs.
        Before the function is built (``num`` None) a cached library is loaded without
        building the SX problem; a missing one is scheduled once the function is built."""
        now = time.monotonic()
        if self._next_check is None or now < self._next_check:
            return
        exts = _store.load_set(self._prob, self._name, self.expected())
        if exts is not None:
            self.num, self.compiled, self._next_check = _Numeric(exts[self._name]), True, None
            self._parts_num = _Numeric(exts["hess_parts"])
            return
        if self.num is None:          # called from __init__: build first, then schedule
            self.num = _Numeric(self._build(self._prob, int(self._name[4:])))
        _store.schedule(self._prob, self._name, [self.num.fn, self._prob._hess_parts_fn])
        self._next_check = now + 2.0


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


def _constructor(cls):
    """``cls(*values)`` for a frozen dataclass without its generated ``__init__``, which
    sets every field through ``object.__setattr__`` (about 0.25 us a field, 7 us for an
    :class:`ElasticaSolution`): the fields go into the instance dict at once, the default
    factories of the trailing fields are called.  The generated ``__init__`` is used when
    the class has a ``__post_init__``, when its defaulted fields are not the trailing
    ones, or when the number of values is not the number of fields without a default
    (so a field added to the class later cannot be skipped silently)."""
    fs = dataclasses.fields(cls)
    names = tuple(f.name for f in fs)
    n_req = sum(1 for f in fs if f.default is dataclasses.MISSING
                and f.default_factory is dataclasses.MISSING)
    tail = fs[n_req:]
    if hasattr(cls, "__post_init__") or any(
            f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
            for f in tail) or any(f.default is not dataclasses.MISSING for f in tail):
        return cls
    factories = tuple((f.name, f.default_factory) for f in tail)
    new = object.__new__

    def make(*values):
        if len(values) != n_req:
            return cls(*values)
        obj = new(cls)
        d = obj.__dict__
        d.update(zip(names, values))
        for name, factory in factories:
            d[name] = factory()
        return obj

    return make


_new_estimate = _constructor(ErrorEstimate)
_new_solution = _constructor(ElasticaSolution)


def _constants(fn, src, prob, p):
    """``(const, s, same)``: the warm function's constant input for the initial solution
    ``src`` at the rod geometry of ``p`` (the initial's adjoint at the quadrature points,
    E I_root / E I and the span integral there, the span on the grid), the grid's arc
    lengths [m], and whether the geometry is the initial's.  Cached on ``src`` while the
    geometry and the adjoint are its own (the usual re-solve changes loads, not the rod)."""
    ps = src.p
    same = p[_D1] == ps[_D1] and p[_BORE].tobytes() == ps[_BORE].tobytes()
    cached = src.__dict__.get("_warm_const") if same else None
    if cached is not None and cached[0] is fn and cached[1] is src._phi:
        return cached[2], cached[3], True
    geo = prob._geometry(p)
    s, span = geo.get("grid") or prob.grid_span(p)
    phi = src.adjoint_points()
    const = np.concatenate((phi.reshape(-1), geo["q_inv"], geo["q"][1], span))
    if same:
        src._warm_const = (fn, phi, const, s)
    return const, s, same


_D1 = _IDX["d_tip"]
#: the bore's parameters (wall, inner diameters): every entry from the wall to the load factor
_BORE = slice(_IDX["wall"], _LAM)


_EPS = float(np.finfo(float).eps)


def _reference(fn, src, prob):
    """``(lambda_min(H0) - rounding margin, k0, parts0)`` of the initial solution ``src``
    for :func:`_stable_near`, computed on its second use as a warm start (so that a chain
    in which every solution is used once pays nothing) and cached on it; None before."""
    ref = src.__dict__.get("_weyl")
    if ref is None:
        uses = src.__dict__.get("_weyl_uses", 0)
        src._weyl_uses = uses + 1
        if uses == 0:
            return None
        parts0 = src._hess_parts
        if parts0 is None:
            parts0 = fn.parts_num()(src.w, src.p)[0]
        lam0 = src.branch_check()[0]
        margin = 1e3 * fn.nc * _EPS * float(np.linalg.norm(src.reduced_hessian()))
        ref = src._weyl = (lam0 - margin, float(parts0[-1]), np.ascontiguousarray(parts0))
    return ref


def _stable_near(ref, k, weyl):
    """True if the energy Hessian ``H = k v v^T + bending + diag(d)`` is certainly positive
    definite (so that the Cholesky test would pass), by Weyl's inequality from the initial
    solution's ``H0`` on the same rod; False where that does not decide (the caller runs
    the Cholesky test).  ``ref``: :func:`_reference`; ``weyl``: v.v, v0.v0, v.v0 and
    max |d - d0| (computed in the warm call).

    Both Hessians share the bending part, so ``H - H0 = k v v^T - k0 v0 v0^T +
    diag(d - d0)``: a rank-two matrix, whose 2-norm follows from the three dot products,
    and a diagonal.  ``lambda_min(H) >= lambda_min(H0) - |H - H0|_2``; certified when that
    is above a rounding margin of ``1e3 N d eps |H0|_F`` (the rounding of forming both
    matrices and of the eigenvalue, a few ``eps |H|`` each, and the Cholesky test's own
    positive-definiteness threshold of order ``N d eps |H|``, with room).
    """
    floor, k0 = ref[0], ref[1]
    if not floor > 0.0:
        return False
    vv, v0v0, vv0, dd = weyl
    if k >= 0.0 and k0 >= 0.0:
        # |a a^T - b b^T|_2 with a = sqrt(k) v, b = sqrt(k0) v0: (|al - be| + sqrt((al +
        # be)^2 - 4 ga^2)) / 2.  The square root cancels: the rounding of the dot products
        # (N d eps relative) becomes sqrt(N d eps) ~ 1e-7 of al + be there; 1e-6 is added
        al, be = k * vv, k0 * v0v0
        disc = max((al + be) ** 2 - 4.0 * k * k0 * vv0 * vv0, 0.0)
        rank2 = 0.5 * (abs(al - be) + math.sqrt(disc)) + 1e-6 * (al + be)
    else:
        rank2 = abs(k) * vv + abs(k0) * v0v0
    return rank2 + dd < floor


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
            ps[_LEN] != p[_LEN] or ps[_E] != p[_E] or ps[_D0] != p[_D0] or \
            p.tobytes() == ps.tobytes():
        return None, None
    k, start = 2, src.w
    if predictor is not None and predictor[0] is prob:
        k, start = 1, predictor[1]
    if prob.max_iter < k + 1 or (src.iterations is not None and src.iterations > k + 1):
        return None, None
    fn = warm_function(prob, k)
    if fn._next_check is not None:
        fn.try_compiled()
    const, s, same_rod = _constants(fn, src, prob, p)
    ref = _reference(fn, src, prob) if same_rod and o["check_stability"] else None
    try:
        out = fn.call(start, src.w, p, src.scale, const, fn.no_ref if ref is None else ref[2])
    except RuntimeError:      # a QR of an exactly singular Jacobian (a critical load)
        return None, None     # the general path: its root finder reports the failure
    # the scalars of _HEAD in one conversion
    (res, rz, its, step, total, k_h, vv, v0v0, vv0, dd, vx, vy, tip, emax, local, fx, fyL,
     fy0, tx, ty, psi_tip, m_root) = out[:_H].tolist()
    n = fn.n
    w = out[_H:fn.o_xp]
    its = int(its)
    finite = math.isfinite(total)
    if not (finite and rz <= prob.rf_abstol and res <= prob.tol):
        # Newton needs more iterations: the root finder continues from the k-th iterate,
        # as newton_steps does, and the general path takes it from there
        w2, ok, its2, res = prob.newton(w if finite and res < math.inf else start, p)
        return None, (w2, ok, k + max(its2, 0), res, None)
    if not (step <= ADJOINT_REUSE and step <= o["max_jump"]):
        return None, (w, True, its, res, None)
    tol_position = o["tol_position"]
    if tip > 0.1 * tol_position:
        # near the tolerance: the general path computes a fresh adjoint
        return None, (w, True, its, res, None)
    N = fn.N
    Xp = out[fn.o_xp:fn.o_parts].reshape(-1, 4)
    e = fn.o_post
    post = (out[e + N:e + 3 * N].reshape(2, N).T, local)
    impl = CollocationImpl._warm_result(prob, w, p, src.scale, Xp, post, src.adjoint(),
                                        src.adjoint_points(), its, (fx, fyL))
    impl._hess_parts = out[fn.o_parts:e]
    if o["check_stability"]:
        if ref is not None and _stable_near(ref, k_h, (vv, v0v0, vv0, dd)):
            impl._stable = True                    # certified: no Hessian, no Cholesky
        elif not impl.is_stable():
            return None, (w, True, its, res, None)     # the general path warns
    # the solution object, as assemble_solution builds it (test_elastica_speedpath compares
    # every field with the general path's)
    if cable is not None:
        ax, ay = cable.anchor
        vcx, vcy = ax - tx, ay - ty
        length = math.hypot(vcx, vcy)
        if length < 1e-9 * beam.length:
            return None, (w, True, its, res, None)     # the general path raises
        ex, ey = vcx / length, vcy / length
        direction, beta = np.array((ex, ey)), math.atan2(ey, ex)
    else:
        direction = length = beta = None
    npts = fn.npts
    f = fn.o_fields
    force_x = np.empty(npts)              # np.full's value, without its Python wrapper
    force_x.fill(fx)
    est = _new_estimate(tip, np.array((vx, vy)), emax, float(tol_position), N, 0,
                        out[e:e + N])
    stats = {"continuation_steps": 0, "iterations": its, "residual": res,
             "time": perf_counter() - t0, "n_unknowns": n, "solver": o["solver"],
             "n_intervals": N, "degree": prob.degree, "scheme": prob.scheme, "refinements": 0}
    return _new_solution(beam, cable, tip_mass, tip_force, tip_moment, gravity, s, Xp[:, 0],
                         Xp[:, 1], Xp[:, 2], Xp[:, 3], force_x, out[f:f + npts],
                         out[f + npts:f + 2 * npts], out[f + 2 * npts:f + 3 * npts],
                         np.array((tx, ty)), psi_tip, beta, direction, length,
                         np.array((-fx, -fy0)), -m_root, "collocation", True,
                         stats, est, initial.branch, impl), None
