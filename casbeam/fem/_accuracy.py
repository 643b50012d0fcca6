"""Mesh error of the FE frequencies: Richardson estimates and the error-controlled mesh (private).

On a straight rod cubic Hermite elements converge in the frequencies as ``h^4`` (``h`` the
element length), but on a curved static shape the straight elements' geometry error
dominates and the rate is ``h^2``: measured 1.94-2.18 on the paper's config 3 and 1.97-2.04
on a full loop (meshes 10-160, tests/test_modal.py).  With the frequencies ``f_h`` and
``f_{h/2}`` of a mesh and of its bisection, the error of ``f_h`` is
``|f_h - f_{h/2}| 2^p / (2^p - 1)`` and that of ``f_{h/2}`` is ``|f_h - f_{h/2}| / (2^p - 1)``
with ``p = 2`` (conservative on straight rods); once three meshes are available the rate is
measured per mode (clipped to 1..4).

The eigenvalues here only choose a mesh, so this module solves them itself (a dense
``eigh`` or a shift-invert ``eigsh``) rather than importing the modal stage above it.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import scipy.linalg as sla

from ..errors import InaccurateSolutionWarning

#: Convergence rate of the frequencies in the element size on curved shapes (measured).
RATE = 2.0

_START = 10  # the paper's mesh: "auto" never returns fewer elements


def refined(model, build_on_static, factor: int = 2):
    """The model rebuilt on its static solution with every element split in ``factor``.

    ``build_on_static(static, s_nodes, options)`` is the FE builder of ``_model`` (passed in,
    so that this module does not import the one that calls it).
    """
    if model.static is None or model._options is None:
        raise ValueError("a frequency error estimate needs an FEModel built by "
                         "build_fe_model(static, ...) (it re-meshes the static shape); this "
                         "model was built from a bare geometry")
    s = np.asarray(model.s_nodes)
    t = np.arange(1, factor) / factor
    inner = (s[:-1, None] + t[None, :] * np.diff(s)[:, None]).ravel()
    s_fine = np.sort(np.concatenate([s, inner]))
    return build_on_static(model.static, s_fine, model._options)


def lowest_frequencies(model, k: int) -> np.ndarray:
    """The ``k`` lowest natural frequencies [Hz] (sqrt of |lambda| for negative ones)."""
    k = min(k, model.n_dof - 1)
    if model._dense is not None:
        Kd, Md = model._dense
        dk, dm = np.diagonal(Kd), np.diagonal(Md)
        dg = dk + dm * max(float(np.mean(dk / dm)), 0.0)
        sc = 1.0 / np.sqrt(np.where(dg > 0, dg, 1.0))
        S = sc[:, None] * sc[None, :]
        lam = sla.eigh(Kd * S, Md * S, subset_by_index=(0, k - 1), eigvals_only=True,
                       check_finite=False)
    else:
        import scipy.sparse.linalg as spla   # lazy: 25 ms at import, for large models only

        lam = np.sort(spla.eigsh(model.K.tocsc(), k=k, M=model.M.tocsr(), sigma=-1.0,
                                 which="LM", return_eigenvectors=False, tol=1e-12))
    return np.sqrt(np.abs(lam)) / (2.0 * np.pi)


def richardson(f_coarse, f_fine, rate=RATE):
    """Error estimates of the coarse and of the fine frequencies [same unit as f]."""
    q = 2.0**rate
    d = np.abs(np.asarray(f_coarse) - np.asarray(f_fine))
    return d * q / (q - 1.0), d / (q - 1.0)


def auto_model(static, options, rtol: float, n_check: int, build_on_static, max_elements: int):
    """Uniform mesh from 10 elements up, doubled until the lowest ``n_check`` frequencies'
    estimated relative error is <= ``rtol``; the estimate is stored on the model.

    ``build_on_static`` and ``max_elements`` come from ``_model`` (see :func:`refined`).
    """
    L = static.beam.length

    def build(n):
        return build_on_static(static, np.linspace(0.0, L, n + 1), options)

    n = _START
    coarse = build(n)
    f_c = lowest_frequencies(coarse, n_check)
    f_prev = None
    while True:
        fine = build(2 * n)
        f_f = lowest_frequencies(fine, n_check)
        k = min(f_c.size, f_f.size)
        rate = np.full(k, RATE)
        if f_prev is not None:
            k = min(k, f_prev.size)
            rate = rate[:k]
            with np.errstate(divide="ignore", invalid="ignore"):
                measured = np.log2(np.abs(f_prev[:k] - f_c[:k]) / np.abs(f_c[:k] - f_f[:k]))
            rate = np.where(np.isfinite(measured), np.clip(measured, 1.0, 4.0), RATE)
        e_c, e_f = richardson(f_c[:k], f_f[:k], rate)
        rel_c, rel_f = e_c / f_f[:k], e_f / f_f[:k]
        if np.max(rel_c) <= rtol:
            return _with_error(coarse, rel_c)
        if np.max(rel_f) <= rtol:
            return _with_error(fine, rel_f)
        if 4 * n > max_elements:
            warnings.warn(
                f"n_elements='auto': the estimated relative frequency error is still "
                f"{np.max(rel_f):.1e} > frequency_rtol = {rtol:.1e} with {2 * n} elements "
                f"(the mesh budget MAX_ELEMENTS = {max_elements} is reached); returning that "
                "mesh. Loosen frequency_rtol or check the static solution",
                InaccurateSolutionWarning, stacklevel=4)
            return _with_error(fine, rel_f)
        f_prev, f_c, coarse, n = f_c, f_f, fine, 2 * n


def _with_error(model, rel):
    rel = np.array(rel, dtype=float)
    rel.setflags(write=False)
    return dataclasses.replace(model, relative_frequency_error=rel)
