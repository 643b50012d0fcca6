"""H-infinity analysis and synthesis: norm, Riccati and LMI synthesis, weights, generalized plants.

Entry points: :func:`hinfnorm`, :func:`hinfsyn` (``method="riccati"`` or ``"lmi"``),
:func:`hinfsyn_state_feedback`, :func:`hinfsyn_multimodel`, the weight builders
(:func:`makeweight`, ...) and the generalized-plant builders (:func:`mixed_sensitivity_plant`,
:func:`disturbance_rejection_plant`).  Conventions: continuous time, ``u = K y``, closed loop
``F_l(P, K)``; see ``docs/hinf.md``.
"""

from __future__ import annotations

from .. import _threads
from ._common import HinfResult
from .lmi import hinfsyn_lmi
from .lmi_multimodel import (
    MultiModelResult,
    hinfsyn_multimodel,
    hinfsyn_multimodel_output,
    hinfsyn_state_feedback,
)
from .norm import NormBracket, hinfnorm, hinfnorm_bracket
from .plant import disturbance_rejection_plant, mixed_sensitivity_plant
from .riccati import hinfsyn_riccati
from .lmi_regions import LMIDesign, h2hinfsyn, hinfsyn_regional, multimodel_state_feedback
from .structured import StructuredResult, balanced_truncation, hinfstruct
from .weights import highpass_weight, lowpass_weight, makeweight, performance_weight

__all__ = [
    "HinfResult",
    "LMIDesign",
    "MultiModelResult",
    "StructuredResult",
    "balanced_truncation",
    "disturbance_rejection_plant",
    "h2hinfsyn",
    "highpass_weight",
    "hinfnorm",
    "hinfnorm_bracket",
    "NormBracket",
    "hinfsyn",
    "hinfsyn_lmi",
    "hinfsyn_multimodel",
    "hinfsyn_multimodel_output",
    "hinfsyn_regional",
    "hinfsyn_riccati",
    "hinfsyn_state_feedback",
    "hinfstruct",
    "lowpass_weight",
    "makeweight",
    "mixed_sensitivity_plant",
    "multimodel_state_feedback",
    "performance_weight",
]

_METHODS = ("riccati", "lmi")


@_threads.limited
def hinfsyn(P, nmeas: int, ncon: int, method: str = "riccati", gamma_tol: float = 1e-6,
            **options) -> HinfResult:
    """H-infinity optimal output-feedback controller for a generalized plant.

    Parameters
    ----------
    P : LTISystem, python-control StateSpace or (A, B, C, D)
        Generalized plant ``[w; u] -> [z; y]``: the last ``ncon`` inputs are the controls u and
        the last ``nmeas`` outputs are the measurements y (continuous time).
    nmeas, ncon : int
        Numbers of measurements and controls.
    method : {"riccati", "lmi"}
        Case-insensitive (``"LMI"``, ``"Riccati"``).
        ``"riccati"``: Glover-Doyle two-Riccati formulas with gamma bisection (needs D12 full
        column rank, D21 full row rank and the imaginary-axis conditions; fast).
        ``"lmi"``: Gahinet-Apkarian projected LMIs in CVXPY (no rank assumptions: singular
        plants are fine; stabilisability/detectability checked first; options
        ``solver="CLARABEL"|"SCS"``, ``backoff``, ``solver_options``; see
        :func:`hinfsyn_lmi`).
    gamma_tol : float
        Relative bisection tolerance of the Riccati method (ignored by ``"lmi"``, whose
        accuracy is the SDP solver's).
    **options
        Passed to :func:`hinfsyn_riccati` (``gamma_min``, ``gamma_max``, ``max_iter``,
        ``regularize`` for singular plants) or
        :func:`hinfsyn_lmi`.

    Returns
    -------
    HinfResult
        ``controller`` (``u = K y``), certified ``gamma``, ``closed_loop`` and its
        independently computed ``closed_loop_norm <= gamma (1 + 1e-6)``.

    Raises
    ------
    ValueError, TypeError
        Bad partition sizes, non-finite matrices, unknown method.
    AssumptionError
        A structural assumption of the Riccati method fails (named in the message).
    SynthesisError
        Infeasible gamma range, solver failure, or a controller failing verification.

    Examples
    --------
    >>> P = ([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 1.0], [1.0, 0.0]])
    >>> r = hinfsyn(P, 1, 1)              # gamma_opt = 0: the state can be reconstructed exactly
    >>> r.closed_loop_norm < 1e-6
    True
    """
    if not isinstance(method, str) or method.lower() not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    if method.lower() == "riccati":
        return hinfsyn_riccati(P, nmeas, ncon, gamma_tol=gamma_tol, **options)
    return hinfsyn_lmi(P, nmeas, ncon, **options)
