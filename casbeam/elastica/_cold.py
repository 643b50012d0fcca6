"""The cold solve from a mesh's compiled library: its first solve without the SX problem.

Building a mesh's CasADi problem (the SX residual, its Jacobians, the root finder, the
tangent and adjoint solves) is most of the first solve of that mesh in a new process (about
50 ms of 60 on the paper's mesh).  With the opt-in cache of :mod:`._store`
(``CASBEAM_COMPILE=1``) a mesh whose library is cached is not built: the functions a cold
solve evaluates come from one compiled library, and the root finder is replaced by
:meth:`ColdLibrary.newton`, a Python loop over a compiled Newton step that reproduces
CasADi's ``newton`` root finder (no line search, QR) test for test.  The library holds

* ``cold_step``: ``(z, p) -> (J(z)^-1 g(z), |g(z)|_inf)`` on the condensed system, the
  root finder's Jacobian function and QR solve (the same SX Jacobian, the same CasADi QR
  code, so the same bits);
* ``tangent``, ``expand``, ``res_norm``, ``adjoint``: the mesh's own functions
  (:class:`~._collocation.Collocation`), which the cold solve, its error estimate and the
  solution's sensitivities evaluate.

Beside the library, the mesh's NumPy arrays (its bases, grid and the matrices of the
estimate and the energy Hessian, ``Collocation._arrays``: 3-5 ms of a first solve) are
stored and restored byte for byte (:func:`arrays`, :func:`save_arrays`).

Everything else (arclength continuation's full Jacobians, the warm path's functions, other
solvers' root finders) builds the SX problem on first use, as it would have been built
before (``Collocation.__getattr__``).  Any failure (no library, a corrupt one, a step that
raises or returns non-finite numbers) makes that call take the virtual machine, from the
same start, so results never depend on whether a library was there.
"""

from __future__ import annotations

import json
import math
import os
import zlib

import casadi as ca
import numpy as np

from . import _store
from ._numeric import _Numeric
from ._results import _NP

#: the library's name in the cache (one per mesh)
LIBRARY = "cold"
#: CasADi ``newton``'s default ``abstolStep`` (the root finder is built without one): a
#: step this small ends the iteration without being taken
_ABSTOL_STEP = 1e-12
#: the mesh attribute each compiled function replaces
_ATTRS = {"tangent": "_tangent_num", "expand": "_expand_num", "res_norm": "_res_norm_num",
          "adjoint": "_adjoint_num"}


def expected(prob) -> dict:
    """The sizes (:func:`._store.layout`) of the library's functions, from the mesh's
    dimensions alone (no SX problem needed to check a loaded library)."""
    n, nz = prob.n, prob.nz
    return {"cold_step": [[nz, _NP], [nz, 1]], "tangent": [[n, _NP, _NP], [n]],
            "expand": [[nz, _NP], [n, 1]], "res_norm": [[n, _NP], [1]],
            "adjoint": [[n, _NP], [2 * n]]}


def _functions(prob):
    """The library's CasADi functions, from the built SX problem of ``prob``."""
    z, p = ca.MX.sym("z", prob.nz), ca.MX.sym("p", _NP)
    J, g = prob._jac_gz(z, p)
    # the root finder's linear solver: QR of the same sparsity (rootfinder's linear_solver)
    lin = ca.Linsol("cold_qr", "qr", prob._jac_gz.sparsity_out(0))
    step = ca.Function("cold_step", [z, p], [lin.solve(J, g), ca.norm_inf(g)])
    return [step, prob.tangent_fn, prob.expand, prob.res_norm, prob.adjoint_fn]


def usable(prob) -> bool:
    """Whether the cold library can serve ``prob``: the cache is on and the mesh's root
    finder is the one :meth:`ColdLibrary.newton` reproduces (``newton``: no line search,
    QR).  (A mesh without a cache key, a callable profile's, finds no library.)"""
    return prob.solver == "newton" and _store.enabled()


