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

Mesh accuracy: ``build_fe_model(static, n_elements="auto", frequency_rtol=...)`` doubles
the mesh until the Richardson estimate of the lowest frequencies' relative error meets the
tolerance (:attr:`FEModel.relative_frequency_error`); a fixed mesh whose elements span too much of
the static shape's rotation warns (:data:`MAX_ELEMENT_TURN`).

The subpackage: ``_elements`` (element matrices, frames, scatter), ``_model``
(:class:`FEModel`, builders, derivatives), ``_accuracy`` (mesh error estimate, auto mesh).
"""

from . import _elements
from ._model import (
    DOF_COMPONENTS,
    MAX_ELEMENT_TURN,
    MAX_ELEMENTS,
    FEModel,
    StaticNotConvergedError,
    build_fe_model,
    build_fe_model_from_geometry,
    fe_matrix_derivatives,
)
from ._physics import PHYSICS_OPTIONS

__all__ = ["DOF_COMPONENTS", "MAX_ELEMENT_TURN", "MAX_ELEMENTS", "PHYSICS_OPTIONS", "FEModel",
           "StaticNotConvergedError", "build_fe_model", "build_fe_model_from_geometry",
           "fe_matrix_derivatives"]

# private names older code and tests reach for (kept importable from casbeam.fem)
_gauss = _elements.gauss
_frames = _elements.frames
