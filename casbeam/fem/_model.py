"""FE model container, builders and matrix derivatives (see :mod:`casbeam.fem`)."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from .. import _threads
from .. import _validate as _v
from .._display import SummaryMixin
from ..beam import TaperedBeam
from ..errors import ConvergenceError, InaccurateSolutionWarning
from . import _accuracy, _physics
from . import _elements as _el

__all__ = [
    "DOF_COMPONENTS",
    "MAX_ELEMENTS",
    "MAX_ELEMENT_TURN",
    "FEModel",
    "StaticNotConvergedError",
    "build_fe_model",
    "build_fe_model_from_geometry",
    "fe_matrix_derivatives",
]

#: Names of the 6 global DOFs of a node, in storage order.
DOF_COMPONENTS = ("ux", "uy", "uz", "rx", "ry", "rz")
_COMP_INDEX = {c: i for i, c in enumerate(DOF_COMPONENTS)}

#: Largest accepted mesh (elements): refused before anything is allocated.  The condition of
#: the stiffness-mass pencil grows as n^4 (bending), so rounding, not the mesh, bounds the
#: accuracy of huge meshes: on the paper's rod f1 is converged to 1e-6 at 1000-3000
#: elements, 2e-5 off at 5000, 3e-4 at 10000, 1e-3 at 20000, and 1e5 elements gave 5.75-6.42
#: Hz for 1.68 Hz.  ``modal_analysis`` warns when the pencil's condition estimate times
#: machine epsilon exceeds 1 (:data:`casbeam.modal.ILL_CONDITIONED`).
MAX_ELEMENTS = 2000

# complex-step size: derivative = Im(f(x + i h dx)) / h, exact to rounding for analytic f
_CS_H = 1e-30


class StaticNotConvergedError(ConvergenceError, ValueError):
    """The static solution handed to the FE stage did not converge.

    Subclass of both :class:`~casbeam.errors.ConvergenceError` (a solver
    failed) and :class:`ValueError` (it is a bad input to this stage).

    Examples
    --------
    >>> from casbeam import ConvergenceError
    >>> from casbeam.fem import StaticNotConvergedError
    >>> try:
    ...     raise StaticNotConvergedError("static solution did not converge", residual=0.1)
    ... except ValueError as err:           # also a ConvergenceError
    ...     print(isinstance(err, ConvergenceError), err.residual)
    True 0.1
    """


# ---------------------------------------------------------------------------------- model
@dataclass(frozen=True, eq=False, repr=False)
class FEModel(SummaryMixin):
    """Assembled linear FE model (free DOFs only).

    Attributes
    ----------
    K, M : scipy.sparse.csr_matrix, shape (n_dof, n_dof)
        Stiffness [N/m, N, N m] and mass [kg, kg m, kg m^2] matrices over the free DOFs.
    beam : TaperedBeam
        Section and material data.
    s_nodes : ndarray, shape (n_nodes,)
        Arc length of every node along the (unstretched) rod [m].
    node_coords : ndarray, shape (n_nodes, 3)
        Node positions in the global frame [m] (the static deformed shape).
    orientation : ndarray, shape (3,)
        Vector fixing the element frames (local axis 2 = orientation x axis 1, normalised).
    dof_map : ndarray of int, shape (n_nodes, 6)
        Free-DOF index of each (node, component), -1 where constrained.
    tip_node : int
        Index of the tip node (the last node).
    tip_mass : float
        Dynamic tip point mass [kg].
    tip_rotary_inertia : ndarray, shape (3,)
        Rotary inertia of the tip body about global X, Y, Z [kg m^2].
    cable_direction : ndarray, shape (3,) or None
        Unit vector from the tip towards the cable anchor (direction of the cable force on the tip).
    cable_ground : ndarray, shape (3,) or None
        Point where the cable spring is grounded [m] (None: no spring).
    spring_direction : ndarray, shape (3,) or None
        Unit vector tip -> ``cable_ground`` (axis of the truss spring).
    cable_stiffness : float
        Axial stiffness of the cable spring [N/m].
    cable_tension, cable_length : float
        Static cable tension [N] and tip-anchor distance [m] (used by the prestress term).
    anchor : ndarray, shape (3,) or None
        Cable anchor [m].
    prestress : bool
        Whether the geometric stiffness is included.
    n_gauss : int
        Gauss points per element.
    static : object or None
        The ElasticaSolution the model was built on (None for a purely geometric model).
    relative_frequency_error : ndarray (k,) or None
        With ``build_fe_model(n_elements="auto")``: the Richardson estimate of the relative
        error of the lowest ``k`` frequencies of this mesh [-]; None otherwise.

    Examples
    --------
    >>> import numpy as np
    >>> from casbeam import TaperedBeam, build_fe_model_from_geometry
    >>> rod = TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0)
    >>> xyz = np.c_[np.linspace(0, 1, 11), np.zeros(11), np.zeros(11)]
    >>> model = build_fe_model_from_geometry(rod, xyz)
    >>> model.n_dof
    60
    """

    K: sp.csr_matrix
    M: sp.csr_matrix
    beam: TaperedBeam
    s_nodes: np.ndarray
    node_coords: np.ndarray
    orientation: np.ndarray
    dof_map: np.ndarray
    tip_node: int
    tip_mass: float
    tip_rotary_inertia: np.ndarray
    cable_direction: np.ndarray | None
    cable_ground: np.ndarray | None
    spring_direction: np.ndarray | None
    cable_stiffness: float
    cable_tension: float
    cable_length: float
    anchor: np.ndarray | None
    prestress: bool
    n_gauss: int
    static: Any = field(default=None, repr=False)
    relative_frequency_error: np.ndarray | None = None
    _ground_is_anchor: bool = field(default=False, repr=False)
    _gauss_forces: np.ndarray | None = field(default=None, repr=False)
    _internal_forces: Callable | None = field(default=None, repr=False)
    _D_g: np.ndarray | None = field(default=None, repr=False)
    _dense: tuple | None = field(default=None, repr=False)
    _options: dict | None = field(default=None, repr=False)
    _clamp: bool = field(default=True, repr=False)

    def _summary(self):
        return [("n_elements", self.n_elements), ("n_dof", self.n_dof),
                ("prestress", self.prestress), ("tip_mass_kg", self.tip_mass),
                ("cable_tension_N", self.cable_tension)]

    @property
    def n_dof(self) -> int:
        """Number of free DOFs."""
        return int(self.K.shape[0])

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return int(self.node_coords.shape[0])

    @property
    def n_elements(self) -> int:
        """Number of beam elements."""
        return self.n_nodes - 1

    def dof_index(self, node: int, component: str) -> int:
        """Free-DOF index of ``component`` ("ux", "uy", "uz", "rx", "ry", "rz") of ``node``.

        Returns -1 for a constrained DOF (e.g. the clamped root).  Negative
        ``node`` counts from the end (-1 is the tip).
        """
        if isinstance(node, bool) or not isinstance(node, (int, np.integer)):
            raise TypeError(f"node must be an integer, got {type(node).__name__} {node!r}")
        n = self.n_nodes
        if not -n <= node < n:
            raise ValueError(f"node = {node} is out of range (allowed: {-n}..{n - 1})")
        if component not in _COMP_INDEX:
            raise ValueError(f"component must be one of {DOF_COMPONENTS}, got {component!r}")
        return int(self.dof_map[node, _COMP_INDEX[component]])

    def load_vector(self, node: int, direction) -> np.ndarray:
        """Free-DOF vector of a unit force at ``node`` along the 3D ``direction``.

        ``direction`` (3,) is used as given (not normalised), so it may carry a
        magnitude [N]; components on constrained DOFs are dropped.
        """
        d = _v.finite_array("direction", direction, shape=(3,))
        out = np.zeros(self.n_dof)
        for i, c in enumerate(("ux", "uy", "uz")):
            k = self.dof_index(node, c)
            if k >= 0:
                out[k] += d[i]
        return out

    def translation_vector(self, direction) -> np.ndarray:
        """Free-DOF vector of a rigid translation of every node by ``direction`` (3,) [m]."""
        d = _v.finite_array("direction", direction, shape=(3,))
        out = np.zeros(self.n_dof)
        for i in range(3):
            idx = self.dof_map[:, i]
            out[idx[idx >= 0]] = d[i]
        return out

    def element_frames(self) -> np.ndarray:
        """Element rotation matrices, shape (n_elements, 3, 3); columns = local axes in global."""
        return np.real(_el.frames(self.node_coords, self.orientation)[0])

    @property
    def mass_total(self) -> float:
        """Total mass of the rod plus the tip mass [kg] (including the clamped part's share)."""
        return float(self.beam.rho * _rod_volume(self) + self.tip_mass)


def _rod_volume(model: FEModel) -> float:
    # volume integrated on the mesh, for checks against r^T M r
    xi, w = _el.gauss(model.n_gauss)
    sa, sb = model.s_nodes[:-1], model.s_nodes[1:]
    sg = sa[:, None] + xi[None, :] * (sb - sa)[:, None]
    L = np.linalg.norm(np.diff(model.node_coords, axis=0), axis=1)
    A = np.asarray(model.beam.area(sg))
    return float(np.sum(w[None, :] * L[:, None] * A))


# element core: casbeam/fem/_elements.py

# ---------------------------------------------------------------------------------- builders
def _as_point(name, value):
    a = _v.finite_array(name, value)
    if a.shape == (2,):
        a = np.array([a[0], a[1], 0.0])
    if a.shape != (3,):
        raise ValueError(f"{name} must be a point (x, y) or (x, y, z) [m], got shape {a.shape}")
    return a


def _rot3(name, value):
    if np.ndim(value) == 0:
        r = _v.nonnegative(name, value)
        return np.full(3, r)
    a = _v.finite_array(name, value, shape=(3,))
    if np.any(a < 0):
        raise ValueError(f"{name} must be >= 0, got {a}")
    return a


@_threads.limited
def build_fe_model_from_geometry(
    beam: TaperedBeam,
    node_coords,
    s_nodes=None,
    *,
    clamp: bool = True,
    orientation=(0.0, 0.0, 1.0),
    tip_mass: float = 0.0,
    tip_rotary_inertia=0.0,
    cable_ground=None,
    cable_stiffness: float = 0.0,
    anchor=None,
    cable_tension: float = 0.0,
    internal_forces: Callable | None = None,
    prestress: bool = False,
    n_gauss: int = 5,
    _static=None,
    _ground_is_anchor: bool = False,
    _options: dict | None = None,
) -> FEModel:
    """Assemble the FE model for an arbitrary 3D node layout (lower-level entry point).

    Parameters
    ----------
    beam : TaperedBeam
        Section/material data; the diameter at a point is ``beam.diameter(s)``.
    node_coords : array_like, shape (n_nodes, 3)
        Node positions [m], root first, tip last, n_nodes >= 2.
    s_nodes : array_like, shape (n_nodes,), optional
        Arc length of the nodes [m] (increasing, 0 .. beam.length); default the
        cumulative chord length scaled to ``beam.length``.
    clamp : bool
        Clamp the first node (remove its 6 DOFs); False gives a free-free model.
    orientation : array_like, shape (3,)
        Orientation vector; local axis 2 = ``orientation x e1`` normalised, axis 3 = e1 x e2.
        Must not be parallel to any element.
    tip_mass : float
        Tip point mass [kg] on the translations of the last node.
    tip_rotary_inertia : float or (3,)
        Rotary inertia of the tip body [kg m^2] about global X, Y, Z.
    cable_ground : (x, y) or (x, y, z), optional
        Grounding point of the cable spring [m] (None: no spring).
    cable_stiffness : float
        Axial stiffness of the cable spring [N/m] (truss, eq. 16).
    anchor : (x, y) or (x, y, z), optional
        Anchor of the constant-tension cable [m] (for the prestress term and ``cable_direction``).
    cable_tension : float
        Static cable tension [N].
    internal_forces : callable, optional
        ``f(s) -> (n, m)`` with global internal force and moment vectors, shapes
        (k, 3) each, at arc lengths ``s`` (k,) [N, N m]; needed for ``prestress``.
    prestress : bool
        Add the geometric stiffness of the internal forces and of the cable.
    n_gauss : int
        Gauss points per element (>= 1; 5 integrates the linear taper exactly).

    Returns
    -------
    FEModel

    Examples
    --------
    A straight uniform cantilever (1 m long, 10 mm aluminium rod) against the
    Euler-Bernoulli first frequency ``(1.8751^2 / 2 pi) sqrt(EI / (rho A L^4))``:

    >>> import numpy as np
    >>> from casbeam import TaperedBeam, build_fe_model_from_geometry, modal_analysis
    >>> rod = TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0)
    >>> xyz = np.c_[np.linspace(0, 1, 11), np.zeros(11), np.zeros(11)]    # nodes [m]
    >>> model = build_fe_model_from_geometry(rod, xyz)
    >>> f1 = modal_analysis(model, n_modes=2).frequencies_hz[0]
    >>> f_ref = 1.8751**2 / (2 * np.pi) * np.sqrt(rod.EI(0.0) / rod.mass_per_length(0.0))
    >>> bool(abs(f1 / f_ref - 1) < 1e-4)
    True
    """
    if not isinstance(beam, TaperedBeam):
        raise TypeError(f"beam must be a TaperedBeam, got {type(beam).__name__}")
    prestress = _flag("prestress", prestress)
    clamp = _flag("clamp", clamp)
    X = _v.finite_array("node_coords", node_coords, shape=(None, 3))
    n_nodes = X.shape[0]
    if n_nodes < 2:
        raise ValueError(f"node_coords must hold at least 2 nodes (1 element), got {n_nodes}")
    if n_nodes - 1 > MAX_ELEMENTS:
        raise ValueError(f"node_coords holds {n_nodes - 1} elements, out of range (allowed: "
                         f"1..{MAX_ELEMENTS} elements)")
    chord = np.linalg.norm(np.diff(X, axis=0), axis=1)
    if np.any(chord <= 1e-12 * beam.length):
        raise ValueError("node_coords has coincident consecutive nodes (zero-length element)")
    if s_nodes is None:
        s = np.concatenate([[0.0], np.cumsum(chord)])
        s = s * (beam.length / s[-1])
    else:
        s = _v.finite_array("s_nodes", s_nodes, shape=(n_nodes,))
        if np.any(np.diff(s) <= 0):
            raise ValueError("s_nodes must be strictly increasing")
        if s[0] < -1e-12 * beam.length or s[-1] > beam.length * (1 + 1e-12):
            raise ValueError(f"s_nodes must lie in [0, length={beam.length}], got "
                             f"[{s[0]}, {s[-1]}]")
        s = np.clip(s, 0.0, beam.length)
    orient = _v.finite_array("orientation", orientation, shape=(3,))
    if not np.linalg.norm(orient) > 0.0:
        # a zero vector defines no element frame (the parallel test below cannot catch it)
        raise ValueError(f"orientation must be a nonzero 3-vector, got {orientation!r}")
    if isinstance(n_gauss, bool) or not isinstance(n_gauss, (int, np.integer)) or \
            not 1 <= n_gauss <= 20:
        raise ValueError(f"n_gauss must be an integer in 1..20, got {n_gauss!r}")
    fr = _el.frames(X, orient)
    n2 = fr[2]
    bad = np.flatnonzero(n2 < 1e-8 * np.linalg.norm(orient))
    if bad.size:
        raise ValueError(f"orientation {orient} is parallel to element(s) {bad[:5].tolist()}; "
                         "choose an orientation vector not along the beam axis")
    tip_mass = _v.nonnegative("tip_mass", tip_mass)
    rot = _rot3("tip_rotary_inertia", tip_rotary_inertia)
    k_cable = _v.nonnegative("cable_stiffness", cable_stiffness)
    tension = _v.nonnegative("cable_tension", cable_tension)
    ground = None if cable_ground is None else _as_point("cable_ground", cable_ground)
    anc = None if anchor is None else _as_point("anchor", anchor)
    for name, pt in (("cable_ground", ground), ("anchor", anc)):
        if pt is not None and np.linalg.norm(pt - X[-1]) < 1e-9 * beam.length:
            raise ValueError(f"{name} {pt} coincides with the tip node; the cable has no direction")
    if ground is not None and anc is not None and np.array_equal(ground, anc):
        _ground_is_anchor = True  # the spring's far end moves with the anchor (derivatives)
    if prestress and internal_forces is None:
        raise ValueError("prestress=True needs internal_forces (or use build_fe_model(static))")
    if internal_forces is not None and not callable(internal_forces):
        raise TypeError("internal_forces must be a callable s -> (n (k, 3), m (k, 3))")

    xi, _w = _el.gauss(int(n_gauss))
    sg = s[:-1, None] + xi[None, :] * np.diff(s)[:, None]
    D_g = np.asarray(beam.diameter(sg), dtype=float).reshape(sg.shape)
    forces_g = None
    if internal_forces is not None and prestress:
        # only the geometric stiffness uses them: without prestress they are never needed
        forces_g = _eval_forces(internal_forces, sg)

    dof_map = np.arange(6 * n_nodes).reshape(n_nodes, 6)
    if clamp:
        dof_map = dof_map - 6
        dof_map[0] = -1
    p = _el.Params(X, D_g, beam.E, beam.rho, beam.nu, tip_mass, rot, k_cable, tension, anc,
                   ground, forces_g, beam.wall, _el.inner_gauss(beam, sg))
    pat = _el.pattern(n_nodes, clamp)
    kv, mv = _el.values(p, orient, int(n_gauss), prestress, fr)
    dense = pat.n <= _el.DENSE_MAX_DOF
    K, Kd = _el.scatter(kv, pat, dense)
    M, Md = _el.scatter(mv, pat, dense)
    if dense:
        Kd.setflags(write=False)
        Md.setflags(write=False)

    def unit(pt):
        return None if pt is None else (pt - X[-1]) / np.linalg.norm(pt - X[-1])
    for arr in (X, s, orient, rot, dof_map, D_g):
        arr.setflags(write=False)
    cdir, sdir = unit(anc), unit(ground)
    for arr in (cdir, sdir, anc, ground):
        if arr is not None:
            arr.setflags(write=False)
    return FEModel(
        K=K, M=M, beam=beam, s_nodes=s, node_coords=X, orientation=orient, dof_map=dof_map,
        tip_node=n_nodes - 1, tip_mass=tip_mass, tip_rotary_inertia=rot, cable_direction=cdir,
        cable_ground=ground, spring_direction=sdir, cable_stiffness=k_cable,
        cable_tension=tension,
        cable_length=float(np.linalg.norm(anc - X[-1])) if anc is not None else float("nan"),
        anchor=anc, prestress=bool(prestress), n_gauss=int(n_gauss), static=_static,
        _ground_is_anchor=_ground_is_anchor, _gauss_forces=forces_g,
        _internal_forces=internal_forces, _D_g=D_g, _dense=(Kd, Md) if dense else None,
        _options=_options, _clamp=clamp,
    )


def _eval_forces(fn, sg):
    n, m = fn(sg.ravel())
    n = np.asarray(n, dtype=float).reshape(sg.size, 3)
    m = np.asarray(m, dtype=float).reshape(sg.size, 3)
    if not (np.all(np.isfinite(n)) and np.all(np.isfinite(m))):
        raise ValueError("internal_forces returned non-finite values")
    return np.concatenate([n, m], axis=1).reshape(sg.shape + (6,))


class _StaticForces:
    """Internal forces ``s -> (n (k, 3), m (k, 3))`` of a planar static field.

    A module-level class rather than a closure so FE models (and the modal results that hold
    them) pickle.  ``field`` is an ElasticaSolution or its sensitivity (``evaluate(s)``
    returning ``force_x, force_y, moment``).
    """

    def __init__(self, field):
        self.field = field

    def __call__(self, s):
        ev = self.field.evaluate(np.asarray(s, dtype=float))
        z = np.zeros(np.shape(ev.force_x))
        n = np.stack([np.asarray(ev.force_x, float), np.asarray(ev.force_y, float), z], axis=-1)
        m = np.stack([z, z, np.asarray(ev.moment, float)], axis=-1)
        return n, m


def _static_forces(static):
    return _StaticForces(static)


def _flag(name, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {type(value).__name__} {value!r}")
    return bool(value)


@_threads.limited
def build_fe_model(
    static,
    *,
    n_elements: int | str = 10,
    tip_mass: float | None = None,
    prestress: bool = False,
    cable_ground="anchor",
    cable_stiffness: float | None = None,
    tip_rotary_inertia=0.0,
    s_nodes=None,
    orientation=(0.0, 0.0, 1.0),
    n_gauss: int = 5,
    frequency_rtol: float = 1e-3,
    n_modes_checked: int = 10,
    physics: Mapping | None = None,
) -> FEModel:
    """FE model of the rod meshed on its static deformed shape (paper, eq. 16-25).

    Parameters
    ----------
    static : ElasticaSolution
        Converged static solution (:func:`casbeam.solve_elastica`); its beam,
        cable and tip mass are the defaults.
    n_elements : int or "auto"
        Number of elements, uniform in arc length (paper: 10, at most
        :data:`MAX_ELEMENTS`); ignored if ``s_nodes`` is given.  ``"auto"`` picks the
        mesh by mesh doubling from 10 elements until the Richardson estimate (two meshes,
        the measured h^2 rate of straight elements on a curved shape) of the relative error of the lowest
        ``n_modes_checked`` frequencies is at most ``frequency_rtol``; the estimate is
        stored in :attr:`FEModel.relative_frequency_error`.
    tip_mass : float, optional
        Dynamic tip mass [kg]; default ``static.tip_mass``.
    prestress : bool
        Add the geometric stiffness of the static internal forces and the cable's
        lateral stiffness ``T / L_c`` (tangent stiffness about the equilibrium).
        Default off, as in the paper.
    cable_ground : "anchor", None or point (x, y[, z])
        Where the cable spring's far end is grounded (None: no spring).  Ignored without a cable.
    cable_stiffness : float, optional
        Override of ``static.cable.stiffness`` [N/m].
    tip_rotary_inertia : float or (3,)
        Rotary inertia of the tip body [kg m^2].
    s_nodes : array_like, optional
        Custom node arc lengths [m] from 0 to L.
    orientation : array_like (3,)
        Element orientation vector (default global Z: local axis 3 = Z, out of plane).
    n_gauss : int
        Gauss points per element (1..20; 5 integrates the linear taper exactly).
    frequency_rtol : float
        Relative frequency tolerance of ``n_elements="auto"`` (1e-8 .. 0.1).
    n_modes_checked : int
        How many of the lowest frequencies ``"auto"`` checks (1..100).
    physics : mapping, optional
        Clamp, tip body, Timoshenko shear, sensor cable, hanging weight (an appended DOF):
        ``root_rotational_stiffness`` [N m/rad], ``root_translational_stiffness`` [N/m],
        ``tip_body_drop`` [m], ``tip_body_inertia`` [kg m^2], ``rod_shear_coefficient`` [-],
        ``sensor_cable_stiffness`` [N/m], ``hanging_weight_ratio`` [-], ``cable_mass_per_length``
        [kg/m] (string modes; ``PHYSICS_OPTIONS``,
        docs/sensitivity.md).

    Returns
    -------
    FEModel

    Raises
    ------
    StaticNotConvergedError
        If ``static.converged`` is False.

    Warns
    -----
    InaccurateSolutionWarning
        With a fixed mesh, when an element spans more than :data:`MAX_ELEMENT_TURN` rad of
        the static shape's rotation (a looped or heavily bent rod): straight elements then
        miss the curvature and the frequencies can be off by percent (27 % was seen on a
        full loop with 10 elements).  Use ``n_elements="auto"``.

    Examples
    --------
    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, tip_mass=0.015)
    >>> model = casbeam.build_fe_model(sol, n_elements=10)
    >>> model.n_dof                    # 10 elements x 6 DOFs, root clamped
    60
    >>> auto = casbeam.build_fe_model(sol, n_elements="auto", frequency_rtol=1e-4)
    >>> bool(auto.relative_frequency_error.max() <= 1e-4), auto.n_elements >= 10
    (True, True)
    """
    for attr in ("beam", "evaluate", "converged"):
        if not hasattr(static, attr):
            raise TypeError(f"static must be an ElasticaSolution, got {type(static).__name__}")
    if not bool(static.converged):
        res = float(static.stats.get("residual", np.nan)) if isinstance(
            getattr(static, "stats", None), dict) else np.nan
        raise StaticNotConvergedError(
            "the static solution passed as 'static' did not converge; the FE model would be "
            "meshed on a wrong shape", residual=res,
            hint="re-solve the elastica with more intervals or load continuation")
    options = {"tip_mass": tip_mass, "prestress": _flag("prestress", prestress),
               "cable_ground": cable_ground, "cable_stiffness": cable_stiffness,
               "tip_rotary_inertia": tip_rotary_inertia, "orientation": orientation,
               "n_gauss": n_gauss, "physics": _physics.check(physics)}
    L = static.beam.length
    if s_nodes is None:
        if isinstance(n_elements, str):
            if n_elements != "auto":
                raise ValueError(f"n_elements must be an integer or 'auto', got {n_elements!r}")
            rtol = _v.real_scalar("frequency_rtol", frequency_rtol, low=1e-8, high=0.1)
            if isinstance(n_modes_checked, bool) or not isinstance(
                    n_modes_checked, (int, np.integer)) or not 1 <= n_modes_checked <= 100:
                raise ValueError(f"n_modes_checked must be an integer in 1..100, got "
                                 f"{n_modes_checked!r}")
            return _accuracy.auto_model(static, options, rtol, int(n_modes_checked),
                                        _build_on_static, MAX_ELEMENTS)
        _check_n_elements(n_elements)
        s = np.linspace(0.0, L, int(n_elements) + 1)
        model = _build_on_static(static, s, options)
        _warn_turning(model)
        return model
    s = _v.finite_array("s_nodes", s_nodes, ndim=1)
    if s.size < 2 or abs(s[0]) > 1e-12 * L or abs(s[-1] - L) > 1e-9 * L:
        raise ValueError(f"s_nodes must run from 0 to the beam length {L}, got {s_nodes!r}")
    s[0], s[-1] = 0.0, L
    model = _build_on_static(static, s, options)
    _warn_turning(model)
    return model


def _check_n_elements(n):
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"n_elements must be an integer or 'auto', got {type(n).__name__} "
                        f"{n!r}")
    if not 1 <= n <= MAX_ELEMENTS:
        raise ValueError(f"n_elements = {n} is out of range (allowed: 1..{MAX_ELEMENTS})")


#: Largest rotation of the static shape across one element [rad] accepted without a warning
#: on a fixed mesh.  The frequency error of straight elements on a wound rod grows as about
#: turn^2 / 7.5 (uniform rod wound 1, 1.5, 2 turns on 10 elements: 0.63, 0.94, 1.26 rad per
#: element, 5 %, 13 %, 24 % off; tests/test_fem.py); the paper's shapes reach 0.78 rad
#: (5 % on the 10th mode), so 0.85 rad flags everything worse than the paper's own mesh.
MAX_ELEMENT_TURN = 0.85


def _element_turn(model) -> float:
    """Largest angle between consecutive element chords [rad] (static shape per element)."""
    d = np.diff(model.node_coords, axis=0)
    d = d / np.linalg.norm(d, axis=1)[:, None]
    if d.shape[0] < 2:
        return 0.0
    c = np.clip(np.sum(d[1:] * d[:-1], axis=1), -1.0, 1.0)
    return float(np.max(np.arccos(c)))


def _warn_turning(model):
    turn = _element_turn(model)
    if turn > MAX_ELEMENT_TURN:
        warnings.warn(
            f"the static shape turns by {turn:.2f} rad across one element (> "
            f"MAX_ELEMENT_TURN = {MAX_ELEMENT_TURN} rad with {model.n_elements} elements): "
            "straight elements miss that curvature and the frequencies may be off by "
            "percent; use n_elements='auto' (error-controlled mesh) or more elements",
            InaccurateSolutionWarning, stacklevel=4)


def _build_on_static(static, s, options):
    """FE model on nodes at arc lengths ``s`` of ``static`` with the build ``options``."""
    beam = static.beam
    tip_mass, cable_stiffness = options["tip_mass"], options["cable_stiffness"]
    cable_ground = options["cable_ground"]
    ev = static.evaluate(s)
    X = np.zeros((s.size, 3))
    X[:, 0], X[:, 1] = ev.x, ev.y
    cable = static.cable
    mt = static.tip_mass if tip_mass is None else _v.nonnegative("tip_mass", tip_mass)
    if cable_stiffness is not None:
        # validated here too: without a cable the value is unused, but a bad one is still a bug
        cable_stiffness = _v.nonnegative("cable_stiffness", cable_stiffness)
    anchor = ground = None
    k = 0.0
    tension = 0.0
    is_anchor = False
    if isinstance(cable_ground, str) and cable_ground != "anchor":
        raise ValueError(f"cable_ground must be 'anchor', None or a point (x, y[, z]), got "
                         f"{cable_ground!r}")
    if cable is not None:
        anchor = np.array([cable.anchor[0], cable.anchor[1], 0.0])
        tension = cable.tension
        k = cable.stiffness if cable_stiffness is None else cable_stiffness
        if isinstance(cable_ground, str):
            ground, is_anchor = anchor, True
        elif cable_ground is not None:
            ground = cable_ground
    phys = options.get("physics") or {}
    return _physics.apply(build_fe_model_from_geometry(
        beam, X, s, clamp=not _physics.needs_free_root(phys),
        orientation=options["orientation"], tip_mass=mt,
        tip_rotary_inertia=options["tip_rotary_inertia"], cable_ground=ground,
        cable_stiffness=k, anchor=anchor, cable_tension=tension,
        internal_forces=_static_forces(static), prestress=options["prestress"],
        n_gauss=options["n_gauss"], _static=static, _ground_is_anchor=is_anchor,
        _options=dict(options)), phys, static)


# ---------------------------------------------------------------------------------- derivatives
_SCALAR_KEYS = ("E", "rho", "nu", "d_root", "d_tip", "tip_mass", "cable_stiffness",
                "cable_tension", "anchor_x", "anchor_y", "wall", "d_inner_root", "d_inner_tip")


@_threads.limited
def fe_matrix_derivatives(model: FEModel, d_node_coords=None, d_params: Mapping | None = None
                          ) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Exact directional derivative (dK, dM) of the model's matrices.

    Parameters
    ----------
    model : FEModel
    d_node_coords : array_like (n_nodes, 3), optional
        Derivative of the node coordinates [m per unit parameter] (e.g. from the
        elastica sensitivity ``(dx, dy, 0)`` at ``model.s_nodes``).
    d_params : mapping, optional
        Derivatives of scalar inputs, keys among ``"E", "rho", "nu", "d_root", "d_tip"``
        (linear taper only), ``"wall", "d_inner_root", "d_inner_tip"`` (tubes), ``"tip_mass",
        "cable_stiffness", "cable_tension", "anchor_x", "anchor_y"``, ``"tip_rotary_inertia"`` (3,),
        and for prestressed models ``"internal_forces"``: the derivative of the
        internal forces, either a callable ``s -> (dn (k, 3), dm (k, 3))`` or an
        object with ``evaluate(s)`` returning ``force_x, force_y, moment``
        (the elastica's ``sensitivity(p)``).

    Returns
    -------
    dK, dM : scipy.sparse.csr_matrix
        Over the free DOFs, same shape as ``model.K``.

    Notes
    -----
    Computed with the complex step ``Im f(x + i h dx) / h`` (h = 1e-30) through
    the assembly itself: exact to rounding since all operations are analytic.
    The arc lengths of the nodes are held fixed.

    Examples
    --------
    ``K`` is linear in Young's modulus and ``M`` does not depend on it, so
    ``dK/dE = K / E`` and ``dM/dE = 0``:

    >>> import numpy as np
    >>> from casbeam import TaperedBeam, build_fe_model_from_geometry, fe_matrix_derivatives
    >>> rod = TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0)
    >>> model = build_fe_model_from_geometry(rod, np.c_[np.linspace(0, 1, 6), np.zeros((6, 2))])
    >>> dK, dM = fe_matrix_derivatives(model, d_params={"E": 1.0})    # per Pa
    >>> bool(abs(dK - model.K / rod.E).max() <= 1e-12 * abs(model.K / rod.E).max())
    True
    >>> bool(abs(dM).max() == 0.0)
    True
    """
    if not isinstance(model, FEModel):
        raise TypeError(f"model must be an FEModel, got {type(model).__name__}")
    kv, mv = _derivative_values(model, d_node_coords, d_params)
    pat = _el.pattern(model.n_nodes, model._clamp)
    return _el.scatter(kv, pat, False)[0], _el.scatter(mv, pat, False)[0]


def _dense_derivatives(model: FEModel, d_node_coords=None, d_params: Mapping | None = None):
    """(dK, dM) as dense arrays for small models, CSR above ``DENSE_MAX_DOF`` (private)."""
    kv, mv = _derivative_values(model, d_node_coords, d_params)
    pat = _el.pattern(model.n_nodes, model._clamp)
    if pat.n <= _el.DENSE_MAX_DOF:
        return _el.dense_only(kv, pat), _el.dense_only(mv, pat)
    return _el.scatter(kv, pat, False)[0], _el.scatter(mv, pat, False)[0]


def _derivative_values(model: FEModel, d_node_coords, d_params):
    """Complex-step derivative of the scatter-order value vectors of K and M."""
    d_params = dict(d_params or {})
    unknown = set(d_params) - set(_SCALAR_KEYS) - {"internal_forces", "tip_rotary_inertia"}
    if unknown:
        raise ValueError(f"unknown d_params keys {sorted(unknown)}; allowed: "
                         f"{list(_SCALAR_KEYS) + ['tip_rotary_inertia', 'internal_forces']}")
    dX = np.zeros_like(model.node_coords) if d_node_coords is None else _v.finite_array(
        "d_node_coords", d_node_coords, shape=model.node_coords.shape)
    sc = {k: _v.real_scalar(f"d_params[{k!r}]", d_params.get(k, 0.0)) for k in _SCALAR_KEYS}
    beam = model.beam
    h = _CS_H
    j = 1j * h
    xi, _w = _el.gauss(model.n_gauss)
    s = model.s_nodes
    sg = s[:-1, None] + xi[None, :] * np.diff(s)[:, None]
    D_g = model._D_g if model._D_g is not None else np.asarray(
        beam.diameter(sg), dtype=float).reshape(sg.shape)
    if sc["d_root"] or sc["d_tip"]:
        if not beam.is_linear_taper:
            raise ValueError("d_root/d_tip derivatives need a linear-taper beam (no profile)")
        u = sg / beam.length
        D_g = D_g + j * (sc["d_root"] * (1 - u) + sc["d_tip"] * u)
    if sc["wall"] and not beam.is_tube:
        raise ValueError("a 'wall' derivative needs a hollow tube (TaperedBeam(wall=...))")
    wall = None if beam.wall is None else cs_wall(beam.wall, sc["wall"], j)
    Di_g = _el.inner_gauss(beam, sg, sc["d_inner_root"], sc["d_inner_tip"], j)
    d_anchor = np.array([sc["anchor_x"], sc["anchor_y"], 0.0])
    moved = bool(np.any(d_anchor))
    anchor = None if model.anchor is None else (model.anchor + j * d_anchor if moved
                                                 else model.anchor)
    ground = None
    if model.cable_ground is not None:
        ground = model.cable_ground + j * d_anchor if (model._ground_is_anchor and moved) \
            else model.cable_ground
    forces = model._gauss_forces
    if forces is not None:
        dfn = d_params.get("internal_forces")
        if dfn is not None:
            if hasattr(dfn, "evaluate"):
                dfn = _static_forces(dfn)
            if not callable(dfn):
                raise TypeError("d_params['internal_forces'] must be callable or have evaluate(s)")
            forces = forces + j * _eval_forces(dfn, sg)
    drot = d_params.get("tip_rotary_inertia", 0.0)
    drot = np.full(3, float(drot)) if np.ndim(drot) == 0 else _v.finite_array(
        "d_params['tip_rotary_inertia']", drot, shape=(3,))

    def cs(x, dx):
        # inputs without a derivative stay real: the same numbers (x + 0j multiplies exactly
        # like x) with real instead of complex arithmetic in the element core
        return x + j * dx if np.any(dx) else x

    p = _el.Params(cs(model.node_coords, dX), D_g, cs(beam.E, sc["E"]), cs(beam.rho, sc["rho"]),
                   cs(beam.nu, sc["nu"]), cs(model.tip_mass, sc["tip_mass"]),
                   cs(model.tip_rotary_inertia, drot),
                   cs(model.cable_stiffness, sc["cable_stiffness"]),
                   cs(model.cable_tension, sc["cable_tension"]), anchor, ground, forces, wall, Di_g)
    kv, mv = _el.values(p, model.orientation, model.n_gauss, model.prestress)
    return np.imag(kv) / h, np.imag(mv) / h


def cs_wall(t, dt, j):
    """Wall thickness with its complex-step direction (real when dt == 0)."""
    return t + j * dt if dt else t


def _refined(model, factor: int = 2):
    """``model`` rebuilt on its static solution with every element split in ``factor``
    (the finer mesh of the modal stage's Richardson error estimate)."""
    return _accuracy.refined(model, _build_on_static, factor)
