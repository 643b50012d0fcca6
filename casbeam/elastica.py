"""Large-deflection statics of a tapered, cable-guyed cantilever (the elastica).

The planar problem of the paper (eq. 1-15), derived again from first principles
(the paper's eq. 4, 8 and 12 contain typos, see ``docs/paper.md``).  The rod is
clamped at the origin with its undeformed axis along +x; gravity acts along -y.

Governing equations (arc length ``s`` in [0, L])::

    x' = cos(psi),   y' = sin(psi)                    (eq. 2-3)
    psi' = m / (E I(s))                                (eq. 1)
    m'   = Fx sin(psi) - Fy(s) cos(psi)                (derivative of eq. 4)
    Fx   = const,    Fy(s) = Fy(L) - rho g (A_int(L) - A_int(s))

where ``(Fx, Fy)(s)`` is the resultant force that the part of the rod beyond
``s`` (including the tip loads) exerts on the part before it, ``m`` is the
bending moment (positive counter-clockwise) and ``A_int(s) = int_0^s A``.  The
tip force is ``P e + (fx, fy) - m_tip g e_y`` with ``e`` the unit vector from
the (unknown) tip position to the cable anchor, so the cable direction is part
of the same nonlinear system.  Boundary conditions: ``x = y = psi = 0`` at the
clamp (eq. 14) and ``m(L) = M_tip`` at the tip (eq. 15).

Methods
-------
``"collocation"`` (default)
    Orthogonal collocation (Legendre or Radau points, degree ``d`` on ``N``
    intervals graded toward the thin tip) assembled symbolically in CasADi and
    solved as one square root-finding problem.  Derivatives of the solution with
    respect to every load, material and geometry parameter follow exactly from
    CasADi AD of the residual and the implicit function theorem
    (:meth:`ElasticaSolution.sensitivity`).
``"shooting"``
    The paper's method: :func:`scipy.integrate.solve_ivp` from the clamp and
    :func:`scipy.optimize.root` on the unknown clamp moment and tip force.
``"solve_bvp"``
    :func:`scipy.integrate.solve_bvp`, an independent cross-check.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from typing import Sequence

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import _validate as _v
from ._display import SummaryMixin
from .beam import Cable, TaperedBeam
from .errors import ConvergenceError

__all__ = [
    "PARAMETERS",
    "ElasticaState",
    "ElasticaSolution",
    "ElasticaSensitivity",
    "ElasticaSweep",
    "solve_elastica",
    "solve_elastica_sweep",
]

#: Names of the parameters the collocation solution is differentiable in (SI units).
PARAMETERS = (
    "tension", "tip_mass", "tip_force_x", "tip_force_y", "tip_moment", "E", "rho",
    "gravity", "anchor_x", "anchor_y", "d_root", "d_tip",
)
_IDX = {name: i for i, name in enumerate(PARAMETERS)}
_LAM = len(PARAMETERS)  # index of the internal load-homotopy factor
_NP = _LAM + 1
_FIELDS = ("x", "y", "psi", "moment", "force_x", "force_y", "axial_force", "shear_force")


# ---------------------------------------------------------------------------------------------
# result types
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ElasticaState:
    """Fields of the static solution at a set of arc lengths (all SI).

    Attributes
    ----------
    s : ndarray
        Arc length [m].
    x, y : ndarray
        Position of the rod axis [m].
    psi : ndarray
        Tangent angle from +x [rad].
    moment : ndarray
        Bending moment ``E I dpsi/ds`` [N m], positive counter-clockwise.
    force_x, force_y : ndarray
        Internal resultant force [N] that the part beyond ``s`` exerts on the part before it.
    axial_force : ndarray
        ``F . t`` [N], positive in tension (``t = (cos psi, sin psi)``).
    shear_force : ndarray
        ``F . n`` [N] with ``n = (-sin psi, cos psi)``.

    Examples
    --------
    Get one from :meth:`ElasticaSolution.evaluate`:

    >>> from casbeam import paper, solve_elastica
    >>> sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015)
    >>> st = sol.evaluate([0.0, paper.TABLE1_BEAM.length])    # root and tip [m]
    >>> st.x.shape
    (2,)
    >>> bool(abs(st.moment[-1]) < 1e-9)                        # no tip moment applied
    True
    """

    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    moment: np.ndarray
    force_x: np.ndarray
    force_y: np.ndarray
    axial_force: np.ndarray
    shear_force: np.ndarray


@dataclass(frozen=True)
class ElasticaSensitivity:
    """Exact derivative of an :class:`ElasticaSolution` with respect to one parameter.

    The fields have the names of :class:`ElasticaState` and hold ``d field / d p`` on
    the solution grid (``s`` itself is fixed).  ``tip`` is ``d(tip x, tip y)/dp``,
    shape (2,), in m per SI unit of the parameter.

    Examples
    --------
    Get one from :meth:`ElasticaSolution.sensitivity`:

    >>> from casbeam import paper, solve_elastica
    >>> sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015)
    >>> d = sol.sensitivity("tension")     # d(field)/dP, P in N
    >>> d.parameter, d.tip.shape
    ('tension', (2,))
    >>> bool(d.tip[1] < 0)                  # more tension pulls the tip down [m/N]
    True
    """

    parameter: str
    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    moment: np.ndarray
    force_x: np.ndarray
    force_y: np.ndarray
    axial_force: np.ndarray
    shear_force: np.ndarray
    tip: np.ndarray
    tip_angle: float
    _solution: "ElasticaSolution" = field(repr=False, compare=False)

    def evaluate(self, s) -> ElasticaState:
        """Derivatives of all fields at arbitrary arc lengths ``s`` [m]."""
        return self._solution._eval_derivative(np.atleast_1d(np.asarray(s, float)), self.parameter)


@dataclass(frozen=True, eq=False, repr=False)
class ElasticaSolution(SummaryMixin):
    """Static equilibrium of the guyed tapered rod.

    Attributes
    ----------
    beam, cable, tip_mass, tip_force, tip_moment, gravity
        The inputs that made this solution (``cable`` may be None).
    s, x, y, psi, moment, force_x, force_y, axial_force, shear_force : ndarray
        Fields on the solution grid (see :class:`ElasticaState`), SI units.
    tip : ndarray, shape (2,)
        Tip position (x, y) [m].
    tip_angle : float
        Tangent angle at the tip [rad].
    cable_angle : float or None
        Direction ``beta`` of the cable force on the tip, from +x [rad] (eq. 4).
    cable_direction : ndarray (2,) or None
        Unit vector from the tip to the anchor.
    cable_length : float or None
        Tip-anchor distance [m].
    clamp_force : ndarray, shape (2,)
        Force of the wall on the rod [N].
    clamp_moment : float
        Moment of the wall on the rod [N m].
    method : str
    converged : bool
    stats : dict
        ``iterations``, ``residual`` (inf-norm), ``time`` [s], ``n_unknowns``,
        ``continuation_steps``, ``solver``.

    Examples
    --------
    >>> from casbeam import paper, solve_elastica
    >>> sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015)
    >>> sol.converged, sol.tip.shape
    (True, (2,))
    >>> bool(sol.stats["residual"] < 1e-10)
    True
    """

    beam: TaperedBeam
    cable: Cable | None
    tip_mass: float
    tip_force: tuple
    tip_moment: float
    gravity: float
    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    moment: np.ndarray
    force_x: np.ndarray
    force_y: np.ndarray
    axial_force: np.ndarray
    shear_force: np.ndarray
    tip: np.ndarray
    tip_angle: float
    cable_angle: float | None
    cable_direction: np.ndarray | None
    cable_length: float | None
    clamp_force: np.ndarray
    clamp_moment: float
    method: str
    converged: bool
    stats: dict
    _impl: object = field(repr=False)
    _cache: dict = field(default_factory=dict, repr=False)

    # -- evaluation ------------------------------------------------------------------------
    def evaluate(self, s) -> ElasticaState:
        """All fields at arbitrary arc lengths ``s`` [m] (collocation polynomials).

        Examples
        --------
        >>> from casbeam import TaperedBeam, solve_elastica
        >>> rod = TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0)
        >>> sol = solve_elastica(rod, tip_force=(0.0, -1.0), gravity=0.0)
        >>> st = sol.evaluate([0.5, 1.0])
        >>> bool(abs(st.y[1] - sol.tip[1]) < 1e-12)
        True
        """
        return self._impl.evaluate(self, self._arc_lengths(s))

    @property
    def parameters(self) -> dict:
        """Values of the differentiable parameters (see :data:`PARAMETERS`)."""
        return dict(zip(PARAMETERS, _parameter_vector(self.beam, self.cable, self.tip_mass,
                                                       self.tip_force, self.tip_moment,
                                                       self.gravity)[:_LAM]))

    # -- derivatives -----------------------------------------------------------------------
    def sensitivity(self, parameter: str) -> ElasticaSensitivity:
        """Exact derivative of the solution with respect to ``parameter``.

        Computed from CasADi's exact Jacobians of the collocation residual ``g(w, p)``
        through the implicit function theorem, ``dw/dp = -(dg/dw)^-1 dg/dp``: one
        sparse LU factorisation serves every parameter.

        Parameters
        ----------
        parameter : str
            One of :data:`PARAMETERS` ("tension" [N], "tip_mass" [kg], "tip_force_x",
            "tip_force_y" [N], "tip_moment" [N m], "E" [Pa], "rho" [kg/m^3], "gravity"
            [m/s^2], "anchor_x", "anchor_y" [m], "d_root", "d_tip" [m]).

        Examples
        --------
        >>> from casbeam import paper, solve_elastica
        >>> sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015)
        >>> d = sol.sensitivity("tension")
        >>> d.tip.shape
        (2,)
        """
        self._check_parameter(parameter)
        if parameter not in self._cache:
            self._cache[parameter] = self._impl.sensitivity(self, parameter)
        return self._cache[parameter]

    def derivative_at(self, parameter: str, s) -> ElasticaState:
        """Derivative of every field with respect to ``parameter`` at arc lengths ``s`` [m].

        The same numbers as ``sensitivity(parameter).evaluate(s)``, computed for this one
        parameter only: one back-substitution with the cached LU factorisation of the
        collocation Jacobian and a cached interpolation matrix for repeated ``s`` (the FE
        nodes of a study), so repeated calls cost tens of microseconds.

        Parameters
        ----------
        parameter : str
            One of :data:`PARAMETERS` (see :meth:`sensitivity` for units).
        s : array_like
            Arc lengths in [0, length] [m].

        Returns
        -------
        ElasticaState
            Fields holding ``d field / d parameter`` (``s`` is the input arc length).

        Examples
        --------
        >>> import numpy as np
        >>> from casbeam import paper, solve_elastica
        >>> sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015)
        >>> s = np.linspace(0.0, paper.TABLE1_BEAM.length, 11)
        >>> d = sol.derivative_at("tension", s)       # m/N, rad/N, N m/N, N/N
        >>> bool(np.allclose(d.y, sol.sensitivity("tension").evaluate(s).y, rtol=1e-12, atol=0))
        True
        """
        self._check_parameter(parameter)
        return self._impl.evaluate_derivative(self, self._arc_lengths(s), parameter)

    def _arc_lengths(self, s):
        s = np.atleast_1d(np.asarray(s, dtype=float))
        L = self.beam.length
        if s.ndim != 1 or np.any(~np.isfinite(s)) or np.any(s < -1e-12 * L) or \
                np.any(s > L * (1 + 1e-12)):
            raise ValueError(f"s must lie in [0, length={L}] (1-D, finite), got {s}")
        return np.clip(s, 0.0, L)

    def _check_parameter(self, parameter):
        if not isinstance(parameter, str) or parameter not in _IDX:
            raise ValueError(f"parameter must be one of {PARAMETERS}, got {parameter!r}")
        if self.method != "collocation":
            raise ValueError("derivatives need method='collocation' (exact AD); this "
                             f"solution was computed with method={self.method!r}")
        if parameter in ("d_root", "d_tip") and not self.beam.is_linear_taper:
            raise ValueError(f"sensitivity to {parameter!r} is defined for the linear taper only; "
                             "this beam has a general diameter profile")
        if parameter in ("anchor_x", "anchor_y", "tension") and self.cable is None:
            raise ValueError(f"sensitivity to {parameter!r} needs a cable")

    def _eval_derivative(self, s, parameter):
        return self._impl.evaluate_derivative(self, self._arc_lengths(s), parameter)

    def _summary(self):
        out = [("tip x [m]", float(self.tip[0])), ("tip y [m]", float(self.tip[1])),
               ("tip angle [rad]", self.tip_angle), ("method", self.method),
               ("converged", self.converged), ("residual", self.stats.get("residual"))]
        return out


@dataclass(frozen=True, repr=False)
class ElasticaSweep(SummaryMixin):
    """Solutions along a parameter path, continued from the first value.

    Attributes
    ----------
    parameter : str
        Swept parameter (e.g. "tension").
    values : ndarray
        Parameter values, in sweep order.
    solutions : tuple of ElasticaSolution
    tip : ndarray, shape (n, 2)
        Tip positions [m].
    tip_angle : ndarray
        Tip angles [rad].
    jacobian_sign : ndarray
        Sign of det(dg/dw) at each point: a change of sign marks a limit point or
        bifurcation, i.e. the path has left the principal branch's stable part.
    branch : str
        Human-readable description of the branch the sweep followed.

    Examples
    --------
    Get one from :func:`casbeam.solve_elastica_sweep`:

    >>> import numpy as np
    >>> from casbeam import paper, solve_elastica_sweep
    >>> sw = solve_elastica_sweep(paper.TABLE1_BEAM, np.linspace(0.0, 2.0, 3),
    ...                           cable=paper.cable(1), tip_mass=0.015)
    >>> sw.parameter, sw.tip.shape, len(sw.solutions)
    ('tension', (3, 2), 3)
    >>> bool(np.all(sw.jacobian_sign == sw.jacobian_sign[0]))   # no limit point crossed
    True
    """

    parameter: str
    values: np.ndarray
    solutions: tuple
    tip: np.ndarray
    tip_angle: np.ndarray
    jacobian_sign: np.ndarray
    branch: str
    time: float

    def __len__(self):
        return len(self.solutions)

    def _summary(self):
        return [("parameter", self.parameter), ("points", len(self.values)),
                ("from", float(self.values[0])), ("to", float(self.values[-1])),
                ("branch", self.branch), ("time [s]", self.time)]

    def __getitem__(self, i):
        return self.solutions[i]


# ---------------------------------------------------------------------------------------------
# input handling
# ---------------------------------------------------------------------------------------------
def _parameter_vector(beam, cable, tip_mass, tip_force, tip_moment, gravity, lam=1.0):
    p = np.zeros(_NP)
    if cable is not None:
        p[_IDX["tension"]] = cable.tension
        p[_IDX["anchor_x"]], p[_IDX["anchor_y"]] = cable.anchor
    p[_IDX["tip_mass"]] = tip_mass
    p[_IDX["tip_force_x"]], p[_IDX["tip_force_y"]] = tip_force
    p[_IDX["tip_moment"]] = tip_moment
    p[_IDX["E"]] = beam.E
    p[_IDX["rho"]] = beam.rho
    p[_IDX["gravity"]] = gravity
    p[_IDX["d_root"]] = beam.d_root
    p[_IDX["d_tip"]] = beam.d_tip
    p[_LAM] = lam
    return p


def _check_inputs(beam, cable, tip_mass, tip_force, tip_moment, gravity):
    if not isinstance(beam, TaperedBeam):
        raise TypeError(f"beam must be a TaperedBeam, got {type(beam).__name__}")
    if cable is not None and not isinstance(cable, Cable):
        raise TypeError(f"cable must be a Cable or None, got {type(cable).__name__}")
    tip_mass = _v.nonnegative("tip_mass", tip_mass)
    tf = _v.finite_array("tip_force", tip_force, shape=(2,))
    tip_moment = _v.real_scalar("tip_moment", tip_moment)
    gravity = _v.nonnegative("gravity", gravity)
    if cable is not None:
        gap = np.hypot(cable.anchor[0] - beam.length, cable.anchor[1])
        if gap < 1e-9 * beam.length:
            raise ValueError(f"cable anchor {cable.anchor} coincides with the undeformed tip "
                             f"({beam.length}, 0.0): the cable direction is undefined")
    return tip_mass, (float(tf[0]), float(tf[1])), tip_moment, gravity


# ---------------------------------------------------------------------------------------------
# collocation
# ---------------------------------------------------------------------------------------------
def _collocation_points(degree: int, scheme: str) -> np.ndarray:
    if scheme == "legendre":
        return np.sort(0.5 * (np.polynomial.legendre.leggauss(degree)[0] + 1.0))
    # Radau IIA: roots of P_d - P_{d-1} on [-1, 1] mapped to [0, 1]; includes the right end
    c = np.zeros(degree + 1)
    c[degree], c[degree - 1] = 1.0, -1.0
    r = np.polynomial.legendre.legroots(c)
    return np.sort(0.5 * (1.0 - r))


def _barycentric_weights(nodes):
    diff = nodes[:, None] - nodes[None, :]
    np.fill_diagonal(diff, 1.0)
    return 1.0 / diff.prod(axis=1)


def _lagrange_matrix(nodes, x):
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


def _derivative_matrix(nodes):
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


class _Collocation:
    """A discretised elastica problem: symbolic residual, root finder, Jacobians.

    Built once per (length, profile, mesh, scheme, cable on/off, solver) and reused
    for every parameter value: E, rho, loads, anchor and (linear-taper) diameters
    are symbolic parameters.
    """

    def __init__(self, beam: TaperedBeam, has_cable: bool, n_intervals: int, degree: int,
                 scheme: str, grading: float, solver: str, tol: float, max_iter: int):
        self.L = beam.length
        self.linear = beam.is_linear_taper
        self.has_cable = has_cable
        self.degree, self.scheme, self.solver, self.tol = degree, scheme, solver, tol
        self.bounds = _mesh(beam, n_intervals, grading)
        N, d = len(self.bounds) - 1, degree
        self.N = N
        tau = np.concatenate([[0.0], _collocation_points(d, scheme)])
        self.tau = tau
        self.C = _derivative_matrix(tau)[1:]  # (d, d+1)
        self.Dend = _lagrange_matrix(tau, np.array([1.0]))[0]  # (d+1,)
        h = np.diff(self.bounds)
        self.u_grid = np.concatenate(
            [self.bounds[k] + h[k] * tau for k in range(N)] + [np.array([1.0])])
        self.n = 4 * len(self.u_grid)
        # numeric profile data for a general profile (constants w.r.t. the parameters)
        if not self.linear:
            s_grid = self.u_grid * self.L
            self._d_num = beam.diameter(_interior(s_grid, self.bounds * self.L))
            self._aint_num = beam.area_integral(s_grid)
            self._aint_L = beam.area_integral(self.L)
            self._beam_profile = beam
        w = ca.SX.sym("w", self.n)
        p = ca.SX.sym("p", _NP)
        g = self._residual(w, p)
        self.g = ca.Function("g", [w, p], [g])
        self.jac = ca.Function("elastica_jac", [w, p], [ca.jacobian(g, w), ca.jacobian(g, p)])
        opts = {"abstol": tol * 1e-2, "max_iter": max_iter, "error_on_fail": False}
        if solver == "newton":
            opts["line_search"] = False
        if solver == "kinsol":
            opts = {"abstol": tol * 1e-2, "max_iter": max_iter, "error_on_fail": False,
                    "linear_solver_type": "dense"}
        elif solver in ("newton", "fast_newton"):
            opts["linear_solver"] = "qr" if solver == "newton" else "csparse"
        self.rf = ca.rootfinder("rf", solver, self.g, opts)
        # predictor-corrector steps: a corrector needing many iterations means "step too long"
        self.rf_short = ca.rootfinder("rf_short", solver, self.g, {**opts, "max_iter": 8})
        self._maps = {}
        self._interp = {}
        # pointwise field evaluation (for evaluate() and its derivatives)
        X = ca.SX.sym("X", 4)
        rL = ca.SX.sym("rL", 2)
        u = ca.SX.sym("u")
        aint = ca.SX.sym("aint")
        fx, fy = self._fields_expr(X, rL, p, u, aint)
        out = ca.vertcat(X, fx, fy, fx * ca.cos(X[2]) + fy * ca.sin(X[2]),
                         -fx * ca.sin(X[2]) + fy * ca.cos(X[2]))
        self.fields = ca.Function("fields", [X, rL, p, u, aint], [out])
        self.fields_jac = ca.Function("fields_jac", [X, rL, p, u, aint],
                                      [ca.jacobian(out, X), ca.jacobian(out, rL),
                                       ca.jacobian(out, p)])

    # -- symbolic model ----------------------------------------------------------------------
    def _diameter(self, p, u, k_point=None):
        if self.linear:
            return p[_IDX["d_root"]] + (p[_IDX["d_tip"]] - p[_IDX["d_root"]]) * u
        return self._d_num[k_point]

    def _aint(self, p, u, aint_num):
        """int_0^s A ds' as a function of the parameters (linear taper) or a constant."""
        if self.linear:
            d0 = p[_IDX["d_root"]]
            dd = p[_IDX["d_tip"]] - d0
            return np.pi / 4 * self.L * (d0**2 * u + d0 * dd * u**2 + dd**2 * u**3 / 3)
        return aint_num

    def _aint_total(self, p):
        return self._aint(p, 1.0, self._aint_L if not self.linear else None)

    def _tip_force(self, rL, p):
        lam = p[_LAM]
        fx = p[_IDX["tip_force_x"]]
        fy = p[_IDX["tip_force_y"]] - p[_IDX["tip_mass"]] * p[_IDX["gravity"]]
        if self.has_cable:
            dx = p[_IDX["anchor_x"]] - rL[0]
            dy = p[_IDX["anchor_y"]] - rL[1]
            dist = ca.sqrt(dx**2 + dy**2)
            fx = fx + p[_IDX["tension"]] * dx / dist
            fy = fy + p[_IDX["tension"]] * dy / dist
        return lam * fx, lam * fy

    def _fields_expr(self, X, rL, p, u, aint_num):
        fx, fyL = self._tip_force(rL, p)
        wline = p[_LAM] * p[_IDX["rho"]] * p[_IDX["gravity"]]
        fy = fyL - wline * (self._aint_total(p) - self._aint(p, u, aint_num))
        return fx, fy

    def _rhs(self, X, rL, p, u, k_point):
        aint_num = None if self.linear else self._aint_num[k_point]
        fx, fy = self._fields_expr(X, rL, p, u, aint_num)
        D = self._diameter(p, u, k_point)
        EI = p[_IDX["E"]] * np.pi * D**4 / 64
        psi, m = X[2], X[3]
        return ca.vertcat(ca.cos(psi), ca.sin(psi), m / EI, fx * ca.sin(psi) - fy * ca.cos(psi))

    def _residual(self, w, p):
        d, N, L = self.degree, self.N, self.L
        Xall = ca.reshape(w, 4, -1)
        rL = Xall[0:2, -1]
        res = [Xall[0:3, 0]]
        for k in range(N):
            h = L * (self.bounds[k + 1] - self.bounds[k])
            base = k * (d + 1)
            Xk = [Xall[:, base + r] for r in range(d + 1)]
            for j in range(1, d + 1):
                dX = sum(self.C[j - 1, r] * Xk[r] for r in range(d + 1))
                res.append(dX - h * self._rhs(Xk[j], rL, p, self.u_grid[base + j], base + j))
            Xend = sum(self.Dend[r] * Xk[r] for r in range(d + 1))
            res.append(Xall[:, base + d + 1] - Xend)
        res.append(Xall[3, -1] - p[_LAM] * p[_IDX["tip_moment"]])
        return ca.vertcat(*res)

    # -- numerics ------------------------------------------------------------------------------
    def straight(self):
        X = np.zeros((len(self.u_grid), 4))
        X[:, 0] = self.u_grid * self.L
        return X.ravel()

    def residual_norm(self, w, p):
        r = np.asarray(self.g(w, p)).ravel()
        return float(np.max(np.abs(r))) if np.all(np.isfinite(r)) else np.inf

    def jacobians(self, w, p):
        Jw, Jp = self.jac(w, p)
        return _to_csc(Jw), _to_csc(Jp)

    def factorized(self, w, p):
        """(solve, Jp dense, sign of det Jw) from a sparse LU of the residual Jacobian.

        SuperLU (single-threaded) rather than dense LAPACK: on small machines a threaded
        BLAS under load made a 200x200 dense LU 300x slower than this.
        """
        Jw, Jp = self.jacobians(w, p)
        fac = spla.splu(Jw)
        sign = np.prod(np.sign(fac.U.diagonal())) * _parity(fac.perm_r) * _parity(fac.perm_c)
        return fac.solve, Jp.toarray(), int(sign)

    def newton(self, w0, p, short=False):
        """One root-finder call; returns (w, converged, iterations, residual)."""
        rf = self.rf_short if short else self.rf
        w = np.asarray(rf(w0, p)).ravel()
        stats = rf.stats()
        res = self.residual_norm(w, p)
        # the residual is checked here: a failed Newton can report a stale success flag
        ok = res <= self.tol and np.all(np.isfinite(w))
        return w, ok, int(stats.get("iter_count", stats.get("n_iter", -1)) or -1), res

    def tangent(self, w, p, dp):
        Jw, Jp = self.jacobians(w, p)
        return -spla.splu(Jw).solve(Jp @ dp)

    def continuation(self, w_a, p_a, p_b, max_jump, min_step=1e-6, stats=None, max_steps=2000,
                     first_step=1.0):
        """Solution at p_b reached continuously from (w_a, p_a) along p_a + t (p_b - p_a).

        Natural continuation in t with a tangent predictor (fast: CasADi's Newton per step)
        while its steps stay large; from where they shrink below 1/64 (a limit point ahead),
        pseudo-arclength continuation, which follows the curve around folds.
        """
        t, dt, w = 0.0, first_step, w_a
        steps = 0
        while t < 1.0 and dt >= 1.0 / 64:
            dt = min(dt, 1.0 - t)
            w_pred = w + dt * self.tangent(w, p_a + t * (p_b - p_a), p_b - p_a)
            w_new, ok, it, _ = self.newton(w_pred, p_a + (t + dt) * (p_b - p_a), short=True)
            steps += 1
            if ok and np.max(np.abs(w_new - w_pred)) <= max_jump:
                t, w = t + dt, w_new
                dt *= 2.0 if it <= 4 else 1.0
            else:
                dt *= 0.5
        if stats is not None:
            stats["continuation_steps"] = stats.get("continuation_steps", 0) + steps
        if t >= 1.0:
            return w
        p_t = p_a + t * (p_b - p_a)
        return self._arclength(w, p_t, p_b, max_jump, min_step, stats, max_steps)

    def _arclength(self, w_a, p_a, p_b, max_jump, min_step, stats, max_steps):
        """Pseudo-arclength continuation of g(w, p_a + t (p_b - p_a)) = 0 from t = 0 to t = 1."""
        dp = p_b - p_a
        n = self.n

        def jac_aug(w, t):
            Jw, Jp = self.jacobians(w, p_a + t * dp)
            return Jw, Jp @ dp

        def tangent(w, t, v_prev):
            Jw, Jt = jac_aug(w, t)
            A = _bordered(Jw, Jt, v_prev)
            rhs = np.zeros(n + 1)
            rhs[n] = 1.0
            v = spla.splu(A).solve(rhs)
            return v / np.linalg.norm(v)

        w, t = w_a.copy(), 0.0
        v = np.zeros(n + 1)
        v[n] = 1.0
        v = tangent(w, t, v)
        if v[n] < 0:
            v = -v
        ds = 1.0
        steps = 0
        last_res = np.inf
        while True:
            steps += 1
            if steps > max_steps:
                raise ConvergenceError("continuation exceeded its step budget", residual=last_res,
                                       hint="try a sweep with intermediate loads")
            z_pred = np.concatenate([w, [t]]) + ds * v
            z, ok, it, last_res = self._arclength_corrector(z_pred, v, p_a, dp)
            jump = np.max(np.abs(z - z_pred)) if ok else np.inf
            if not ok or jump > max_jump:
                ds *= 0.5
                if ds < min_step:
                    raise ConvergenceError(
                        f"load continuation stalled at t = {t:.6f} of the load path "
                        f"(arclength step {ds:.1e})", residual=last_res,
                        hint="the tip may be reaching the cable anchor or the rod touching "
                             "itself; try n_intervals larger or a smaller load")
                continue
            w_new, t_new = z[:n], z[n]
            if self.has_cable:
                anchor = (p_a + t_new * dp)[[_IDX["anchor_x"], _IDX["anchor_y"]]]
                gap = float(np.hypot(*(w_new[-4:-2] - anchor)))
                if gap < 1e-3 * self.L:
                    raise ConvergenceError(
                        f"the tip reaches the cable anchor at t = {t_new:.4f} of the load path "
                        f"(cable length {gap:.2e} m): no equilibrium with a finite cable beyond it",
                        hint="reduce the tension or move the anchor farther from the rod")
            if t_new >= 1.0:
                # land exactly on t = 1 from the bracketing pair (secant guess, plain Newton)
                frac = (1.0 - t) / (t_new - t)
                w_guess = w + frac * (w_new - w)
                w_fin, ok1, _, res1 = self.newton(w_guess, p_b)
                if ok1 and np.max(np.abs(w_fin - w_guess)) <= max_jump:
                    w = w_fin
                    break
                ds *= 0.5
                continue
            v_new = tangent(w_new, t_new, v)
            if v_new @ v < 0:
                v_new = -v_new
            w, t, v = w_new, t_new, v_new
            ds = min(ds * (1.6 if it <= 4 else 1.0), 4.0)
        if stats is not None:
            stats["continuation_steps"] = stats.get("continuation_steps", 0) + steps
        return w

    def _arclength_corrector(self, z0, v, p_a, dp, max_iter=12):
        n = self.n
        z = z0.copy()
        res = np.inf
        for it in range(1, max_iter + 1):
            w, t = z[:n], z[n]
            p = p_a + t * dp
            g = np.asarray(self.g(w, p)).ravel()
            F = np.concatenate([g, [v @ (z - z0)]])
            res = float(np.max(np.abs(g)))
            if not np.all(np.isfinite(F)):
                return z, False, it, np.inf
            if res <= self.tol * 1e-2:
                return z, True, it, res
            Jw, Jp = self.jacobians(w, p)
            A = _bordered(Jw, Jp @ dp, v)
            try:
                z = z - spla.splu(A).solve(F)
            except RuntimeError:  # singular augmented Jacobian
                return z, False, it, res
        w, t = z[:n], z[n]
        res = self.residual_norm(w, p_a + t * dp)
        return z, res <= self.tol, max_iter, res

    # -- post-processing --------------------------------------------------------------------
    def locate(self, u):
        """Interval index and local coordinate of normalised arc lengths u."""
        k = np.clip(np.searchsorted(self.bounds, u, side="right") - 1, 0, self.N - 1)
        h = self.bounds[k + 1] - self.bounds[k]
        return k, (u - self.bounds[k]) / h

    def interpolation(self, u):
        """Sparse matrix E (len(u), n_points) such that X(u) = E @ X_points."""
        k, loc = self.locate(u)
        d1 = self.degree + 1
        basis = _lagrange_matrix(self.tau, loc)  # (n, d+1), vectorised barycentric
        rows = np.repeat(np.arange(len(u)), d1)
        cols = (k[:, None] * d1 + np.arange(d1)[None, :]).ravel()
        return sp.csr_matrix((basis.ravel(), (rows, cols)), shape=(len(u), len(self.u_grid)))

    def interpolation_cached(self, s):
        """Interpolation matrix at arc lengths s [m] (None on the grid itself), cached by s.

        Dense for small sets (the FE nodes): a dense product beats sparse for tens of rows.
        """
        key = s.tobytes()
        E = self._interp.get(key, False)
        if E is False:
            if len(s) == len(self.u_grid) and np.array_equal(s, self.u_grid * self.L):
                E = None
            else:
                E = self.interpolation(s / self.L)
                if E.shape[0] <= 512:
                    E = E.toarray()
            if len(self._interp) > 64:
                self._interp.clear()
            self._interp[key] = E
        return E

    def _mapped(self, fun, n):
        key = (fun.name(), n)
        if key not in self._maps:
            self._maps[key] = fun.map(n)
        return self._maps[key]

    def aint_at(self, beam, s):
        if self.linear:
            return np.zeros_like(s)  # unused: the symbolic formula is evaluated
        return np.asarray(beam.area_integral(s), float)

    def field_values(self, X, rL, p, u, aint):
        n = len(u)
        F = self._mapped(self.fields, n)
        out = np.asarray(F(X.T, np.tile(rL[:, None], (1, n)), np.tile(p[:, None], (1, n)),
                           u[None, :], aint[None, :]))
        return out  # (8, n)

    def field_derivatives(self, X, rL, p, u, aint, dX, drL, dp):
        n = len(u)
        JX, JrL, Jp = self._mapped(self.fields_jac, n)(X.T, np.tile(rL[:, None], (1, n)),
                                             np.tile(p[:, None], (1, n)), u[None, :], aint[None, :])
        JX = _split(JX, 8, 4, n)
        JrL = _split(JrL, 8, 2, n)
        Jp = _split(Jp, 8, _NP, n)
        return (np.einsum("ink,nk->in", JX, dX) + np.einsum("ink,k->in", JrL, drL)
                + np.einsum("ink,k->in", Jp, dp))


