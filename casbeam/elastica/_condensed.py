"""The collocation system with x, y and m eliminated inside each interval (Newton's system).

Inside an interval the collocation equations of x, y and m are linear in those unknowns:
with ``Q = C1^-1`` (the inverse of the differentiation matrix on the collocation points,
an integration matrix) they give, exactly,

    x_j = x_0 + h (Q cos psi)_j,   y_j = y_0 + h (Q sin psi)_j,   m_j = m_0 + h (Q f_m)_j,

and continuity to the next interval start becomes ``x_n = x_0 + h wq . cos psi`` (and so
on) with the quadrature weights ``wq = Dend_1 Q`` of the scheme.  What is left to solve
is psi at every grid point and (m, x, y) at the interval starts and the tip:
``N (d + 4) + 4`` unknowns instead of ``4 (N (d + 1) + 1)`` (76 instead of 196 on the
paper's mesh), with the same Jacobian block structure per interval.  The system is an
exact reformulation (the eliminated block is constant and invertible), so it has the same
solutions, and a Newton step on it costs about half as much: the sparse QR of the
Jacobian dominates, and its fill (R + V) is 736 + 518 nonzeros on the paper's mesh
against 2193 + 1191 for the full system.

The unknowns are ordered interval by interval, ``(psi_0 .. psi_d, m_0, x_0, y_0)``, then
the tip's ``(psi, m, x, y)``; the rows are the clamp (psi, x, y at the root), per interval
the d angle-collocation rows and the continuity of psi, m, x and y, and the tip moment.
Callers expand a solution back to the full vector and verify it with the full residual.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def z_index(N: int, d: int) -> np.ndarray:
    """Positions in the full vector w of the condensed unknowns, in z's order."""
    idx = []
    for k in range(N):
        first = k * (d + 1)
        idx += [4 * (first + j) + 2 for j in range(d + 1)]
        idx += [4 * first + 3, 4 * first, 4 * first + 1]
    tip = N * (d + 1)
    idx += [4 * tip + 2, 4 * tip + 3, 4 * tip, 4 * tip + 1]
    return np.array(idx)


def quadrature(C: np.ndarray, Dend: np.ndarray):
    """(Q, wq): the in-interval integration matrix and the interval quadrature weights."""
    Q = np.linalg.inv(C[:, 1:])
    return Q, Dend[1:] @ Q


def build(prob, ratio_all, wspan_all, fx, fy, p, z, tip_moment):
    """Condensed residual and the expansion ``z -> w`` as SX expressions.

    ``ratio_all``/``wspan_all``: E I / E I_root and the weight beyond each collocation point
    (nondimensional), d x N; ``fx``, ``fy``: the nondimensional tip force (functions of the
    tip in z); ``tip_moment``: the nondimensional tip moment.  Returns (residual, w).
    """
    d, N = prob.degree, prob.N
    Q, wq = quadrature(prob.C, prob.Dend)
    Qd, wqd = ca.DM(Q), ca.DM(wq).T
    C0, C1 = ca.DM(prob.C[:, 0]), ca.DM(prob.C[:, 1:])
    Dend0, Dend1 = float(prob.Dend[0]), ca.DM(prob.Dend[1:]).T
    # one interval, mapped over the N intervals (build time independent of N)
    Zk, Zn = ca.SX.sym("Zk", d + 4), ca.SX.sym("Zn", 4)
    h, ratio, wspan = ca.SX.sym("h"), ca.SX.sym("ratio", d), ca.SX.sym("wspan", d)
    fxh, fyh = ca.SX.sym("fx"), ca.SX.sym("fy")
    psi0, psi = Zk[0], Zk[1:d + 1]
    m0, x0, y0 = Zk[d + 1], Zk[d + 2], Zk[d + 3]
    c, s = ca.cos(psi), ca.sin(psi)
    fm = fxh * s - (fyh - wspan) * c
    m = m0 + h * ca.mtimes(Qd, fm)
    rows = ca.vertcat(C0 * psi0 + ca.mtimes(C1, psi) - h * m / ratio,
                      Zn[0] - Dend0 * psi0 - ca.mtimes(Dend1, psi),
                      Zn[1] - m0 - h * ca.mtimes(wqd, fm),
                      Zn[2] - x0 - h * ca.mtimes(wqd, c),
                      Zn[3] - y0 - h * ca.mtimes(wqd, s))
    block = ca.vertcat(ca.horzcat(x0, x0 + h * ca.mtimes(Qd, c).T),
                       ca.horzcat(y0, y0 + h * ca.mtimes(Qd, s).T),
                       ca.vertcat(psi0, psi).T,
                       ca.horzcat(m0, m.T))
    cell = ca.Function("condensed_interval", [Zk, Zn, h, ratio, wspan, fxh, fyh],
                       [rows, block])
    mapped = cell.map(N)
    Zs = ca.reshape(z[:N * (d + 4)], d + 4, N)
    tip = z[N * (d + 4):]
    # each interval's next start (psi, m, x, y): the following interval's, the tip's last
    Zn_all = ca.horzcat(Zs[[0, d + 1, d + 2, d + 3], 1:], tip)
    out, blocks = mapped(Zs, Zn_all, ca.DM(prob.h).T, ratio_all, wspan_all, fx, fy)
    residual = ca.vertcat(Zs[0, 0], Zs[d + 2, 0], Zs[d + 3, 0], ca.vec(out),
                          tip[1] - tip_moment)
    # blocks: 4 x N(d+1), point-major; then the tip point (x, y, psi, m)
    w = ca.vertcat(ca.vec(blocks), tip[2], tip[3], tip[0], tip[1])
    return residual, w
