"""3D Euler-Bernoulli beam finite elements on the deformed (static) shape.

Second stage of the pipeline (paper, section "Finite Elements Model", eq. 16-25).
The static elastica gives the deformed centre line; the nodes of a coarse beam
mesh are placed *exactly* on it (``static.evaluate(s_nodes)``, z = 0) and every
element is a straight 12-DOF 3D beam between two nodes:

* axial bar and torsion bar with linear shape functions (eq. 19, 20),
* two bending planes with cubic Hermite shape functions (eq. 21),
* consistent mass including the torsional (polar) inertia ``rho J``,
* the taper integrated by Gauss quadrature of ``EA, EI, GJ, rho A, rho J``
  against the shape-function products (exact for the linear taper with the
  default 5 points: the mass integrand ``rho A H_i H_j`` is a polynomial of
  degree 8 in the element coordinate),
* the element frame (R, Q, O of the paper's Figure 3) from the node coordinates
  and an orientation vector, ``K_e = T^T k_e T`` (eq. 23-25).

The guy cable is an axial spring (truss element, eq. 16) between the tip and a
grounding point; the accelerometer is a tip point mass.  With
``prestress=True`` the geometric stiffness of the static internal forces and
the lateral stiffness ``T / L_c`` of the constant-tension cable are added, so
that ``K`` is the tangent stiffness of the geometrically exact (Simo-Reissner
with the Euler-Bernoulli constraint) problem about the static equilibrium.

Global DOFs are 6 per node in the global frame: ``ux, uy, uz`` [m] and the
(small) rotation vector components ``rx, ry, rz`` [rad].  The root node is
clamped by default (its 6 DOFs removed); matrices are over the free DOFs.

Derivatives of ``K`` and ``M`` (for frequency sensitivities) are obtained by
the complex-step method through the very same assembly code: every operation
is complex-analytic, so the derivative is exact to rounding (no subtractive
cancellation, unlike finite differences).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from . import _validate as _v
from .beam import TaperedBeam
from .errors import ConvergenceError

__all__ = [
    "DOF_COMPONENTS",
    "FEModel",
    "StaticNotConvergedError",
    "build_fe_model",
    "build_fe_model_from_geometry",
    "fe_matrix_derivatives",
]

#: Names of the 6 global DOFs of a node, in storage order.
DOF_COMPONENTS = ("ux", "uy", "uz", "rx", "ry", "rz")
_COMP_INDEX = {c: i for i, c in enumerate(DOF_COMPONENTS)}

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
@dataclass(frozen=True, eq=False)
class FEModel:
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
    _ground_is_anchor: bool = field(default=False, repr=False)
    _gauss_forces: np.ndarray | None = field(default=None, repr=False)
    _internal_forces: Callable | None = field(default=None, repr=False)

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
        return np.real(_frames(self.node_coords, self.orientation)[0])

    @property
    def mass_total(self) -> float:
        """Total mass of the rod plus the tip mass [kg] (including the clamped part's share)."""
        return float(self.beam.rho * _rod_volume(self) + self.tip_mass)


def _rod_volume(model: FEModel) -> float:
    # volume integrated on the mesh, for checks against r^T M r
    xi, w = np.polynomial.legendre.leggauss(model.n_gauss)
    xi, w = 0.5 * (xi + 1.0), 0.5 * w
    sa, sb = model.s_nodes[:-1], model.s_nodes[1:]
    sg = sa[:, None] + xi[None, :] * (sb - sa)[:, None]
    L = np.linalg.norm(np.diff(model.node_coords, axis=0), axis=1)
    A = np.pi * np.asarray(model.beam.diameter(sg)) ** 2 / 4.0
    return float(np.sum(w[None, :] * L[:, None] * A))


# ---------------------------------------------------------------------------------- element core
def _gauss(n: int):
    xi, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (xi + 1.0), 0.5 * w


def _frames(coords, orientation):
    """Element lengths and frames R (ne, 3, 3), columns e1 (axis), e2, e3; complex-safe."""
    d = coords[1:] - coords[:-1]
    L = np.sqrt(np.sum(d * d, axis=1))
    e1 = d / L[:, None]
    v = np.broadcast_to(orientation, e1.shape)
    e2 = np.cross(v, e1)
    n2 = np.sqrt(np.sum(e2 * e2, axis=1))
    with np.errstate(invalid="ignore", divide="ignore"):  # parallel case is reported by caller
        e2 = e2 / n2[:, None]
    e3 = np.cross(e1, e2)
    R = np.stack([e1, e2, e3], axis=2)
    return R, L, n2


def _shape_ops(L, xi):
    """Interpolation operators at Gauss points, each (ne, ng, 12) acting on local element DOFs.

    Local DOF order per node: u1 (axial), u2, u3, th1 (torsion), th2, th3; bending in
    the 1-2 plane uses (u2, th3), in the 1-3 plane (u3, th2) with th2 = -du3/dx.
    """
    ne, ng = L.shape[0], xi.shape[0]
    Lg = L[:, None] * np.ones((1, ng))
    x = np.ones_like(Lg) * xi[None, :]
    H1, H2, H3, H4 = 1 - 3 * x**2 + 2 * x**3, Lg * (x - 2 * x**2 + x**3), 3 * x**2 - 2 * x**3, \
        Lg * (-(x**2) + x**3)
    d1, d2, d3, d4 = (-6 * x + 6 * x**2) / Lg, 1 - 4 * x + 3 * x**2, (6 * x - 6 * x**2) / Lg, \
        -2 * x + 3 * x**2
    c1, c2 = (-6 + 12 * x) / Lg**2, (-4 + 6 * x) / Lg
    c3, c4 = (6 - 12 * x) / Lg**2, (-2 + 6 * x) / Lg
    dt = np.result_type(L, float)

    def op(entries):
        o = np.zeros((ne, ng, 12), dtype=dt)
        for k, val in entries:
            o[:, :, k] = val
        return o

    one = np.ones_like(Lg)
    return {
        "u1": op([(0, 1 - x), (6, x)]),
        "du1": op([(0, -one / Lg), (6, one / Lg)]),
        "t1": op([(3, 1 - x), (9, x)]),
        "dt1": op([(3, -one / Lg), (9, one / Lg)]),
        "u2": op([(1, H1), (5, H2), (7, H3), (11, H4)]),
        "du2": op([(1, d1), (5, d2), (7, d3), (11, d4)]),
        "ddu2": op([(1, c1), (5, c2), (7, c3), (11, c4)]),
        "u3": op([(2, H1), (4, -H2), (8, H3), (10, -H4)]),
        "du3": op([(2, d1), (4, -d2), (8, d3), (10, -d4)]),
        "ddu3": op([(2, c1), (4, -c2), (8, c3), (10, -c4)]),
    }


def _quad_form(ops, names, coef, wL):
    """sum_g wL * sum_r coef_r B_r^T B_r for diagonal constitutive coefficients."""
    B = np.stack([ops[n] for n in names], axis=2)          # (ne, ng, r, 12)
    CB = B * (coef * wL[:, :, None])[..., None]
    return np.einsum("egri,egrj->eij", CB, B)


def _geometric_local(ops, fl, wL):
    """Local geometric stiffness from the local stress resultants at Gauss points.

    ``fl`` (ne, ng, 6) = (N, V2, V3, Mt, M2, M3) in the element frame.  The
    quadratic form is twice the stress-weighted second-order strains of the
    Simo-Reissner beam with th3 = u2', th2 = -u3' (derivation in docs/fem.md):
    N (u2'^2 + u3'^2) - 2 V2 u1' u2' - 2 V3 u1' u3' + V2 th1 u3' - V3 th1 u2'
    - Mt (u2' u3'' - u3' u2'') - M2 (u2' th1' - th1 u2'') - M3 (u3' th1' - th1 u3'').
    """
    B = np.stack([ops[n] for n in ("du1", "du2", "du3", "t1", "ddu2", "ddu3", "dt1")], axis=2)
    N, V2, V3, Mt, M2, M3 = (fl[..., k] for k in range(6))
    S = np.zeros(fl.shape[:2] + (7, 7), dtype=fl.dtype)

    def put(i, j, val):
        S[..., i, j] += val / 2.0
        S[..., j, i] += val / 2.0

    put(1, 1, N)
    put(2, 2, N)
    put(0, 1, -2 * V2)
    put(0, 2, -2 * V3)
    put(3, 2, V2)
    put(3, 1, -V3)
    put(1, 5, -Mt)
    put(2, 4, Mt)
    put(1, 6, -M2)
    put(3, 4, M2)
    put(2, 6, -M3)
    put(3, 5, M3)
    SB = np.einsum("egrs,egsj->egrj", S * wL[:, :, None, None], B)
    return np.einsum("egri,egrj->eij", B, SB)


def _to_global(k_loc, R):
    """K_e = T^T k_e T with T = blockdiag(R^T, R^T, R^T, R^T) (eq. 24, 25), batched matmuls."""
    ne = k_loc.shape[0]
    Tt = np.zeros((ne, 12, 12), dtype=np.result_type(k_loc, R))
    for b in range(4):
        Tt[:, 3 * b:3 * b + 3, 3 * b:3 * b + 3] = R
    return Tt @ k_loc @ np.swapaxes(Tt, 1, 2)


@dataclass(frozen=True)
class _Params:
    """Everything the assembly depends on (may be complex for the complex step)."""

    coords: np.ndarray          # (n_nodes, 3)
    D_g: np.ndarray             # (ne, ng) diameters at Gauss points
    E: Any
    rho: Any
    nu: Any
    tip_mass: Any
    tip_rot: np.ndarray         # (3,)
    k_cable: Any
    tension: Any
    anchor: np.ndarray | None   # (3,)
    ground: np.ndarray | None   # (3,)
    forces_g: np.ndarray | None  # (ne, ng, 6) global n (3) and m (3)


def _element_values(p: _Params, orientation, xi, w, prestress: bool):
    coords = p.coords
    R, L, _ = _frames(coords, orientation)
    ops = _shape_ops(L, xi)
    wL = w[None, :] * L[:, None]
    D = p.D_g
    A = np.pi * D**2 / 4.0
    I2 = np.pi * D**4 / 64.0
    J = np.pi * D**4 / 32.0
    G = p.E / (2.0 * (1.0 + p.nu))
    ck = np.stack([p.E * A, G * J, p.E * I2, p.E * I2], axis=2)
    k_loc = _quad_form(ops, ("du1", "dt1", "ddu2", "ddu3"), ck, wL)
    cm = np.stack([p.rho * A, p.rho * A, p.rho * A, p.rho * J], axis=2)
    m_loc = _quad_form(ops, ("u1", "u2", "u3", "t1"), cm, wL)
    if prestress and p.forces_g is not None:
        f = p.forces_g
        nl = np.einsum("eip,egi->egp", R, f[..., :3])
        ml = np.einsum("eip,egi->egp", R, f[..., 3:])
        k_loc = k_loc + _geometric_local(ops, np.concatenate([nl, ml], axis=2), wL)
    return _to_global(k_loc, R), _to_global(m_loc, R)


def _tip_values(p: _Params, prestress: bool):
    """3x3 tip translational stiffness (cable spring and cable prestress) and mass."""
    tip = p.coords[-1]
    Kt = np.zeros((3, 3), dtype=np.result_type(tip, p.k_cable, p.tension, float))
    if p.ground is not None:
        d = p.ground - tip
        e = d / np.sqrt(np.sum(d * d))
        Kt = Kt + p.k_cable * np.outer(e, e)
    if prestress and p.anchor is not None:
        d = p.anchor - tip
        Lc = np.sqrt(np.sum(d * d))
        e = d / Lc
        # constant-magnitude force T e towards a fixed point: dF/dx = -(T/Lc)(I - e e^T)
        Kt = Kt + (p.tension / Lc) * (np.eye(3) - np.outer(e, e))
    return Kt


@dataclass(frozen=True)
class _Pattern:
    rows: np.ndarray
    cols: np.ndarray
    keep: np.ndarray
    n: int


def _pattern(dof_map, tip_node):
    ne = dof_map.shape[0] - 1
    gd = np.concatenate([dof_map[:-1], dof_map[1:]], axis=1)  # (ne, 12)
    r = np.repeat(gd[:, :, None], 12, axis=2).ravel()
    c = np.repeat(gd[:, None, :], 12, axis=1).ravel()
    td = dof_map[tip_node, :3]
    rt = np.repeat(td[:, None], 3, axis=1).ravel()
    ct = np.repeat(td[None, :], 3, axis=0).ravel()
    rd = dof_map[tip_node]
    rows = np.concatenate([r, rt, rd])
    cols = np.concatenate([c, ct, rd])
    keep = (rows >= 0) & (cols >= 0)
    n = int(dof_map.max()) + 1
    del ne
    return _Pattern(rows[keep], cols[keep], keep, n)


def _values(p: _Params, orientation, xi, w, prestress):
    ke, me = _element_values(p, orientation, xi, w, prestress)
    kt = _tip_values(p, prestress)
    dt = np.result_type(ke, kt)
    zero3 = np.zeros(3, dtype=dt)
    mdiag = np.concatenate([np.ones(3) * p.tip_mass, p.tip_rot]).astype(np.result_type(me, float))
    kv = np.concatenate([ke.ravel(), kt.ravel(), np.zeros(6, dtype=dt)])
    mv = np.concatenate([me.ravel(), np.zeros(9, dtype=me.dtype), mdiag])
    del zero3
    return kv, mv


def _to_csr(vals, pat: _Pattern):
    v = vals[pat.keep]
    mat = sp.coo_matrix((v, (pat.rows, pat.cols)), shape=(pat.n, pat.n)).tocsr()
    mat.sum_duplicates()
    return mat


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
    X = _v.finite_array("node_coords", node_coords, shape=(None, 3))
    n_nodes = X.shape[0]
    if n_nodes < 2:
        raise ValueError(f"node_coords must hold at least 2 nodes (1 element), got {n_nodes}")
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
    if isinstance(n_gauss, bool) or not isinstance(n_gauss, (int, np.integer)) or n_gauss < 1:
        raise ValueError(f"n_gauss must be an integer >= 1, got {n_gauss!r}")
    _, _, n2 = _frames(X, orient)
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

    xi, w = _gauss(int(n_gauss))
    sg = s[:-1, None] + xi[None, :] * np.diff(s)[:, None]
    D_g = np.asarray(beam.diameter(sg), dtype=float).reshape(sg.shape)
    forces_g = None
    if internal_forces is not None:
        forces_g = _eval_forces(internal_forces, sg)

    dof_map = np.arange(6 * n_nodes).reshape(n_nodes, 6)
    if clamp:
        dof_map = dof_map - 6
        dof_map[0] = -1
    p = _Params(X, D_g, beam.E, beam.rho, beam.nu, tip_mass, rot, k_cable, tension, anc, ground,
                forces_g)
    pat = _pattern(dof_map, n_nodes - 1)
    kv, mv = _values(p, orient, xi, w, bool(prestress))
    K = _to_csr(kv, pat)
    M = _to_csr(mv, pat)

    def unit(pt):
        return None if pt is None else (pt - X[-1]) / np.linalg.norm(pt - X[-1])
    for arr in (X, s, orient, rot, dof_map):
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
        _internal_forces=internal_forces,
    )