def _bordered(Jw, col, row):
    """Sparse [[Jw, col], [row^T]] of the arclength-augmented system."""
    n = Jw.shape[0]
    return sp.bmat([[Jw, sp.csc_matrix(col.reshape(n, 1))],
                    [sp.csc_matrix(row[:n].reshape(1, n)), sp.csc_matrix([[row[n]]])]],
                   format="csc")


def _split(M, rows, cols, n):
    """Mapped Jacobian (rows, cols*n) -> (rows, n, cols)."""
    A = np.asarray(M).reshape(rows, n, cols)
    return A


def _to_csc(M):
    M = ca.DM(M) if not isinstance(M, ca.DM) else M
    colind, row = M.sparsity().get_ccs()
    return sp.csc_matrix((np.asarray(M.nonzeros(), float), row, colind), shape=M.shape)


def _interior(s_grid, bounds_s):
    """Points nudged inside their interval so stepped profiles take the interval's side."""
    s = s_grid.copy()
    eps = 1e-12 * bounds_s[-1]
    # interval start points take the right-hand value, the final point the left-hand value
    s[:-1] = np.where(np.isin(np.round(s[:-1], 14), np.round(bounds_s, 14)), s[:-1] + eps, s[:-1])
    s[-1] -= eps
    return s


def _mesh(beam, n_intervals, grading):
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


