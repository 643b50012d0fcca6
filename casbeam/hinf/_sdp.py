"""Linear matrix inequalities assembled into a Clarabel cone program, without CVXPY.

The LMIs of :mod:`casbeam.hinf.lmi` are sums of a few structured terms in a few matrix
unknowns: ``He(L X R) = L X R + (L X R)'`` with X symmetric or full, a symmetric unknown placed
as a diagonal block, ``g M`` for a scalar g, and a constant.  Their coefficient matrices are
built here with vectorised NumPy (one broadcasted outer product per term) and handed to Clarabel
in its standard form::

    minimise q'x   subject to   A x + s = b,   s in K,

with K a product of nonnegative orthants and PSD triangle cones.  Clarabel's PSD cone of order m
holds ``svec(S)``: the upper triangle of S, column by column (S11, S12, S22, S13, S23, S33, ...),
the off-diagonal entries multiplied by sqrt(2), so that ``svec(X)'svec(Y) = trace(X Y)``.  A
symmetric unknown is parametrised by its own svec (an isometry, as Clarabel's cones), a full one
by its row-major entries.  tests/test_hinf_sdp.py checks this assembly against the CVXPY
formulation that :mod:`casbeam.hinf.lmi` keeps for SCS (same optima), and the convention on
small SDPs with known optima.

Why not CVXPY: its canonicalisation is redone on every solve (0.12-1.0 s at n = 30-40 for the
stage-1 SDP, measured; the assembly here takes 0.02-0.2 s), and the relaxations and margins of
:mod:`casbeam.hinf.lmi` are a few lines each on the same builders.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import warnings

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from .. import _threads
from .._validate import real_scalar
from ..errors import InaccurateSolutionWarning, SynthesisError

__all__: list[str] = []

_R2 = float(np.sqrt(2.0))


def _tri(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices (i <= j) of svec's entries, in Clarabel's order (column-wise)."""
    lo_i, lo_j = np.tril_indices(m)     # row-wise lower = column-wise upper, swapped
    return lo_j, lo_i


def svec(X: np.ndarray) -> np.ndarray:
    """Clarabel's ``svec`` of a symmetric matrix (upper triangle column-wise, sqrt(2) off it).

    Examples
    --------
    >>> svec(np.array([[1.0, 2.0], [2.0, 3.0]])).round(4).tolist()
    [1.0, 2.8284, 3.0]
    """
    X = np.asarray(X, float)
    i, j = _tri(X.shape[0])
    return X[i, j] * np.where(i == j, 1.0, _R2)


def smat(x: np.ndarray, m: int) -> np.ndarray:
    """Inverse of :func:`svec`: the symmetric m x m matrix of an svec vector.

    Examples
    --------
    >>> smat(svec(np.array([[1.0, 2.0], [2.0, 3.0]])), 2).tolist()
    [[1.0, 2.0], [2.0, 3.0]]
    """
    i, j = _tri(m)
    v = np.asarray(x, float) * np.where(i == j, 1.0, 1.0 / _R2)
    X = np.zeros((m, m))
    X[i, j] = v
    X[j, i] = v
    return X


@dataclass(frozen=True)
class Var:
    """A block of the unknown vector: ``kind`` is "sym" (svec), "full" (row-major) or "scalar"."""

    kind: str
    shape: tuple[int, int]
    offset: int

    @property
    def size(self) -> int:
        r, c = self.shape
        return r * (r + 1) // 2 if self.kind == "sym" else r * c


@dataclass
class SDPSolution:
    """Clarabel's answer: ``status`` (its name), the unknowns, iterations and times (s)."""

    status: str
    x: np.ndarray
    iterations: int
    solve_time: float
    setup_time: float
    objective: float

    def value(self, v: Var) -> np.ndarray | float:
        """The value of one unknown block (matrix, or float for a scalar)."""
        seg = self.x[v.offset:v.offset + v.size]
        if v.kind == "scalar":
            return float(seg[0])
        if v.kind == "sym":
            return smat(seg, v.shape[0])
        return seg.reshape(v.shape)