def _eval_forces(fn, sg):
    n, m = fn(sg.ravel())
    n = np.asarray(n, dtype=float).reshape(sg.size, 3)
    m = np.asarray(m, dtype=float).reshape(sg.size, 3)
    if not (np.all(np.isfinite(n)) and np.all(np.isfinite(m))):
        raise ValueError("internal_forces returned non-finite values")
    return np.concatenate([n, m], axis=1).reshape(sg.shape + (6,))


def _static_forces(static):
    def fn(s):
        ev = static.evaluate(np.asarray(s, dtype=float))
        z = np.zeros(np.shape(ev.force_x))
        n = np.stack([np.asarray(ev.force_x, float), np.asarray(ev.force_y, float), z], axis=-1)
        m = np.stack([z, z, np.asarray(ev.moment, float)], axis=-1)
        return n, m
    return fn


def build_fe_model(
    static,
    *,
    n_elements: int = 10,
    tip_mass: float | None = None,
    prestress: bool = False,
    cable_ground="anchor",
    cable_stiffness: float | None = None,
    tip_rotary_inertia=0.0,
    s_nodes=None,
    orientation=(0.0, 0.0, 1.0),
    n_gauss: int = 5,
) -> FEModel:
    """FE model of the rod meshed on its static deformed shape (paper, eq. 16-25).

    Parameters
    ----------
    static : ElasticaSolution
        Converged static solution (:func:`casbeam.solve_elastica`); its beam,
        cable and tip mass are the defaults.
    n_elements : int
        Number of elements, uniform in arc length (paper: 10); ignored if ``s_nodes`` is given.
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
        Gauss points per element.

    Returns
    -------
    FEModel

    Raises
    ------
    StaticNotConvergedError
        If ``static.converged`` is False.

    Examples
    --------
    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, tip_mass=0.015)
    >>> model = casbeam.build_fe_model(sol, n_elements=10)
    >>> model.n_dof                    # 10 elements x 6 DOFs, root clamped
    60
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
    beam = static.beam
    L = beam.length
    if s_nodes is None:
        if isinstance(n_elements, bool) or not isinstance(n_elements, (int, np.integer)):
            raise TypeError(f"n_elements must be an integer, got {type(n_elements).__name__}")
        if n_elements < 1:
            raise ValueError(f"n_elements = {n_elements} is out of range (allowed: >= 1)")
        s = np.linspace(0.0, L, int(n_elements) + 1)
    else:
        s = _v.finite_array("s_nodes", s_nodes, ndim=1)
        if s.size < 2 or abs(s[0]) > 1e-12 * L or abs(s[-1] - L) > 1e-9 * L:
            raise ValueError(f"s_nodes must run from 0 to the beam length {L}, got {s_nodes!r}")
        s[0], s[-1] = 0.0, L
    ev = static.evaluate(s)
    X = np.c_[np.asarray(ev.x, float), np.asarray(ev.y, float), np.zeros(s.size)]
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
    return build_fe_model_from_geometry(
        beam, X, s, clamp=True, orientation=orientation, tip_mass=mt,
        tip_rotary_inertia=tip_rotary_inertia, cable_ground=ground, cable_stiffness=k,
        anchor=anchor, cable_tension=tension, internal_forces=_static_forces(static),
        prestress=prestress, n_gauss=n_gauss, _static=static, _ground_is_anchor=is_anchor)


# ---------------------------------------------------------------------------------- derivatives
_SCALAR_KEYS = ("E", "rho", "nu", "d_root", "d_tip", "tip_mass", "cable_stiffness",
                "cable_tension", "anchor_x", "anchor_y")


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
        Derivatives of scalar inputs, keys among ``"E", "rho", "nu", "d_root",
        "d_tip"`` (linear taper only), ``"tip_mass", "cable_stiffness",
        "cable_tension", "anchor_x", "anchor_y"``, ``"tip_rotary_inertia"`` (3,),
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
    xi, w = _gauss(model.n_gauss)
    s = model.s_nodes
    sg = s[:-1, None] + xi[None, :] * np.diff(s)[:, None]
    D_g = np.asarray(beam.diameter(sg), dtype=float).reshape(sg.shape).astype(complex)
    if sc["d_root"] or sc["d_tip"]:
        if not beam.is_linear_taper:
            raise ValueError("d_root/d_tip derivatives need a linear-taper beam (no profile)")
        u = sg / beam.length
        D_g = D_g + j * (sc["d_root"] * (1 - u) + sc["d_tip"] * u)
    d_anchor = np.array([sc["anchor_x"], sc["anchor_y"], 0.0])
    anchor = None if model.anchor is None else model.anchor + j * d_anchor
    ground = None
    if model.cable_ground is not None:
        ground = model.cable_ground + (j * d_anchor if model._ground_is_anchor else 0.0)
    forces = model._gauss_forces
    if forces is not None:
        forces = forces.astype(complex)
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
    p = _Params(model.node_coords + j * dX, D_g, beam.E + j * sc["E"], beam.rho + j * sc["rho"],
                beam.nu + j * sc["nu"], model.tip_mass + j * sc["tip_mass"],
                model.tip_rotary_inertia + j * drot,
                model.cable_stiffness + j * sc["cable_stiffness"],
                model.cable_tension + j * sc["cable_tension"], anchor, ground, forces)
    pat = _pattern(model.dof_map, model.tip_node)
    kv, mv = _values(p, model.orientation.astype(complex), xi, w, model.prestress)
    return _to_csr(np.imag(kv) / h, pat), _to_csr(np.imag(mv) / h, pat)