_PROBLEMS: dict = {}


def _problem(beam, has_cable, n_intervals, degree, scheme, grading, solver, tol, max_iter):
    prof = beam.profile
    if prof is None:
        pkey = None
    elif callable(prof):
        pkey = ("callable", id(prof), beam.d_root, beam.d_tip)
    else:
        pkey = ("table", beam._table[0].tobytes(), beam._table[1].tobytes())
    key = (beam.length, pkey, has_cable, n_intervals, degree, scheme, grading, solver, tol, max_iter)
    if key not in _PROBLEMS:
        if len(_PROBLEMS) > 64:
            _PROBLEMS.clear()
        _PROBLEMS[key] = _Collocation(beam, has_cable, n_intervals, degree, scheme, grading,
                                      solver, tol, max_iter)
    return _PROBLEMS[key]


class _CollocationImpl:
    """Binds a solved vector w to its discretisation (stored in the solution)."""

    def __init__(self, prob: _Collocation, w: np.ndarray, p: np.ndarray):
        self.prob, self.w, self.p = prob, w, p
        self._fac = None
        self._dw = {}

    def X(self):
        return self.w.reshape(-1, 4)

    def evaluate(self, sol, s):
        prob = self.prob
        E = prob.interpolation_cached(s)
        X = self.X() if E is None else E @ self.X()
        # numeric forces (same model as the symbolic residual; cheaper than a CasADi call)
        tip_force_at, fy_profile, _ = _numeric_model(sol.beam, sol.cable, sol.tip_mass,
                                                     sol.tip_force, sol.tip_moment, sol.gravity)
        fx, fyL = tip_force_at(self.X()[-1, :2], 1.0)
        fy = np.asarray(fy_profile(s, fyL, 1.0), float).reshape(s.shape)
        return _state(s, X.T, np.full_like(s, fx), fy)

    def factor(self):
        """Sparse LU of dg/dw and dense dg/dp at the solution (cached: one per solution)."""
        if self._fac is None:
            Jw, Jp = self.prob.jacobians(self.w, self.p)
            self._fac = (spla.splu(Jw), Jp.toarray())
        return self._fac

    def dw(self, j):
        """dw/dp_j by the implicit function theorem (cached per parameter)."""
        if j not in self._dw:
            lu, Jp = self.factor()
            self._dw[j] = -lu.solve(Jp[:, j])
        return self._dw[j]

    def __getstate__(self):
        # SuperLU objects do not pickle; the factorisation is rebuilt on demand
        return {"prob": self.prob, "w": self.w, "p": self.p}

    def __setstate__(self, state):
        self.__init__(state["prob"], state["w"], state["p"])

    def sensitivity(self, sol, parameter):
        st = self.evaluate_derivative(sol, sol.s, parameter)
        tip = np.array([st.x[-1], st.y[-1]])
        return ElasticaSensitivity(parameter, sol.s, st.x, st.y, st.psi, st.moment, st.force_x,
                                   st.force_y, st.axial_force, st.shear_force, tip,
                                   float(st.psi[-1]), sol)

    def evaluate_derivative(self, sol, s, parameter):
        """d(fields)/d(parameter) at arc lengths s: one back-substitution, analytic loads."""
        prob = self.prob
        j = _IDX[parameter]
        dX_pts = self.dw(j).reshape(-1, 4)
        Xp = self.X()
        E = prob.interpolation_cached(s)
        X, dX = (Xp, dX_pts) if E is None else (E @ Xp, E @ dX_pts)
        rL, drL = Xp[-1, :2], dX_pts[-1, :2]
        f, df_dr, df_dp = _tip_force_jacobian(rL, self.p, prob.has_cable)
        aint, daint = _area_integral_and_gradient(sol.beam, self.p, s, prob.linear)
        aint_L, daint_L = _area_integral_and_gradient(sol.beam, self.p, np.array([prob.L]),
                                                      prob.linear)
        lam, rho, g = self.p[_LAM], self.p[_IDX["rho"]], self.p[_IDX["gravity"]]
        span = aint_L[0] - aint
        fx = np.full_like(s, f[0])
        fy = f[1] - lam * rho * g * span
        dfx = df_dr[0] @ drL + df_dp[0, j]
        dW = lam * rho * g * (daint_L[j][0] - daint[j])
        if parameter == "rho":
            dW = dW + lam * g * span
        elif parameter == "gravity":
            dW = dW + lam * rho * span
        dfy = df_dr[1] @ drL + df_dp[1, j] - dW
        psi, dpsi = X[:, 2], dX[:, 2]
        c, sn = np.cos(psi), np.sin(psi)
        dfx = np.full_like(s, dfx)
        d_axial = dfx * c + dfy * sn + (-fx * sn + fy * c) * dpsi
        d_shear = -dfx * sn + dfy * c - (fx * c + fy * sn) * dpsi
        return ElasticaState(s, dX[:, 0], dX[:, 1], dpsi, dX[:, 3], dfx, dfy, d_axial, d_shear)


