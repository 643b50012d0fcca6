"""Orthogonal collocation of the nondimensional elastica: residual, Newton, estimate, energy.

Unknowns are nondimensional, ``(x/L, y/L, psi, m / (E I_root / L))`` at every grid point, and
every residual row is nondimensional (forces enter as ``F L^2 / E I_root``), so solver
tolerances and continuation step bounds mean the same for a 1 mm fibre and a 1 km tether.
The length ``L`` is a parameter: one compiled mesh serves every linear-taper rod.
"""

from __future__ import annotations

import math
import threading

import casadi as ca
import numpy as np
import scipy.sparse as sp

from . import _cold, _condensed
from ._basis import (_integration_matrix, _interior, _lagrange_derivative_at,
                     collocation_points, derivative_matrix, lagrange_matrix, mesh)
from ._numeric import _Numeric, singular_error, to_csc
from . import _tube
from ._results import _IDX, _LAM, _LEN, _NP

#: quadrature points per interval of the error estimate (exact beyond the defect's degree)
_EXTRA_QUAD = 3
#: iterations of the predictor-corrector's root finder: more means "step too long"
_SHORT_ITER = 8
#: what :meth:`Collocation._symbolic` builds (a compiled mesh builds it on first use)
_SYMBOLIC = frozenset(("g", "res_norm", "_jac_sym", "_gz_sym", "expand", "_expand_num",
                       "_jac_gz_sym", "_rf_args", "rf_short", "_rf_short_num", "_res_norm_num",
                       "tangent_fn", "adjoint_fn", "_tangent_num", "_adjoint_num", "_hess_sym"))


