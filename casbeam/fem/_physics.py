"""Optional boundary physics of the FE model: a compliant clamp and an extended tip body.

``build_fe_model(static, physics={...})`` adds, each with its own physical parameter:

* ``root_rotational_stiffness`` [N m/rad] and ``root_translational_stiffness`` [N/m]: the
  clamp as springs from the root node to the ground, scalar (the same about / along X, Y,
  Z) or (3,) per global axis; ``inf`` (or None) = rigid.  With either given, the root node's
  six DOFs are free (``clamp=False`` layout) and rigid directions get a penalty spring of
  :data:`RIGID_FACTOR` times the root's own diagonal stiffness (relative effect ~1e-6).
* ``tip_body_drop`` [m] and ``tip_body_inertia`` [kg m^2]: the tip mass as a rigid body whose
  centre of mass hangs ``drop`` below the tip node (global -Y, so its weight adds no static
  moment), with rotary inertia about its centre of mass (scalar or (3,) about X, Y, Z).  Its
  mass is the model's dynamic tip mass; the inertia coupling is exact for small rotations
  (``u_cg = u + th x r``), and the weight of the hanging body (the static tip mass times
  gravity) adds the pendulum load stiffness ``m g drop`` on the tip rotations about X and Z.
* ``sensor_cable_stiffness`` [N/m]: the accelerometer's signal cable as a spring from the tip
  translations to the ground, scalar (isotropic) or (3,) along X, Y, Z (0 / None = none).
  The sensor's own mass is the tip mass (``tip_mass`` / the calibrated dynamic tip mass); a
  lumped share of the cable's mass on the tip is the same term, so it has no option of its own.
* ``rod_shear_coefficient`` [-]: Timoshenko beam (shear deformation and rotary inertia of the
  rod's sections) with shear coefficient ``kappa`` (solid circle ``6 (1 + nu) / (7 + 6 nu)``,
  :func:`circular_shear_coefficient`); ``inf`` = rotary inertia only (Rayleigh beam).  Added to
  the Euler-Bernoulli elements as the difference between the two-node Timoshenko element with
  interdependent interpolation (Friedman & Kosmatka 1993, shear parameter
  ``phi = 12 EI / (kappa G A L^2)``) and the Hermite element, on both bending planes, with the
  element-mean section (the taper's effect on this ~1e-4 correction is of second order).  The
  derivatives of E, rho and the diameters (computed by the assembly) omit the correction's
  own dependence on them (a relative 1e-4 of those Jacobian columns).
* ``hanging_weight_ratio`` [-]: the hanging weight that makes the cable tension, over its
  pulley, as a dynamic boundary condition: one extra DOF ``q`` (the weight's displacement
  along the cable spring's axis ``n``, appended after the rod's DOFs) of mass
  ``m = ratio T / g`` (``T`` the static tension; ``ratio = 1`` is the weight alone, a pulley
  of rotary inertia ``J`` and radius ``r`` adds ``J / r^2``: plausible 1..1.5).  The cable
  spring ``k`` then connects the tip to the weight instead of the ground: energy
  ``k (n . u_tip - q)^2 / 2``; the weight's gravity is a constant force (no stiffness).  The
  grounded spring of the standard model is the limit ``m -> inf``.  The extra DOF is
  in-plane (the cable line lies in the plane of the rod), see :func:`extra_dofs`.
* ``cable_mass_per_length`` [kg/m]: the cable's own mass and transverse dynamics, a taut
  string of :data:`casbeam.fem._string.STRING_SEGMENTS` segments between tip and anchor
  (two transverse DOFs per interior node, appended after the rod's), replacing the massless
  cable's lateral ``T / L_c``, plus the cable's axial mass ``mu L_c / 3`` on the tip
  (:mod:`casbeam.fem._string`; plausible for the paper's nylon cable 1e-4 .. 1e-3 kg/m).
  Needs ``prestress=True``; void without a cable; not combined with the hanging weight.

Every term is constant in the other parameters except the body's mass coupling (linear in
the dynamic tip mass); :func:`derivative` gives the exact (dK, dM) of each physics
parameter and of the dynamic tip mass, so frequency sensitivities stay exact.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np
import scipy.sparse as sp

from . import _string

__all__ = ["PHYSICS_OPTIONS", "RIGID_FACTOR", "STANDARD_GRAVITY", "apply", "check",
           "circular_shear_coefficient", "coupling_derivative", "derivative", "extra_dofs",
           "hanging_mass",
           "needs_free_root", "weight_coupling_derivative"]

#: Names accepted in ``build_fe_model(physics=...)``.
PHYSICS_OPTIONS = ("root_rotational_stiffness", "root_translational_stiffness",
                   "tip_body_drop", "tip_body_inertia", "sensor_cable_stiffness",
                   "rod_shear_coefficient", "hanging_weight_ratio", _string.OPTION)
#: Penalty of a rigid root direction, relative to the root node's diagonal stiffness of the
#: unclamped assembly (frequencies within ~1e-6 of the clamped model, tests/test_physics.py).
RIGID_FACTOR = 1e6
_ROOT = ("root_translational_stiffness", "root_rotational_stiffness")
#: Gravity [m/s^2] for the hanging weight's mass ``T / g`` on a model without a static solution.
STANDARD_GRAVITY = 9.80665


def _vec3(name, value):
    if value is None:
        return np.full(3, np.inf)
    v = np.asarray(value, dtype=float)
    v = np.full(3, float(v)) if v.ndim == 0 else v.ravel()
    if v.shape != (3,) or np.any(np.isnan(v)) or np.any(v < 0):
        raise ValueError(f"physics[{name!r}] must be a nonnegative scalar or 3 values "
                         f"(inf = rigid), got {value!r}")
    return v


def check(physics) -> dict:
    """Validated copy of a ``physics`` mapping ({} for None)."""
    if physics is None:
        return {}
    if not isinstance(physics, Mapping):
        raise TypeError(f"physics must be a mapping of {PHYSICS_OPTIONS}, got "
                        f"{type(physics).__name__}")
    unknown = set(physics) - set(PHYSICS_OPTIONS)
    if unknown:
        raise ValueError(f"unknown physics option(s) {sorted(unknown)}; allowed: "
                         f"{list(PHYSICS_OPTIONS)}")
    out = {}
    for k, v in physics.items():
        if k in _ROOT:
            out[k] = _vec3(k, v)
        elif k in ("tip_body_inertia", "sensor_cable_stiffness"):
            j = np.zeros(3) if v is None else _vec3(k, v)
            if not np.all(np.isfinite(j)):
                raise ValueError(f"physics[{k!r}] must be finite, got {v!r}")
            out[k] = j
        elif k == "hanging_weight_ratio":
            r = float(v)
            if not np.isfinite(r) or r <= 0:
                raise ValueError(f"physics['hanging_weight_ratio'] must be finite and > 0 (the "
                                 f"hanging mass over T / g; plausible 1..1.5), got {v!r}")
            out[k] = r
        elif k == _string.OPTION:
            mu = float(v)
            if not np.isfinite(mu) or mu <= 0:
                raise ValueError(f"physics[{k!r}] must be finite and > 0 [kg/m] (the paper's "
                                 f"nylon cable: {_string.PLAUSIBLE_MU[0]:g} .. "
                                 f"{_string.PLAUSIBLE_MU[1]:g}), got {v!r}")
            out[k] = mu
        elif k == "rod_shear_coefficient":
            kap = float(np.inf if v is None else v)
            if np.isnan(kap) or kap <= 0:
                raise ValueError(f"physics['rod_shear_coefficient'] must be > 0 (inf = no shear "
                                 f"deformation), got {v!r}")
            out[k] = kap
        else:
            d = float(v)
            if not np.isfinite(d) or d < 0:
                raise ValueError(f"physics['tip_body_drop'] must be finite and >= 0 [m], got {v!r}")
            out[k] = d
    return out


def needs_free_root(physics: Mapping) -> bool:
    """Whether the model must keep the root node's DOFs (a compliant clamp)."""
    return any(k in physics for k in _ROOT)


