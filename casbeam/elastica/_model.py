"""NumPy form of the load model (tip force, internal force profile) and solution assembly.

The collocation residual is symbolic (CasADi); these NumPy twins of the same formulas give
the internal forces of a solved state and their derivatives without a CasADi call.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConvergenceError
from . import _tube
from ._results import _IDX, _LAM, _NP, ElasticaSolution, ElasticaState


def numeric_model(beam, cable, tip_mass, tip_force, tip_moment, gravity):
    """Tip force, ``Fy(s)`` profile and the ODE right-hand side in SI units."""
    wline = beam.rho * gravity
    aint_L = beam.area_integral(beam.length)

    def tip_force_at(rL, lam):
        fx, fy = tip_force[0], tip_force[1] - tip_mass * gravity
        if cable is not None:
            vec = np.asarray(cable.anchor) - rL
            e = vec / np.hypot(*vec)
            fx, fy = fx + cable.tension * e[0], fy + cable.tension * e[1]
        return lam * fx, lam * fy

    def fy_profile(s, fyL, lam):
        return fyL - lam * wline * (aint_L - beam.area_integral(s))

    def rhs(s, X, fx, fyL, lam):
        psi, m = X[2], X[3]
        fy = fy_profile(s, fyL, lam)
        return np.array([np.cos(psi), np.sin(psi), m / beam.EI(s),
                         fx * np.sin(psi) - fy * np.cos(psi)])

    return tip_force_at, fy_profile, rhs


def tip_force_jacobian(rL, p, has_cable):
    """Tip force (fx, fy(L)) [N] and its derivatives by the tip position and by p."""
    lam, g, m = p[_LAM], p[_IDX["gravity"]], p[_IDX["tip_mass"]]
    fx, fy = p[_IDX["tip_force_x"]], p[_IDX["tip_force_y"]] - m * g
    df_dr = np.zeros((2, 2))
    df_dp = np.zeros((2, _NP))
    df_dp[0, _IDX["tip_force_x"]] = df_dp[1, _IDX["tip_force_y"]] = lam
    df_dp[1, _IDX["tip_mass"]] = -lam * g
    df_dp[1, _IDX["gravity"]] = -lam * m
    if has_cable:
        P = p[_IDX["tension"]]
        vx, vy = p[_IDX["anchor_x"]] - rL[0], p[_IDX["anchor_y"]] - rL[1]
        dist = math.hypot(vx, vy)
        ex, ey = vx / dist, vy / dist
        # de/d(anchor) = (I - e e^T) / dist = -de/d(tip)
        pxx, pxy, pyy = (1 - ex * ex) / dist, -ex * ey / dist, (1 - ey * ey) / dist
        fx, fy = fx + P * ex, fy + P * ey
        df_dr[0, 0], df_dr[0, 1] = -lam * P * pxx, -lam * P * pxy
        df_dr[1, 0], df_dr[1, 1] = -lam * P * pxy, -lam * P * pyy
        df_dp[0, _IDX["tension"]], df_dp[1, _IDX["tension"]] = lam * ex, lam * ey
        df_dp[0, _IDX["anchor_x"]], df_dp[1, _IDX["anchor_x"]] = lam * P * pxx, lam * P * pxy
        df_dp[0, _IDX["anchor_y"]], df_dp[1, _IDX["anchor_y"]] = lam * P * pxy, lam * P * pyy
    return np.array([lam * fx, lam * fy]), df_dr, df_dp


def area_integral_and_gradient(beam, p, s, linear):
    """``int_0^s A`` [m^3] and its gradient by (d_root, d_tip) (linear taper only) and, for a
    tube, by the bore's parameters (any profile; see ``_tube``)."""
    grad = {}
    if beam.is_tube:
        return _tube.area_integral_and_gradient(beam, p, s, linear)
    if not linear:
        return np.asarray(beam.area_integral(s), float).reshape(s.shape), grad
    L = beam.length
    u = s / L
    d0, d1 = p[_IDX["d_root"]], p[_IDX["d_tip"]]
    dd = d1 - d0
    k = np.pi / 4 * L
    aint = k * (d0**2 * u + d0 * dd * u**2 + dd**2 * u**3 / 3)
    grad[_IDX["d_root"]] = k * (2 * d0 * u + (dd - d0) * u**2 - 2 * dd * u**3 / 3)
    grad[_IDX["d_tip"]] = k * (d0 * u**2 + 2 * dd * u**3 / 3)
    return aint, grad


class DenseImpl:
    """Evaluation through a dense-output callable (shooting and solve_bvp)."""

    def __init__(self, interp, forces_fn):
        self.interp, self.forces = interp, forces_fn

    def evaluate(self, sol, s):
        fx, fy = self.forces(s)
        return state(s, np.asarray(self.interp(s)), fx, fy)


def state(s, X, fx, fy) -> ElasticaState:
    """ElasticaState from states X (4, n) = (x, y, psi, m) and the force components."""
    psi = X[2]
    c, sn = np.cos(psi), np.sin(psi)
    return ElasticaState(s, X[0], X[1], psi, X[3], fx, fy, fx * c + fy * sn, -fx * sn + fy * c)


def assemble_solution(beam, cable, tip_mass, tip_force, tip_moment, gravity, method, st, stats,
                      impl, error_estimate=None, branch="zero-load branch"):
    """ElasticaSolution from the state ``st`` on the solution grid."""
    tx, ty = float(st.x[-1]), float(st.y[-1])
    tip = np.array((tx, ty))
    if cable is not None:
        vx, vy = cable.anchor[0] - tx, cable.anchor[1] - ty
        length = math.hypot(vx, vy)
        if length < 1e-9 * beam.length:
            raise ConvergenceError("the tip reached the cable anchor (zero cable length)",
                                   hint="move the anchor away from the rod")
        direction = np.array((vx / length, vy / length))
        beta = math.atan2(direction[1], direction[0])
    else:
        direction, length, beta = None, None, None
    return ElasticaSolution(beam, cable, tip_mass, tip_force, tip_moment, gravity,
                            st.s, st.x, st.y, st.psi, st.moment, st.force_x, st.force_y,
                            st.axial_force, st.shear_force, tip, float(st.psi[-1]), beta,
                            direction, length, np.array((-st.force_x[0], -st.force_y[0])),
                            float(-st.moment[0]), method, True, stats, error_estimate, branch,
                            impl)