class Collocation:
    """A discretised nondimensional elastica: symbolic residual, root finder, estimate, energy.

    Built once per (profile, mesh, scheme, cable on/off, solver) and reused for every value
    of the parameters (length, E, rho, loads, anchor, linear-taper diameters).
    """

    def __init__(self, beam, has_cable, n_intervals, degree, scheme, grading, solver, tol,
                 max_iter, key=None):
        self._fixed_lock = threading.RLock()    # guards the functions built on first use
        self.linear = beam.is_linear_taper
        # hollow tube: the wall thickness is a parameter (p[wall]) of the residual
        self.tube = beam.is_tube and beam._hollow     # False, "wall", "inner", "inner-table"
        self.has_cable = has_cable
        self.degree, self.scheme, self.solver, self.tol = degree, scheme, solver, tol
        self.rf_abstol = tol * 1e-2      # the root finders' residual tolerance (|g|_inf)
        self.max_iter = max_iter
        self.key, self.key_beam = key, None
        # the mesh's NumPy arrays, restored from the opt-in cache when it holds them (._cold)
        cached = _cold.arrays(self) if key is not None else None
        if cached is None:
            before = set(self.__dict__)
            self._arrays(beam, n_intervals, grading)
            if key is not None:
                _cold.save_arrays(self, {k: v for k, v in self.__dict__.items()
                                         if k not in before})
        else:
            self.__dict__.update(cached)
        if not self.linear:
            self._beam = beam
        self._geo = None
        self._unit = {}
        self._interp = {}
        # plain Newton steps in one call (built on first use): the warm-start fast path
        self._fixed = {}
        # opt-in (CASBEAM_COMPILE=1): a mesh whose compiled library is cached evaluates it
        # and builds the SX problem only if something else is asked of it (see ._cold)
        self._cold = _cold.attach(self) if key is not None else None
        self._deferred = self._cold is not None
        if not self._deferred:
            self._symbolic()
            _cold.schedule(self)

    def _arrays(self, beam, n_intervals, grading):
        """The mesh, its bases and the NumPy matrices of the estimate and the energy Hessian
        (what :func:`._cold.save_arrays` stores: the problem key determines all of it)."""
        self.bounds = mesh(beam, n_intervals, grading)
        N, d = len(self.bounds) - 1, self.degree
        self.N = N
        tau = np.concatenate([[0.0], collocation_points(d, self.scheme)])
        self.tau = tau
        self.C = derivative_matrix(tau)[1:]                        # (d, d+1)
        self.Dend = lagrange_matrix(tau, np.array([1.0]))[0]       # (d+1,)
        xg, wg = np.polynomial.legendre.leggauss(d + 2)     # once (it was once per row)
        self.b = np.array([wg @ row / 2 for row in lagrange_matrix(tau[1:], 0.5 * (xg + 1)).T])
        self.h = np.diff(self.bounds)
        self.u_grid = np.concatenate(
            [self.bounds[k] + self.h[k] * tau for k in range(N)] + [np.array([1.0])])
        self.n_points = len(self.u_grid)
        self.n = 4 * self.n_points
        if not self.linear:
            L = beam.length
            s_grid = self.u_grid * L
            self._ratio4 = (beam.d_root / beam.diameter(_interior(s_grid, self.bounds * L))) ** 4
            self._aint_num = beam.area_integral(s_grid)
            self._aint_L = beam.area_integral(L)
        self.quad_weight = np.repeat(self.h, d) * np.tile(self.b, N)   # L2 mass (diagonal)
        self._precompute(beam)
        self.coll_psi = 4 * self._coll_points() + 2
        # Newton runs on the condensed system (x, y, m eliminated inside the intervals:
        # 76 instead of 196 unknowns on the paper's mesh, half the QR work); its solution
        # is expanded to w and verified by the full residual
        self.z_idx = _condensed.z_index(N, d)
        self.nz = len(self.z_idx)

    def _symbolic(self):
        """Build the SX problem: residual, condensed residual, root finders, tangent and
        adjoint (on construction, or on first use when a compiled library serves the cold
        solve)."""
        w = ca.SX.sym("w", self.n)
        p = ca.SX.sym("p", _NP)
        g = self._residual(w, p)
        self.g = ca.Function("g", [w, p], [g])
        self.res_norm = ca.Function("res_norm", [w, p], [ca.norm_inf(g)])
        Jw = ca.jacobian(g, w)
        self._jac_sym = (w, p, Jw, g)     # self.jac (with dg/dp) is built on first use
        jac_w = ca.Function("elastica_jac_w", [w, p], [Jw])
        z = ca.SX.sym("z", self.nz)
        gz, wz = self._condensed(z, p)
        self._gz_sym = (z, p, gz)             # self.gz (the warm path's) on first use
        self.expand = ca.Function("expand", [z, p], [wz, ca.norm_inf(self.g(wz, p))])
        self._expand_num = _Numeric(self.expand)
        Jz = ca.jacobian(gz, z)
        self._jac_gz_sym = (z, p, Jz, gz)     # self._jac_gz (the warm path's) on first use
        # the root finder's auxiliary output is the residual norm at the solution it returns
        gz_aux = ca.Function("gz_aux", [z, p], [gz, ca.norm_inf(gz)])
        # the root finders take this Jacobian instead of differentiating gz again (5-6 ms
        # of a new mesh's build each); the same SX Jacobian, so the iterates are bit for
        # bit those of the self-built one (tests/test_elastica_speedpath.py)
        jac_f_z = ca.Function("jac_f_z", [z, p], [Jz, gz, ca.norm_inf(gz)])
        opts = {"abstol": self.rf_abstol, "max_iter": self.max_iter, "error_on_fail": False,
                "jacobian_function": jac_f_z}
        if self.solver == "kinsol":
            opts["linear_solver_type"] = "dense"
        else:
            opts["linear_solver"] = "qr" if self.solver == "newton" else "csparse"
            if self.solver == "newton":
                opts["line_search"] = False
        self._rf_args = (self.solver, gz_aux, opts)      # self.rf is built on first use
        self.rf_short = ca.rootfinder("rf_short", self.solver, gz_aux,
                                      {**opts, "max_iter": _SHORT_ITER})
        self._rf_short_num = _Numeric(self.rf_short)
        self._res_norm_num = _Numeric(self.res_norm)
        w0, pm = ca.MX.sym("w0", self.n), ca.MX.sym("p", _NP)
        # tangent of the solution path w(t) for a parameter direction dp, on the condensed
        # system (half the QR work): dz = -Jz^-1 (dgz/dp) dp, then the expansion's
        # directional derivative.  At a solution, w = expand(z, p) identically, so this is
        # the full system's tangent (to the residual's level)
        dpm = ca.MX.sym("dp", _NP)
        dz_s, dp_s = ca.SX.sym("dz", self.nz), ca.SX.sym("dp", _NP)
        tan_parts = ca.Function("tangent_parts", [z, p, dp_s], [Jz, ca.jtimes(gz, p, dp_s)])
        expand_dir = ca.Function("expand_dir", [z, p, dz_s, dp_s],
                                 [ca.jtimes(wz, ca.vertcat(z, p), ca.vertcat(dz_s, dp_s))])
        zm0 = w0[self.z_idx]
        Jzm, gpm = tan_parts(zm0, pm, dpm)
        self.tangent_fn = ca.Function("tangent", [w0, pm, dpm],
                                      [expand_dir(zm0, pm, -ca.solve(Jzm, gpm, "qr"), dpm)])
        # adjoint of the tip position (x, y), for the a posteriori error estimate
        sel = np.zeros((self.n, 2))
        sel[self.n - 4, 0] = sel[self.n - 3, 1] = 1.0
        # J^-T e from the QR factors of J itself (a transposed solve): factoring J^T instead
        # costs 1.7x as much on this sparsity (more fill)
        lin = ca.Linsol("adjoint_qr", "qr", jac_w.sparsity_out(0))
        self.adjoint_fn = ca.Function("adjoint", [w0, pm],
                                      [lin.solve(jac_w(w0, pm), ca.DM(sel), True)])
        self._tangent_num, self._adjoint_num = _Numeric(self.tangent_fn), _Numeric(self.adjoint_fn)
        # the energy Hessian's state-dependent parts (warm path) are built on first use
        self._hess_sym = (w, p)
        self._deferred = False
        if self._cold is not None:      # keep the compiled evaluators (the same bits)
            self._cold.install(self)

    #: attribute -> (what it is built from, builder): made on first use, because a plain
    #: cold solve needs none of them (about 15 ms of a new mesh's build): the full-length
    #: root finder (warm steps beyond the fixed iterations, refinement), the full Jacobians
    #: with dg/dp (arclength continuation), the condensed Jacobian function and the energy
    #: Hessian's parts of the warm path
    _LAZY = {
        "rf": ("_rf_args", lambda self, a: ca.rootfinder("rf", *a)),
        "_rf_num": ("_rf_args", lambda self, a: _Numeric(self.rf)),
        "jac": ("_jac_sym", lambda self, a: ca.Function("elastica_jac", a[:2],
                                                         [a[2], ca.jacobian(a[3], a[1])])),
        "_jac_gz": ("_jac_gz_sym", lambda self, a: ca.Function("elastica_jac_gz", a[:2],
                                                                list(a[2:]))),
        "gz": ("_gz_sym", lambda self, a: ca.Function("gz", a[:2], [a[2]])),
        "_hess_parts_fn": ("_hess_sym", lambda self, a: ca.Function(
            "hess_parts", list(a), [self._hessian_parts_sym(*a)])),
    }

    def __getattr__(self, name):
        d = self.__dict__
        lazy = Collocation._LAZY.get(name)
        if d.get("_deferred") and (name in _SYMBOLIC or lazy is not None and lazy[0] in _SYMBOLIC):
            with d["_fixed_lock"]:
                if d["_deferred"]:
                    self._symbolic()       # a compiled mesh asked for more than it holds
            if name in d:
                return d[name]
        if lazy is None or lazy[0] not in d:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        with d["_fixed_lock"]:
            if name not in d:
                d[name] = lazy[1](self, d[lazy[0]])
        return d[name]

    def _precompute(self, beam):
        """Constant matrices of the estimate and of the energy Hessian (NumPy)."""
        d, N = self.degree, self.N
        m = d + _EXTRA_QUAD
        xq, wq = np.polynomial.legendre.leggauss(m)
        self.xq, self.wq = 0.5 * (xq + 1), 0.5 * wq
        Lq = lagrange_matrix(self.tau, self.xq)                     # (m, d+1)
        Dq = _lagrange_derivative_at(self.tau, self.xq)             # (m, d+1)
        # phi in the interval interpolates the start, the collocation points and the end
        # (d + 2 nodes); with Radau the last collocation point is the end, which it serves
        phi_nodes = self.tau if self.scheme == "radau" else np.concatenate([self.tau, [1.0]])
        self.Pq = lagrange_matrix(phi_nodes, self.xq)           # (m, d+2) or (m, d+1)
        self.Qint = _integration_matrix(self.xq)                     # (m, m)
        rows = N * m
        # block matrices assembled sparse (at 1024 intervals the dense G alone was 6 GiB);
        # dense while small: a dense product beats sparse dispatch for the paper's 256 x 196
        cols = (np.arange(N)[:, None] * (d + 1) + np.arange(d + 1)[None, :])       # (N, d+1)
        r_idx = np.repeat(np.arange(rows).reshape(N, m, 1), d + 1, axis=2)
        c_idx = np.repeat(cols[:, None, :], m, axis=1)
        shape = (rows, self.n_points)
        Eq = sp.csr_matrix((np.tile(Lq, (N, 1, 1)).ravel(), (r_idx.ravel(), c_idx.ravel())),
                           shape=shape)
        Dq_all = Dq[None, :, :] / self.h[:, None, None]
        Dqs = sp.csr_matrix((Dq_all.ravel(), (r_idx.ravel(), c_idx.ravel())), shape=shape)
        self.uq = (self.bounds[:-1, None] + self.h[:, None] * self.xq[None, :]).ravel()
        # rows of the residual: 3 clamp rows, per interval d collocation blocks of 4 and one
        # continuity block of 4, then the tip-moment row
        k = np.arange(N)
        row0 = 3 + k * (d + 1) * 4
        self._rows_coll = row0[:, None, None] + 4 * np.arange(d)[None, :, None] + \
            np.arange(4)[None, None, :]                                # (N, d, 4)
        self._rows_cont = row0[:, None] + 4 * d + np.arange(4)[None, :]   # (N, 4)
        # linear map from the discrete adjoint (one column of lam) to phi at the quadrature
        # points, flattened (k, q, component)
        # (kk, component c, phi node i) -> residual row and multiplier scale: the interval
        # start is the previous continuity row (the clamp rows for kk = 0), a collocation
        # point's multiplier is b_j phi, the end (not with Radau) its continuity row.
        # Vectorised (the loop over N * 4 * (d + 2) was 1-2 ms of a new mesh's build); no
        # (row, column) pair repeats, so the matrix is the loop's exactly
        nphi = len(phi_nodes)
        col = np.empty((N, 4, nphi), dtype=np.intp)
        scale = np.ones((N, 4, nphi))
        col[0, :, 0] = np.arange(4)
        col[1:, :, 0] = self._rows_cont[:-1]
        col[:, :, 1:d + 1] = self._rows_coll.transpose(0, 2, 1)
        scale[:, :, 1:d + 1] = 1.0 / self.b
        if nphi > d + 1:
            col[:, :, d + 1] = self._rows_cont
        keep = np.ones((N, 4, nphi), dtype=bool)
        keep[0, 3, 0] = False                   # phi_m(0) = 0: the clamp moment is free
        g_rows = (np.arange(N)[:, None, None, None] * (m * 4) + np.arange(m) * 4
                  + np.arange(4)[None, :, None, None])
        shape4 = (N, 4, nphi, m)
        g_rows = np.broadcast_to(g_rows, shape4)[keep]
        g_cols = np.broadcast_to(col[..., None], shape4)[keep]
        g_vals = (self.Pq.T[None, None, :, :] * scale[..., None])[keep]
        G = sp.csr_matrix((g_vals.ravel(), (g_rows.ravel(), g_cols.ravel())),
                          shape=(N * m * 4, self.n))
        self.G_adj = G.toarray() if G.shape[0] * G.shape[1] <= 400_000 else G
        self.w_defect = (self.h[:, None, None] * self.wq[None, :, None]
                         * np.ones((1, 1, 4))).ravel()
        EDq = sp.vstack([Eq, Dqs], format="csr")
        self.EDq = EDq.toarray() if EDq.shape[0] * EDq.shape[1] <= 400_000 else EDq
        # in-interval integral of the defect from the interval start to each point
        hQ = sp.block_diag([self.h[kk] * self.Qint for kk in range(N)], format="csr")
        self.hQ = hQ.toarray() if (N * m) ** 2 <= 400_000 else hQ
        # energy: psi at the collocation points; interval starts follow from continuity
        nc = N * d
        T = np.zeros((N + 1, nc))                    # start of interval k (row N: the tip)
        for kk in range(N):
            T[kk + 1] = self.Dend[0] * T[kk]
            T[kk + 1, kk * d:(kk + 1) * d] += self.Dend[1:]
        A = np.zeros((nc, nc))                       # dpsi/du at the collocation points
        for kk in range(N):
            blk = slice(kk * d, (kk + 1) * d)
            A[blk] += np.outer(self.C[:, 0], T[kk]) / self.h[kk]
            A[blk, blk] += self.C[:, 1:] / self.h[kk]
        self.A_energy, self.T_tip = A, T[N]
        self.u_coll = np.concatenate([self.bounds[kk] + self.h[kk] * self.tau[1:]
                                      for kk in range(N)])
        if not self.linear:
            L = beam.length
            self._ratio_q = (beam.diameter(self.uq * L) / beam.d_root) ** 4
            self._aint_q = beam.area_integral(self.uq * L)
            self._ratio_c = (beam.diameter(self.u_coll * L) / beam.d_root) ** 4
            self._aint_c = beam.area_integral(self.u_coll * L)
            if self.tube:     # wall-independent profile data: D and int_0^s D
                _tube.precompute(self, beam, self.u_grid * L,
                                 _interior(self.u_grid * L, self.bounds * L))

    # -- symbolic model ----------------------------------------------------------------------
    def _scales(self, p):
        L, E, d0 = p[_LEN], p[_IDX["E"]], p[_IDX["d_root"]]
        EI0 = E * np.pi * d0**4 / 64
        return L, EI0, EI0 / L, EI0 / L**2

    def _tip_force(self, rL_hat, p):
        """Dimensional tip force [N] (times the load factor) at nondimensional tip rL_hat."""
        lam, L = p[_LAM], p[_LEN]
        fx = p[_IDX["tip_force_x"]]
        fy = p[_IDX["tip_force_y"]] - p[_IDX["tip_mass"]] * p[_IDX["gravity"]]
        if self.has_cable:
            dx = p[_IDX["anchor_x"]] - L * rL_hat[0]
            dy = p[_IDX["anchor_y"]] - L * rL_hat[1]
            dist = ca.sqrt(dx**2 + dy**2)
            fx = fx + p[_IDX["tension"]] * dx / dist
            fy = fy + p[_IDX["tension"]] * dy / dist
        return lam * fx, lam * fy

    def _interval_data(self, p):
        """(E I / E I_root, weight beyond / F0) at the collocation points, d x N each, and the
        scales (M0, F0) (CasADi expressions of the parameters).  The full and the condensed
        residual share them (built once per parameter symbol: 1-3 ms of a mesh's build)."""
        cached = self.__dict__.get("_interval_sym")
        if cached is not None and cached[0] is p:
            return cached[1]
        out = self._interval_data_sym(p)
        self._interval_sym = (p, out)
        return out

    def _interval_data_sym(self, p):
        d, N = self.degree, self.N
        _, _, M0, F0 = self._scales(p)
        u_c = self.u_coll
        if self.tube:
            ratio_all = _tube.ratio_sym(self, p)
        elif self.linear:
            d0, d1 = p[_IDX["d_root"]], p[_IDX["d_tip"]]
            ratio_all = ((d0 + (d1 - d0) * ca.DM(u_c)) / d0) ** 4
        else:
            ratio_all = ca.DM(1.0 / self._ratio4[self._coll_points()])
        wspan_all = self._weight_span_sym(p, u_c) / F0
        return ca.reshape(ratio_all, d, N), ca.reshape(wspan_all, d, N), M0, F0

    def _residual(self, w, p):
        """Nondimensional collocation residual; the per-interval part is one mapped function."""
        d, N = self.degree, self.N
        Xall = ca.reshape(w, 4, -1)
        fx, fyL = self._tip_force(Xall[0:2, -1], p)
        ratio_all, wspan_all, M0, F0 = self._interval_data(p)
        # per-interval residual, built once and mapped over the N intervals (build time
        # independent of N)
        Xk = ca.SX.sym("Xk", 4, d + 1)
        Xn = ca.SX.sym("Xn", 4)
        h = ca.SX.sym("h")
        ratio = ca.SX.sym("ratio", d)       # E I / E I_root at the collocation points
        wspan = ca.SX.sym("wspan", d)       # rod weight beyond the point / F0
        fxh, fyh = ca.SX.sym("fx"), ca.SX.sym("fy")
        rows = []
        for j in range(1, d + 1):
            dX = ca.mtimes(Xk, ca.DM(self.C[j - 1]))
            psi, mm = Xk[2, j], Xk[3, j]
            fyj = fyh - wspan[j - 1]
            rhs = ca.vertcat(ca.cos(psi), ca.sin(psi), mm / ratio[j - 1],
                             fxh * ca.sin(psi) - fyj * ca.cos(psi))
            rows.append(dX - h * rhs)
        rows.append(Xn - ca.mtimes(Xk, ca.DM(self.Dend)))
        cell = ca.Function("interval", [Xk, Xn, h, ratio, wspan, fxh, fyh], [ca.vertcat(*rows)])
        mapped = cell.map(N)
        idx = np.arange(N)[:, None] * (d + 1) + np.arange(d + 1)[None, :]
        # one slice each (the same SX elements as column by column, without N (d + 2)
        # slicing calls)
        Xk_all = Xall[:, idx.ravel().tolist()]                                  # 4 x N(d+1)
        Xn_all = Xall[:, [(k + 1) * (d + 1) for k in range(N)]]
        out = mapped(Xk_all, Xn_all, ca.DM(self.h).T, ratio_all, wspan_all, fx / F0, fyL / F0)
        return ca.vertcat(Xall[0:3, 0], ca.vec(out),
                          Xall[3, -1] - p[_LAM] * p[_IDX["tip_moment"]] / M0)

    def _condensed(self, z, p):
        """Condensed residual and the expanded full vector (see :mod:`._condensed`)."""
        fx, fyL = self._tip_force(z[-2:], p)
        ratio_all, wspan_all, M0, F0 = self._interval_data(p)
        return _condensed.build(self, ratio_all, wspan_all, fx / F0, fyL / F0, p, z,
                                p[_LAM] * p[_IDX["tip_moment"]] / M0)

    def _coll_points(self):
        d = self.degree
        return np.array([k * (d + 1) + j for k in range(self.N) for j in range(1, d + 1)])

    def _weight_span_sym(self, p, u):
        """lam rho g (A_int(L) - A_int(u)) [N] at the numeric points u (CasADi column)."""
        wline = p[_LAM] * p[_IDX["rho"]] * p[_IDX["gravity"]]
        if self.tube:
            return _tube.weight_span_sym(self, p, u, wline)
        if self.linear:
            d0 = p[_IDX["d_root"]]
            dd = p[_IDX["d_tip"]] - d0
            u = ca.DM(u)
            one = ca.DM.ones(u.shape[0])
            span = d0**2 * (one - u) + d0 * dd * (one - u**2) + dd**2 * (one - u**3) / 3
            return wline * np.pi / 4 * p[_LEN] * span
        aint = self._aint_num[self._coll_points()]
        return wline * ca.DM(self._aint_L - aint)

    # -- a posteriori estimate and energy Hessian (NumPy) --------------------------------------
    def _geometry(self, p):
        """Profile-dependent arrays for (L, d_root, d_tip), cached (one rod at a time):
        E I / E I_root and the span integral A_int(L) - A_int(u) [m^3] at the quadrature
        and collocation points, and the bending part of the reduced energy Hessian."""
        key = (float(p[_LEN]), float(p[_IDX["d_root"]]), float(p[_IDX["d_tip"]]),
               *(float(v) for v in p[_IDX["wall"]:_LAM]))      # wall, d_inner_root/tip
        cached = self._geo          # one (key, arrays) tuple: read once (threads share meshes)
        if cached is not None and cached[0] == key:
            return cached[1]
        L, d0, d1 = key[:3]
        out = {}
        for which, u in (("q", self.uq), ("c", self.u_coll)):
            if self.tube:
                ratio, span = _tube.geometry(self, which, u, key)
            elif self.linear:
                dd = d1 - d0
                ratio = ((d0 + dd * u) / d0) ** 4
                span = np.pi / 4 * L * (d0**2 * (1 - u) + d0 * dd * (1 - u**2)
                                        + dd**2 * (1 - u**3) / 3)
            else:
                ratio = self._ratio_q if which == "q" else self._ratio_c
                span = self._aint_L - (self._aint_q if which == "q" else self._aint_c)
            out[which] = (ratio, span)
        out["q_inv"] = 1.0 / out["q"][0]
        out["EI0"] = np.pi * d0**4 / 64          # E I_root / E [m^4]
        sqw = np.sqrt(self.quad_weight)
        A = self.A_energy / sqw[None, :]                  # reduced: H -> D^-1/2 H D^-1/2
        out["bending"] = A.T @ ((self.quad_weight * out["c"][0])[:, None] * A)
        out["sqw"] = sqw
        out["key"] = key
        self._geo = (key, out)
        return out

    def grid_span(self, p):
        """(s, A_int(L) - A_int(s)) on the solution grid [m, m^3], cached per rod."""
        geo = self._geometry(p)
        out = geo.get("grid")
        if out is None:
            s = self.u_grid * p[_LEN]
            out = geo["grid"] = (s, self.span_at(self._beam if not self.linear else None, p, s))
        return out

    def span_at(self, beam, p, s):
        """A_int(L) - A_int(s) [m^3] at arc lengths s [m] (cached per rod and s)."""
        geo = self._geometry(p)
        key = s.tobytes()
        span = geo.get(key)
        if span is None:
            if self.tube:
                span = _tube.span(self, beam, s, geo["key"])
            elif self.linear:
                L, d0, d1 = geo["key"][:3]
                u, dd = s / L, d1 - d0
                span = np.pi / 4 * L * (d0**2 * (1 - u) + d0 * dd * (1 - u**2)
                                        + dd**2 * (1 - u**3) / 3)
            else:
                span = beam.area_integral(beam.length) - np.asarray(beam.area_integral(s), float)
            if len(geo) < 64:
                geo[key] = span
        return span

    def _tip_force_hat(self, w, p):
        L = p[_LEN]
        F0 = p[_IDX["E"]] * np.pi * p[_IDX["d_root"]] ** 4 / 64 / L**2
        lam = p[_LAM]
        fx = p[_IDX["tip_force_x"]]
        fy = p[_IDX["tip_force_y"]] - p[_IDX["tip_mass"]] * p[_IDX["gravity"]]
        e = dist = None
        if self.has_cable:
            vx, vy = p[_IDX["anchor_x"]] / L - w[-4], p[_IDX["anchor_y"]] / L - w[-3]
            dist = math.hypot(vx, vy)
            e = (vx / dist, vy / dist)
            fx, fy = fx + p[_IDX["tension"]] * e[0], fy + p[_IDX["tension"]] * e[1]
        return lam * fx / F0, lam * fy / F0, e, dist

    def adjoint(self, w, p):
        """Discrete adjoint of the tip position (x/L, y/L): J^-T e_tip, shape (n, 2)."""
        try:
            lam = self._adjoint_num(w, p)[0]
        except RuntimeError:      # CasADi's QR refuses an exactly singular J
            lam = None
        if lam is None or not np.isfinite(lam).all():
            raise singular_error("the tip adjoint of the error estimate (J^-T e_tip)")
        return np.ascontiguousarray(lam.reshape(2, self.n).T)

    def estimate(self, w, p, phi_w):
        """Adjoint-weighted defect per interval (N, 2) and the largest in-interval defect.

        The tip error is ``int phi . (X_h' - f(X_h)) du`` with phi the adjoint of the tip
        position.  phi comes from the discrete adjoint ``lam = J^-T e_tip``: at a collocation
        point its multiplier is ``b_j phi``, at a mesh point the continuity multiplier is
        phi itself (phi_m(0) = 0: the clamp moment is free); the d + 2 values per interval
        are interpolated and the product integrated with a Gauss rule of d + 3 points
        (``phi_w`` here: phi at those points times the quadrature weights, from
        :meth:`adjoint_at_points`, shape (N, 4 m, 2)).  Nondimensional (lengths / L).
        """
        nq = self.N * len(self.xq)
        both = self.EDq @ w.reshape(-1, 4)             # values and derivatives at the points
        Xq, R = both[:nq], both[nq:]                   # R becomes the defect, in place
        geo = self._geometry(p)
        inv_ratio, span = geo["q_inv"], geo["q"][1]
        lam, F0 = p[_LAM], geo["EI0"] * p[_IDX["E"]] / p[_LEN] ** 2
        fx, fyL, _, _ = self._tip_force_hat(w, p)
        psi = Xq[:, 2]
        c, sn = np.cos(psi), np.sin(psi)
        R[:, 0] -= c
        R[:, 1] -= sn
        R[:, 2] -= Xq[:, 3] * inv_ratio
        # f_m = fx sin psi - (fy(L) - W(u)) cos psi, with W the weight beyond u
        t = span * (lam * p[_IDX["rho"]] * p[_IDX["gravity"]] / F0)
        t -= fyL
        t *= c
        sn *= fx
        t += sn
        R[:, 3] -= t
        contrib = np.matmul(R.reshape(self.N, 1, -1), phi_w).reshape(self.N, 2)
        local = self.hQ @ R[:, :2]
        local *= local
        return contrib, math.sqrt(float(local.sum(axis=1).max()))

    def adjoint_at_points(self, lam):
        """phi times the defect's quadrature weights at the estimate's points, from the
        discrete adjoint, shape (N, 4 m, 2) (cacheable: warm starts reuse it)."""
        phi = self.G_adj @ lam
        phi *= self.w_defect[:, None]
        return phi.reshape(self.N, -1, 2)

    def _hessian_parts_sym(self, w, p):
        """[v, diag, k] of ``H = bending + k v v^T + diag(diag)`` (see :meth:`energy_hessian`,
        the same formula) as one CasADi column, for the solve that ends in it."""
        nc = self.N * self.degree
        psi = w[self.coll_psi]
        c, sn = ca.cos(psi), ca.sin(psi)
        lam, E, d0, L = p[_LAM], p[_IDX["E"]], p[_IDX["d_root"]], p[_LEN]
        F0 = E * np.pi * d0**4 / 64 / L**2
        fxd = lam * p[_IDX["tip_force_x"]] / F0
        fyd = lam * (p[_IDX["tip_force_y"]] - p[_IDX["tip_mass"]] * p[_IDX["gravity"]]) / F0
        wspan = self._weight_span_sym(p, self.u_coll) / F0
        diag = fxd * c + (fyd - wspan) * sn
        if self.has_cable:
            vx = p[_IDX["anchor_x"]] / L - w[self.n - 4]
            vy = p[_IDX["anchor_y"]] / L - w[self.n - 3]
            dist = ca.sqrt(vx**2 + vy**2)
            T = lam * p[_IDX["tension"]] / F0
            u = (vx / dist) * c + (vy / dist) * sn
            v = ca.DM(np.sqrt(self.quad_weight)) * u
            k = T / dist
            diag = diag + T * u
        else:
            v, k = ca.DM.zeros(nc), ca.DM(0.0)
        return ca.vertcat(v, diag, k)

    def hessian_from_parts(self, parts, p):
        """The reduced energy Hessian from :meth:`newton_steps`' parts (NumPy, 5 operations)."""
        nc = self.N * self.degree
        v = parts[:nc]
        H = np.outer(v, v)                         # exactly symmetric, then scaled
        H *= parts[-1]
        H += self._geometry(p)["bending"]
        H.reshape(-1)[::nc + 1] += parts[nc:2 * nc]
        return H

    def energy_hessian(self, w, p):
        """Reduced Hessian of the total potential / (E I_root / L) by psi at the collocation
        points, ``D^-1/2 H D^-1/2`` with D the quadrature weights (the L2 metric of the
        angle, so its eigenvalues do not depend on the mesh).

        Bending energy, the self weight (as ``int W(s) sin psi ds`` with W the weight beyond
        s), the tip mass and fixed tip force, the tip moment and the cable potential
        ``P |r_tip - anchor|``; the integrals use the collocation quadrature (so the tip
        position is exactly the solver's).
        """
        psi = w[self.coll_psi]
        geo = self._geometry(p)
        c, sn = np.cos(psi), np.sin(psi)
        lam, E = p[_LAM], p[_IDX["E"]]
        F0 = geo["EI0"] * E / p[_LEN] ** 2
        fxd = lam * p[_IDX["tip_force_x"]] / F0
        fyd = lam * (p[_IDX["tip_force_y"]] - p[_IDX["tip_mass"]] * p[_IDX["gravity"]]) / F0
        # d2 r / dpsi_i^2 = -wgt_i (cos, sin): minus the dead-load work, plus self weight
        # (the reduced form divides the diagonal by the weights); W / F0 is the weight beyond
        diag = geo["c"][1] * (-lam * p[_IDX["rho"]] * p[_IDX["gravity"]] / F0)
        diag += fyd
        diag *= sn
        diag += fxd * c
        H = geo["bending"].copy()
        if self.has_cable:
            _, _, e, dist = self._tip_force_hat(w, p)
            T = lam * p[_IDX["tension"]] / F0
            # e points from the tip to the anchor.  The cable term is T R^T (I - e e^T) R /
            # dist with R = sqrt(wgt) (-sin, cos) the reduced dr/dpsi; I - e e^T = n n^T
            # (n the unit normal of e), so it is the rank-one T / dist v v^T with
            # v = R^T n = sqrt(wgt) (e . (cos, sin)): the same matrix to rounding, one
            # outer product instead of two 2 x n products
            u = e[0] * c
            u += e[1] * sn
            v = geo["sqw"] * u
            vv = np.outer(v, v)                        # exactly symmetric, then scaled
            vv *= T / dist
            H += vv
            u *= T
            diag += u
        H.reshape(-1)[::psi.size + 1] += diag        # the diagonal, as a strided view
        return H

    # -- numerics ------------------------------------------------------------------------------
    def scale(self, p):
        """Physical value of one nondimensional unit, per state component (x, y, psi, m)."""
        L = p[_LEN]
        EI0 = p[_IDX["E"]] * np.pi * p[_IDX["d_root"]] ** 4 / 64
        return np.array([L, L, 1.0, EI0 / L])

    def straight(self):
        X = np.zeros((self.n_points, 4))
        X[:, 0] = self.u_grid
        return X.ravel()

    def residual_norm(self, w, p):
        res = float(self._res_norm_num(w, p)[0][0])      # NaN anywhere gives NaN
        return res if np.isfinite(res) else np.inf

    def jacobians(self, w, p):
        Jw, Jp = self.jac(w, p)
        return to_csc(Jw), to_csc(Jp)

    def newton(self, w0, p, short=False):
        """One root-finder call on the condensed system from ``w0`` (full vector); returns
        (w, converged, iterations, residual) with the full residual of the expanded w."""
        cold = self._cold
        out = cold and cold.newton(w0[self.z_idx], p, _SHORT_ITER if short else self.max_iter)
        if out:
            z, its = out              # the compiled step in the root finder's loop (._cold)
        else:
            rf = self._rf_short_num if short else self._rf_num
            z, _ = rf(w0[self.z_idx], p)
            its = int(rf.stats().get("iter_count", -1))
        # the residual is checked here, on the full system at the expanded solution: a
        # failed Newton can report a stale success flag
        w, r = self._expand_num(z, p)
        res = float(r[0])
        if not math.isfinite(res):
            res = math.inf
        ok = res <= self.tol and bool(np.isfinite(w).all())
        return w, ok, its, res

    def _fixed_steps(self, k):
        fn = self._fixed.get(k)
        if fn is None:
            with self._fixed_lock:
                fn = self._fixed.get(k)
                if fn is None:
                    wm, pm = ca.MX.sym("w0", self.n), ca.MX.sym("p", _NP)
                    w, res, rz, its = self.newton_graph(k, wm, pm, f"newton{k}_qr")
                    fn = _Numeric(ca.Function(f"newton{k}", [wm, pm],
                                              [w, res, rz, its, self._hess_parts_fn(w, pm)]))
                    self._fixed[k] = fn
        return fn

    def newton_graph(self, k, wm, pm, name):
        """MX of up to ``k`` root-finder iterations from the full vector ``wm``:
        ``(w, full residual, condensed residual, iterations)`` (see :meth:`newton_steps`)."""
        lin = ca.Linsol(name, "qr", self._jac_gz.sparsity_out(0))
        z, its, abstol = wm[self.z_idx], 1, self.rf_abstol
        for _ in range(k):
            # the root finder's iteration: J and g at z, the QR step taken only while the
            # residual is above its tolerance (a select: a short-circuit branch would redo
            # the QR's symbolic analysis per call, 1.7x the cost)
            J, g = self._jac_gz(z, pm)
            more = ca.norm_inf(g) > abstol
            z = ca.if_else(more, z - lin.solve(J, g), z)
            its = its + more
        w, res = self.expand(z, pm)
        return w, res, ca.norm_inf(self.gz(z, pm)), its

    def newton_steps(self, w0, p, k):
        """Up to ``k`` Newton iterations in one CasADi call, then the residual check; the
        warm-start fast path.  Returns (w, converged, iterations, residual) like
        :meth:`newton`, which continues (from the k-th iterate when it is finite) if the
        residual is not yet below the root finder's own tolerance ``tol * 1e-2``, plus the
        energy Hessian's state-dependent parts at the solution (:meth:`hessian_from_parts`;
        None after a fallback).

        The iterations are the root finder's (residual test, then the QR solve of the same
        Jacobian, no line search), so the iterates are bit for bit the same; what is saved
        is the last iteration's Jacobian evaluation (the root finder evaluates J to test
        the residual; here a residual evaluation does) and the statistics call (together
        about 15 us of a 0.1 ms solve).  Iterations are counted as the root finder counts
        them: residual tests until one passes.
        """
        if self.solver != "newton" or self.max_iter < k + 1:
            return self.newton(w0, p) + (None,)
        try:
            w, r, rz, its, parts = self._fixed_steps(k)(w0, p)
        except RuntimeError:  # the QR of an exactly singular J: the root finder reports it
            return self.newton(w0, p) + (None,)
        res, its = float(r[0]), int(its[0])
        finite = bool(np.isfinite(w).all())
        if finite and rz[0] <= self.rf_abstol and res <= self.tol:
            return w, True, its, res, parts
        w2, ok, its2, res = self.newton(w if finite and math.isfinite(res) else w0, p)
        return w2, ok, k + max(its2, 0), res, None

    def tangent(self, w, p, dp):
        try:
            return self._tangent_num(w, p, dp)[0]
        except RuntimeError:      # a singular condensed Jacobian (QR)
            raise singular_error("the tangent of the solution path (dw/dp)") from None

    def parameter_tangent(self, w, p, j):
        """dw/dp_j (nondimensional w), one QR solve; the unit direction is cached."""
        e = self._unit.get(j)
        if e is None:
            e = np.zeros(_NP)
            e[j] = 1.0
            self._unit[j] = e
        try:
            return self._tangent_num(w, p, e)[0]
        except RuntimeError:
            raise singular_error(f"the derivative dw/dp[{j}] of the solution") from None

    def interpolation(self, u):
        """Sparse matrix E (len(u), n_points) such that X(u) = E @ X_points."""
        k = np.clip(np.searchsorted(self.bounds, u, side="right") - 1, 0, self.N - 1)
        loc = (u - self.bounds[k]) / self.h[k]
        d1 = self.degree + 1
        basis = lagrange_matrix(self.tau, loc)
        rows = np.repeat(np.arange(len(u)), d1)
        cols = (k[:, None] * d1 + np.arange(d1)[None, :]).ravel()
        return sp.csr_matrix((basis.ravel(), (rows, cols)), shape=(len(u), self.n_points))

    def interpolation_cached(self, u):
        """Interpolation matrix at u = s/L (None on the grid itself), cached by u.

        Dense for small sets (the FE nodes): a dense product beats sparse for tens of rows.
        """
        key = u.tobytes()
        E = self._interp.get(key, False)
        if E is False:
            if len(u) == self.n_points and np.allclose(u, self.u_grid, rtol=0, atol=1e-15):
                E = None
            else:
                E = self.interpolation(u)
                if E.shape[0] <= 512:
                    E = E.toarray()
            if len(self._interp) > 64:
                self._interp.clear()
            self._interp[key] = E
        return E

    def __reduce__(self):
        # CasADi functions are rebuilt (or taken from the cache) on unpickling
        return (_rebuild, (self.key, self.key_beam))