def _tip_force_jacobian(rL, p, has_cable):
    """Tip force (fx, fy(L)) and its derivatives by the tip position and by p (NumPy)."""
    lam, g, m = p[_LAM], p[_IDX["gravity"]], p[_IDX["tip_mass"]]
    f = np.array([p[_IDX["tip_force_x"]], p[_IDX["tip_force_y"]] - m * g])
    df_dr = np.zeros((2, 2))
    df_dp = np.zeros((2, _NP))
    df_dp[0, _IDX["tip_force_x"]] = df_dp[1, _IDX["tip_force_y"]] = lam
    df_dp[1, _IDX["tip_mass"]] = -lam * g
    df_dp[1, _IDX["gravity"]] = -lam * m
    if has_cable:
        P = p[_IDX["tension"]]
        vec = np.array([p[_IDX["anchor_x"]], p[_IDX["anchor_y"]]]) - rL
        dist = float(np.hypot(*vec))
        e = vec / dist
        proj = (np.eye(2) - np.outer(e, e)) / dist   # de/d(anchor) = -de/d(tip)
        f = f + P * e
        df_dr = -lam * P * proj
        df_dp[:, _IDX["tension"]] = lam * e
        df_dp[:, _IDX["anchor_x"]] = lam * P * proj[:, 0]
        df_dp[:, _IDX["anchor_y"]] = lam * P * proj[:, 1]
    return lam * f, df_dr, df_dp


