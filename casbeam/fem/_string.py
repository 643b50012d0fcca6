"""The cable's own mass and transverse dynamics: a taut string between tip and anchor.

Physics option ``cable_mass_per_length`` ``mu`` [kg/m] of ``build_fe_model(physics=)``
(:mod:`casbeam.fem._physics`).  The standard model treats the cable between the tip and its
anchor as massless: its tension ``T`` gives the tip the lateral geometric stiffness
``(T / L_c) (I - e e^T)`` (``e`` the unit vector tip -> anchor, ``L_c`` their distance).  With
this option that term is replaced by a taut string of :data:`STRING_SEGMENTS` equal segments
of length ``l = L_c / N``:

* the ``N - 1`` interior nodes carry two transverse DOFs each, ``w1`` along
  ``t1 = unit(e_z x e)`` (in the rod's plane) and ``w2`` along ``t2 = e_z`` (out of plane),
  appended after the rod's DOFs (:func:`casbeam.fem._physics.extra_dofs`);
* the string's ends are the tip, whose transverse displacement relative to the cable line is
  ``t_k . u_tip``, and the anchor (fixed);
* stiffness: the tension's geometric stiffness ``T / l`` per segment and direction, energy
  ``T / (2 l) sum (w_{j+1} - w_j)^2``; with the interior nodes condensed out (``mu -> 0``)
  it is exactly the standard ``T / L_c`` on the tip;
* mass: consistent linear-element mass ``mu l / 6 [[2, 1], [1, 2]]`` per segment and
  direction (the tip's share on ``t_k t_k^T`` of its translations), and the cable's axial
  mass on the tip: with the far end held (the pulley; the hanging weight was rejected by
  cross-validation, docs/sensitivity.md) the axial displacement falls linearly from the tip
  to the anchor, kinetic energy ``(mu L_c / 3) (e . u_tip)'^2 / 2``, i.e. ``mu L_c / 3 e e^T``.

Closed forms (tests/test_physics_string.py): with the tip held, the string's frequencies are
those of the discrete fixed-fixed string, ``w_n^2 = 6 T / (mu l^2) (1 - cos a) / (2 + cos a)``,
``a = n pi / N``, which tend to ``f_n = n / (2 L_c) sqrt(T / mu)`` (relative error
``(n pi / N)^2 / 24``: 0.29 % for n = 1, 2.6 % for n = 3 at N = 12).  ``mu -> 0``
reproduces the standard model.  The cable spring (axial stiffness ``k``) is unchanged.

The terms depend on the static tip position, the anchor and the tension; their derivatives
(:func:`coupling_derivative`) are complex-step exact, so calibration Jacobians stay exact.
"""

from __future__ import annotations

import numpy as np

__all__ = ["NYLON_MU", "OPTION", "PLAUSIBLE_MU", "STRING_SEGMENTS", "active", "check",
           "coupling_derivative", "extra_dofs", "grow", "mass_derivative", "n_extra",
           "string_blocks"]

#: Name of the physics option [kg/m].
OPTION = "cable_mass_per_length"
#: Number of string segments between tip and anchor (first string mode within 0.3 %).
STRING_SEGMENTS = 12
#: Plausible mass per length of the paper's nylon cable [kg/m]: nylon (1140 kg/m^3), 0.33 to
#: 1.05 mm diameter.  The stated 1 kN/m over ~1 m of cable (EA ~ 1 kN, E = 2-4 GPa) gives
#: 0.56-0.80 mm, 2.8e-4 .. 5.7e-4 kg/m; the docs' value is 3.8e-4 kg/m (0.65 mm, 3 GPa).
PLAUSIBLE_MU = (1.0e-4, 1.0e-3)
#: The estimate from the paper's data: EA = k L ~ 1 kN at E = 3 GPa, A = 3.3e-7 m^2 (0.65 mm),
#: times 1140 kg/m^3 [kg/m].
NYLON_MU = 3.8e-4
_EZ = np.array([0.0, 0.0, 1.0])


def active(model, phys) -> bool:
    """Whether the model carries the string (option set, and a cable with tension pulls: a
    configuration without a cable, the paper's config 1, has no string; the option is void).

    Examples
    --------
    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> m = casbeam.build_fe_model(sol, prestress=True)
    >>> active(m, {OPTION: NYLON_MU}), n_extra(m, {OPTION: NYLON_MU}), active(m, {})
    (True, 22, False)
    """
    return OPTION in phys and model.cable_tension > 0 and model.anchor is not None


