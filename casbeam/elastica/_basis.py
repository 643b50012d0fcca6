"""The mesh and the Lagrange bases of its collocation intervals: interval bounds, points,
interpolation, derivative and integration matrices (NumPy, no CasADi).  The estimate's matrices use the Legendre
Vandermonde matrix (the monomial one lost 8 digits at degree 12)."""

from __future__ import annotations

import numpy as np


def collocation_points(degree: int, scheme: str) -> np.ndarray:
    if scheme == "legendre":
        return np.sort(0.5 * (np.polynomial.legendre.leggauss(degree)[0] + 1.0))
    # Radau IIA: roots of P_d - P_{d-1} on [-1, 1] (one of them +1) mapped to [0, 1], so the
    # last point is the interval end (mapping by (1 - r) / 2 put one on the start instead,
    # a duplicate node of the interval's start value: singular matrices)
    c = np.zeros(degree + 1)
    c[degree], c[degree - 1] = 1.0, -1.0
    r = np.polynomial.legendre.legroots(c)
    return np.sort(0.5 * (1.0 + r))


def _barycentric_weights(nodes):
    diff = nodes[:, None] - nodes[None, :]
    np.fill_diagonal(diff, 1.0)
    return 1.0 / diff.prod(axis=1)


def lagrange_matrix(nodes, x):
    """Values of the Lagrange basis on ``nodes`` at points ``x`` (barycentric formula)."""
    w = _barycentric_weights(nodes)
    x = np.atleast_1d(x)
    diff = x[:, None] - nodes[None, :]
    exact = np.isclose(diff, 0.0, atol=1e-15, rtol=0)
    diff[exact] = 1.0
    t = w / diff
    out = t / t.sum(axis=1, keepdims=True)
    rows = exact.any(axis=1)
    out[rows] = exact[rows].astype(float)
    return out


def derivative_matrix(nodes):
    """Differentiation matrix ``D[i, j] = l_j'(nodes_i)`` (barycentric)."""
    w = _barycentric_weights(nodes)
    n = len(nodes)
    D = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            if i != j:
                D[i, j] = (w[j] / w[i]) / (nodes[i] - nodes[j])
        D[i, i] = -D[i].sum()
    return D


def _legendre_coefficients(nodes):
    """Legendre coefficients (in xi = 2 x - 1) of the Lagrange basis on ``nodes`` in [0, 1],
    column j for l_j.  The Legendre Vandermonde matrix of Gauss-type nodes is well
    conditioned (the monomial one is not: at degree 12 its inverse lost 8 digits, which
    made the error estimate 1e7 times too large)."""
    V = np.polynomial.legendre.legvander(2.0 * np.asarray(nodes) - 1.0, len(nodes) - 1)
    return np.linalg.solve(V, np.eye(len(nodes)))


def _lagrange_derivative_at(nodes, x):
    """Derivatives of the Lagrange basis on ``nodes`` at points ``x``."""
    dcoef = 2.0 * np.polynomial.legendre.legder(_legendre_coefficients(nodes), axis=0)
    return np.polynomial.legendre.legvander(2.0 * np.asarray(x) - 1.0, len(nodes) - 2) @ dcoef


def _integration_matrix(nodes):
    """Q[i, j] = int_0^{nodes_i} l_j (Lagrange basis on ``nodes``)."""
    icoef = 0.5 * np.polynomial.legendre.legint(_legendre_coefficients(nodes), lbnd=-1.0, axis=0)
    return np.polynomial.legendre.legvander(2.0 * np.asarray(nodes) - 1.0, len(nodes)) @ icoef


def mesh(beam, n_intervals, grading):
    """Interval bounds in u = s/L, graded toward the tip, aligned with profile breakpoints."""
    brk = beam.breakpoints / beam.length

    def graded(n):
        k = np.arange(n + 1) / n
        return 1.0 - (1.0 - k) ** grading

    if len(brk) == 2:
        return graded(n_intervals)
    pieces = []
    total = brk[-1] - brk[0]
    for a, b in zip(brk[:-1], brk[1:]):
        m = max(1, int(round(n_intervals * (b - a) / total)))
        pieces.append(a + (b - a) * graded(m)[:-1])
    return np.concatenate(pieces + [[1.0]])


def _interior(s_grid, bounds_s):
    """Points nudged inside their interval so stepped profiles take the interval's side."""
    s = s_grid.copy()
    eps = 1e-12 * bounds_s[-1]
    s[:-1] = np.where(np.isin(np.round(s[:-1], 14), np.round(bounds_s, 14)), s[:-1] + eps, s[:-1])
    s[-1] -= eps
    return s
