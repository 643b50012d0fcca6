"""Hollow-tube section of the collocation: the annulus's bending stiffness and weight in the
residual, with the bore's parameters symbolic so that their derivatives are exact.

Three kinds of bore (``prob.tube``, from ``TaperedBeam._hollow``):

- ``"wall"``: constant wall ``t = p[wall]``, inner diameter ``Di = D - 2 t``;
- ``"inner"``: linear inner taper ``Di = p[d_inner_root] + (p[d_inner_tip] - p[d_inner_root]) u``,
  independent of the outer profile;
- ``"inner-table"``: tabulated ``Di`` (third profile column), numeric (no parameter).

The stiffness ratio to the moment unit's ``E pi d_root^4 / 64`` (the solid root's, kept as the
nondimensional scale for every rod) is ``(D^4 - Di^4) / d_root^4`` and the weight beyond
``u`` is ``rho g int_u^1 A``.  ``D`` and its integrals are symbolic in (d_root, d_tip) for the
linear taper and numeric (computed once per mesh) for a general profile.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..beam import annulus_d4, tube_d4
from ._results import _IDX, _LEN


def kind_key(beam):
    """First part of the problem cache key of a tube: the residual differs by bore kind, and a
    tabulated bore's numbers are built into it."""
    kind = beam._hollow
    if kind == "wall":
        return "tube"         # the key of constant-wall tubes before inner diameters existed
    if kind == "inner":
        return "tube-inner"
    st, dt = beam._inner_table
    return ("tube-inner-table", st.tobytes(), dt.tobytes())


def placeholder(key0):
    """A linear-taper beam with the residual structure of profile key ``key0`` (unpickling:
    L, E, the diameters and the bore's parameters are all parameters of that residual)."""
    from ..beam import TaperedBeam
    kind = key0[0] if isinstance(key0, tuple) else None
    return TaperedBeam(1.0, 0.01, 0.01, 1e9, 1000.0, wall=1e-3 if kind == "tube" else None,
                       d_inner_root=5e-3 if kind == "tube-inner" else None,
                       d_inner_tip=5e-3 if kind == "tube-inner" else None)


def _outer_disc_integral(beam, s):
    """``int_0^s pi D^2 / 4`` [m^3] of the outer disc of any profile (the annulus integral
    plus the bore's, which is exact)."""
    s = np.atleast_1d(np.asarray(s, float))
    return np.asarray(beam.area_integral(s), float).reshape(s.shape) + \
        beam._inner_area_integral(s)


def precompute(prob, beam, s_grid, s_interior):
    """Bore-parameter-independent profile data of a general profile: D, int_0^s D (walls),
    the outer disc's area integral (linear bore) or the annulus's arrays (tabulated bore)."""
    L = beam.length
    kind = prob.tube
    prob._D_grid = beam.diameter(s_interior)
    prob._D_q, prob._D_c = beam.diameter(prob.uq * L), beam.diameter(prob.u_coll * L)
    if kind == "wall":
        prob._dint_grid = beam._diameter_integral(s_grid)
        prob._dint_L = float(beam._diameter_integral(L)[0])
        prob._dint_q = beam._diameter_integral(prob.uq * L)
        prob._dint_c = beam._diameter_integral(prob.u_coll * L)
    elif kind == "inner":
        prob._aout_L = float(_outer_disc_integral(beam, L)[0])
        prob._aout_grid = _outer_disc_integral(beam, s_grid)
        prob._aout_q = _outer_disc_integral(beam, prob.uq * L)
        prob._aout_c = _outer_disc_integral(beam, prob.u_coll * L)
    else:   # tabulated bore: everything is numeric
        prob._Di_grid = beam.inner_diameter(s_interior)
        prob._Di_q = beam.inner_diameter(prob.uq * L)
        prob._Di_c = beam.inner_diameter(prob.u_coll * L)
        aL = float(beam.area_integral(L))
        prob._aspan_grid = aL - beam.area_integral(s_grid)
        prob._aspan_q = aL - beam.area_integral(prob.uq * L)
        prob._aspan_c = aL - beam.area_integral(prob.u_coll * L)


def _bore_span(L, a, b, u):
    """``int_u^1 (a + (b - a) v)^2 L dv`` [m^3] of a linear diameter (NumPy or CasADi ``u``)."""
    dd = b - a
    one = 1.0 if isinstance(u, np.ndarray) else ca.DM.ones(u.shape[0])
    return L * (a * a * (one - u) + a * dd * (one - u**2) + dd * dd * (one - u**3) / 3)


def ratio_sym(prob, p):
    """E I / (E pi d_root^4 / 64) at the collocation points (CasADi column)."""
    d0 = p[_IDX["d_root"]]
    if prob.linear:
        D = d0 + (p[_IDX["d_tip"]] - d0) * ca.DM(prob.u_coll)
    else:
        D = ca.DM(prob._D_grid[prob._coll_points()])
    if prob.tube == "wall":
        return tube_d4(D, p[_IDX["wall"]]) / d0**4
    if prob.tube == "inner":
        di0 = p[_IDX["d_inner_root"]]
        Di = di0 + (p[_IDX["d_inner_tip"]] - di0) * ca.DM(prob.u_coll)
    else:
        Di = ca.DM(prob._Di_grid[prob._coll_points()])
    return annulus_d4(D, Di) / d0**4


