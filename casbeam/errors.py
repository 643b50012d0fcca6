"""Exceptions and warnings raised by casbeam.

Bad *input* raises the built-in :class:`ValueError` or :class:`TypeError`
(naming the argument, its value and the allowed range).  Failures of a
*solver* on valid input raise a subclass of :class:`CasbeamError` that says
what failed and what to try next.
"""

from __future__ import annotations

import math

__all__ = [
    "AssumptionError",
    "CasbeamError",
    "CasbeamWarning",
    "ConvergenceError",
    "InaccurateSolutionWarning",
    "SynthesisError",
]


class CasbeamError(RuntimeError):
    """Base class of every casbeam solver failure."""


class ConvergenceError(CasbeamError):
    """A nonlinear or iterative solver did not converge.

    Attributes
    ----------
    residual : float
        Infinity norm of the residual at the last iterate (NaN if unknown).
    hint : str
        What to try next (continuation, more intervals, a warm start, ...).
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
    """A controller synthesis failed (infeasible, numerically broken, ...)."""


class AssumptionError(SynthesisError, ValueError):
    """A structural assumption of a synthesis method is violated (rank, stabilisability, ...)."""


class CasbeamWarning(UserWarning):
    """Base class of casbeam warnings."""


class InaccurateSolutionWarning(CasbeamWarning):
    """A solver reported an inaccurate solution; the result was kept but check its residual."""