def _area_integral_and_gradient(beam, p, s, linear):
    """int_0^s A and its gradient by (d_root, d_tip) (linear taper), keyed by parameter index."""
    zero = np.zeros_like(s)
    grad = {j: zero for j in range(_NP)}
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


class _DenseImpl:
    """Evaluation through a dense-output callable (shooting and solve_bvp)."""

    def __init__(self, interp, forces):
        self.interp, self.forces = interp, forces

    def evaluate(self, sol, s):
        fx, fy = self.forces(s)
        return _state(s, np.asarray(self.interp(s)), fx, fy)


def _state(s, X, fx, fy) -> ElasticaState:
    """ElasticaState from states X (4, n) = (x, y, psi, m) and the force components."""
    psi = X[2]
    c, sn = np.cos(psi), np.sin(psi)
    return ElasticaState(s, X[0], X[1], psi, X[3], fx, fy, fx * c + fy * sn, -fx * sn + fy * c)


def _numeric_model(beam, cable, tip_mass, tip_force, tip_moment, gravity):
    """NumPy form of the load model: tip force, Fy(s) profile and the ODE right-hand side."""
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


# ---------------------------------------------------------------------------------------------
# public solver
# ---------------------------------------------------------------------------------------------
_DEFAULTS = dict(n_intervals=8, degree=5, scheme="legendre", grading=1.6, solver="newton",
                 tol=1e-10, max_iter=30, continuation="auto", max_jump=0.5)