def weight_span_sym(prob, p, u, wline):
    """wline int_u^1 A L [N] at the numeric points u (CasADi column)."""
    L = p[_LEN]
    one_u = ca.DM(1.0 - np.asarray(u, float))
    if prob.tube == "inner-table":
        return wline * ca.DM(prob._aspan_grid[prob._coll_points()])
    if prob.tube == "inner":
        uu = ca.DM(u)
        if prob.linear:
            outer = np.pi / 4 * _bore_span(L, p[_IDX["d_root"]], p[_IDX["d_tip"]], uu)
        else:
            outer = ca.DM(prob._aout_L - prob._aout_grid[prob._coll_points()])
        bore = np.pi / 4 * _bore_span(L, p[_IDX["d_inner_root"]], p[_IDX["d_inner_tip"]], uu)
        return wline * (outer - bore)
    t = p[_IDX["wall"]]
    if prob.linear:
        d0 = p[_IDX["d_root"]]
        dd = p[_IDX["d_tip"]] - d0
        uu = ca.DM(u)
        dspan = L * (d0 * one_u + dd * (ca.DM.ones(uu.shape[0]) - uu**2) / 2)
    else:
        dspan = ca.DM(prob._dint_L - prob._dint_grid[prob._coll_points()])
    return wline * np.pi * t * (dspan - t * L * one_u)


def geometry(prob, which, u, key):
    """(E I / E I_root-scale, A_int(L) - A_int(u) [m^3]) at the "q" or "c" points (NumPy).

    ``key`` = (L, d_root, d_tip, wall, d_inner_root, d_inner_tip) of the parameter vector.
    """
    L, d0, d1, t = key[:4]
    q = which == "q"
    D = d0 + (d1 - d0) * u if prob.linear else (prob._D_q if q else prob._D_c)
    if prob.tube == "inner-table":
        return (annulus_d4(D, prob._Di_q if q else prob._Di_c) / d0**4,
                prob._aspan_q if q else prob._aspan_c)
    if prob.tube == "inner":
        di0, di1 = key[4:6]
        outer = (np.pi / 4 * _bore_span(L, d0, d1, u) if prob.linear else
                 prob._aout_L - (prob._aout_q if q else prob._aout_c))
        return (annulus_d4(D, di0 + (di1 - di0) * u) / d0**4,
                outer - np.pi / 4 * _bore_span(L, di0, di1, u))
    if prob.linear:
        dspan = L * (d0 * (1 - u) + (d1 - d0) * (1 - u**2) / 2)
    else:
        dspan = prob._dint_L - (prob._dint_q if q else prob._dint_c)
    return tube_d4(D, t) / d0**4, np.pi * t * (dspan - t * L * (1 - u))


def span(prob, beam, s, key):
    """A_int(L) - A_int(s) [m^3] at arc lengths s [m] (NumPy)."""
    L, d0, d1, t = key[:4]
    u = s / L
    if prob.tube == "inner-table":
        return float(beam.area_integral(L)) - np.asarray(beam.area_integral(s), float)
    if prob.tube == "inner":
        di0, di1 = key[4:6]
        outer = (np.pi / 4 * _bore_span(L, d0, d1, u) if prob.linear else
                 prob._aout_L - _outer_disc_integral(beam, s).reshape(s.shape))
        return outer - np.pi / 4 * _bore_span(L, di0, di1, u)
    if prob.linear:
        dspan = L * (d0 * (1 - u) + (d1 - d0) * (1 - u**2) / 2)
    else:
        dspan = prob._dint_L - beam._diameter_integral(s).reshape(s.shape)
    return np.pi * t * (dspan - t * (L - s))


def area_integral_and_gradient(beam, p, s, linear):
    """``int_0^s A`` [m^3] of a tube and its gradient {parameter index: array} by (d_root,
    d_tip) (linear taper only) and by the bore's parameters (wall, or d_inner_root/tip)."""
    grad = {}
    kind = beam._hollow
    L = beam.length
    u = s / L
    if kind == "inner-table":
        return np.asarray(beam.area_integral(s), float).reshape(s.shape), grad
    if kind == "inner":
        # int_0^s pi/4 (D^2 - Di^2): the bore part is pi/4 L int_0^u (a + (b - a) v)^2 dv
        di0, di1 = p[_IDX["d_inner_root"]], p[_IDX["d_inner_tip"]]
        k = np.pi / 4 * L
        ddi = di1 - di0
        bore = k * (di0**2 * u + di0 * ddi * u**2 + ddi**2 * u**3 / 3)
        grad[_IDX["d_inner_root"]] = -k * (2 * di0 * u + (ddi - di0) * u**2 - 2 * ddi * u**3 / 3)
        grad[_IDX["d_inner_tip"]] = -k * (di0 * u**2 + 2 * ddi * u**3 / 3)
        if linear:
            d0, d1 = p[_IDX["d_root"]], p[_IDX["d_tip"]]
            dd = d1 - d0
            outer = k * (d0**2 * u + d0 * dd * u**2 + dd**2 * u**3 / 3)
            grad[_IDX["d_root"]] = k * (2 * d0 * u + (dd - d0) * u**2 - 2 * dd * u**3 / 3)
            grad[_IDX["d_tip"]] = k * (d0 * u**2 + 2 * dd * u**3 / 3)
        else:
            outer = _outer_disc_integral(beam, s).reshape(s.shape)
        return outer - bore, grad
    # constant wall: int_0^s pi t (D - t) = pi t (int_0^s D - t s)
    t = p[_IDX["wall"]]
    if linear:
        d0, d1 = p[_IDX["d_root"]], p[_IDX["d_tip"]]
        dint = L * (d0 * u + (d1 - d0) * u**2 / 2)
        grad[_IDX["d_root"]] = np.pi * t * L * (u - u**2 / 2)
        grad[_IDX["d_tip"]] = np.pi * t * L * u**2 / 2
    else:
        dint = np.asarray(beam._diameter_integral(s), float).reshape(s.shape)
    grad[_IDX["wall"]] = np.pi * (dint - 2 * t * s)
    return np.pi * t * (dint - t * s), grad