def attach(prob):
    """The :class:`ColdLibrary` of ``prob`` from the cache, its functions installed on the
    mesh, or None (no valid library: the mesh builds its SX problem)."""
    if not usable(prob):
        return None
    exts = _store.load_set(prob, LIBRARY, expected(prob))
    if exts is None:
        return None
    lib = ColdLibrary({name: _Numeric(fn) for name, fn in exts.items()}, prob.rf_abstol)
    lib.install(prob)
    return lib


#: first bytes of a stored set of arrays (:func:`save_arrays`)
_MAGIC = b"casbeam-arrays-1\n"


def arrays(prob):
    """The NumPy matrices of ``prob``'s ``_precompute`` from the cache (``{attribute:
    value}``, the same bytes and memory order), or None.

    Stored by :func:`save_arrays` under the mesh's library key: the problem key determines
    them, as it does for the meshes shared within a process.  One file, a JSON index and
    the raw bytes (``np.load`` of an ``.npz`` took longer than computing them, 4 ms against
    3); a truncated or altered file fails its CRC-32 or its layout and is deleted, and the
    caller computes them (and stores them anew).
    """
    path = _store.path(prob, LIBRARY, ".arrays") if usable(prob) else None
    try:
        with open(path, "rb") as f:
            raw = bytearray(os.fstat(f.fileno()).st_size)   # writable, as computed arrays
            f.readinto(raw)
    except (OSError, TypeError):       # TypeError: no path
        return None
    out = _unpack(raw, prob)
    if out is None:
        _store._discard(path)          # corrupt or stale: written anew by save_arrays
    return out


def _unpack(raw, prob):
    """The arrays of a file written by :func:`save_arrays` (None: it is not one for prob)."""
    m = len(_MAGIC)
    if raw[:m] != _MAGIC:
        return None
    try:
        n = int.from_bytes(raw[m:m + 8], "little")
        head = json.loads(raw[m + 8:m + 8 + n])
        blob = memoryview(raw)[m + 8 + n:]
        if zlib.crc32(blob) != head["crc"] or head["layout"] != [prob.degree, prob.scheme]:
            return None
        out = {}
        for k, (dtype, shape, off, order) in head["index"].items():
            if order == "coo":     # a sparse matrix stored as its nonzeros (exact bits)
                nnz = shape[2]
                ij = np.frombuffer(blob, np.int32, 2 * nnz, off).reshape(2, nnz)
                a = np.zeros(shape[:2], np.dtype(dtype))
                a[ij[0], ij[1]] = np.frombuffer(blob, np.dtype(dtype), nnz, off + 8 * nnz)
                out[k] = a
                continue
            a = np.frombuffer(blob, np.dtype(dtype), math.prod(shape), off)
            out[k] = float(a[0]) if order == "float" else int(a[0]) if order == "int" else \
                a[0] if order == "scalar" else \
                a.reshape(shape[::-1]).T if order == "F" else a.reshape(shape)
    except (ValueError, KeyError, TypeError, IndexError):
        return None
    return out