class LMIProgram:
    """Unknowns, LMIs and linear inequalities of one SDP, assembled for Clarabel.

    Examples
    --------
    Minimise g subject to ``[[g, 1], [1, g]] >= 0`` (optimum g = 1):

    >>> p = LMIProgram()
    >>> g = p.scalar()
    >>> p.psd(2, const=np.array([[0.0, 1.0], [1.0, 0.0]]), scalars=[(g, np.eye(2))])
    >>> p.objective(g, 1.0)
    >>> round(p.solve().value(g), 6)
    1.0
    """

    def __init__(self) -> None:
        self.nvar = 0
        self._q: dict[int, float] = {}
        self._blocks: list[tuple[str, int, sp.spmatrix, np.ndarray]] = []

    # ------------------------------------------------------------------ unknowns
    def _new(self, kind: str, shape: tuple[int, int]) -> Var:
        v = Var(kind, shape, self.nvar)
        self.nvar += v.size
        return v

    def sym(self, n: int) -> Var:
        """A symmetric n x n unknown."""
        return self._new("sym", (int(n), int(n)))

    def full(self, r: int, c: int) -> Var:
        """A full r x c unknown."""
        return self._new("full", (int(r), int(c)))

    def scalar(self) -> Var:
        """A scalar unknown."""
        return self._new("scalar", (1, 1))

    def objective(self, v: Var, coef: float) -> None:
        """Add ``coef * v`` (a scalar unknown) to the objective to be minimised."""
        self._q[v.offset] = self._q.get(v.offset, 0.0) + float(coef)

    # ------------------------------------------------------------------ constraints
    def psd(self, m: int, *, const: np.ndarray | None = None, he: tuple = (), blocks: tuple = (),
            scalars: tuple = (), negative: bool = False) -> None:
        """The LMI ``F >= 0`` (or ``F <= 0`` with ``negative``) of order m, where

        ``F = const + sum He(L X R) + sum E_k X E_k' + sum g M``:
        ``he`` lists ``(X, L, R)`` (X sym or full, L m x r, R c x m), ``blocks`` lists
        ``(X, k)``: symmetric X at rows/columns k..k+n, ``scalars`` lists ``(g, M)``.
        """
        oi, oj = _tri(m)
        wout = np.where(oi == oj, 1.0, _R2)
        rows, cols, vals = [], [], []
        for X, L, R in he:
            L, R = np.asarray(L, float), np.asarray(R, float)
            # C[k, a, b]: coefficient of X_ab in entry (oi_k, oj_k) of L X R + R' X' L'
            C = L[oi][:, :, None] * R.T[oj][:, None, :] + L[oj][:, :, None] * R.T[oi][:, None, :]
            if X.kind == "sym":
                ai, aj = _tri(X.shape[0])
                # X_ab = X_ba = x_ab / sqrt(2) off the diagonal, x_aa on it
                C = (C[:, ai, aj] + C[:, aj, ai]) * np.where(ai == aj, 0.5, 1.0 / _R2)
            else:
                C = C.reshape(len(oi), -1)
            C = C * wout[:, None]
            k, c = np.nonzero(C)
            rows.append(k)
            cols.append(c + X.offset)
            vals.append(C[k, c])
        for X, k0 in blocks:
            # svec of a diagonal block: the block's own svec entries, coefficient 1
            ai, aj = _tri(X.shape[0])
            J = aj + k0
            pos = J * (J + 1) // 2 + (ai + k0)        # index of (i, j), i <= j, column-wise
            rows.append(pos)
            cols.append(X.offset + np.arange(X.size))
            vals.append(np.ones(X.size))
        for g, M in scalars:
            col = svec(np.asarray(M, float))
            k = np.nonzero(col)[0]
            rows.append(k)
            cols.append(np.full(k.size, g.offset))
            vals.append(col[k])
        F0 = np.zeros(len(oi)) if const is None else svec(const)
        L = sp.csr_matrix((np.concatenate(vals) if vals else np.zeros(0),
                           (np.concatenate(rows) if rows else np.zeros(0, int),
                            np.concatenate(cols) if cols else np.zeros(0, int))),
                          shape=(len(oi), max(self.nvar, 1)))
        # Clarabel: A x + s = b, s = svec(F) (F >= 0) or -svec(F) (F <= 0)
        sign = 1.0 if negative else -1.0
        self._blocks.append(("psd", m, sign * L, -sign * F0))

    def trace_le(self, X: Var, bound: float) -> None:
        """``trace(X) <= bound`` for a symmetric X, written with a unit right-hand side.

        A right-hand side of 1e9 is beyond what Clarabel's equilibration (row scalings within
        1e+-4) can even out: its starting point would be set by the bound instead of the LMIs
        (n = 20: 19-21 iterations became 45-51).  Dividing the row by ``bound`` is the same
        constraint.
        """
        bound = real_scalar("bound", bound, low=0.0, low_open=True)
        ai, aj = _tri(X.shape[0])
        d = np.nonzero(ai == aj)[0]
        row = sp.csr_matrix((np.full(d.size, 1.0 / bound), (np.zeros(d.size, int), d + X.offset)),
                            shape=(1, max(self.nvar, 1)))
        self._blocks.append(("nonneg", 1, row, np.ones(1)))

    # ------------------------------------------------------------------ assembly and solve
    def assemble(self):
        """``(q, A, b, cones)`` in Clarabel's form (A sparse CSC); nonnegative rows first."""
        import clarabel
        order = sorted(range(len(self._blocks)), key=lambda k: self._blocks[k][0] != "nonneg")
        mats, rhs, cones = [], [], []
        for k in order:
            kind, m, L, b = self._blocks[k]
            L = L.tocsr()
            if L.shape[1] < self.nvar:
                L = sp.hstack([L, sp.csr_matrix((L.shape[0], self.nvar - L.shape[1]))])
            mats.append(L[:, :self.nvar])
            rhs.append(b)
            cones.append(clarabel.NonnegativeConeT(m) if kind == "nonneg"
                         else clarabel.PSDTriangleConeT(m))
        q = np.zeros(self.nvar)
        for i, c in self._q.items():
            q[i] += c
        A = sp.vstack(mats).tocsc()
        A.sort_indices()
        return q, A, np.concatenate(rhs), cones

    def solve(self, settings: dict | None = None) -> SDPSolution:
        """Solve with Clarabel (``settings``: attributes of ``clarabel.DefaultSettings``).

        Raises
        ------
        ValueError
            An unknown settings name.
        """
        import clarabel
        t0 = time.perf_counter()
        q, A, b, cones = self.assemble()
        st = clarabel.DefaultSettings()
        st.verbose = False
        for k, v in (settings or {}).items():
            if not hasattr(st, k):
                raise ValueError(f"solver_options: unknown Clarabel setting {k!r}")
            setattr(st, k, v)
        P = sp.csc_matrix((self.nvar, self.nvar))
        solver = clarabel.DefaultSolver(P, q, A, b, cones, st)
        t_setup = time.perf_counter() - t0
        sol = solver.solve()
        status = str(sol.status).split(".")[-1]
        return SDPSolution(status, np.asarray(sol.x, float), int(sol.iterations),
                           float(sol.solve_time), t_setup, float(sol.obj_val))