def n_extra(model, phys) -> int:
    """Number of appended string DOFs (0 when void)."""
    return 2 * (STRING_SEGMENTS - 1) if active(model, phys) else 0


def check(model, phys):
    """Raise a ValueError when the string cannot be built on ``model``."""
    if not model.prestress:
        raise ValueError("physics['cable_mass_per_length'] needs prestress=True: the string's "
                         "stiffness is the tension's geometric stiffness")
    if "hanging_weight_ratio" in phys:
        raise ValueError("physics['cable_mass_per_length'] and 'hanging_weight_ratio' cannot "
                         "be combined (both append DOFs at the cable's far end)")


def _frame(x_tip, anchor):
    d = anchor - x_tip
    Lc = np.sqrt(d @ d)                        # complex-step safe (no abs)
    e = d / Lc
    t1 = np.array([-e[1], e[0], 0.0 * e[0]])
    t1 = t1 / np.sqrt(t1 @ t1)
    return Lc, e, t1


def string_blocks(x_tip, anchor, tension, mu, n_seg: int | None = None):
    """(K, M) of the string on (tip translations (3), interior DOFs (2 (N - 1))) [SI].

    K holds the string's stiffness *minus* the standard model's lateral tension term
    ``(T / L_c) (I - e e^T)`` on the tip (which the assembly already has); M holds the
    string's transverse mass and the axial ``mu L_c / 3 e e^T``.  Complex-safe in every input.

    Parameters
    ----------
    x_tip, anchor : array_like (3,)
        Static tip position and cable anchor [m].
    tension : float
        Static cable tension T [N].
    mu : float
        Cable mass per length [kg/m].
    n_seg : int, optional
        Number of segments N (default :data:`STRING_SEGMENTS`).

    Returns
    -------
    K, M : ndarray (3 + 2 (N - 1), 3 + 2 (N - 1))

    Examples
    --------
    >>> import numpy as np
    >>> K, M = string_blocks([0.0, 0, 0], [1.0, 0, 0], 2.0, 1e-3, n_seg=2)
    >>> K.shape, round(float(K[3, 3]), 6), round(float(M[0, 0]), 6)   # 2 T / l [N/m]; mu L / 3
    ((5, 5), 8.0, 0.000333)
    """
    n_seg = STRING_SEGMENTS if n_seg is None else int(n_seg)
    x_tip, anchor = np.asarray(x_tip), np.asarray(anchor)
    Lc, e, t1 = _frame(x_tip, anchor)
    dt = np.result_type(x_tip, anchor, tension, mu, float)
    n_i = n_seg - 1
    size = 3 + 2 * n_i
    K = np.zeros((size, size), dtype=dt)
    M = np.zeros((size, size), dtype=dt)
    ll = Lc / n_seg
    k_seg, m_seg = tension / ll, mu * ll / 6.0
    ke = k_seg * np.array([[1.0, -1.0], [-1.0, 1.0]])
    me = m_seg * np.array([[2.0, 1.0], [1.0, 2.0]])
    for c, t in enumerate((t1, _EZ)):
        # node j of direction c: 0 = tip (map t), 1..N-1 interior, N = anchor (fixed)
        B = np.zeros((n_seg + 1, size), dtype=dt)
        B[0, :3] = t
        for j in range(1, n_seg):
            B[j, 3 + 2 * (j - 1) + c] = 1.0
        for s in range(n_seg):
            Bs = B[s:s + 2]
            K += Bs.T @ ke @ Bs
            M += Bs.T @ me @ Bs
    lateral = np.eye(3) - np.outer(e, e)
    K[:3, :3] -= (tension / Lc) * lateral
    M[:3, :3] += (mu * Lc / 3.0) * np.outer(e, e)
    return K, M


def _geometry(model):
    x = np.asarray(model.node_coords[model.tip_node], float)
    return x, np.asarray(model.anchor, float)


def _scatter(model, Kb, Mb, size):
    """Dense (size, size) matrices with the blocks placed on the tip and appended DOFs."""
    tip = model.dof_map[model.tip_node][:3]
    n0 = int(model.dof_map.max()) + 1
    idx = np.concatenate([tip, n0 + np.arange(Kb.shape[0] - 3)])
    ok = idx >= 0
    K = np.zeros((size, size), dtype=Kb.dtype)
    M = np.zeros((size, size), dtype=Mb.dtype)
    ij = np.ix_(idx[ok], idx[ok])
    K[ij] += Kb[np.ix_(ok, ok)]
    M[ij] += Mb[np.ix_(ok, ok)]
    return K, M