def solve_elastica(beam: TaperedBeam, *, cable: Cable | None = None, tip_mass: float = 0.0,
                   tip_force: Sequence[float] = (0.0, 0.0), tip_moment: float = 0.0,
                   gravity: float = 9.81, method: str = "collocation",
                   initial: ElasticaSolution | None = None, **options) -> ElasticaSolution:
    """Solve the large-deflection statics of the guyed tapered rod.

    Parameters
    ----------
    beam : TaperedBeam
        Rod geometry and material (SI).
    cable : Cable, optional
        Constant-tension cable pulling the tip towards ``cable.anchor``.
    tip_mass : float
        Point mass at the tip [kg]; its weight ``tip_mass * gravity`` acts at the tip.
    tip_force : (float, float)
        Additional fixed-direction tip force (fx, fy) [N].
    tip_moment : float
        Tip moment [N m], positive counter-clockwise (eq. 15).
    gravity : float
        Gravitational acceleration along -y [m/s^2], >= 0.  The self weight is
        ``rho g A(s)`` per unit length (eq. 12, re-derived).
    method : {"collocation", "shooting", "solve_bvp"}
        Solver; only collocation supports :meth:`ElasticaSolution.sensitivity`.
    initial : ElasticaSolution, optional
        Warm start (any method or mesh; it is interpolated onto this mesh).
    **options
        Collocation: ``n_intervals`` (8), ``degree`` (5), ``scheme`` ("legendre" or
        "radau"), ``grading`` (1.6; interval bounds ``1 - (1 - k/N)^grading`` cluster
        toward the thin tip), ``solver`` ("newton" without line search and QR,
        "fast_newton", or "kinsol"), ``tol`` (1e-10, inf-norm of the residual,
        checked independently of the solver's flag), ``max_iter`` (30),
        ``continuation`` ("auto": direct Newton, then load continuation from the
        unloaded rod if that fails; "always"; "never"), ``max_jump`` (0.5, largest
        accepted predictor-corrector distance, which keeps continuation on its branch).
        Shooting / solve_bvp: ``rtol`` (1e-11), ``tol`` (1e-10).

    Returns
    -------
    ElasticaSolution

    Raises
    ------
    ValueError, TypeError
        Invalid input.
    ConvergenceError
        The solver failed; the exception carries the residual and a hint.

    Examples
    --------
    >>> from casbeam import paper, solve_elastica
    >>> sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(6), tip_mass=0.015)
    >>> sol.tip.round(3)  # doctest: +SKIP
    array([0.5.., -0.5..])
    """
    tip_mass, tip_force, tip_moment, gravity = _check_inputs(beam, cable, tip_mass, tip_force,
                                                             tip_moment, gravity)
    if method not in ("collocation", "shooting", "solve_bvp"):
        raise ValueError(f"method must be 'collocation', 'shooting' or 'solve_bvp', got {method!r}")
    if initial is not None and not isinstance(initial, ElasticaSolution):
        raise TypeError(f"initial must be an ElasticaSolution, got {type(initial).__name__}")
    args = (beam, cable, tip_mass, tip_force, tip_moment, gravity)
    if method == "collocation":
        return _solve_collocation(*args, initial=initial, **options)
    from ._elastica_baselines import solve_shooting, solve_scipy_bvp
    fn = solve_shooting if method == "shooting" else solve_scipy_bvp
    return fn(*args, initial=initial, **options)


