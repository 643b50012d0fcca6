"""Exceptions and warnings raised by casbeam.

Bad *input* raises the built-in :class:`ValueError` or :class:`TypeError`
(naming the argument, its value and the allowed range).  Failures of a
*solver* on valid input raise a subclass of :class:`CasbeamError` that says
what failed and what to try next.
"""

from __future__ import annotations

import math

__all__ = [
    "AccuracyWarning",
    "AssumptionError",
    "CasbeamError",
    "CasbeamWarning",
    "ConvergenceError",
    "DesignError",
    "DesignWarning",
    "InaccurateSolutionWarning",
    "NoEquilibriumError",
    "SynthesisError",
    "UnitsWarning",
    "UnstableSystemWarning",
    "UnstableEquilibriumWarning",
]


class CasbeamError(RuntimeError):
    """Base class of every casbeam solver failure.

    Examples
    --------
    Catch any casbeam solver failure (but not bad-input ``ValueError``) with one clause:

    >>> from casbeam import CasbeamError, SynthesisError
    >>> try:
    ...     raise SynthesisError("gamma search found no feasible level; relax the weights")
    ... except CasbeamError as err:
    ...     print(type(err).__name__)
    SynthesisError
    """


class ConvergenceError(CasbeamError):
    """A nonlinear or iterative solver did not converge.

    Attributes
    ----------
    residual : float
        Infinity norm of the residual at the last iterate (NaN if unknown).
    hint : str
        What to try next (continuation, more intervals, a warm start, ...).

    Examples
    --------
    >>> from casbeam import ConvergenceError
    >>> err = ConvergenceError("Newton did not converge", residual=1e-3,
    ...                        hint="use tension continuation")
    >>> str(err)
    'Newton did not converge (residual 1.000e-03). Hint: use tension continuation'
    >>> err.residual, err.hint
    (0.001, 'use tension continuation')
    """

    def __init__(self, message: str, *, residual: float = float("nan"), hint: str = ""):
        self.residual = float(residual)
        self.hint = hint
        full = message
        if not math.isnan(self.residual):
            full += f" (residual {residual:.3e})"
        if hint:
            full += f". Hint: {hint}"
        super().__init__(full)


class SynthesisError(CasbeamError):
    """A controller synthesis failed (infeasible, numerically broken, ...).

    Examples
    --------
    >>> from casbeam import CasbeamError, SynthesisError
    >>> issubclass(SynthesisError, CasbeamError)
    True
    """


class DesignError(CasbeamError):
    """No controller meets the design targets; the message names the physical limit.

    Raised by the automatic design when every candidate fails the verification gate
    (:func:`casbeam.control.verification.verify_controller`), e.g. when keeping the cable
    taut under the design disturbance needs more pretension than the rod has.

    Examples
    --------
    >>> from casbeam.errors import CasbeamError, DesignError
    >>> try:
    ...     raise DesignError("keeping the cable taut needs 14.9 N of pretension; "
    ...                       "this rod has 3 N")
    ... except CasbeamError as err:
    ...     print(type(err).__name__)
    DesignError
    """


class AssumptionError(SynthesisError, ValueError):
    """A structural assumption of a synthesis method is violated (rank, stabilisability, ...).

    It is both a :class:`SynthesisError` and a :class:`ValueError` (the plant given is
    unsuitable for the method).

    Examples
    --------
    >>> from casbeam import AssumptionError
    >>> try:
    ...     raise AssumptionError("D12 has rank 0 < 1 (ncon); add a control weight")
    ... except ValueError as err:
    ...     print(err)
    D12 has rank 0 < 1 (ncon); add a control weight
    """


class CasbeamWarning(UserWarning):
    """Base class of casbeam warnings.

    Examples
    --------
    Silence every casbeam warning (not recommended) or turn them into errors:

    >>> import warnings
    >>> from casbeam import CasbeamWarning
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("error", CasbeamWarning)
    ...     try:
    ...         warnings.warn("check the residual", CasbeamWarning)
    ...     except CasbeamWarning as w:
    ...         print(w)
    check the residual
    """