def _root_springs(model, phys):
    """(diag values (6,), free-DOF indices (6,)) of the root springs, or None."""
    if not needs_free_root(phys):
        return None
    k = np.concatenate([phys.get(n, np.full(3, np.inf)) for n in _ROOT])
    idx = model.dof_map[0]
    base = np.asarray(model.K.diagonal())[idx]
    return np.where(np.isfinite(k), k, RIGID_FACTOR * base), idx


def _tip_body(model, phys, static, unit_mass=False):
    """(K, M) extra terms (dense 12-DOF block on the tip's u, th) of the tip body."""
    e = phys.get("tip_body_drop", 0.0)
    J = phys.get("tip_body_inertia", np.zeros(3))
    m = 1.0 if unit_mass else model.tip_mass
    r = np.array([0.0, -e, 0.0])
    S = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])  # [r]x
    # u_cg = u + th x r = u - [r]x th: kinetic energy m |u_cg|^2 minus the point mass already in M
    Mb = np.zeros((6, 6))
    Mb[:3, 3:] = -m * S
    Mb[3:, :3] = m * S
    Mb[3:, 3:] = -m * (S @ S) + (0.0 if unit_mass else np.diag(J))
    Kb = np.zeros((6, 6))
    if not unit_mass and static is not None and e > 0:
        gvec = np.array([0.0, -float(static.gravity), 0.0])
        W = float(static.tip_mass)
        Kb[3:, 3:] = -W * (0.5 * (np.outer(gvec, r) + np.outer(r, gvec)) - (gvec @ r) * np.eye(3))
    return Kb, Mb, model.dof_map[model.tip_node]


