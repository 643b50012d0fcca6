"""Hollow-tube section of the collocation (``TaperedBeam(wall=t)``): the annulus's bending
stiffness and weight in the residual, with the wall thickness ``t = p[wall]`` a parameter.

With ``Di = D - 2 t`` the stiffness ratio to the moment unit's ``E pi d_root^4 / 64`` (the
solid root's, kept as the nondimensional scale for every rod) is ``(D^4 - Di^4) / d_root^4``,
and the weight beyond ``u`` is ``rho g pi t (int_u^1 D - t L (1 - u))``.  ``D`` and its
integral are symbolic in (d_root, d_tip) for the linear taper and numeric (computed once
per mesh) for a general profile; ``t`` is symbolic in both, so ``d/d wall`` is exact.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..beam import tube_d4
from ._results import _IDX, _LEN


def precompute(prob, beam, s_grid, s_interior):
    """Wall-independent profile data of a general profile: D and int_0^s D."""
    L = beam.length
    prob._D_grid = beam.diameter(s_interior)
    prob._dint_grid = beam._diameter_integral(s_grid)
    prob._dint_L = float(beam._diameter_integral(L)[0])
    prob._D_q, prob._D_c = beam.diameter(prob.uq * L), beam.diameter(prob.u_coll * L)
    prob._dint_q = beam._diameter_integral(prob.uq * L)
    prob._dint_c = beam._diameter_integral(prob.u_coll * L)


def ratio_sym(prob, p):
    """E I / (E pi d_root^4 / 64) at the collocation points (CasADi column)."""
    d0, t = p[_IDX["d_root"]], p[_IDX["wall"]]
    if prob.linear:
        D = d0 + (p[_IDX["d_tip"]] - d0) * ca.DM(prob.u_coll)
    else:
        D = ca.DM(prob._D_grid[prob._coll_points()])
    return tube_d4(D, t) / d0**4


def weight_span_sym(prob, p, u, wline):
    """wline pi t (int_u^1 D - t L (1 - u)) [N] at the numeric points u (CasADi column)."""
    t, L = p[_IDX["wall"]], p[_LEN]
    one_u = ca.DM(1.0 - np.asarray(u, float))
    if prob.linear:
        d0 = p[_IDX["d_root"]]
        dd = p[_IDX["d_tip"]] - d0
        uu = ca.DM(u)
        dspan = L * (d0 * one_u + dd * (ca.DM.ones(uu.shape[0]) - uu**2) / 2)
    else:
        dspan = ca.DM(prob._dint_L - prob._dint_grid[prob._coll_points()])
    return wline * np.pi * t * (dspan - t * L * one_u)


def geometry(prob, which, u, key):
    """(E I / E I_root-scale, A_int(L) - A_int(u) [m^3]) at the "q" or "c" points (NumPy)."""
    L, d0, d1, t = key
    if prob.linear:
        D = d0 + (d1 - d0) * u
        dspan = L * (d0 * (1 - u) + (d1 - d0) * (1 - u**2) / 2)
    else:
        D = prob._D_q if which == "q" else prob._D_c
        dspan = prob._dint_L - (prob._dint_q if which == "q" else prob._dint_c)
    return tube_d4(D, t) / d0**4, np.pi * t * (dspan - t * L * (1 - u))


def span(prob, beam, s, key):
    """A_int(L) - A_int(s) [m^3] at arc lengths s [m] (NumPy)."""
    L, d0, d1, t = key
    u = s / L
    if prob.linear:
        dspan = L * (d0 * (1 - u) + (d1 - d0) * (1 - u**2) / 2)
    else:
        dspan = prob._dint_L - beam._diameter_integral(s).reshape(s.shape)
    return np.pi * t * (dspan - t * (L - s))