_PROBLEMS: dict = {}


def _profile_key(beam):
    if beam.is_tube:      # a tube has its own residual (the wall is a parameter of it)
        return (_tube.kind_key(beam), _solid_profile_key(beam))
    return _solid_profile_key(beam)


def _solid_profile_key(beam):
    prof = beam.profile
    if prof is None:
        return None
    if callable(prof):
        return ("callable", id(prof), beam.length, beam.d_root, beam.d_tip)
    return ("table", beam.length, beam._table[0].tobytes(), beam._table[1].tobytes())


def problem(beam, has_cable, n_intervals, degree, scheme, grading, solver, tol, max_iter):
    key = (_profile_key(beam), has_cable, n_intervals, degree, scheme, grading, solver, tol,
           max_iter)
    prob = _PROBLEMS.get(key)
    if prob is None:
        if len(_PROBLEMS) > 64:
            _PROBLEMS.clear()
        prob = Collocation(beam, has_cable, n_intervals, degree, scheme, grading, solver, tol,
                           max_iter, key)
        prob.key_beam = beam if beam.profile is not None else None
        _PROBLEMS[key] = prob
    return prob


def _rebuild(key, beam):
    prob = _PROBLEMS.get(key)
    if prob is not None:
        return prob
    _, has_cable, n_intervals, degree, scheme, grading, solver, tol, max_iter = key
    if beam is None:
        beam = _tube.placeholder(key[0])   # L, E, d and the bore are parameters
    return problem(beam, has_cable, n_intervals, degree, scheme, grading, solver, tol, max_iter)