def circular_shear_coefficient(nu: float) -> float:
    """Timoshenko shear coefficient of a solid circular section, ``6 (1 + nu) / (7 + 6 nu)``."""
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


def _timoshenko_plane(L, EI, kGA, rA, rI):
    """Timoshenko minus Euler-Bernoulli (k, m) of one bending plane, DOFs (w1, t1, w2, t2)
    with t = dw/dx at phi = 0, each (ne, 4, 4); complex-safe in ``kGA``."""
    phi = 12.0 * EI / (kGA * L * L)
    ne = L.shape[0]
    dt = np.result_type(phi, float)

    def stiff(ph):
        a = EI / ((1.0 + ph) * L**3)
        k = np.zeros((ne, 4, 4), dtype=dt)
        rows = [[12, 6 * L, -12, 6 * L], [6 * L, (4 + ph) * L * L, -6 * L, (2 - ph) * L * L],
                [-12, -6 * L, 12, -6 * L], [6 * L, (2 - ph) * L * L, -6 * L, (4 + ph) * L * L]]
        for i in range(4):
            for j in range(4):
                k[:, i, j] = a * rows[i][j]
        return k

    def mass(ph, rI):
        c = rA * L / (210.0 * (1.0 + ph) ** 2)
        a11, a22 = 70 * ph**2 + 147 * ph + 78, (7 * ph**2 + 14 * ph + 8) * L * L / 4
        a12, a13 = (35 * ph**2 + 77 * ph + 44) * L / 4, 35 * ph**2 + 63 * ph + 27
        a14, a24 = -(35 * ph**2 + 63 * ph + 26) * L / 4, -(7 * ph**2 + 14 * ph + 6) * L * L / 4
        mA = [[a11, a12, a13, a14], [a12, a22, -a14, a24], [a13, -a14, a11, -a12],
              [a14, a24, -a12, a22]]
        d = rI / (30.0 * (1.0 + ph) ** 2 * L)
        b12, b22, b24 = -(15 * ph - 3) * L, (10 * ph**2 + 5 * ph + 4) * L * L, \
            (5 * ph**2 - 5 * ph - 1) * L * L
        mI = [[36, b12, -36, b12], [b12, b22, -b12, b24], [-36, -b12, 36, -b12],
              [b12, b24, -b12, b22]]
        m = np.zeros((ne, 4, 4), dtype=dt)
        for i in range(4):
            for j in range(4):
                m[:, i, j] = c * mA[i][j] + d * mI[i][j]
        return m

    zero = np.zeros_like(phi)
    # the Euler-Bernoulli elements have no rotary inertia: subtract their translational mass only
    return stiff(phi) - stiff(zero), mass(phi, rI) - mass(zero, 0.0 * rI) + 0.0 * phi[:, None, None]