class InaccurateSolutionWarning(CasbeamWarning):
    """A solver reported an inaccurate solution; the result was kept but check its residual.

    Examples
    --------
    >>> import warnings
    >>> from casbeam import InaccurateSolutionWarning
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     warnings.warn("SDP status optimal_inaccurate", InaccurateSolutionWarning)
    >>> caught[0].category.__name__
    'InaccurateSolutionWarning'
    """


class NoEquilibriumError(ConvergenceError):
    """The requested loads have no equilibrium connected to the unloaded rod.

    Raised by the statics when the load path ends: the tip reaches the cable anchor (a
    constant-tension cable of zero length has no direction) or the path turns back at a
    limit point (fold).

    Attributes
    ----------
    load_factor : float
        Fraction of the requested load where the path ended (NaN if unknown).
    tension : float
        Cable tension there [N] (NaN without a cable).

    Examples
    --------
    >>> from casbeam import NoEquilibriumError, ConvergenceError
    >>> err = NoEquilibriumError("no equilibrium: the tip reaches the anchor at load factor "
    ...                          "0.0265 (tension 26.5 N)", load_factor=0.0265, tension=26.5,
    ...                          hint="reduce the tension or move the anchor")
    >>> isinstance(err, ConvergenceError), err.load_factor
    (True, 0.0265)
    """

    def __init__(self, message: str, *, load_factor: float = float("nan"),
                 tension: float = float("nan"), residual: float = float("nan"), hint: str = ""):
        self.load_factor = float(load_factor)
        self.tension = float(tension)
        super().__init__(message, residual=residual, hint=hint)


class DesignWarning(CasbeamWarning):
    """A controller misses a design target (stability, margin, RMS, compliance, slack, ...).

    Issued by :func:`casbeam.control.verification.verify_controller` with the measured
    numbers and what to try; the result still carries every number.

    Examples
    --------
    >>> import warnings
    >>> from casbeam.errors import CasbeamWarning, DesignWarning
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     warnings.warn("RMS ratio 1.37 >= 1", DesignWarning)
    >>> issubclass(caught[0].category, CasbeamWarning)
    True
    """


class AccuracyWarning(CasbeamWarning):
    """A converged result misses its accuracy tolerance (the estimate is in the message).

    Examples
    --------
    >>> import warnings
    >>> from casbeam import AccuracyWarning, CasbeamWarning
    >>> issubclass(AccuracyWarning, CasbeamWarning)
    True
    """


class UnstableEquilibriumWarning(CasbeamWarning):
    """The computed equilibrium is unstable (the total potential is not a minimum there).

    Examples
    --------
    >>> from casbeam import UnstableEquilibriumWarning, CasbeamWarning
    >>> issubclass(UnstableEquilibriumWarning, CasbeamWarning)
    True
    """


class UnitsWarning(CasbeamWarning):
    """An input is valid but implausible for its SI unit (most often a unit slip); the
    message names the field and says "did you mean ...?".

    Examples
    --------
    >>> import warnings
    >>> from casbeam.errors import CasbeamWarning, UnitsWarning
    >>> issubclass(UnitsWarning, CasbeamWarning)
    True
    """


class UnstableSystemWarning(CasbeamWarning):
    """:func:`casbeam.hinfnorm` of a system with a pole on or right of the imaginary axis: the
    H-infinity norm is infinite (the message names the poles).

    Examples
    --------
    >>> import warnings
    >>> from casbeam import hinfnorm
    >>> from casbeam.lti import LTISystem
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     hinfnorm(LTISystem([[0.5]], [[1.0]], [[1.0]], [[0.0]]))
    (inf, nan)
    >>> w[0].category.__name__, "0.5" in str(w[0].message)
    ('UnstableSystemWarning', True)
    """