# ---------------------------------------------------------------- the H-infinity LMIs


def _gterm(p: LMIProgram, g, M: np.ndarray, const: np.ndarray) -> tuple[np.ndarray, tuple]:
    """``g M`` as a scalar term (g an unknown) or folded into the constant (g a number)."""
    if isinstance(g, Var):
        return const, ((g, M),)
    return const + float(g) * M, ()


def null(M: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the null space of M (the identity when M has no rows).

    Examples
    --------
    >>> null(np.array([[1.0, 0.0]])).ravel().tolist()
    [0.0, 1.0]
    """
    return sla.null_space(M, rcond=1e-10) if M.size else np.eye(M.shape[1])


def add_projected(p: LMIProgram, pl, R: Var | None, S: Var | None, g,
                  margin: Var | None = None, shift: float = 0.0) -> None:
    """The two projected LMIs of Gahinet & Apkarian (1994) on ``p`` (see casbeam.hinf.lmi).

    ``pl`` is a Plant, ``g`` an unknown or a number (the level), ``margin`` an optional unknown
    ``s`` asking for ``LMI <= -s I`` (a number ``shift``: ``LMI <= -shift I``); ``R`` or ``S``
    None skips that LMI.

    Examples
    --------
    Scalar plant a = 0 with ``z = [x; u]``, ``y = x + w2`` (gamma_opt = sqrt 2): the R-LMI
    alone needs only g >= 1 (approached as R -> 0); the coupling is what raises it to sqrt 2.

    >>> from casbeam.hinf._common import Plant
    >>> pl = Plant(np.zeros((1, 1)), np.array([[1.0, 0.0]]), np.array([[1.0]]),
    ...            np.array([[1.0], [0.0]]), np.array([[1.0]]), np.zeros((2, 2)),
    ...            np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), np.zeros((1, 1)))
    >>> p = LMIProgram(); R = p.sym(1); g = p.scalar(); p.objective(g, 1.0)
    >>> add_projected(p, pl, R, None, g)
    >>> p.psd(1, blocks=[(R, 0)])
    >>> round(p.solve().value(g), 6)
    1.0
    """
    n, m1, _m2, p1, _p2 = pl.dims
    A, B1, C1, D11 = pl.A, pl.B1, pl.C1, pl.D11
    if R is not None:
        NR = null(np.hstack([pl.B2.T, pl.D12.T]))
        T = np.block([[NR, np.zeros((n + p1, m1))], [np.zeros((m1, NR.shape[1])), np.eye(m1)]])
        k = T.shape[0]
        F = np.vstack([A, C1, np.zeros((m1, n))])          # R part: He(F R [I 0 0])
        K0 = np.zeros((k, k))
        K0[:n, n + p1:], K0[n:n + p1, n + p1:] = B1, D11
        Mg = np.diag(np.r_[np.zeros(n), -np.ones(p1 + m1)])
        const, sc = _gterm(p, g, T.T @ Mg @ T, T.T @ (K0 + K0.T) @ T)
        m = T.shape[1]
        const = const + shift * np.eye(m)
        sI = () if margin is None else ((margin, np.eye(m)),)
        p.psd(m, const=const, he=[(R, T.T @ F, T[:n])], scalars=sc + sI, negative=True)
    if S is not None:
        NS = null(np.hstack([pl.C2, pl.D21]))
        T = np.block([[NS, np.zeros((n + m1, p1))], [np.zeros((p1, NS.shape[1])), np.eye(p1)]])
        k = T.shape[0]
        Rm = np.hstack([A, B1, np.zeros((n, p1))])        # S part: He([I; 0; 0] S [A B1 0])
        K0 = np.zeros((k, k))
        K0[n + m1:, :n], K0[n + m1:, n:n + m1] = C1, D11
        Mg = np.diag(np.r_[np.zeros(n), -np.ones(p1 + m1)])
        const, sc = _gterm(p, g, T.T @ Mg @ T, T.T @ (K0 + K0.T) @ T)
        m = T.shape[1]
        const = const + shift * np.eye(m)
        sI = () if margin is None else ((margin, np.eye(m)),)
        p.psd(m, const=const, he=[(S, T[:n].T, Rm @ T)], scalars=sc + sI, negative=True)


def add_coupling(p: LMIProgram, R: Var, S: Var, margin: Var | None = None) -> None:
    """``[[R, I], [I, S]] >= 0`` (``>= s I`` with a margin unknown s).

    Examples
    --------
    Largest margin with trace(R), trace(S) <= 2 (n = 1: R = S = 2, eigenvalues 2 -+ 1):

    >>> p = LMIProgram(); R = p.sym(1); S = p.sym(1); s = p.scalar()
    >>> add_coupling(p, R, S, margin=s)
    >>> p.trace_le(R, 2.0); p.trace_le(S, 2.0); p.objective(s, -1.0)
    >>> round(p.solve().value(s), 6)
    1.0
    """
    n = R.shape[0]
    E = np.zeros((2 * n, 2 * n))
    E[:n, n:] = np.eye(n)
    sc = () if margin is None else ((margin, -np.eye(2 * n)),)
    p.psd(2 * n, const=E + E.T, blocks=[(R, 0), (S, n)], scalars=sc)


# ---------------------------------------------------------------- the SDPs of casbeam.hinf.lmi


class SolverFailed(SynthesisError):
    """Internal: an SDP solve failed (the caller retries or explains)."""


def settings(options: dict | None, direct_method: str) -> dict:
    """Clarabel settings of casbeam's LMIs, user ``options`` on top (same names as Clarabel's).

    Chordal decomposition off: every LMI entry depends on every R, S entry, so it only adds
    overlap variables (n = 40: as fast off, and more accurate on the beam design plant).  faer's
    supernodal LDL^T: 3.6x fewer CPU-s per iteration than QDLDL on the dense cone blocks (n = 20
    flexible plant: 7.6 -> 2.1 s, same iterates).  One thread, as casbeam's other linear algebra.

    Raises
    ------
    ValueError
        An option that is not a Clarabel setting (named, with the allowed names).

    Examples
    --------
    >>> settings({"max_iter": 50}, "qdldl")["max_iter"]
    50
    """
    import clarabel
    known = {k for k in dir(clarabel.DefaultSettings()) if not k.startswith("_")}
    bad = sorted(set(options or {}) - known)
    if bad:
        raise ValueError(f"solver_options: {bad} are not Clarabel settings (allowed: "
                         f"{', '.join(sorted(known))})")
    # static regularisation 1e-10 (Clarabel's default 1e-8) and a longer, wider Ruiz
    # equilibration (50 passes within 1e+-6, default 10 within 1e+-4): on six random plants and
    # the n = 10, 20 flexible ones the stage-1 optimum moved from 4.6e-4 .. -4.5e-7 to
    # 2.0e-4 .. -4.5e-7 relative to the Riccati optimum (seed 2: 1.7e-4 -> 2.1e-5, seed 3:
    # 1.5e-5 -> 0) in 157 instead of 204 iterations; 1e-11 ended in NumericalError on one
    st = {"chordal_decomposition_enable": False, "direct_solve_method": direct_method,
          "max_threads": _threads.get_threads() or 0, "static_regularization_constant": 1e-10,
          "equilibrate_max_iter": 50, "equilibrate_min_scaling": 1e-6,
          "equilibrate_max_scaling": 1e6}
    st.update(options or {})
    return st


def run(p: LMIProgram, what: str, timing: dict, options: dict) -> SDPSolution:
    """Solve ``p``, accumulate its times and iterations in ``timing``, map bad statuses.

    "AlmostSolved" is a warning (the closed loop is verified independently anyway); any other
    status but "Solved" raises :class:`SolverFailed`.

    Examples
    --------
    >>> p = LMIProgram(); g = p.scalar(); p.psd(1, const=-np.eye(1), scalars=[(g, np.eye(1))])
    >>> p.objective(g, 1.0); t = {}
    >>> round(run(p, "demo", t, {}).value(g), 6), t["solver"]
    (1.0, 'CLARABEL')
    """
    try:
        sol = p.solve(options)
    except (ValueError, TypeError) as exc:
        raise SolverFailed(f"LMI {what}: Clarabel rejected the problem ({exc})") from None
    timing["compile_time"] = timing.get("compile_time", 0.0) + sol.setup_time
    timing["solver_time"] = timing.get("solver_time", 0.0) + sol.solve_time
    timing.setdefault("solver", "CLARABEL")
    timing["sdp_iterations"] = timing.get("sdp_iterations", 0) + sol.iterations
    if sol.status == "AlmostSolved":
        warnings.warn(f"LMI {what}: CLARABEL reports 'optimal_inaccurate'; the closed loop is "
                      "verified independently anyway", InaccurateSolutionWarning, stacklevel=4)
    elif sol.status != "Solved":
        raise SolverFailed(f"LMI {what}: solver CLARABEL returned status '{sol.status}'")
    return sol


def min_gamma(pl, cap: float, timing: dict, options: dict):
    """Stage 1: minimal gamma over the projected LMIs and the coupling, with
    ``trace(R), trace(S) <= cap n``; returns ``(g, R, S, status)``.

    Examples
    --------
    >>> from casbeam.hinf._common import Plant
    >>> pl = Plant(np.zeros((1, 1)), np.array([[1.0, 0.0]]), np.array([[1.0]]),
    ...            np.array([[1.0], [0.0]]), np.array([[1.0]]), np.zeros((2, 2)),
    ...            np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), np.zeros((1, 1)))
    >>> g, R, S, _ = min_gamma(pl, 1e8, {}, settings(None, "qdldl"))
    >>> bool(abs(g - np.sqrt(2)) < 1e-6)       # the scalar plant's optimum sqrt(2)
    True
    """
    n = pl.dims[0]
    p = LMIProgram()
    R, S, g = p.sym(n), p.sym(n), p.scalar()
    # (tried and not kept: Gramian-balanced state coordinates, to equilibrate R and S - cond S
    # 4e5 -> 5e2 on the n = 10 flexible plant, but the optimum moved from 2.0e-4 to 4.7e-4 off
    # Riccati's, and n = 20 took 1.72 instead of 1.09 CPU-s)
    # non-strict: the optimum is an infimum anyway; strictness comes from the back-off
    add_projected(p, pl, R, S, g)
    add_coupling(p, R, S)
    p.trace_le(R, cap * n)
    p.trace_le(S, cap * n)
    p.objective(g, 1.0)
    sol = run(p, "gamma minimisation", timing, options)
    status = "optimal" if sol.status == "Solved" else "optimal_inaccurate"
    return sol.value(g), sol.value(R), sol.value(S), status


def decoupled_bound(pl, cap: float, timing: dict, options: dict, sides: str = "RS",
                    stop: float = np.inf) -> float:
    """A lower bound on stage 1's optimum: the two projected LMIs with ``R >= 0``, ``S >= 0``
    instead of the coupling ``[[R, I], [I, S]] >= 0`` (which implies both), as two SDPs.

    ``sides`` says which (and in which order) are solved; once the bound reaches ``stop`` the
    rest are skipped (the caller needs the bound only up to there).

    Each has one n-sized unknown and no 2n x 2n cone, whose dense block dominates the KKT
    factorisation of the coupled SDP; on the benchmark's flexible plants the bound is the
    optimum (the coupling is inactive: n = 20, 30 within 5e-7 of the Riccati optimum).

    Examples
    --------
    >>> from casbeam.hinf._common import Plant
    >>> pl = Plant(np.zeros((1, 1)), np.array([[1.0, 0.0]]), np.array([[1.0]]),
    ...            np.array([[1.0], [0.0]]), np.array([[1.0]]), np.zeros((2, 2)),
    ...            np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), np.zeros((1, 1)))
    >>> round(decoupled_bound(pl, 1e8, {}, settings(None, "qdldl")), 6)  # 1 < sqrt 2: coupled
    1.0
    """
    n = pl.dims[0]
    out = [0.0]
    for side in sides:
        if max(out) >= stop:
            break
        p = LMIProgram()
        X, g = p.sym(n), p.scalar()
        add_projected(p, pl, X if side == "R" else None, X if side == "S" else None, g)
        p.psd(n, blocks=[(X, 0)])
        p.trace_le(X, cap * n)
        p.objective(g, 1.0)
        out.append(run(p, f"decoupled bound ({side})", timing, options).value(g))
    return float(max(out))


def min_gamma_common(pls, shift: float, timing: dict, options: dict):
    """Minimal gamma of the projected LMIs (each ``<= -shift I``) of every plant with one
    common (R, S) and the coupling; ``(g, R, S, status)`` (multi-model output feedback).

    Examples
    --------
    >>> from casbeam.hinf._common import Plant
    >>> pl = Plant(np.zeros((1, 1)), np.array([[1.0, 0.0]]), np.array([[1.0]]),
    ...            np.array([[1.0], [0.0]]), np.array([[1.0]]), np.zeros((2, 2)),
    ...            np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), np.zeros((1, 1)))
    >>> g, *_ = min_gamma_common([pl, pl], 1e-9, {}, settings(None, "qdldl"))
    >>> bool(abs(g - np.sqrt(2)) < 1e-6)       # one plant twice: its own optimum sqrt(2)
    True
    """
    n = pls[0].dims[0]
    p = LMIProgram()
    R, S, g = p.sym(n), p.sym(n), p.scalar()
    for pl in pls:
        add_projected(p, pl, R, S, g, shift=shift)
    add_coupling(p, R, S)
    p.objective(g, 1.0)
    sol = run(p, "multi-model gamma", timing, options)
    status = "optimal" if sol.status == "Solved" else "optimal_inaccurate"
    return sol.value(g), sol.value(R), sol.value(S), status


def projected_interior(pls, gb: float, cap: float, timing: dict, options: dict):
    """Maximal-margin (R, S) of the projected LMIs of every plant at level gb (bounded).

    Examples
    --------
    >>> from casbeam.hinf._common import Plant
    >>> pl = Plant(np.zeros((1, 1)), np.array([[1.0, 0.0]]), np.array([[1.0]]),
    ...            np.array([[1.0], [0.0]]), np.array([[1.0]]), np.zeros((2, 2)),
    ...            np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), np.zeros((1, 1)))
    >>> R, S = projected_interior([pl], 2.0, 10.0, {}, settings(None, "qdldl"))
    >>> bool(R[0, 0] * S[0, 0] > 1.0)          # the coupling holds strictly
    True
    """
    n = pls[0].dims[0]
    p = LMIProgram()
    R, S, s = p.sym(n), p.sym(n), p.scalar()
    for pl in pls:
        add_projected(p, pl, R, S, gb, margin=s)
    add_coupling(p, R, S, margin=s)
    p.trace_le(R, cap * n)
    p.trace_le(S, cap * n)
    p.objective(s, -1.0)
    sol = run(p, "projected back-off", timing, options)
    if not sol.value(s) > 0:
        raise SynthesisError(f"LMI back-off: no interior point at gamma = {gb:.6g}")
    return sol.value(R), sol.value(S)


def augmented(pl):
    """Closed loop with a full-order controller as an affine map of ``Om = [[AK, BK], [CK, DK]]``.

    Returns ``(A0, B0, C0, Bb, Cb, D12b, D21b)`` with ``Acl = A0 + Bb Om Cb``,
    ``Bcl = B0 + Bb Om D21b``, ``Ccl = C0 + D12b Om Cb``, ``Dcl = D11 + D12b Om D21b`` (D22 = 0).

    Examples
    --------
    >>> from casbeam.hinf._common import Plant
    >>> pl = Plant(np.zeros((1, 1)), np.array([[1.0, 0.0]]), np.array([[1.0]]),
    ...            np.array([[1.0], [0.0]]), np.array([[1.0]]), np.zeros((2, 2)),
    ...            np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), np.zeros((1, 1)))
    >>> A0, B0, C0, Bb, Cb, D12b, D21b = augmented(pl)
    >>> A0.shape, Bb.shape, Cb.shape                  # 2 n states, [AK BK; CK DK] is 2 x 2
    ((2, 2), (2, 2), (2, 2))
    """
    n, m1, m2, p1, p2 = pl.dims
    Z = np.zeros
    A0 = sla.block_diag(pl.A, Z((n, n)))
    B0 = np.vstack([pl.B1, Z((n, m1))])
    C0 = np.hstack([pl.C1, Z((p1, n))])
    Bb = np.block([[Z((n, n)), pl.B2], [np.eye(n), Z((n, m2))]])
    Cb = np.block([[Z((n, n)), np.eye(n)], [pl.C2, Z((p2, n))]])
    D12b = np.hstack([Z((p1, n)), pl.D12])
    D21b = np.vstack([Z((n, m1)), pl.D21])
    return A0, B0, C0, Bb, Cb, D12b, D21b


def fixed_lyapunov(pls, X: np.ndarray, eps: float, timing: dict, options: dict):
    """Common ``Om = [[AK, BK], [CK, DK]]`` minimising gamma with the closed-loop Lyapunov
    matrix X fixed: ``Psi(g) + He(U' Om V) <= -eps I`` per plant (D22 = 0); ``(Om, g)``.

    Examples
    --------
    >>> from casbeam.hinf._common import Plant
    >>> pl = Plant(np.zeros((1, 1)), np.array([[1.0, 0.0]]), np.array([[1.0]]),
    ...            np.array([[1.0], [0.0]]), np.array([[1.0]]), np.zeros((2, 2)),
    ...            np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), np.zeros((1, 1)))
    >>> Om, g = fixed_lyapunov([pl], np.eye(2), 0.0, {}, settings(None, "qdldl"))
    >>> bool(g >= np.sqrt(2) * (1 - 1e-6))     # no controller beats the optimum
    True
    """
    n, m1, m2, p1, p2 = pls[0].dims
    p = LMIProgram()
    Om, g = p.full(n + m2, n + p2), p.scalar()
    Z = np.zeros
    N = 2 * n + m1 + p1
    Mg = np.diag(np.r_[np.zeros(2 * n), -np.ones(m1 + p1)])
    for pl in pls:
        A0, B0, C0, Bb, Cb, D12b, D21b = augmented(pl)
        psi = np.block([[A0.T @ X + X @ A0, X @ B0, C0.T],
                        [B0.T @ X, Z((m1, m1)), pl.D11.T],
                        [C0, pl.D11, Z((p1, p1))]])
        U = np.hstack([Bb.T @ X, Z((n + m2, m1)), D12b.T])
        V = np.hstack([Cb, D21b, Z((n + p2, p1))])
        p.psd(N, const=0.5 * (psi + psi.T) + eps * np.eye(N), he=[(Om, U.T, V)],
              scalars=[(g, Mg)], negative=True)
    p.objective(g, 1.0)
    sol = run(p, "fixed-Lyapunov controller", timing, options)
    return sol.value(Om), sol.value(g)
