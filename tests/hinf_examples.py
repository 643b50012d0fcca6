"""Shared H-infinity test plants with known optimal gammas (published or derived by hand).

Each example is a small frozen record: the generalized plant (A, B, C, D), the partition and
the optimal gamma with the precision to which it is known.  Derivations of the analytic
optima are in the docstrings so a reviewer can check them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from casbeam.hinf import mixed_sensitivity_plant, performance_weight
from casbeam.lti import LTISystem


@dataclass(frozen=True)
class Example:
    name: str
    plant: LTISystem
    nmeas: int
    ncon: int
    gamma_opt: float
    gamma_abs_precision: float      # how precisely gamma_opt is known (published digits)
    source: str


def sp_example_2_11() -> Example:
    """Skogestad & Postlethwaite, Multivariable Feedback Control (2nd ed.), Example 2.11.

    G = 200 / ((10 s + 1)(0.05 s + 1)^2), Wp = (s/M + wb)/(s + wb A), M = 1.5, wb = 10,
    A = 1e-4, Wu = 1; S/KS mixed sensitivity.  The book reports gamma_opt = 1.37 (two
    decimals), as does python-control's test suite (``robust_test.py``, atol 1e-2).
    """
    # G = 200 / (0.025 s^3 + 10.5 s^2 ... ) built as a series of first-order lags (exact)
    lag = lambda tau: LTISystem([[-1.0 / tau]], [[1.0]], [[1.0 / tau]], [[0.0]])
    from casbeam.lti import series
    G = series(series(lag(10.0), lag(0.05)), lag(0.05))
    G = LTISystem(G.A, G.B, 200.0 * G.C, 200.0 * G.D)
    P = mixed_sensitivity_plant(G, performance_weight(1.5, 10.0, 1e-4), 1.0)
    return Example("S&P Example 2.11", P, 1, 1, 1.37, 0.005, "Skogestad & Postlethwaite Ex. 2.11")


def scalar_output_feedback(a: float) -> Example:
    """x' = a x + w1 + u, z = [x; u], y = x + w2 (D11 = 0, D12 = [0; 1], D21 = [0 1]).

    DGKF: X solves (1 - g^-2) X^2 - 2 a X - 1 = 0, X = (a + sqrt(a^2 + q)) / q with
    q = 1 - g^-2; by symmetry Y = X; the binding condition rho(XY) = X^2 < g^2 gives
    sqrt(a^2 + q) = g q - a  ->  g^2 - 2 a g - 2 = 0, i.e. gamma_opt = a + sqrt(a^2 + 2)
    (sqrt(2) for a = 0, the classical value).
    """
    P = LTISystem([[a]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
                  [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    return Example(f"scalar output feedback a={a}", P, 1, 1, a + math.sqrt(a * a + 2.0), 1e-12,
                   "derived (DGKF conditions)")


def scalar_state_feedback(a: float) -> tuple[LTISystem, float]:
    """x' = a x + w + u, z = [x; u], u = F x, a < 0.

    T(s) = [1; F] / (s - a - F) peaks at w = 0: g^2 = (1 + (al + a)^2) / al^2 with
    al = -(a + F) > 0; d/d al = 0 gives al = -a - 1/a, so gamma_opt = 1 / sqrt(1 + a^2)
    at F = 1/a.  (For a >= 0 the infimum 1 is not attained.)
    """
    if a >= 0:
        raise ValueError("the optimum is attained only for a < 0")
    P = LTISystem([[a]], [[1.0, 1.0]], [[1.0], [0.0]], [[0.0, 0.0], [0.0, 1.0]])
    return P, 1.0 / math.sqrt(1.0 + a * a)


def octave_example() -> Example:
    """python-control / Octave test plant: x' = -x + w + u, z = x + u, y = x + w.

    w = y - x is measurable, so the observer x^' = -2 x^ + y + u reconstructs x exactly and
    u = -x^ makes z = x - x^ = 0: gamma_opt = 0 (K = (-3, 1, -1, 0), as Octave/SB10AD return).
    """
    P = LTISystem([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 1.0], [1.0, 0.0]])
    return Example("Octave SB10AD example", P, 1, 1, 0.0, 1e-6, "python-control robust_test.py")


def random_plant(seed: int, n: int = 4, m1: int = 2, m2: int = 1, p1: int = 2, p2: int = 1,
                 d11: bool = False, d22: bool = False) -> LTISystem:
    """Random stabilisable/detectable plant with D12 full column rank, D21 full row rank."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) - 0.5) * np.eye(n)   # some unstable modes (Re = 0.5)
    B1 = rng.standard_normal((n, m1))
    B2 = rng.standard_normal((n, m2))
    C1 = rng.standard_normal((p1, n))
    C2 = rng.standard_normal((p2, n))
    D11 = 0.3 * rng.standard_normal((p1, m1)) if d11 else np.zeros((p1, m1))
    D12 = np.vstack([np.zeros((p1 - m2, m2)), np.eye(m2)]) + 0.1 * rng.standard_normal((p1, m2))
    D21 = np.hstack([np.zeros((p2, m1 - p2)), np.eye(p2)]) + 0.1 * rng.standard_normal((p2, m1))
    D22 = 0.2 * rng.standard_normal((p2, m2)) if d22 else np.zeros((p2, m2))
    return LTISystem(A, np.hstack([B1, B2]), np.vstack([C1, C2]),
                     np.block([[D11, D12], [D21, D22]]))


