"""Central-difference check of a calibration model's exact Jacobian (shared by the physics
option tests: the hanging weight, the cable string)."""

from __future__ import annotations

import numpy as np


def assert_jacobian_is_exact(model, cases, theta, measured_only: bool = False) -> None:
    """Every column of ``model.evaluate(theta)``'s Jacobian against central differences.

    ``h = 1e-4 theta_k``: truncation ~1e-8 of the column, rounding ~1e-12 f / h, so
    ``rtol = 1e-5`` with an absolute floor of 1e-5 of the column's largest entry (the measured
    agreement is 4e-7 or better).  ``measured_only`` compares the rows that have a
    measurement (a model with appended DOFs pairs only those)."""
    theta = np.asarray(theta, dtype=float)
    f, J = model.evaluate(theta)
    by_name = {c.name: c for c in cases}
    for k in range(theta.size):
        h = 1e-4 * theta[k]
        step = h * np.eye(theta.size)[k]
        fp, _ = model.evaluate(theta + step, jacobian=False)
        fm, _ = model.evaluate(theta - step, jacobian=False)
        for c in f:
            fd = (fp[c] - fm[c]) / (2 * h)
            ok = (np.isfinite(by_name[c].measured_hz) if measured_only
                  else np.ones(fd.shape, bool))
            np.testing.assert_allclose(J[c][ok, k], fd[ok], rtol=1e-5,
                                       atol=1e-5 * np.abs(fd).max() + 1e-9 * f[c].max() / theta[k])
