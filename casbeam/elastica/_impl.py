"""A solved collocation vector bound to its mesh: fields, derivatives, estimate, stability."""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg.lapack import dpotrf as _potrf
from scipy.linalg.lapack import dsyevr as _syevr

from ._model import area_integral_and_gradient, state, tip_force_jacobian
from ._results import _IDX, _LAM, _LEN, TUBE_PARAMETERS, ElasticaSensitivity, ElasticaState


class CollocationImpl:
    """Nondimensional solution ``w`` of ``prob`` at parameters ``p`` (stored in the solution)."""

    def __init__(self, prob, w, p, post=None, adjoint=None):
        self.prob, self.w, self.p = prob, w, p
        self.scale = prob.scale(p)
        self.Xp = w.reshape(-1, 4) * self.scale      # physical states at the grid points
        self._post = post
        self._adjoint = adjoint
        self._adjoint_fresh = adjoint is None
        self._phi = None
        self._hess = self._stable = self._hess_parts = None
        self.iterations = None      # Newton iterations of the warm step that found it, if one
        self._tipf = self._tipj = None
        self._dw = {}

    @classmethod
    def _warm_result(cls, prob, w, p, scale, Xp, post, adjoint, phi, iterations, tipf):
        """The solution of a one-call warm solve (:mod:`._warm`), with what that call
        computed: ``scale`` (the initial's: the warm path keeps L, E and d_root), ``Xp``,
        the estimate's ``post``, the initial's (reused) adjoint and its point values, the
        Newton count and the tip force.  The attributes of ``__init__`` set at once (a
        warm solve costs about 0.2 ms; ``__init__`` and the assignments after it cost 5 us)."""
        self = cls.__new__(cls)
        # a dict literal given as the instance dict (no keyword-argument dict, no update)
        self.__dict__ = {"prob": prob, "w": w, "p": p, "scale": scale, "Xp": Xp,
                         "_post": post, "_adjoint": adjoint, "_adjoint_fresh": False,
                         "_phi": phi, "_hess": None, "_stable": None, "_hess_parts": None,
                         "iterations": iterations, "_tipf": tipf, "_tipj": None, "_dw": {}}
        return self

    def __getstate__(self):
        return {"prob": self.prob, "w": self.w, "p": self.p, "post": self._post,
                "adjoint": self._adjoint, "fresh": self._adjoint_fresh}

    def __setstate__(self, st):
        self.__init__(st["prob"], st["w"], st["p"], st["post"], st["adjoint"])
        self._adjoint_fresh = st["fresh"]

    # -- fields --------------------------------------------------------------------------------
    def evaluate(self, sol, s):
        return self._fields(sol.beam, s, self.prob.interpolation_cached(s / prob_L(self)))

    def evaluate_grid(self, beam):
        s, span = self.prob.grid_span(self.p)
        return self._fields(beam, s, None, span)

    def evaluate_states(self, u):
        """Physical (x, y, psi, m) at normalised arc lengths u, shape (len(u), 4)."""
        return self.prob.interpolation(np.clip(u, 0.0, 1.0)) @ self.Xp

    def _fields(self, beam, s, E, span=None):
        X = self.Xp if E is None else E @ self.Xp
        p = self.p
        fx, fyL = self._tip_force()
        if span is None:
            span = self.prob.span_at(beam, p, s)
        fy = span * (-p[_LAM] * p[_IDX["rho"]] * p[_IDX["gravity"]])
        fy += fyL
        return state(s, X.T, np.full_like(s, fx), fy)

    # -- derivatives ---------------------------------------------------------------------------
    def dw(self, j):
        """Physical d(states)/dp_j at the grid points, shape (n_points, 4) (cached)."""
        if j not in self._dw:
            dwh = self.prob.parameter_tangent(self.w, self.p, j).reshape(-1, 4)
            dX = dwh * self.scale
            # the moment unit E I_root / L depends on E and d_root
            if j == _IDX["E"]:
                dX[:, 3] += self.Xp[:, 3] / self.p[j]
            elif j == _IDX["d_root"]:
                dX[:, 3] += 4.0 * self.Xp[:, 3] / self.p[j]
            self._dw[j] = dX
        return self._dw[j]

    def sensitivity(self, sol, parameter):
        st = self.evaluate_derivative(sol, sol.s, parameter)
        tip = np.array([st.x[-1], st.y[-1]])
        return ElasticaSensitivity(parameter, sol.s, st.x, st.y, st.psi, st.moment, st.force_x,
                                   st.force_y, st.axial_force, st.shear_force, tip,
                                   float(st.psi[-1]), sol)

    def evaluate_derivative(self, sol, s, parameter):
        """d(fields)/d(parameter) at arc lengths s: one linear solve, analytic loads."""
        prob, p = self.prob, self.p
        j = _IDX[parameter]
        dX_pts = self.dw(j)
        E = prob.interpolation_cached(s / prob_L(self))
        X, dX = (self.Xp, dX_pts) if E is None else (E @ self.Xp, E @ dX_pts)
        dfx0, dfy0 = self._tip_force_derivative(j, dX_pts[-1, :2])
        lam, rho, g = p[_LAM], p[_IDX["rho"]], p[_IDX["gravity"]]
        span = prob.span_at(sol.beam, p, s)
        fx0, fyL = self._tip_force()
        fy = fyL - lam * rho * g * span
        # the weight beyond s depends on rho, g and (linear taper) the diameters
        if parameter == "rho":
            dfy = dfy0 - lam * g * span
        elif parameter == "gravity":
            dfy = dfy0 - lam * rho * span
        elif parameter in ("d_root", "d_tip") and prob.linear or parameter in TUBE_PARAMETERS:
            lin = prob.linear
            _, daint = area_integral_and_gradient(sol.beam, p, s, lin)
            _, daint_L = area_integral_and_gradient(sol.beam, p, np.array([sol.beam.length]), lin)
            dfy = dfy0 - lam * rho * g * (daint_L[j][0] - daint[j])
        else:
            dfy = np.full_like(s, dfy0)
        psi, dpsi = X[:, 2], dX[:, 2]
        c, sn = np.cos(psi), np.sin(psi)
        dfx = np.full_like(s, dfx0)
        d_axial = dfx0 * c + dfy * sn + (fy * c - fx0 * sn) * dpsi
        d_shear = dfy * c - dfx0 * sn - (fx0 * c + fy * sn) * dpsi
        return ElasticaState(s, dX[:, 0], dX[:, 1], dpsi, dX[:, 3], dfx, dfy, d_axial, d_shear)

    def _tip_force(self):
        """Tip force (fx, fy(L)) [N] times the load factor."""
        if self._tipf is None:
            p = self.p
            fx = p[_IDX["tip_force_x"]]
            fy = p[_IDX["tip_force_y"]] - p[_IDX["tip_mass"]] * p[_IDX["gravity"]]
            if self.prob.has_cable:
                P = p[_IDX["tension"]]
                vx, vy = p[_IDX["anchor_x"]] - self.Xp[-1, 0], p[_IDX["anchor_y"]] - self.Xp[-1, 1]
                dist = math.hypot(vx, vy)
                fx, fy = fx + P * (vx / dist), fy + P * (vy / dist)
            self._tipf = (float(p[_LAM] * fx), float(p[_LAM] * fy))
        return self._tipf

    def _tip_force_derivative(self, j, drL):
        """d(fx, fy(L))/dp_j including the tip's own motion drL (dw/dp_j at the tip)."""
        if self._tipj is None:
            self._tipj = tip_force_jacobian(self.Xp[-1, :2], self.p, self.prob.has_cable)[1:]
        df_dr, df_dp = self._tipj
        return (df_dr[0, 0] * drL[0] + df_dr[0, 1] * drL[1] + df_dp[0, j],
                df_dr[1, 0] * drL[0] + df_dr[1, 1] * drL[1] + df_dp[1, j])

    # -- estimate and stability ------------------------------------------------------------------
    def adjoint(self):
        """Tip adjoint at this solution (computed on first use)."""
        if self._adjoint is None:
            self._adjoint = self.prob.adjoint(self.w, self.p)
            self._adjoint_fresh = True
        return self._adjoint

    def adjoint_points(self):
        """The adjoint at the estimate's quadrature points (cached: reused by warm starts)."""
        if self._phi is None:
            self._phi = self.prob.adjoint_at_points(self.adjoint())
        return self._phi

    def post(self, fresh=False):
        """(per-interval tip-error contributions (2, N), in-interval defect max), cached.

        A warm start close to its initial solution reuses that solution's adjoint (it moves
        by O(step), and so does the estimate, relatively); ``fresh=True`` recomputes it.
        """
        if fresh and not self._adjoint_fresh:
            self._adjoint, self._post, self._phi = None, None, None
        if self._post is None:
            self._post = self.prob.estimate(self.w, self.p, self.adjoint_points())
        return self._post

    @property
    def adjoint_fresh(self):
        return self._adjoint_fresh

    def reduced_hessian(self):
        """Energy Hessian in the L2 metric of the angle (mesh-independent eigenvalues)."""
        if self._hess is None:
            if self._hess_parts is not None:    # computed with the solve (one CasADi call)
                self._hess = self.prob.hessian_from_parts(self._hess_parts, self.p)
            else:
                self._hess = self.prob.energy_hessian(self.w, self.p)
        return self._hess

    def is_stable(self):
        """Positive definiteness of the energy Hessian (a Cholesky attempt, cheap; cached)."""
        if self._stable is None:
            _, info = _potrf(self.reduced_hessian(), lower=1, clean=0)
            self._stable = info == 0
        return self._stable

    def stability_margin(self):
        return self.branch_check()[0]

    def branch_check(self):
        """(lowest eigenvalue of the energy Hessian, sign of its determinant).

        A stable point (every eigenvalue positive, sign +1: the lowest one is, and so is the
        Cholesky attempt when one ran first) needs only the lowest eigenvalue: LAPACK's
        dsyevr for that one eigenvalue at full bisection accuracy (abstol 2 safmin) agrees
        with the full ``eigvalsh`` to its rounding level,
        ``eps * |H|`` (measured 3e-14 on the paper's rod, |H| ~ 1e5) and saves the
        eigenvalues nobody reads; an unstable one counts its negative eigenvalues.
        """
        H = self.reduced_hessian()
        if self._stable is not False:
            ev, _, _, _, info = _syevr(H, compute_v=0, range="I", il=1, iu=1, lower=1,
                                       abstol=_SAFMIN2)
            if info == 0:
                if self._stable is None:       # no Cholesky yet: the eigenvalue decides
                    self._stable = bool(ev[0] > 0)
                if self._stable and ev[0] > 0:
                    return float(ev[0]), 1
        ev = np.linalg.eigvalsh(H)
        return float(ev[0]), -1 if np.count_nonzero(ev < 0) % 2 else 1


_SAFMIN2 = 2.0 * np.finfo(float).tiny


def prob_L(impl):
    return impl.p[_LEN]