def modal_chain_plant(nmodes: int = 3, seed: int = 0) -> LTISystem:
    """Lightly damped flexible structure (modes 5..150 rad/s, 1 % damping) in the Figure-8
    disturbance-rejection structure: Wp low-pass, Wu high-pass, Wn = 1e-2 (order 2 nmodes + 2)."""
    from casbeam.hinf import disturbance_rejection_plant, makeweight
    rng = np.random.default_rng(seed)
    wn = np.geomspace(5.0, 150.0, nmodes)
    A = np.zeros((2 * nmodes, 2 * nmodes))
    B = np.zeros((2 * nmodes, 2))
    C = np.zeros((2, 2 * nmodes))
    for i, w in enumerate(wn):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0.0, w], [-w, -0.02 * w]]
        B[2 * i + 1] = rng.uniform(0.5, 1.5, 2) / (i + 1)
        C[:, 2 * i] = [rng.uniform(0.5, 1.5), rng.uniform(-1.0, 1.0)] / w
    G = LTISystem(A, B, C, np.zeros((2, 2)))
    return disturbance_rejection_plant(G, 1, 1, Wn=1e-2, Wp=makeweight(10.0, 3.0, 0.01),
                                       Wu=makeweight(0.05, 100.0, 10.0))


# ------------------------------------------------ random stable systems for hinfnorm
# Shared by tests/test_hinf_norm_fast.py and benchmarks/bench_hinfnorm.py (which puts tests/
# on sys.path, as its other reference imports do), so both measure the same families.


def random_stable(rng: np.random.Generator, n: int, feedthrough: bool = False) -> LTISystem:
    """Dense stable 2 x 2 system of order ``n``: a Gaussian A shifted left until its
    abscissa is -U(0.05, 1); ``feedthrough`` draws a Gaussian D (else D = 0).  The draws are
    A, the shift, D (if any), B, C, in that order."""
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.05, 1.0)) * np.eye(n)
    D = rng.standard_normal((2, 2)) if feedthrough else np.zeros((2, 2))
    return LTISystem(A, rng.standard_normal((n, 2)), rng.standard_normal((2, n)), D)


def random_modal(rng: np.random.Generator, k: int, zeta: float,
                 feedthrough: bool = False) -> LTISystem:
    """Lightly damped modal chain, ``k`` modes at U(1, 100) rad/s with damping ratio ``zeta``
    (blocks ``[[-zeta w, w], [-w, -zeta w]]``), 2 x 2, Gaussian B and C; ``feedthrough``
    draws a Gaussian D after C (else D = 0)."""
    wn = np.sort(rng.uniform(1.0, 100.0, k))
    A = np.zeros((2 * k, 2 * k))
    for i, w in enumerate(wn):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[-zeta * w, w], [-w, -zeta * w]]
    B, C = rng.standard_normal((2 * k, 2)), rng.standard_normal((2, 2 * k))
    D = rng.standard_normal((2, 2)) if feedthrough else np.zeros((2, 2))
    return LTISystem(A, B, C, D)
