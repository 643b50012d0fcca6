"""Element core of the FE stage: shape functions, element matrices, frames, scatter (private).

Every function here is complex-analytic in its inputs (node coordinates, section, material,
internal forces), so :func:`casbeam.fem.fe_matrix_derivatives` differentiates the assembly
by the complex step through the very same code.

Speed (issue 13): the local stiffness and mass matrices are ``(C @ P) * L**E``: ``C`` holds
the Gauss-weighted constitutive coefficients of every element, ``P`` the shape-function
outer products of a *unit-length* element at the Gauss points (cached per Gauss rule) and
``E`` the power of the element length each entry scales with.  The four stiffness terms
(axial, torsion, two bending planes) and the four mass terms act on disjoint local DOFs, so
one matrix product and one power table give all of them.  The scatter into the global
matrices goes through a cached index map (``np.bincount``), straight into CSR order and,
for small models, into a dense array (no COO sort, no sparse-to-dense conversion later).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..beam import annulus_d2, annulus_d4, tube_d4

#: Up to this many free DOFs the assembly also returns dense matrices (the modal stage's
#: dense ``eigh`` path and the sensitivities use them directly).
DENSE_MAX_DOF = 240


@functools.lru_cache(maxsize=16)
def gauss(n: int):
    """Gauss-Legendre rule on [0, 1]: points and weights (read-only)."""
    xi, w = np.polynomial.legendre.leggauss(n)
    xi, w = 0.5 * (xi + 1.0), 0.5 * w
    xi.setflags(write=False)
    w.setflags(write=False)
    return xi, w


def _cross(a, b):
    # componentwise (np.cross costs ~20 us of axis handling per call on these small arrays)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def frames(coords, orientation):
    """Element lengths and frames R (ne, 3, 3), columns e1 (axis), e2, e3; complex-safe."""
    d = coords[1:] - coords[:-1]
    L = np.sqrt(np.sum(d * d, axis=1))
    e1 = d / L[:, None]
    e2 = _cross(np.broadcast_to(orientation, e1.shape), e1)
    n2 = np.sqrt(np.sum(e2 * e2, axis=1))
    with np.errstate(invalid="ignore", divide="ignore"):  # parallel case is reported by caller
        e2 = e2 / n2[:, None]
    e3 = _cross(e1, e2)
    R = np.stack([e1, e2, e3], axis=2)
    return R, L, n2


def _unit_rows(x):
    """Shape-function rows of a unit element at points x: name -> ((ng, 12), exponents (12,)).

    Local DOF order per node: u1 (axial), u2, u3, th1 (torsion), th2, th3; bending in the 1-2
    plane uses (u2, th3), in the 1-3 plane (u3, th2) with th2 = -du3/dx.  The value on an
    element of length L is the unit row times ``L**exponent`` entrywise.
    """
    ng = x.size
    H1, H2, H3, H4 = 1 - 3 * x**2 + 2 * x**3, x - 2 * x**2 + x**3, 3 * x**2 - 2 * x**3, \
        -(x**2) + x**3
    c1, c2, c3, c4 = -6 + 12 * x, -4 + 6 * x, 6 - 12 * x, -2 + 6 * x
    one = np.ones(ng)

    def row(entries):
        o = np.zeros((ng, 12))
        ex = np.zeros(12)
        for k, val, e in entries:
            o[:, k] = val
            ex[k] = e
        return o, ex

    return {
        "u1": row([(0, 1 - x, 0), (6, x, 0)]),
        "du1": row([(0, -one, -1), (6, one, -1)]),
        "t1": row([(3, 1 - x, 0), (9, x, 0)]),
        "dt1": row([(3, -one, -1), (9, one, -1)]),
        "u2": row([(1, H1, 0), (5, H2, 1), (7, H3, 0), (11, H4, 1)]),
        "ddu2": row([(1, c1, -2), (5, c2, -1), (7, c3, -2), (11, c4, -1)]),
        "u3": row([(2, H1, 0), (4, -H2, 1), (8, H3, 0), (10, -H4, 1)]),
        "ddu3": row([(2, c1, -2), (4, -c2, -1), (8, c3, -2), (10, -c4, -1)]),
    }


@functools.lru_cache(maxsize=16)
def _tables(n_gauss: int):
    """Stacked unit outer products and length exponents of the stiffness and mass forms."""
    xi, _ = gauss(n_gauss)
    rows = _unit_rows(xi)
    out = []
    for names in (("du1", "dt1", "ddu2", "ddu3"), ("u1", "u2", "u3", "t1")):
        P = np.concatenate([np.einsum("gi,gj->gij", rows[n][0], rows[n][0]).reshape(-1, 144)
                            for n in names])                      # (4 ng, 144)
        ex = np.zeros(144)
        for n in names:
            b, e = rows[n]
            sup = np.any(b != 0, axis=0)
            m = np.outer(sup, sup).ravel()
            ex[m] = (e[:, None] + e[None, :]).ravel()[m]
        ex = ex + 1.0                                              # the Jacobian L of dx
        P.setflags(write=False)
        out.append((P, ex.astype(int)))
    return tuple(out)


def shape_ops(L, xi):
    """Interpolation operators at Gauss points, each (ne, ng, 12) (geometric stiffness only)."""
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
    del H1, H2, H3, H4
    return {
        "du1": op([(0, -one / Lg), (6, one / Lg)]),
        "t1": op([(3, 1 - x), (9, x)]),
        "dt1": op([(3, -one / Lg), (9, one / Lg)]),
        "du2": op([(1, d1), (5, d2), (7, d3), (11, d4)]),
        "ddu2": op([(1, c1), (5, c2), (7, c3), (11, c4)]),
        "du3": op([(2, d1), (4, -d2), (8, d3), (10, -d4)]),
        "ddu3": op([(2, c1), (4, -c2), (8, c3), (10, -c4)]),
    }


def geometric_local(ops, fl, wL):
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


def to_global(k_loc, R):
    """K_e = T^T k_e T with T = blockdiag(R^T, R^T, R^T, R^T) (eq. 24, 25), batched matmuls."""
    ne = k_loc.shape[0]
    Tt = np.zeros((ne, 12, 12), dtype=np.result_type(k_loc, R))
    for b in range(4):
        Tt[:, 3 * b:3 * b + 3, 3 * b:3 * b + 3] = R
    return Tt @ k_loc @ np.swapaxes(Tt, 1, 2)


@dataclass(frozen=True)
class Params:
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
    wall: Any = None            # tube wall thickness [m] (None: solid)
    Di_g: Any = None            # (ne, ng) inner diameters at Gauss points (bore profiles)


def inner_gauss(beam, sg, d_inner_root=0.0, d_inner_tip=0.0, j=0.0):
    """Inner diameters [m] at the Gauss points ``sg`` of a beam whose bore is an inner
    diameter profile, with the complex-step direction ``j (d_inner_root (1 - u) +
    d_inner_tip u)`` of its linear taper; None for solid rods and constant walls.

    Examples
    --------
    >>> import numpy as np
    >>> from casbeam import TaperedBeam
    >>> tube = TaperedBeam(1.0, 0.02, 0.01, 70e9, 2700.0, d_inner_root=0.01, d_inner_tip=0.0)
    >>> inner_gauss(tube, np.array([[0.5]])).tolist()
    [[0.005]]
    """
    if d_inner_root or d_inner_tip:
        if beam._hollow != "inner":
            raise ValueError("d_inner_root/d_inner_tip derivatives need a hollow tube with a "
                             "linearly tapered bore (TaperedBeam(d_inner_root=..., "
                             "d_inner_tip=...))")
    if beam._hollow not in ("inner", "inner-table"):
        return None
    Di = np.asarray(beam.inner_diameter(sg), dtype=float).reshape(np.shape(sg))
    if d_inner_root or d_inner_tip:
        u = sg / beam.length
        Di = Di + j * (d_inner_root * (1 - u) + d_inner_tip * u)
    return Di


def element_values(p: Params, orientation, n_gauss: int, prestress: bool, fr=None):
    """Global element stiffness and mass matrices, each (ne, 12, 12).

    ``fr``: the ``frames(p.coords, orientation)`` already computed by the caller, if any.
    """
    R, L, _ = frames(p.coords, orientation) if fr is None else fr
    (PK, exK), (PM, exM) = _tables(n_gauss)
    _, w = gauss(n_gauss)
    ne = L.shape[0]
    if p.Di_g is not None:    # annulus of a bore profile; J = 2 I as for the solid
        A = (np.pi / 4.0) * annulus_d2(p.D_g, p.Di_g) * w
        I2 = (np.pi / 64.0) * annulus_d4(p.D_g, p.Di_g) * w
    elif p.wall is None:
        D2 = p.D_g * p.D_g
        A = (np.pi / 4.0) * D2 * w
        I2 = (np.pi / 64.0) * D2 * D2 * w
    else:   # annulus, exact (thin walls without cancellation); J = 2 I as for the solid
        A = (np.pi * p.wall) * (p.D_g - p.wall) * w
        I2 = (np.pi / 64.0) * tube_d4(p.D_g, p.wall) * w
    G = p.E / (2.0 * (1.0 + p.nu))
    EI = p.E * I2
    ck = np.concatenate([p.E * A, (2.0 * G) * I2, EI, EI], axis=1)      # J = 2 I
    rA = p.rho * A
    cm = np.concatenate([rA, rA, rA, (2.0 * p.rho) * I2], axis=1)
    pw = np.stack([1.0 / L**3, 1.0 / L**2, 1.0 / L, np.ones_like(L), L, L * L, L**3])
    k_loc = ((ck @ PK) * pw[exK + 3].T).reshape(ne, 12, 12)
    m_loc = ((cm @ PM) * pw[exM + 3].T).reshape(ne, 12, 12)
    if prestress and p.forces_g is not None:
        xi, _ = gauss(n_gauss)
        f = p.forces_g
        nl = np.einsum("eip,egi->egp", R, f[..., :3])
        ml = np.einsum("eip,egi->egp", R, f[..., 3:])
        wL = w[None, :] * L[:, None]
        k_loc = k_loc + geometric_local(shape_ops(L, xi), np.concatenate([nl, ml], axis=2), wL)
    both = to_global(np.concatenate([k_loc, m_loc]), np.concatenate([R, R]))
    return both[:ne], both[ne:]


def tip_values(p: Params, prestress: bool):
    """3x3 tip translational stiffness (cable spring and cable prestress)."""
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


def values(p: Params, orientation, n_gauss, prestress, fr=None):
    """Flat value vectors (elements, tip 3x3, tip diagonal) of K and M, scatter order."""
    ke, me = element_values(p, orientation, n_gauss, prestress, fr)
    kt = tip_values(p, prestress)
    dt = np.result_type(ke, kt)
    mdiag = np.concatenate([np.ones(3) * p.tip_mass, p.tip_rot]).astype(
        np.result_type(me, p.tip_mass, p.tip_rot, float))
    kv = np.concatenate([ke.ravel(), kt.ravel(), np.zeros(6, dtype=dt)])
    mv = np.concatenate([me.ravel(), np.zeros(9, dtype=me.dtype), mdiag])
    return kv, mv


@dataclass(frozen=True, eq=False)
class Pattern:
    """Cached scatter map from the value vectors of :func:`values` to CSR (and dense) order."""

    keep: np.ndarray      # (n_values,) bool: value lands on two free DOFs
    pos: np.ndarray       # (n_kept,) CSR data position of each kept value
    indices: np.ndarray
    indptr: np.ndarray
    flat: np.ndarray      # (nnz,) row-major flat index of each CSR entry
    n: int


@functools.lru_cache(maxsize=32)
def pattern(n_nodes: int, clamp: bool) -> Pattern:
    """Scatter map of a chain of ``n_nodes`` nodes, 6 DOFs each, root optionally clamped."""
    dof_map = np.arange(6 * n_nodes).reshape(n_nodes, 6)
    if clamp:
        dof_map = dof_map - 6
        dof_map[0] = -1
    tip = n_nodes - 1
    gd = np.concatenate([dof_map[:-1], dof_map[1:]], axis=1)  # (ne, 12)
    r = np.repeat(gd[:, :, None], 12, axis=2).ravel()
    c = np.repeat(gd[:, None, :], 12, axis=1).ravel()
    td = dof_map[tip, :3]
    rt = np.repeat(td[:, None], 3, axis=1).ravel()
    ct = np.repeat(td[None, :], 3, axis=0).ravel()
    rd = dof_map[tip]
    rows = np.concatenate([r, rt, rd])
    cols = np.concatenate([c, ct, rd])
    keep = (rows >= 0) & (cols >= 0)
    n = int(dof_map.max()) + 1
    flat_all = rows[keep].astype(np.int64) * n + cols[keep]
    flat, pos = np.unique(flat_all, return_inverse=True)       # row-major = CSR order
    indices = (flat % n).astype(np.int32)
    counts = np.bincount(flat // n, minlength=n)
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
    for a in (keep, pos, indices, indptr, flat):
        a.setflags(write=False)
    return Pattern(keep, pos, indices, indptr, flat, n)


def scatter(vals, pat: Pattern, dense: bool):
    """(CSR matrix, dense array or None) of real values ``vals`` in the order of :func:`values`."""
    data = np.bincount(pat.pos, weights=vals[pat.keep], minlength=pat.flat.size)
    mat = sp.csr_matrix((data, pat.indices, pat.indptr), shape=(pat.n, pat.n))
    if not dense:
        return mat, None
    full = np.zeros(pat.n * pat.n)
    full[pat.flat] = data
    return mat, full.reshape(pat.n, pat.n)


def dense_only(vals, pat: Pattern):
    """Dense array of real values ``vals`` (no CSR object: the sensitivities' inner loop)."""
    data = np.bincount(pat.pos, weights=vals[pat.keep], minlength=pat.flat.size)
    full = np.zeros(pat.n * pat.n)
    full[pat.flat] = data
    return full.reshape(pat.n, pat.n)