def grow(model, phys, Kx, Mx):
    """Extra-term matrices ``Kx, Mx`` (rod size) grown by the string's DOFs."""
    check(model, phys)
    x, a = _geometry(model)
    Kb, Mb = string_blocks(x, a, float(model.cable_tension), float(phys[OPTION]))
    N = Kx.shape[0]
    size = N + Kb.shape[0] - 3
    K, M = _scatter(model, Kb, Mb, size)
    K[:N, :N] += Kx
    M[:N, :N] += Mx
    return K, M


def extra_dofs(model):
    """(in_plane (n,), translation (n, 3)) of the string's appended DOFs.

    Interior node ``j`` has ``w1`` (in the rod's plane, along ``t1``) then ``w2`` (along
    ``e_z``); a rigid translation ``v`` of everything (anchor included) gives them ``t_k . v``.

    Examples
    --------
    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> m = casbeam.build_fe_model(sol, prestress=True, physics={OPTION: NYLON_MU})
    >>> ins, tr = extra_dofs(m)
    >>> ins[:4].tolist(), tr[1].tolist()
    ([True, False, True, False], [0.0, 0.0, 1.0])
    """
    x, a = _geometry(model)
    _, _, t1 = _frame(x, a)
    n_i = STRING_SEGMENTS - 1
    in_plane = np.tile([True, False], n_i)
    trans = np.tile(np.vstack([t1, _EZ]), (n_i, 1))
    return in_plane, trans


def mass_derivative(model, phys):
    """(dK, dM) (dense, full size) of the string for a unit change of ``mu`` [per kg/m]
    (the terms are linear in ``mu``: exact).

    Examples
    --------
    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> m = casbeam.build_fe_model(sol, prestress=True, physics={OPTION: NYLON_MU})
    >>> dK, dM = mass_derivative(m, {OPTION: NYLON_MU})
    >>> float(abs(dK).max()), round(float(dM[-1, -1]), 4)   # 2 l / 3 [m], l = L_c / 12
    (0.0, 0.0509)
    """
    n = model.n_dof
    if not active(model, phys):
        return np.zeros((n, n)), np.zeros((n, n))
    x, a = _geometry(model)
    Kb, Mb = string_blocks(x, a, float(model.cable_tension), 1.0)
    _, dM = _scatter(model, 0.0 * Kb, Mb, n)
    return np.zeros((n, n)), dM


def coupling_derivative(model, phys, name: str, d_tip=None):
    """Exact (dK, dM) (dense, full size) of the string terms (minus the standard lateral term)
    through the tension, the anchor and the static tip position.

    Parameters
    ----------
    model : FEModel
        Built with ``physics={"cable_mass_per_length": ...}``.
    phys : mapping
        Its validated physics options.
    name : str
        ``"tension"`` [N], ``"anchor_x"`` / ``"anchor_y"`` [m] act directly; any other name
        only through ``d_tip``.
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
    >>> m = casbeam.build_fe_model(sol, prestress=True, physics={OPTION: NYLON_MU})
    >>> dK, _ = coupling_derivative(m, {OPTION: NYLON_MU}, "tension")
    >>> round(float(dK[-1, -1]) * m.cable_length / 12, 6)     # d(2 T / l) / dT times l = L_c / 12
    2.0
    """
    n = model.n_dof
    if not active(model, phys):
        return np.zeros((n, n)), np.zeros((n, n))
    x, a = _geometry(model)
    dx = np.zeros(3) if d_tip is None else np.asarray(d_tip, float)
    da = np.zeros(3)
    dT = 1.0 if name == "tension" else 0.0
    if name in ("anchor_x", "anchor_y"):
        da[0 if name == "anchor_x" else 1] = 1.0
    if not (np.any(dx) or np.any(da) or dT):
        return np.zeros((n, n)), np.zeros((n, n))
    h = 1e-20      # complex step: the blocks are analytic in (x, anchor, T)
    T, mu = float(model.cable_tension), float(phys[OPTION])
    Kb, Mb = string_blocks(x + 1j * h * dx, a + 1j * h * da, T + 1j * h * dT, mu)
    return _scatter(model, np.imag(Kb) / h, np.imag(Mb) / h, n)
