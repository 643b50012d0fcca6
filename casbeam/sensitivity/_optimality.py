"""Scale-invariant first-order optimality check of a bounded least-squares fit.

Private helper of :mod:`casbeam.sensitivity.calibration`.  ``scipy.optimize.least_squares``
may stop on its ``ftol`` (relative cost change) before its gradient test; the calibration
then re-checks stationarity itself.  An absolute test on the gradient ``g = J^T r`` is not
invariant to the weighting of the residuals: with residuals ``(f - f_meas) / sigma_i``
(noise-weighted, ``|r|^2 ~ m - n``) the same optimum has a gradient ~50 times larger than
with relative residuals, and the fit was reported as failed.

The test here is the cosine between each free column of the Jacobian and the residual,
``|g_k| <= rtol |J_k| |r|``: invariant to a scaling of the residuals (weights), of each
parameter (units), and zero exactly at a stationary point.  The tolerance follows the
stopping rule: a relative cost change below ``ftol`` after a Gauss-Newton step bounds the
squared cosine of the residual with the Jacobian's range by about ``ftol``, so the cosine of
a converged fit is ``O(sqrt(ftol))``; :func:`optimality_tolerance` allows 10 times that
(at least 1e-6, at most 0.1).  An exact fit (zero residual up to rounding) has cosines of
rounding noise; it passes when its Gauss-Newton step is below the same tolerance relative to
the parameters (scaled by their start values in the calibration).  Bounds as in scipy's
``trf`` (Coleman-Li): a gradient that pushes towards a bound is weighed by the distance to
it, so a parameter converging onto its bound (which ``trf`` approaches only asymptotically)
is a KKT point, not a failure.  Measured on the paper's calibrations at ``ftol = 1e-10``: the
cosines are 1e-7 .. 1.2e-6, weighted or not, against the tolerance 1e-4.
"""

from __future__ import annotations

import numpy as np

__all__ = ["first_order_optimal", "optimality_cosines", "optimality_tolerance"]


def optimality_tolerance(ftol: float) -> float:
    """Tolerance on the gradient cosine for a fit stopped at relative cost change ``ftol``.

    Examples
    --------
    >>> optimality_tolerance(1e-10), optimality_tolerance(1e-6)
    (0.0001, 0.01)
    """
    return float(min(0.1, max(1e-6, 10.0 * np.sqrt(max(float(ftol), 0.0)))))


def optimality_cosines(J, r, g=None) -> np.ndarray:
    """``|g_k| / (|J_k| |r|)`` per parameter (0 for a zero column or residual).

    Parameters
    ----------
    J : array_like (m, n)
        Jacobian of the (weighted) residuals.
    r : array_like (m,)
        Residuals.
    g : array_like (n,), optional
        Gradient of the cost (default ``J^T r``; a robust loss passes its own).

    Examples
    --------
    >>> import numpy as np
    >>> optimality_cosines(np.eye(2), np.array([0.0, 2.0])).tolist()
    [0.0, 1.0]
    """
    J, r = np.asarray(J, float), np.asarray(r, float)
    g = J.T @ r if g is None else np.asarray(g, float)
    den = np.linalg.norm(J, axis=0) * np.linalg.norm(r)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, np.abs(g) / np.where(den > 0, den, 1.0), 0.0)


def first_order_optimal(J, r, x, lo, hi, *, ftol: float, g=None) -> bool:
    """Whether ``x`` is a first-order (KKT) point of ``min |r|^2 / 2`` on ``lo <= x <= hi``.

    A gradient pushing towards a bound is scaled by the distance to it over ``max(|x_k|, 1)``
    (Coleman-Li, as scipy's ``trf``: at the bound it is exempt); every parameter needs
    ``|g_k| min(1, d_k / max(|x_k|, 1)) <= tol |J_k| |r|`` with ``tol =
    optimality_tolerance(ftol)``, or a Gauss-Newton step ``|(J^+ r)_k| <= tol |x_k|`` (an
    exact fit, whose residual is rounding noise).

    Parameters
    ----------
    J, r : array_like
        Jacobian (m, n) and residuals (m,) at ``x`` (any weighting, any parameter scaling).
    x, lo, hi : array_like (n,)
        Point and bounds in the same scaling as ``J``'s columns.
    ftol : float
        The solver's relative cost tolerance.
    g : array_like (n,), optional
        Gradient (default ``J^T r``).

    Returns
    -------
    bool

    Examples
    --------
    >>> import numpy as np
    >>> J = np.array([[1.0], [1.0]])
    >>> first_order_optimal(J, np.array([1.0, -1.0]), [0.5], [-np.inf], [np.inf], ftol=1e-10)
    True
    >>> first_order_optimal(J, np.array([1.0, 1.0]), [0.5], [-np.inf], [np.inf], ftol=1e-10)
    False
    """
    J, r = np.asarray(J, float), np.asarray(r, float)
    x, lo, hi = (np.asarray(a, float) for a in (x, lo, hi))
    g = J.T @ r if g is None else np.asarray(g, float)
    # Coleman-Li scaling (as scipy's trf): a gradient pushing towards a bound counts with the
    # distance to that bound, relative to the parameter's scale max(|x|, 1) (the calibration
    # scales parameters by their start values); trf approaches a bound only asymptotically
    with np.errstate(invalid="ignore"):
        dist = np.where(g > 0, x - lo, np.where(g < 0, hi - x, np.inf))
    factor = np.minimum(1.0, np.maximum(dist, 0.0) / np.maximum(np.abs(x), 1.0))
    active = factor == 0.0
    tol = optimality_tolerance(ftol)
    ok = optimality_cosines(J, r, g) * factor <= tol
    free = ~active
    if not np.all(ok[free]) and np.any(free):
        # an exact fit (|r| at rounding level) has cosines of rounding noise: accept it when
        # the Gauss-Newton step of the free parameters is negligible relative to them
        step = np.linalg.lstsq(J[:, free], r, rcond=None)[0]
        ok[free] |= np.abs(step) <= tol * np.maximum(np.abs(x[free]), 1e-300)
    return bool(np.all(ok[free]))
