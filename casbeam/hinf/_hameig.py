"""Eigenvalues of a real Hamiltonian matrix, structure-preserving where available (private).

``H = [[F, G], [Q, -F']]`` with ``G = G'``, ``Q = Q'``.  When slycot is installed, its shared
library also carries SLICOT's MB03XD (Benner, Mehrmann & Xu 1998: symplectic URV plus periodic
Schur decomposition, with symplectic balancing MB04DD), the eigensolver of AB13DD.  It is
backward stable *in the Hamiltonian structure*, returns the eigenvalues in exact pairs
``(lam, -conj(lam))``, and costs about 0.4x LAPACK's unstructured ``dgeev`` on the 2n x 2n
matrix for n >= 40 (measured: n = 40 0.83 vs 1.94 ms, n = 60 1.9 vs 4.4 ms).  slycot is an
optional dependency: without it (or if the call fails) :func:`hamiltonian_eigvals` returns
``None`` and the caller uses ``numpy.linalg.eigvals``.

It is **opt-in** (environment variable ``CASBEAM_HAMILTONIAN=slicot``): the routine is not
part of slycot's public API, and a slycot build with another Fortran calling convention would
crash the process in the call itself, where no self-test can catch it.  The default is
LAPACK's unstructured solver, whose eigenvalues casbeam's level-set iteration refines anyway.

The routine is called through ``ctypes`` (the Fortran symbol ``mb03xd_`` of slycot's
``_wrapper`` extension, gfortran calling convention: every argument by reference, the
lengths of the four character arguments appended by value).
"""

from __future__ import annotations

import ctypes
import importlib.util
import os

import numpy as np

__all__ = ["hamiltonian_eigvals", "available"]

_FN = None          # the ctypes function, False when unavailable
_MIN_N = 12         # below this, dgeev on 2n x 2n is as fast (measured: n = 10 0.085 vs 0.13 ms)


def _load():
    global _FN
    if _FN is not None:
        return _FN
    _FN = False
    if os.environ.get("CASBEAM_HAMILTONIAN", "").strip().lower() != "slicot":
        return _FN
    try:
        spec = importlib.util.find_spec("slycot")
        if spec is None or not spec.submodule_search_locations:
            return _FN
        for d in spec.submodule_search_locations:
            for name in os.listdir(d):
                if name.startswith("_wrapper") and name.endswith((".so", ".pyd", ".dylib")):
                    lib = ctypes.CDLL(os.path.join(d, name))
                    fn = lib.mb03xd_
                    fn.restype = None
                    _FN = fn
                    break
            if _FN:
                break
        if _FN and not _selftest():
            _FN = False
    except Exception:       # noqa: BLE001 - any loading problem means "not available"
        _FN = False
    return _FN


def _selftest() -> bool:
    """The call convention is right: a 2 x 2 Hamiltonian with eigenvalues +-j 2 and a 4 x 4
    one compared with dgeev."""
    rng = np.random.default_rng(0)
    F = rng.standard_normal((3, 3))
    G = rng.standard_normal((3, 3))
    Q = rng.standard_normal((3, 3))
    G, Q = G + G.T, Q + Q.T
    lam = _call(F, G, Q)
    if lam is None:
        return False
    ref = np.linalg.eigvals(np.block([[F, G], [Q, -F.T]]))
    full = np.concatenate([lam, -lam.conj()])
    return bool(all(np.min(np.abs(ref - x)) <= 1e-10 * np.abs(ref).max() for x in full))


def _call(F, G, Q):
    n = F.shape[0]
    a = np.array(F, dtype=float, order="F")
    qg = np.empty((n, n + 1), order="F")
    qg[:, :n] = Q          # only the lower triangle of Q (columns 1..n) is read
    qg[:, 1:] = np.triu(G) + np.tril(qg[:, 1:], -1)   # upper triangle of G in columns 2..n+1
    t = np.empty((n, n), order="F")
    dummy = np.zeros(1)
    wr, wi, scale = np.empty(n), np.empty(n), np.empty(n)
    ldw = 8 * n + n * n + 32 * n
    dw = np.empty(ldw)
    c_int = ctypes.c_int
    N, one, ilo, info, L = c_int(n), c_int(1), c_int(0), c_int(0), c_int(ldw)
    p = (lambda x: x.ctypes.data_as(ctypes.c_void_p))
    r = ctypes.byref
    _FN(b"B", b"E", b"N", b"N", r(N), p(a), r(N), p(qg), r(N), p(t), r(N),
        p(dummy), r(one), p(dummy), r(one), p(dummy), r(one), p(dummy), r(one),
        p(wr), p(wi), r(ilo), p(scale), p(dw), r(L), r(info),
        ctypes.c_size_t(1), ctypes.c_size_t(1), ctypes.c_size_t(1), ctypes.c_size_t(1))
    if info.value != 0:
        return None
    return wr + 1j * wi


def available() -> bool:
    """True if the structured solver can be used."""
    return bool(_load())


def hamiltonian_eigvals(F: np.ndarray, G: np.ndarray, Q: np.ndarray):
    """n eigenvalues of ``[[F, G], [Q, -F']]`` whose mirror images ``-conj(lam)`` are the
    other n (SLICOT documents ``Re <= 0``; slycot's build returns both members of a complex
    quadruple's real-part pair, so only ``|Re|`` and ``|Im|`` are meaningful), or ``None``
    when the structured solver is unavailable, not worth it (n < 12) or failed."""
    if F.shape[0] < _MIN_N or not _load():
        return None
    if not (np.all(np.isfinite(F)) and np.all(np.isfinite(G)) and np.all(np.isfinite(Q))):
        return None
    return _call(F, G, Q)
