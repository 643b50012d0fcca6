"""A solved collocation vector bound to its mesh: fields, derivatives, estimate, stability."""

from __future__ import annotations

import numpy as np

from ._model import area_integral_and_gradient, state, tip_force_jacobian
from ._results import _IDX, _LAM, _LEN, _NP, ElasticaSensitivity, ElasticaState


class CollocationImpl:
    """Nondimensional solution ``w`` of ``prob`` at parameters ``p`` (stored in the solution)."""

    def __init__(self, prob, w, p, post=None, adjoint=None):
        self.prob, self.w, self.p = prob, w, p
        self.scale = prob.scale(p)
        self.Xp = w.reshape(-1, 4) * self.scale      # physical states at the grid points
        self._post = post
        self._adjoint = adjoint
        self._adjoint_fresh = adjoint is None
        self._hess = None
        self._dw = {}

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
        return self._fields(beam, self.prob.u_grid * prob_L(self), None)

    def evaluate_states(self, u):
        """Physical (x, y, psi, m) at normalised arc lengths u, shape (len(u), 4)."""
        return self.prob.interpolation(np.clip(u, 0.0, 1.0)) @ self.Xp

    def _fields(self, beam, s, E):
        X = self.Xp if E is None else E @ self.Xp
        f, _, _ = tip_force_jacobian(self.Xp[-1, :2], self.p, self.prob.has_cable)
        aint, _ = area_integral_and_gradient(beam, self.p, s, self.prob.linear)
        aint_L, _ = area_integral_and_gradient(beam, self.p, np.array([beam.length]),
                                               self.prob.linear)
        fy = f[1] - self.p[_LAM] * self.p[_IDX["rho"]] * self.p[_IDX["gravity"]] * (aint_L[0] - aint)
        return state(s, X.T, np.full_like(s, f[0]), fy)

    # -- derivatives ---------------------------------------------------------------------------
    def dw(self, j):
        """Physical d(states)/dp_j at the grid points, shape (n_points, 4) (cached)."""
        if j not in self._dw:
            dp = np.zeros(_NP)
            dp[j] = 1.0
            dwh = self.prob.tangent(self.w, self.p, dp).reshape(-1, 4)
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
        prob = self.prob
        j = _IDX[parameter]
        dX_pts = self.dw(j)
        E = prob.interpolation_cached(s / prob_L(self))
        X, dX = (self.Xp, dX_pts) if E is None else (E @ self.Xp, E @ dX_pts)
        rL, drL = self.Xp[-1, :2], dX_pts[-1, :2]
        f, df_dr, df_dp = tip_force_jacobian(rL, self.p, prob.has_cable)
        aint, daint = area_integral_and_gradient(sol.beam, self.p, s, prob.linear)
        aint_L, daint_L = area_integral_and_gradient(sol.beam, self.p,
                                                     np.array([sol.beam.length]), prob.linear)
        lam, rho, g = self.p[_LAM], self.p[_IDX["rho"]], self.p[_IDX["gravity"]]
        span = aint_L[0] - aint
        fx = np.full_like(s, f[0])
        fy = f[1] - lam * rho * g * span
        dW = lam * rho * g * (daint_L[j][0] - daint[j]) if j in daint else np.zeros_like(s)
        if parameter == "rho":
            dW = dW + lam * g * span
        elif parameter == "gravity":
            dW = dW + lam * rho * span
        dfy = df_dr[1] @ drL + df_dp[1, j] - dW
        dfx = np.full_like(s, df_dr[0] @ drL + df_dp[0, j])
        psi, dpsi = X[:, 2], dX[:, 2]
        c, sn = np.cos(psi), np.sin(psi)
        d_axial = dfx * c + dfy * sn + (-fx * sn + fy * c) * dpsi
        d_shear = -dfx * sn + dfy * c - (fx * c + fy * sn) * dpsi
        return ElasticaState(s, dX[:, 0], dX[:, 1], dpsi, dX[:, 3], dfx, dfy, d_axial, d_shear)

    # -- estimate and stability ------------------------------------------------------------------
    def adjoint(self):
        """Tip adjoint at this solution (computed on first use)."""
        if self._adjoint is None:
            self._adjoint = self.prob.adjoint(self.w, self.p)
            self._adjoint_fresh = True
        return self._adjoint

    def post(self, fresh=False):
        """(per-interval tip-error contributions (2, N), in-interval defect max), cached.

        A warm start close to its initial solution reuses that solution's adjoint (it moves
        by O(step), and so does the estimate, relatively); ``fresh=True`` recomputes it.
        """
        if fresh and not self._adjoint_fresh:
            self._adjoint, self._post = None, None
        if self._post is None:
            self._post = self.prob.estimate(self.w, self.p, self.adjoint())
        return self._post

    @property
    def adjoint_fresh(self):
        return self._adjoint_fresh

    def reduced_hessian(self):
        """Energy Hessian in the L2 metric of the angle (mesh-independent eigenvalues)."""
        if self._hess is None:
            H = self.prob.energy_hessian(self.w, self.p)
            r = 1.0 / np.sqrt(self.prob.quad_weight)
            self._hess = H * r[:, None] * r[None, :]
        return self._hess

    def is_stable(self):
        """Positive definiteness of the energy Hessian (a Cholesky attempt, cheap)."""
        try:
            np.linalg.cholesky(self.reduced_hessian())
            return True
        except np.linalg.LinAlgError:
            return False

    def stability_margin(self):
        return float(np.linalg.eigvalsh(self.reduced_hessian())[0])


def prob_L(impl):
    return impl.p[_LEN]