def _collocation_options(options):
    unknown = set(options) - set(_DEFAULTS)
    if unknown:
        raise TypeError(f"unknown collocation option(s) {sorted(unknown)}; allowed: {sorted(_DEFAULTS)}")
    o = {**_DEFAULTS, **options}
    if not isinstance(o["n_intervals"], (int, np.integer)) or o["n_intervals"] < 1:
        raise ValueError(f"n_intervals must be an integer >= 1, got {o['n_intervals']!r}")
    if not isinstance(o["degree"], (int, np.integer)) or not 1 <= o["degree"] <= 12:
        raise ValueError(f"degree must be an integer in [1, 12], got {o['degree']!r}")
    if o["scheme"] not in ("legendre", "radau"):
        raise ValueError(f"scheme must be 'legendre' or 'radau', got {o['scheme']!r}")
    if o["solver"] not in ("newton", "fast_newton", "kinsol"):
        raise ValueError(f"solver must be 'newton', 'fast_newton' or 'kinsol', got {o['solver']!r}")
    if o["continuation"] not in ("auto", "always", "never"):
        raise ValueError(f"continuation must be 'auto', 'always' or 'never', got {o['continuation']!r}")
    _v.real_scalar("grading", o["grading"], low=1.0, high=4.0)
    _v.positive("tol", o["tol"])
    _v.positive("max_jump", o["max_jump"])
    return o


def _solve_collocation(beam, cable, tip_mass, tip_force, tip_moment, gravity, *, initial=None,
                       **options):
    o = _collocation_options(options)
    t0 = time.perf_counter()
    prob = _problem(beam, cable is not None, int(o["n_intervals"]), int(o["degree"]), o["scheme"],
                    float(o["grading"]), o["solver"], float(o["tol"]), int(o["max_iter"]))
    p = _parameter_vector(beam, cable, tip_mass, tip_force, tip_moment, gravity)
    stats = {"continuation_steps": 0}
    w = None
    iters, res = 0, np.inf
    if initial is not None:
        w0 = _warm_vector(prob, initial)
        p0 = _parameter_vector(initial.beam, initial.cable, initial.tip_mass, initial.tip_force,
                               initial.tip_moment, initial.gravity)
        if initial.cable is None and cable is not None:  # the old solution had no cable
            p0[_IDX["anchor_x"]], p0[_IDX["anchor_y"]] = cable.anchor
            p0[_IDX["tension"]] = 0.0
    else:
        w0, p0 = prob.straight(), p.copy()
        p0[_LAM] = 0.0
    if o["continuation"] != "always":
        if initial is None:
            # start Newton from the linear (tangent) solution of the unloaded rod
            w0 = w0 + prob.tangent(w0, p0, p - p0)
        w, ok, iters, res = prob.newton(w0, p, short=initial is None)
        # A converged Newton far from its start may have jumped to another equilibrium (at a
        # few N the guyed rod has several): accept it only within the continuation's step bound.
        jumped = ok and np.max(np.abs(w - w0)) > float(o["max_jump"])
        if not ok or (jumped and o["continuation"] == "auto"):
            w = None
            w0, p0 = (_warm_vector(prob, initial), p0) if initial is not None else (prob.straight(), p0)
    if w is None:
        if o["continuation"] == "never":
            raise ConvergenceError("Newton did not converge", residual=res,
                                   hint="allow continuation ('auto'), give a warm start, or "
                                        "increase n_intervals")
        if initial is not None and not _same_problem(initial, beam, cable):
            w0, p0 = prob.straight(), p.copy()
            p0[_LAM] = 0.0
        # the full step from the unloaded rod was just tried (and failed): start at half
        first = 0.5 if (initial is None and o["continuation"] == "auto") else 1.0
        w = prob.continuation(w0, p0, p, float(o["max_jump"]), stats=stats, first_step=first)
        res = prob.residual_norm(w, p)
    if not res <= o["tol"]:
        raise ConvergenceError("collocation solve failed", residual=res,
                               hint="increase n_intervals or use a sweep with warm starts")
    stats.update(iterations=iters, residual=res, time=time.perf_counter() - t0,
                 n_unknowns=prob.n, solver=o["solver"], n_intervals=prob.N, degree=prob.degree,
                 scheme=prob.scheme)
    impl = _CollocationImpl(prob, w, p)
    return _assemble_solution(beam, cable, tip_mass, tip_force, tip_moment, gravity, "collocation",
                              impl, prob.u_grid * beam.length, stats)