def save_arrays(prob, values) -> bool:
    """Store the matrices ``values`` (``{attribute: value}``, from ``_precompute``) for
    :func:`arrays` when the cache is on and every value is a float or a C- or
    Fortran-contiguous array (a large mesh's sparse matrices are not stored: computed
    each time)."""
    path = _store.path(prob, LIBRARY, ".arrays") if usable(prob) else None
    if path is None or path.exists():
        return False
    parts, index, off = [], {}, 0
    for k, v in values.items():
        nz = _nonzeros(v)
        if nz is not None:                   # 12 % nonzeros and fewer: as coordinates
            i, j = nz
            data = np.concatenate((i.astype(np.int32), j.astype(np.int32))).tobytes() + \
                v[i, j].tobytes()
            index[k] = [v.dtype.str, [*v.shape, i.size], off, "coo"]
            pad = -len(data) % 16
            parts += [data, b"\0" * pad]
            off += len(data) + pad
            continue
        if type(v) is float:
            a, order = np.array([v]), "float"
        elif type(v) is int:
            a, order = np.array([v], np.int64), "int"
        elif isinstance(v, np.generic) and v.dtype != object:
            a, order = np.array([v]), "scalar"          # a NumPy scalar keeps its type
        elif isinstance(v, np.ndarray) and v.dtype != object and v.flags.c_contiguous:
            a, order = v, "C"
        elif isinstance(v, np.ndarray) and v.dtype != object and v.flags.f_contiguous:
            a, order = v.T, "F"                  # the transpose is C-contiguous
        else:
            return False
        data = a.tobytes()
        index[k] = [a.dtype.str, list(v.shape) if order in ("C", "F") else [1], off, order]
        pad = -len(data) % 16                     # aligned views
        parts += [data, b"\0" * pad]
        off += len(data) + pad
    blob = b"".join(parts)
    head = json.dumps({"layout": [prob.degree, prob.scheme], "crc": zlib.crc32(blob),
                       "index": index}).encode()
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_bytes(_MAGIC + len(head).to_bytes(8, "little") + head + blob)
        os.replace(tmp, path)         # renamed, never rewritten in place
    except OSError:
        tmp.unlink(missing_ok=True)
        return False
    return True


def _nonzeros(v):
    """``(rows, cols)`` of a C-contiguous 2-D float matrix with at most 1/8 nonzero entries
    (a -0.0 counts as nonzero: its bits are kept), else None."""
    if not (isinstance(v, np.ndarray) and v.ndim == 2 and v.dtype == np.float64 and
            v.flags.c_contiguous and v.size >= 1024 and v.shape[0] < 2**31):
        return None
    keep = (v != 0) | np.signbit(v)
    if np.count_nonzero(keep) * 8 > v.size:
        return None
    return np.nonzero(keep)


def schedule(prob) -> bool:
    """Compile ``prob``'s cold library in the background (after its SX problem is built)."""
    if not usable(prob):
        return False
    return _store.schedule(prob, LIBRARY, _functions(prob))


class ColdLibrary:
    """A mesh's compiled cold-solve functions (``_Numeric`` evaluators) and the Newton loop.

    Parameters
    ----------
    nums : dict
        ``_Numeric`` of each function of :func:`expected`, by name.
    abstol : float
        The root finder's residual tolerance (the mesh's ``rf_abstol``).
    """

    def __init__(self, nums, abstol):
        self.nums = nums
        self.step = nums["cold_step"]
        self.abstol = abstol

    def install(self, prob):
        """Put the compiled evaluators in place of the mesh's virtual-machine ones."""
        for name, attr in _ATTRS.items():
            prob.__dict__[attr] = self.nums[name]

    def newton(self, z, p, max_iter):
        """CasADi's ``newton`` root finder from ``z``: ``(z, iterations)``, or None where
        the virtual machine must answer (a step failed or is not finite).

        The root finder's loop (``casadi/solvers/newton.cpp``): stop when ``max_iter``
        iterations ran; else count one, evaluate J and g, stop if ``|g|_inf <= abstol``;
        else solve ``J dz = g`` (QR; a singular J raises) and stop without stepping if
        ``|dz|_inf <= abstolStep``, else ``z -= dz``.  Its residual maximum skips NaN
        entries (``std::max``), so any non-finite value hands over to the virtual machine
        rather than risk a different decision.
        """
        step, abstol = self.step, self.abstol
        its = 0
        while its < max_iter:
            its += 1
            try:
                dz, ng = step(z, p)
            except RuntimeError:        # a singular J: the root finder raises, let it
                return None
            ng = ng[0]
            if not math.isfinite(ng):
                return None
            if ng <= abstol:
                break
            big = float(np.max(np.abs(dz)))
            if not math.isfinite(big):
                return None
            if big <= _ABSTOL_STEP:
                break
            z = z - dz
        return z, its