def _timoshenko(model, kappa):
    """Global (K, M) extra terms (dense) of Timoshenko shear and rotary inertia."""
    from . import _elements as _el
    beam = model.beam
    R, L, _ = _el.frames(model.node_coords, model.orientation)
    xi, w = _el.gauss(model.n_gauss)
    s = model.s_nodes
    sg = s[:-1, None] + xi[None, :] * np.diff(s)[:, None]
    D = np.asarray(beam.diameter(sg), dtype=float).reshape(sg.shape)
    if not beam.is_tube:
        A = np.pi / 4.0 * D**2 @ w
        Iy = np.pi / 64.0 * D**4 @ w
    else:   # hollow tube: annulus area and second moment (rotary inertia rho I)
        A = np.asarray(beam.area(sg)) @ w      # constant wall or bore profile: exact annulus
        Iy = np.asarray(beam.inertia(sg)) @ w
    G = beam.E / (2.0 * (1.0 + beam.nu))
    rA, rI, EI = beam.rho * A, beam.rho * Iy, beam.E * Iy
    kGA = kappa * G * A if np.isfinite(np.real(kappa)) else np.full_like(A, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        dk, dm = _timoshenko_plane(L, EI, kGA, rA, rI)
    dk, dm = np.nan_to_num(dk), np.nan_to_num(dm)
    ne = L.shape[0]
    kl = np.zeros((2 * ne, 12, 12), dtype=np.result_type(dk, dm))
    # plane 1-2: (u2, th3) = (1, 5, 7, 11); plane 1-3: (u3, th2) with th2 = -u3'
    for idx, sgn in (((1, 5, 7, 11), np.array([1, 1, 1, 1])), ((2, 4, 8, 10),
                                                                 np.array([1, -1, 1, -1]))):
        S = np.outer(sgn, sgn)
        ix = np.ix_(idx, idx)
        kl[:ne][(slice(None),) + ix] += dk * S
        kl[ne:][(slice(None),) + ix] += dm * S
    g = _el.to_global(kl, np.concatenate([R, R]))
    n = model.n_dof
    K = np.zeros((n, n), dtype=g.dtype)
    M = np.zeros((n, n), dtype=g.dtype)
    for e in range(ne):
        dofs = np.concatenate([model.dof_map[e], model.dof_map[e + 1]])
        ok = dofs >= 0
        ij = np.ix_(dofs[ok], dofs[ok])
        K[ij] += g[e][np.ix_(ok, ok)]
        M[ij] += g[ne + e][np.ix_(ok, ok)]
    return K, M


def _extras(model, phys, static):
    n = model.n_dof
    dt = complex if np.iscomplexobj(phys.get("rod_shear_coefficient", 0.0)) else float
    K = np.zeros((n, n), dtype=dt)
    M = np.zeros((n, n), dtype=dt)
    if "rod_shear_coefficient" in phys:
        Kt, Mt = _timoshenko(model, phys["rod_shear_coefficient"])
        K += Kt
        M += Mt
    if "sensor_cable_stiffness" in phys:
        tip = model.dof_map[model.tip_node][:3]
        ok = tip >= 0
        K[tip[ok], tip[ok]] += phys["sensor_cable_stiffness"][ok]
    root = _root_springs(model, phys)
    if root is not None:
        K[root[1], root[1]] += root[0]
    if "tip_body_drop" in phys or "tip_body_inertia" in phys:
        Kb, Mb, idx = _tip_body(model, phys, static)
        ok = idx >= 0
        K[np.ix_(idx[ok], idx[ok])] += Kb[np.ix_(ok, ok)]
        M[np.ix_(idx[ok], idx[ok])] += Mb[np.ix_(ok, ok)]
    return K, M


def apply(model, physics: Mapping, static=None):
    """``model`` with the physics terms added to K and M (the model itself if none).

    A compliant clamp needs ``model`` built with ``clamp=False`` (:func:`needs_free_root`).
    """
    phys = check(physics)
    if not phys:
        return model
    if needs_free_root(phys) and model._clamp:
        raise ValueError("a compliant clamp needs the model assembled with clamp=False")
    Kx, Mx = _extras(model, phys, static)
    if _has_weight(model, phys):
        Kx, Mx = _with_weight(model, phys, static, Kx, Mx)
    if _string.OPTION in phys:
        _string.check(model, phys)
    if _string.active(model, phys):
        Kx, Mx = _string.grow(model, phys, Kx, Mx)
    n = model.n_dof
    # the options travel with the model: extra_dofs / derivative read them back
    model = dataclasses.replace(model, _options={**(model._options or {}), "physics": phys})
    if model._dense is not None:
        Kd, Md = Kx, Mx
        Kd[:n, :n] += model._dense[0]
        Md[:n, :n] += model._dense[1]
        Kd.setflags(write=False)
        Md.setflags(write=False)
        return dataclasses.replace(model, K=sp.csr_matrix(Kd), M=sp.csr_matrix(Md),
                                   _dense=(Kd, Md))
    pad = Kx.shape[0] - n
    K0, M0 = (sp.block_diag((model.K, sp.csr_matrix((pad, pad)))) if pad else model.K,
              sp.block_diag((model.M, sp.csr_matrix((pad, pad)))) if pad else model.M)
    return dataclasses.replace(model, K=(K0 + sp.csr_matrix(Kx)).tocsr(),
                               M=(M0 + sp.csr_matrix(Mx)).tocsr())


# ------------------------------------------------------------------ hanging weight (extra DOF)
def hanging_mass(model, ratio: float = 1.0, static=None) -> float:
    """Mass [kg] of the hanging weight (and pulley) behind the cable: ``ratio T / g``.

    Parameters
    ----------
    model : FEModel
        Its static cable tension ``T`` [N] (``model.cable_tension``) is the weight's.
    ratio : float
        Dynamic mass over ``T / g`` [-] (1: the weight alone; plausible 1..1.5 with a pulley).
    static : ElasticaSolution, optional
        Gives ``g`` [m/s^2] (default ``model.static``, else :data:`STANDARD_GRAVITY`).

    Returns
    -------
    float

    Examples
    --------
    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> round(hanging_mass(casbeam.build_fe_model(sol)), 4)       # 0.98 N / 9.81 m/s^2 [kg]
    0.0999
    """
    st = static if static is not None else model.static
    g = float(st.gravity) if st is not None else STANDARD_GRAVITY
    if not (model.cable_tension > 0 and g > 0):
        raise ValueError(f"a hanging weight needs a cable tension > 0 and gravity > 0, got "
                         f"T = {model.cable_tension} N, g = {g} m/s^2")
    return float(ratio) * float(model.cable_tension) / g


def _has_weight(model, phys) -> bool:
    """Whether the model carries the weight's DOF: the option is set and a cable pulls (a
    configuration without a cable, the paper's config 1, has no weight: the option is void)."""
    return "hanging_weight_ratio" in phys and model.cable_tension > 0


def _weight_indices(model):
    if model.spring_direction is None or not model.cable_stiffness > 0:
        raise ValueError("physics['hanging_weight_ratio'] needs a cable spring (cable_ground "
                         "not None and cable_stiffness > 0): the weight hangs on it")
    tip = model.dof_map[model.tip_node][:3]
    n = np.asarray(model.spring_direction, float)
    ok = tip >= 0
    return tip[ok], n[ok]


def _with_weight(model, phys, static, Kx, Mx):
    """Extra-term matrices grown by the weight's DOF (index ``model.n_dof``)."""
    tip, n = _weight_indices(model)
    k = float(model.cable_stiffness)
    m = hanging_mass(model, phys["hanging_weight_ratio"], static)
    N = model.n_dof
    K = np.zeros((N + 1, N + 1), dtype=Kx.dtype)
    M = np.zeros((N + 1, N + 1), dtype=Mx.dtype)
    K[:N, :N], M[:N, :N] = Kx, Mx
    # k (n.u - q)^2 / 2: the grounded k n n^T on the tip is already assembled; add the rest
    K[tip, N] -= k * n
    K[N, tip] -= k * n
    K[N, N] += k
    M[N, N] += m
    return K, M


def extra_dofs(model) -> tuple[np.ndarray, np.ndarray]:
    """Plane and rigid translation of the DOFs appended after the rod's standard layout.

    Returns
    -------
    in_plane : ndarray of bool (n_extra,)
        True for a DOF moving in the rod's plane (the hanging weight: its cable lies there).
    translation : ndarray (n_extra, 3)
        The DOF's value for a unit rigid translation along global X, Y, Z (the weight moves
        along the spring axis ``n``: ``n``).

    Examples
    --------
    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> m = casbeam.build_fe_model(sol, cable_ground=(0.0, 0.0),
    ...                            physics={"hanging_weight_ratio": 1.0})
    >>> extra_dofs(m)[0].tolist()
    [True]
    """
    phys = check((model._options or {}).get("physics"))
    if _string.active(model, phys):
        return _string.extra_dofs(model)
    if not _has_weight(model, phys):
        return np.zeros(0, bool), np.zeros((0, 3))
    return np.ones(1, bool), np.asarray(model.spring_direction, float).reshape(1, 3)


def coupling_derivative(model, name: str, d_tip=None):
    """Exact (dK, dM) (dense, full size) of the appended DOFs' terms that the standard
    layout's derivatives cannot hold: the hanging weight's (:func:`weight_coupling_derivative`)
    or the cable string's (:func:`casbeam.fem._string.coupling_derivative`).

    Parameters
    ----------
    model : FEModel
    name : str
        Parameter name (``"tension"``, ``"cable_stiffness"``, ``"anchor_x"``, ...).
    d_tip : array_like (3,), optional
        Derivative of the static tip position [m per unit of ``name``].

    Returns
    -------
    dK, dM : ndarray (n_dof, n_dof)

    Examples
    --------
    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> m = casbeam.build_fe_model(sol, prestress=True, physics={"cable_mass_per_length": 4e-4})
    >>> dK, dM = coupling_derivative(m, "tension")
    >>> dK.shape == (m.n_dof, m.n_dof), float(abs(dM).max())
    (True, 0.0)
    """
    phys = check((model._options or {}).get("physics"))
    if _string.active(model, phys):
        return _string.coupling_derivative(model, phys, name, d_tip)
    return weight_coupling_derivative(model, name, d_tip)


def weight_coupling_derivative(model, name: str, d_tip=None):
    """Exact (dK, dM) (dense, full size) of the hanging weight's coupling terms.

    The terms that the standard layout's derivatives (``fe_matrix_derivatives``) cannot
    hold: ``-k n`` between tip and weight, ``k`` and ``m = ratio T / g`` on the weight.

    Parameters
    ----------
    model : FEModel
        Built with ``physics={"hanging_weight_ratio": ...}``.
    name : str
        ``"cable_stiffness"`` [N/m], ``"tension"`` [N] (the weight's mass ``ratio / g`` per N
        and the axis change) or any static parameter (the axis ``n`` turns with the tip).
    d_tip : array_like (3,), optional
        Derivative of the static tip position [m per unit of ``name``] (turns ``n``).

    Returns
    -------
    dK, dM : ndarray (n_dof, n_dof)

    Examples
    --------
    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> m = casbeam.build_fe_model(sol, cable_ground=(0.0, 0.0),
    ...                            physics={"hanging_weight_ratio": 1.0})
    >>> dK, dM = weight_coupling_derivative(m, "cable_stiffness")
    >>> float(dK[-1, -1]), float(dM[-1, -1])
    (1.0, 0.0)
    """
    phys = check((model._options or {}).get("physics"))
    N = model.n_dof
    dK, dM = np.zeros((N, N)), np.zeros((N, N))
    if not _has_weight(model, phys):
        return dK, dM
    q = N - 1
    tip, n = _weight_indices(model)
    k = float(model.cable_stiffness)
    if name == "cable_stiffness":
        dK[tip, q] -= n
        dK[q, tip] -= n
        dK[q, q] = 1.0
    if name == "tension":
        dM[q, q] = hanging_mass(model, phys["hanging_weight_ratio"]) / model.cable_tension
    if d_tip is not None and model.cable_ground is not None:
        # n = (g - x) / |g - x|: dn = -(I - n n^T) dx / |g - x| for a fixed grounding point
        x = np.asarray(model.node_coords[model.tip_node], float)
        full = np.asarray(model.spring_direction, float)
        dist = float(np.linalg.norm(np.asarray(model.cable_ground, float) - x))
        dn = -(np.eye(3) - np.outer(full, full)) @ np.asarray(d_tip, float) / dist
        ok = model.dof_map[model.tip_node][:3] >= 0
        dK[tip, q] -= k * dn[ok]
        dK[q, tip] -= k * dn[ok]
    return dK, dM


def derivative(model, name: str):
    """Exact (dK, dM) (dense) of the physics terms for a unit change of ``name``.

    ``name``: ``"root_rotational_stiffness"`` / ``"root_translational_stiffness"`` (all
    three axes together, rigid ones excluded), ``"tip_body_drop"``, ``"tip_body_inertia"``
    (all three axes) or ``"dynamic_tip_mass"`` (the point mass *and* the body coupling).
    """
    phys = check((model._options or {}).get("physics"))
    n = model.n_dof
    dK, dM = np.zeros((n, n)), np.zeros((n, n))
    if name in _ROOT:
        if name not in phys:
            raise ValueError(f"{name!r} is not an option of this model")
        free = np.isfinite(phys[name])
        off = 0 if name == _ROOT[0] else 3
        idx = model.dof_map[0][off:off + 3][free]
        dK[idx, idx] = 1.0
        return dK, dM
    tip = model.dof_map[model.tip_node]
    ok = tip >= 0
    if name == "dynamic_tip_mass":
        dM[tip[:3][ok[:3]], tip[:3][ok[:3]]] = 1.0
        if "tip_body_drop" in phys:
            _, Mb, _ = _tip_body(model, phys, None, unit_mass=True)
            dM[np.ix_(tip[ok], tip[ok])] += Mb[np.ix_(ok, ok)]
        return dK, dM
    if name == "sensor_cable_stiffness":
        t = tip[:3][ok[:3]]
        dK[t, t] = 1.0
        return dK, dM
    if name == "rod_shear_coefficient":
        kap = phys.get("rod_shear_coefficient", np.inf)
        if not np.isfinite(kap):
            raise ValueError("the derivative of 'rod_shear_coefficient' needs a finite value")
        h = 1e-30 * kap        # complex step: the Timoshenko terms are analytic in kappa
        Kc, Mc = _timoshenko(model, kap + 1j * h)
        return np.imag(Kc) / h, np.imag(Mc) / h
    if name == "hanging_weight_ratio":
        if name not in phys:
            raise ValueError(f"{name!r} is not an option of this model")
        if _has_weight(model, phys):          # else void (no cable): a zero derivative
            dM[n - 1, n - 1] = hanging_mass(model, 1.0)
        return dK, dM
    if name == _string.OPTION:
        if name not in phys:
            raise ValueError(f"{name!r} is not an option of this model")
        return _string.mass_derivative(model, phys)
    if name == "tip_body_inertia":
        r = tip[3:][ok[3:]]
        dM[r, r] = 1.0
        return dK, dM
    if name == "tip_body_drop":
        # the terms are quadratic in the drop: a central difference is exact (to rounding)
        e = phys.get("tip_body_drop", 0.0)
        step = 1e-3
        body = {k: v for k, v in phys.items() if k not in _ROOT}
        K1, M1 = _extras(model, {**body, "tip_body_drop": e + step}, model.static)
        K2, M2 = _extras(model, {**body, "tip_body_drop": e - step}, model.static)
        return (K1 - K2) / (2 * step), (M1 - M2) / (2 * step)
    raise ValueError(f"unknown physics parameter {name!r}; allowed: {list(PHYSICS_OPTIONS)} "
                     "or 'dynamic_tip_mass'")