def _same_problem(initial, beam, cable):
    return initial.beam.length == beam.length and (initial.cable is None) == (cable is None)


def _warm_vector(prob, initial):
    impl = initial._impl
    if isinstance(impl, _CollocationImpl) and impl.prob is prob:
        return impl.w.copy()
    s = np.clip(prob.u_grid * prob.L, 0.0, initial.beam.length)
    st = initial.evaluate(s)
    return np.column_stack([st.x, st.y, st.psi, st.moment]).ravel()


def _assemble_solution(beam, cable, tip_mass, tip_force, tip_moment, gravity, method, impl, s_grid,
                       stats):
    proto = ElasticaSolution(beam, cable, tip_mass, tip_force, tip_moment, gravity,
                             *([np.empty(0)] * 9), np.zeros(2), 0.0, None, None, None,
                             np.zeros(2), 0.0, method, True, stats, impl)
    st = impl.evaluate(proto, s_grid)
    tip = np.array([st.x[-1], st.y[-1]])
    if cable is not None:
        vec = np.asarray(cable.anchor) - tip
        length = float(np.hypot(*vec))
        if length < 1e-9 * beam.length:
            raise ConvergenceError("the tip reached the cable anchor (zero cable length)",
                                   hint="move the anchor away from the rod")
        direction = vec / length
        beta = float(np.arctan2(direction[1], direction[0]))
    else:
        direction, length, beta = None, None, None
    return ElasticaSolution(beam, cable, tip_mass, tip_force, tip_moment, gravity,
                            st.s, st.x, st.y, st.psi, st.moment, st.force_x, st.force_y,
                            st.axial_force, st.shear_force, tip, float(st.psi[-1]), beta,
                            direction, length, np.array([-st.force_x[0], -st.force_y[0]]),
                            float(-st.moment[0]), method, True, stats, impl)


def solve_elastica_sweep(beam: TaperedBeam, tensions, *, cable: Cable, tip_mass: float = 0.0,
                         tip_force: Sequence[float] = (0.0, 0.0), tip_moment: float = 0.0,
                         gravity: float = 9.81, progress: bool = False, check_branch: bool = True,
                         **options) -> ElasticaSweep:
    """Solve along a sequence of cable tensions, warm-starting each from the last.

    The path is followed continuously from the first tension (put 0 first to stay
    on the principal branch that starts at the unloaded rod); when a step fails,
    it is subdivided by load continuation.  At large tensions (about 20 N for the
    paper's rod) the elastica has several equilibria: the returned
    ``jacobian_sign`` flags where the followed path crosses a singular point.

    Parameters
    ----------
    beam : TaperedBeam
    tensions : array_like
        Cable tensions [N], >= 0, in the order to follow.
    cable : Cable
        Anchor and stiffness (its own tension is ignored).
    progress : bool
        Show a tqdm progress bar.
    check_branch : bool
        Compute the sign of det(dg/dw) at every point (one sparse LU each, about half the
        cost of a warm solve) to detect singular points; ``jacobian_sign`` is 0 when off.
    **options
        Collocation options of :func:`solve_elastica`.

    Examples
    --------
    >>> import numpy as np
    >>> from casbeam import paper, solve_elastica_sweep
    >>> sw = solve_elastica_sweep(paper.TABLE1_BEAM, np.linspace(0, 5, 11), cable=paper.cable(1),
    ...                           tip_mass=0.015)
    >>> sw.tip.shape
    (11, 2)
    """
    if not isinstance(cable, Cable):
        raise TypeError(f"cable must be a Cable, got {type(cable).__name__}")
    values = _v.finite_array("tensions", tensions, ndim=1)
    if values.size == 0:
        raise ValueError("tensions must not be empty")
    if np.any(values < 0):
        raise ValueError(f"tensions must be >= 0, got min {values.min()}")
    t0 = time.perf_counter()
    iterator = values
    if progress:
        from tqdm.auto import tqdm
        iterator = tqdm(values, desc="elastica sweep", unit="pt")
    sols, signs = [], []
    prev = None
    for P in iterator:
        c = cable.replace(tension=float(P))
        sol = solve_elastica(beam, cable=c, tip_mass=tip_mass, tip_force=tip_force,
                             tip_moment=tip_moment, gravity=gravity, initial=prev, **options)
        sols.append(sol)
        signs.append(_jacobian_sign(sol) if check_branch else 0)
        prev = sol
    signs = np.array(signs)
    changes = np.flatnonzero(np.diff(signs) != 0)
    if not check_branch:
        branch = f"continued from tension {values[0]:g} N (singular points not checked)"
    elif changes.size == 0:
        branch = f"principal branch, continued from tension {values[0]:g} N (no singular point crossed)"
    else:
        at = ", ".join(f"{values[i]:g}-{values[i + 1]:g} N" for i in changes)
        branch = f"continued from tension {values[0]:g} N; singular point(s) crossed at {at}"
        warnings.warn(f"elastica sweep crossed a singular point (limit point or bifurcation) at {at}",
                      stacklevel=2)
    return ElasticaSweep("tension", values, tuple(sols), np.array([s.tip for s in sols]),
                         np.array([s.tip_angle for s in sols]), signs, branch,
                         time.perf_counter() - t0)


def _jacobian_sign(sol) -> int:
    impl = sol._impl
    if not isinstance(impl, _CollocationImpl):
        return 0
    return impl.prob.factorized(impl.w, impl.p)[2]


def _parity(perm) -> int:
    """Sign of a permutation, (-1)^(n - number of cycles)."""
    perm = np.asarray(perm)
    seen = np.zeros(len(perm), bool)
    cycles = 0
    for i in range(len(perm)):
        if not seen[i]:
            cycles += 1
            j = i
            while not seen[j]:
                seen[j] = True
                j = perm[j]
    return -1 if (len(perm) - cycles) % 2 else 1
