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
    intervals graded toward the thin tip) of the nondimensional equations (lengths
    by L, moments by E I_root / L, forces by E I_root / L^2), assembled symbolically
    in CasADi and solved as one square root-finding problem.  Every solve carries an
    a posteriori estimate of its tip error (adjoint-weighted defect) and doubles its
    mesh until the estimate meets ``tol_position``; it reports the stability of the
    equilibrium (Hessian of the total potential).  Derivatives with respect to every
    load, material and geometry parameter follow exactly from CasADi AD and the
    implicit function theorem (:meth:`ElasticaSolution.sensitivity`,
    :meth:`ElasticaSolution.derivative_at`).
``"shooting"``
    The paper's method: :func:`scipy.integrate.solve_ivp` from the clamp and
    :func:`scipy.optimize.root` on the unknown clamp moment and tip force.
``"solve_bvp"``
    :func:`scipy.integrate.solve_bvp`, an independent cross-check.
"""

from ._results import (PARAMETERS, TUBE_PARAMETERS, ElasticaSensitivity, ElasticaSolution, ElasticaState,
                       ElasticaSweep, ErrorEstimate)
from ._solve import solve_elastica, solve_elastica_sweep

__all__ = [
    "PARAMETERS",
    "TUBE_PARAMETERS",
    "ElasticaState",
    "ElasticaSolution",
    "ElasticaSensitivity",
    "ElasticaSweep",
    "ErrorEstimate",
    "solve_elastica",
    "solve_elastica_sweep",
]
