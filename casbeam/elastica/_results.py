"""Result types of the statics stage (states, solutions, sensitivities, sweeps, estimates)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._display import SummaryMixin
from ..beam import Cable, TaperedBeam

#: Names of the parameters the collocation solution is differentiable in (SI units).
PARAMETERS = (
    "tension", "tip_mass", "tip_force_x", "tip_force_y", "tip_moment", "E", "rho",
    "gravity", "anchor_x", "anchor_y", "d_root", "d_tip",
)
#: Parameters defined for hollow tubes only: the wall thickness [m] (``TaperedBeam(wall=...)``)
#: and the inner diameters at the clamp and the tip [m] (``d_inner_root``/``d_inner_tip``).
#: Kept out of :data:`PARAMETERS`, which every rod (solid ones too) is differentiable in.
TUBE_PARAMETERS = ("wall", "d_inner_root", "d_inner_tip")
_IDX = {name: i for i, name in enumerate(PARAMETERS + TUBE_PARAMETERS)}
_LAM = len(PARAMETERS) + len(TUBE_PARAMETERS)   # index of the internal load-homotopy factor
_LEN = _LAM + 1             # rod length: a parameter so one mesh serves every length
_NP = _LEN + 1
_FIELDS = ("x", "y", "psi", "moment", "force_x", "force_y", "axial_force", "shear_force")


@dataclass(frozen=True, repr=False)
class ErrorEstimate(SummaryMixin):
    """A posteriori estimate of the discretisation error of a collocation solution.

    The tip estimate is the adjoint-weighted defect (dual-weighted residual) of the
    collocation polynomials: the defect ``X_h' - f(X_h)`` between the collocation points,
    integrated against the adjoint of the tip position (from the transposed Jacobian).
    It estimates the error itself, sign included, not a bound.

    Attributes
    ----------
    tip : float
        Estimated error of the tip position, ``|r_tip(computed) - r_tip(exact)|`` [m].
    tip_vector : ndarray, shape (2,)
        Its (x, y) components [m] (computed minus exact).
    max : float
        Estimated largest position error over the arc length [m] (the tip estimate plus the
        largest integrated defect inside an interval, where the polynomials are less
        accurate than at the mesh points).
    tolerance : float
        Tip-error tolerance the adaptive mesh aimed at [m] (``tol_position``).
    n_intervals : int
        Intervals of the mesh the estimate belongs to.
    refinements : int
        Mesh doublings the adaptive loop made.
    per_interval : ndarray
        Contribution of each interval to the tip estimate [m] (the refinement indicator).

    Examples
    --------
    >>> from casbeam import paper, solve_elastica
    >>> sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(6), tip_mass=0.015)
    >>> est = sol.error_estimate
    >>> bool(est.tip <= est.tolerance), est.n_intervals >= 8
    (True, True)
    """

    tip: float
    tip_vector: np.ndarray
    max: float
    tolerance: float
    n_intervals: int
    refinements: int
    per_interval: np.ndarray

    @property
    def within_tolerance(self) -> bool:
        """Whether the estimated tip error meets the tolerance."""
        return bool(self.tip <= self.tolerance)

    def _summary(self):
        return [("tip [m]", self.tip), ("max [m]", self.max), ("tolerance [m]", self.tolerance),
                ("n_intervals", self.n_intervals), ("refinements", self.refinements)]


@dataclass(frozen=True, repr=False)
class ElasticaState(SummaryMixin):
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

    def _summary(self):
        s = np.atleast_1d(self.s)
        return [("points", s.size), ("s [m]", (float(s.min()), float(s.max()))),
                ("x [m]", self.x), ("y [m]", self.y), ("max |moment| [N m]",
                                                      float(np.max(np.abs(self.moment))))]


@dataclass(frozen=True, repr=False)
class ElasticaSensitivity(SummaryMixin):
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

    def _summary(self):
        return [("parameter", self.parameter), ("d tip / dp [m/unit]", self.tip),
                ("d tip angle / dp [rad/unit]", self.tip_angle), ("points", np.size(self.s))]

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
        ``iterations``, ``residual`` (inf-norm of the nondimensional residual), ``time``
        [s], ``n_unknowns``, ``continuation_steps``, ``solver``, ``n_intervals``,
        ``refinements``.
    error_estimate : ErrorEstimate or None
        Estimated discretisation error (collocation only; None for the baselines).
    branch : str
        How the equilibrium is connected to the unloaded rod: ``"zero-load branch"`` when
        it was reached by continuation from zero load (directly or through warm starts
        that stayed on it), ``"warm start"`` when it continues a user-given initial
        solution whose branch is unknown.
    stable, stability_margin
        See the properties.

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
    error_estimate: ErrorEstimate | None
    branch: str
    _impl: object = field(repr=False)
    _cache: dict = field(default_factory=dict, repr=False)

    # -- stability ---------------------------------------------------------------------------
    @property
    def stability_margin(self) -> float:
        """Lowest eigenvalue of the second variation of the total potential (nondimensional).

        The Hessian of the discretised total potential (bending energy, self weight, tip
        loads and the cable potential ``P |r_tip - anchor|``) with respect to the tangent
        angles, in units of ``E I_root / L`` per rad^2 and relative to the L2 norm of the
        angle perturbation on ``s / L``.  It is ``(pi/2)^2`` for an unloaded uniform rod and
        reaches 0 at Euler's buckling load; negative means the equilibrium is unstable.
        NaN for the shooting and solve_bvp baselines.

        Examples
        --------
        >>> from casbeam import TaperedBeam, solve_elastica
        >>> rod = TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0)
        >>> round(solve_elastica(rod, gravity=0.0).stability_margin, 4)   # (pi/2)^2
        2.4674
        """
        if "stability_margin" not in self._cache:
            fn = getattr(self._impl, "stability_margin", None)
            self._cache["stability_margin"] = float(fn()) if fn is not None else math.nan
        return self._cache["stability_margin"]

    @property
    def stable(self) -> bool | None:
        """True if the equilibrium is stable (``stability_margin > 0``); None if unknown.

        Examples
        --------
        >>> from casbeam import paper, solve_elastica
        >>> solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015).stable
        True
        """
        m = self.stability_margin
        return None if math.isnan(m) else bool(m > 0)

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
        """Values of the differentiable parameters (see :data:`PARAMETERS`; tubes also
        those of :func:`tube_parameters`: ``"wall"`` or ``"d_inner_root", "d_inner_tip"``)."""
        p = parameter_vector(self.beam, self.cable, self.tip_mass, self.tip_force,
                             self.tip_moment, self.gravity)
        names = PARAMETERS + tube_parameters(self.beam)
        return {k: float(p[_IDX[k]]) for k in names}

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
            raise ValueError(f"parameter must be one of {PARAMETERS} (tubes also "
                             f"{TUBE_PARAMETERS}), got {parameter!r}")
        if self.method != "collocation":
            raise ValueError("derivatives need method='collocation' (exact AD); this "
                             f"solution was computed with method={self.method!r}")
        check_tube_parameter(parameter, self.beam, "sensitivity to")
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
        if self.error_estimate is not None:
            out.append(("tip error est. [m]", self.error_estimate.tip))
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
        Sign of the determinant of the tangent stiffness (the energy Hessian) at each
        point, 0 when ``check_branch`` is off: it changes where det(dg/dw) does, so a
        change of sign marks a limit point or bifurcation crossed by the path.
    stability_margin : ndarray
        :attr:`ElasticaSolution.stability_margin` at each point (nondimensional; < 0:
        unstable), computed when ``check_branch`` is on (empty otherwise).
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
    stability_margin: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __len__(self):
        return len(self.solutions)

    def _summary(self):
        return [("parameter", self.parameter), ("points", len(self.values)),
                ("from", float(self.values[0])), ("to", float(self.values[-1])),
                ("branch", self.branch), ("time [s]", self.time)]

    def __getitem__(self, i):
        return self.solutions[i]


def tube_parameters(beam) -> tuple:
    """The tube parameters ``beam`` is differentiable in: ``("wall",)`` for a constant wall,
    ``("d_inner_root", "d_inner_tip")`` for a linear inner taper, ``()`` otherwise (solid
    rods, tabulated inner diameters).

    Examples
    --------
    >>> from casbeam import TaperedBeam
    >>> from casbeam.elastica._results import tube_parameters
    >>> tube_parameters(TaperedBeam(1.0, 0.02, 0.01, 70e9, 2700.0, wall=1e-3))
    ('wall',)
    """
    kind = beam._hollow
    return {"wall": ("wall",), "inner": ("d_inner_root", "d_inner_tip")}.get(kind, ())


def check_tube_parameter(parameter: str, beam, what: str) -> None:
    """Raise a ValueError when the tube parameter ``parameter`` is not defined for ``beam``
    (``what`` starts the message, e.g. "sensitivity to"); other names pass.

    Examples
    --------
    >>> from casbeam import TaperedBeam
    >>> from casbeam.elastica._results import check_tube_parameter
    >>> solid = TaperedBeam(1.0, 0.02, 0.01, 70e9, 2700.0)
    >>> check_tube_parameter("wall", solid, "parameter")   # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: parameter 'wall' needs a hollow tube with a constant wall ...; this beam is solid
    """
    if parameter not in TUBE_PARAMETERS or parameter in tube_parameters(beam):
        return
    have = {"solid": "this beam is solid",
            "wall": "this tube has a constant wall (parameter 'wall')",
            "inner": "this tube has a linear inner taper (parameters 'd_inner_root', "
                     "'d_inner_tip')",
            "inner-table": "this tube's inner diameter is a profile table (no parameter)"}
    need = ("a hollow tube with a constant wall (TaperedBeam(wall=...))" if parameter == "wall"
            else "a hollow tube with a linearly tapered bore (TaperedBeam(d_inner_root=..., "
            "d_inner_tip=...))")
    raise ValueError(f"{what} {parameter!r} needs {need}; {have[beam._hollow]}")


def parameter_vector(beam, cable, tip_mass, tip_force, tip_moment, gravity, lam=1.0):
    """Numeric parameter vector of the collocation residual (SI, plus the load factor)."""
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
    p[_IDX["wall"]] = 0.0 if beam.wall is None else beam.wall
    if beam.d_inner_root is not None:
        p[_IDX["d_inner_root"]], p[_IDX["d_inner_tip"]] = beam.d_inner_root, beam.d_inner_tip
    p[_LAM] = lam
    p[_LEN] = beam.length
    return p
