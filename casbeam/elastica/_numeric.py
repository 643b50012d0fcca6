"""Numeric evaluation of CasADi functions on NumPy arrays (buffers, no DM conversion)."""

from __future__ import annotations

import threading

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..errors import ConvergenceError

_F64 = np.dtype(float)
# FunctionBuffer's argument and result setters without their Python wrapper methods (about
# 0.5 us each, seven per warm solve); the wrappers where the module does not have them
_set_arg = getattr(ca._casadi, "FunctionBuffer_set_arg", None) or ca.FunctionBuffer.set_arg
_set_res = getattr(ca._casadi, "FunctionBuffer_set_res", None) or ca.FunctionBuffer.set_res


class _Numeric:
    """Numeric evaluation of a CasADi Function through its buffer: NumPy in, NumPy out.

    A call with DM arguments converts each NumPy vector (about 25 us each, more than the
    evaluation of the paper's 196-unknown residual); the buffer reads and writes the arrays
    in place (a few us).  The evaluation itself is the same code, so results are identical
    to the DM path.  Buffers hold memory for one evaluation at a time, and meshes are shared
    between threads: each thread gets its own.
    """

    def __init__(self, fn):
        self.fn = fn
        self.nnz_in = [fn.nnz_in(i) for i in range(fn.n_in())]
        self.nnz_out = [fn.nnz_out(i) for i in range(fn.n_out())]
        self.dense = all(fn.sparsity_in(i).is_dense() for i in range(fn.n_in())) and \
            all(fn.sparsity_out(i).is_dense() for i in range(fn.n_out()))
        ends = np.cumsum([0] + self.nnz_out)
        self._out_slices = list(zip(ends[:-1].tolist(), ends[1:].tolist()))
        self._nnz_total = int(ends[-1])
        self._local = threading.local()

    def _buffer(self):
        b = getattr(self._local, "b", None)
        if b is None:
            b = self._local.b = self.fn.buffer()
        return b

    def __call__(self, *args):
        """Outputs as flat NumPy arrays (column-major for matrices)."""
        if not self.dense:        # the buffer needs dense arguments; not used by this module
            return [np.asarray(ca.DM(o).full(), float).ravel(order="F")
                    for o in self.fn.call(list(args))]
        buf, ev = self._buffer()
        nnz_in = self.nnz_in
        # the buffer keeps raw pointers only: every converted copy must stay alive until the
        # evaluation (rebinding the loop variable would free it and CasADi would read freed
        # memory)
        held = []
        for i, a in enumerate(args):
            if type(a) is not np.ndarray or a.dtype != _F64 or not a.flags.c_contiguous:
                a = np.ascontiguousarray(a, dtype=float)
            if a.size != nnz_in[i]:
                raise ValueError(f"argument {i} of {self.fn.name()} has {a.size} entries, "
                                 f"expected {nnz_in[i]}")
            held.append(a)
            # the caller's arrays are read, never written (CasADi inputs are const)
            _set_arg(buf, i, memoryview(a))
        # NaN-filled: an output the evaluation did not write fails the callers' finiteness
        # and residual checks instead of passing stale memory on.  One block, split into
        # disjoint views (one allocation instead of one per output)
        block = np.empty(self._nnz_total)
        block.fill(np.nan)
        outs = [block[a:b] for a, b in self._out_slices]
        for i, o in enumerate(outs):
            _set_res(buf, i, memoryview(o))
        ev()
        del held
        if buf.ret():             # an evaluation error: raise as the DM call does
            raise RuntimeError(f"CasADi evaluation of {self.fn.name()!r} failed "
                               f"(return code {buf.ret()})")
        return outs

    def stats(self):
        """Statistics of this thread's last evaluation (root finders: ``iter_count``)."""
        return self._buffer()[0].stats()


def to_csc(M):
    M = ca.DM(M) if not isinstance(M, ca.DM) else M
    colind, row = M.sparsity().get_ccs()
    return sp.csc_matrix((np.asarray(M.nonzeros(), float), row, colind), shape=M.shape)


def singular_error(what: str) -> ConvergenceError:
    """The error for a linear solve with the collocation Jacobian that failed (CasADi's QR
    stops on an exactly singular matrix) or gave non-finite values: the converged state
    sits on a critical point of the load path, where J has a null vector (the buckling
    mode at a bifurcation, the path's tangent at a limit point)."""
    return ConvergenceError(
        f"singular collocation Jacobian at the equilibrium found: {what} could not be "
        "computed.  The state is at a critical point of the load path (a bifurcation or a "
        "limit point; e.g. a straight rod exactly at its buckling load)",
        hint="the requested loads are (to round-off) a critical load of this equilibrium, "
             "where the tip's sensitivity to imperfections is unbounded: move them slightly "
             "off it (a relative change of 1e-6 is enough) or break the symmetry with a "
             "small imperfection (anchor y, tip_force y or tip_moment); with "
             "continuation='never', 'auto' (the default) follows the loading path instead")

