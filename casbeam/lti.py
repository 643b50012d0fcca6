"""A small, validated continuous-time state-space container and the operations H-infinity needs.

Everything here is generic linear-systems code (no beams).  Conventions:

* continuous time, ``x' = A x + B u``, ``y = C x + D u``;
* a feedback controller acts as ``u = K y`` (positive feedback into the plant's control input,
  the convention of MATLAB / python-control ``hinfsyn`` and of Zhou, Doyle & Glover, *Robust and
  Optimal Control*, 1996); the closed loop of a generalized plant ``P`` with ``K`` is the lower
  linear fractional transformation ``F_l(P, K)`` (:func:`lft`).

python-control is an optional dependency: it is imported only by :meth:`LTISystem.to_control`
and :func:`from_control`.
"""

from __future__ import annotations

from dataclasses import dataclass
from numbers import Real
from typing import Any

import numpy as np
import scipy.linalg as sla

from . import _threads
from ._display import SummaryMixin
from ._validate import finite_array, nonnegative

__all__ = [
    "LTISystem",
    "append",
    "as_lti",
    "balance",
    "dcgain",
    "feedback",
    "freqresp",
    "from_control",
    "h2norm",
    "is_stable",
    "lft",
    "parallel",
    "partition",
    "poles",
    "series",
    "sigma",
    "similarity_transform",
    "static_gain",
    "zeros",
]


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)  # own copy, so freezing it never touches user data
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False, repr=False)
class LTISystem(SummaryMixin):
    """Continuous-time state-space system ``x' = A x + B u, y = C x + D u``.

    Parameters
    ----------
    A, B, C, D : array_like
        Real finite matrices of shapes (n, n), (n, m), (p, n), (p, m).  ``n = 0`` (a static gain)
        is allowed; pass ``A = np.zeros((0, 0))``, ``B = np.zeros((0, m))``, ``C = np.zeros((p, 0))``
        or use :func:`static_gain`.  The arrays are copied and made read-only.
    input_names, output_names, state_names : sequence of str, optional
        Signal names (m, p and n of them), kept by :meth:`to_control` / :func:`from_control`
        and by the state-preserving operations (:func:`similarity_transform`,
        :func:`balance` keep the input and output names).  Stored as tuples.

    Examples
    --------
    >>> import numpy as np
    >>> g = LTISystem([[-1.0]], [[1.0]], [[2.0]], [[0.0]])   # 2/(s+1)
    >>> float(dcgain(g)[0, 0])
    2.0
    >>> LTISystem([[-1.0]], [[1.0]], [[2.0]], [[0.0]], input_names=["force"])
    LTISystem(nstates=1, ninputs=1, noutputs=1, inputs=[force])
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    input_names: tuple | None = None
    output_names: tuple | None = None
    state_names: tuple | None = None

    def __post_init__(self) -> None:
        A = finite_array("A", self.A)
        B = finite_array("B", self.B)
        C = finite_array("C", self.C)
        D = finite_array("D", self.D)
        if D.ndim == 0:
            D = D.reshape(1, 1)
        if A.size == 0:
            A = A.reshape(0, 0)
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise ValueError(f"A must be a square matrix (n, n), got shape {A.shape}")
        n = A.shape[0]
        if D.ndim != 2:
            raise ValueError(f"D must be a 2-D matrix (p, m), got shape {D.shape}")
        p, m = D.shape
        if B.size == 0:
            B = B.reshape(n, m)
        if C.size == 0:
            C = C.reshape(p, n)
        if B.ndim != 2 or B.shape != (n, m):
            raise ValueError(f"B must have shape (n, m) = ({n}, {m}) to match A and D, got {B.shape}")
        if C.ndim != 2 or C.shape != (p, n):
            raise ValueError(f"C must have shape (p, n) = ({p}, {n}) to match A and D, got {C.shape}")
        for name, val in (("A", A), ("B", B), ("C", C), ("D", D)):
            object.__setattr__(self, name, _readonly(val))
        for field_, size in (("input_names", m), ("output_names", p), ("state_names", n)):
            object.__setattr__(self, field_, _names(field_, getattr(self, field_), size))

    @property
    def nstates(self) -> int:
        """Number of states n."""
        return self.A.shape[0]

    @property
    def ninputs(self) -> int:
        """Number of inputs m."""
        return self.D.shape[1]

    @property
    def noutputs(self) -> int:
        """Number of outputs p."""
        return self.D.shape[0]

    @property
    def shape(self) -> tuple[int, int]:
        """(noutputs, ninputs)."""
        return self.D.shape

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Writable copies of (A, B, C, D)."""
        return self.A.copy(), self.B.copy(), self.C.copy(), self.D.copy()

    def to_control(self):
        """Return a python-control ``StateSpace`` (continuous time) with the signal names.

        Raises
        ------
        ImportError
            If python-control is not installed (``pip install control``).

        Examples
        --------
        >>> g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]], input_names=["u"],
        ...               output_names=["tip"], state_names=["q"])
        >>> g.to_control().output_labels
        ['tip']
        """
        try:
            import control
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("LTISystem.to_control() needs python-control: pip install control") from exc
        names = {key: list(val) for key, val in (("inputs", self.input_names),
                                                  ("outputs", self.output_names),
                                                  ("states", self.state_names)) if val}
        return control.ss(self.A.copy(), self.B.copy(), self.C.copy(), self.D.copy(), **names)

    def __reduce__(self):
        # rebuild through __init__ so that the unpickled arrays are read-only copies again
        return (type(self), (self.A, self.B, self.C, self.D, self.input_names,
                             self.output_names, self.state_names))

    def _summary(self) -> list:
        rows = [("nstates", self.nstates), ("ninputs", self.ninputs),
                ("noutputs", self.noutputs)]
        if self.input_names:
            rows.append(("inputs", self.input_names))
        if self.output_names:
            rows.append(("outputs", self.output_names))
        return rows


def _names(field_: str, value, size: int):
    """Validated signal names: None or a tuple of ``size`` strings."""
    if value is None:
        return None
    if isinstance(value, str):
        value = (value,)
    try:
        names = tuple(value)
    except TypeError:
        raise TypeError(f"{field_} must be a sequence of str or None, got "
                        f"{type(value).__name__}") from None
    if len(names) != size or not all(isinstance(x, str) for x in names):
        raise ValueError(f"{field_} must be {size} strings (one per signal), got {names!r}")
    return names


def static_gain(D) -> LTISystem:
    """A static gain ``y = D u`` as an :class:`LTISystem` with no states.

    Examples
    --------
    >>> from casbeam.lti import static_gain
    >>> static_gain([[2.0, 0.0]]).shape    # (outputs, inputs)
    (1, 2)
    """
    D = finite_array("D", D)
    if D.ndim == 0:
        D = D.reshape(1, 1)
    if D.ndim != 2:
        raise ValueError(f"D must be a scalar or a 2-D matrix, got shape {D.shape}")
    p, m = D.shape
    return LTISystem(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((p, 0)), D)


def from_control(sys) -> LTISystem:
    """Convert a python-control ``StateSpace`` (or ``TransferFunction``) to :class:`LTISystem`.

    Signal names given in python-control (``inputs=``, ``outputs=``, ``states=``) are kept;
    its generated defaults (``u[0]``, ``y[0]``, ``x[0]``, ...) are not.

    Examples
    --------
    >>> import control
    >>> from_control(control.tf([1.0], [1.0, 1.0])).nstates
    1
    >>> from_control(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], outputs=["tip"])).output_names
    ('tip',)
    """
    try:
        import control
    except ImportError as exc:  # pragma: no cover
        raise ImportError("from_control() needs python-control: pip install control") from exc
    if isinstance(sys, control.TransferFunction):
        sys = control.ss(sys)
    if not isinstance(sys, control.StateSpace):
        raise TypeError(f"sys must be a python-control StateSpace, got {type(sys).__name__}")
    if sys.dt not in (0, None):
        raise ValueError(f"sys must be continuous time (dt = 0), got dt = {sys.dt!r}")
    return LTISystem(sys.A, sys.B, sys.C, sys.D,
                     input_names=_control_names(sys, "input_labels", "u"),
                     output_names=_control_names(sys, "output_labels", "y"),
                     state_names=_control_names(sys, "state_labels", "x"))


def _control_names(sys, attr: str, prefix: str):
    """Signal names of a python-control system, or None for its generated ``u[0]``, ..."""
    names = list(getattr(sys, attr, None) or [])
    if not names or names == [f"{prefix}[{i}]" for i in range(len(names))]:
        return None
    return tuple(str(x) for x in names)


def as_lti(obj: Any) -> LTISystem:
    """Coerce ``obj`` to an :class:`LTISystem`.

    Accepts an :class:`LTISystem` (returned as is), a python-control ``StateSpace`` or
    ``TransferFunction`` (signal names kept), an ``(A, B, C, D)`` tuple/list, a 2-D array
    (static gain), a real scalar (1x1 static gain), or a plant object such as casbeam's
    ``BeamPlant`` (anything with an ``as_lti()`` / ``to_lti()`` method or ``A``, ``B``, ``C``,
    ``D`` array attributes; its ``input_names`` / ``output_names`` are kept).

    Examples
    --------
    >>> from casbeam.lti import as_lti
    >>> as_lti(([[-1.0]], [[1.0]], [[1.0]], [[0.0]])).nstates
    1
    >>> as_lti(2.0).shape    # a scalar is a 1x1 static gain
    (1, 1)
    """
    if isinstance(obj, LTISystem):
        return obj
    if isinstance(obj, (tuple, list)):
        if len(obj) != 4:
            raise ValueError(f"a state-space tuple must be (A, B, C, D), got a sequence of length {len(obj)}")
        return LTISystem(*obj)
    if isinstance(obj, np.ndarray) or (isinstance(obj, Real) and not isinstance(obj, bool)):
        return static_gain(obj)
    mod = type(obj).__module__ or ""
    if mod.startswith("control"):
        return from_control(obj)
    # casbeam's BeamPlant (and other plant objects) by duck typing: the control layer sits
    # above lti, which must not import it
    for meth in ("as_lti", "to_lti"):
        conv = getattr(obj, meth, None)
        if callable(conv):
            g = conv()
            if isinstance(g, LTISystem):
                return _with_names(g, obj)
            if isinstance(g, (tuple, list)) and len(g) == 4:
                return _with_names(LTISystem(*g), obj)
    if all(isinstance(getattr(obj, k, None), np.ndarray) for k in "ABCD"):
        return _with_names(LTISystem(obj.A, obj.B, obj.C, obj.D), obj)
    raise TypeError(
        "expected an LTISystem, a python-control StateSpace, an (A, B, C, D) tuple, a static "
        f"gain matrix or a plant with A, B, C, D / as_lti(), got {type(obj).__name__}"
    )


def _with_names(g: LTISystem, obj) -> LTISystem:
    """``g`` with the signal names of ``obj`` (``input_names`` / ``output_names``) if it has
    the right number of them and ``g`` has none."""
    kw = {}
    for key, size in (("input_names", g.ninputs), ("output_names", g.noutputs),
                      ("state_names", g.nstates)):
        val = getattr(g, key) or getattr(obj, key, None)
        try:
            kw[key] = _names(key, val, size)
        except (TypeError, ValueError):
            kw[key] = None
    return LTISystem(g.A, g.B, g.C, g.D, **kw)


def series(sys1, sys2) -> LTISystem:
    """Series connection ``y = sys2(sys1(u))`` (``sys1`` first; same order as ``control.series``).

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import dcgain
    >>> g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])    # 1 / (s + 1)
    >>> from casbeam.lti import series, static_gain
    >>> float(dcgain(series(g, static_gain([[3.0]])))[0, 0])
    3.0
    """
    g1, g2 = as_lti(sys1), as_lti(sys2)
    if g2.ninputs != g1.noutputs:
        raise ValueError(f"series: sys2 has {g2.ninputs} inputs but sys1 has {g1.noutputs} outputs")
    n1, n2 = g1.nstates, g2.nstates
    A = np.block([[g1.A, np.zeros((n1, n2))], [g2.B @ g1.C, g2.A]])
    B = np.vstack([g1.B, g2.B @ g1.D])
    C = np.hstack([g2.D @ g1.C, g2.C])
    return LTISystem(A, B, C, g2.D @ g1.D)


def parallel(sys1, sys2) -> LTISystem:
    """Parallel connection ``y = sys1(u) + sys2(u)``.

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import dcgain
    >>> g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])    # 1 / (s + 1)
    >>> from casbeam.lti import parallel
    >>> float(dcgain(parallel(g, g))[0, 0])
    2.0
    """
    g1, g2 = as_lti(sys1), as_lti(sys2)
    if g1.shape != g2.shape:
        raise ValueError(f"parallel: sys1 and sys2 must have the same (outputs, inputs) shape, "
                         f"got {g1.shape} and {g2.shape}")
    return LTISystem(sla.block_diag(g1.A, g2.A), np.vstack([g1.B, g2.B]),
                     np.hstack([g1.C, g2.C]), g1.D + g2.D)


def append(*systems) -> LTISystem:
    """Block-diagonal stacking: inputs and outputs concatenated, no coupling.

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import dcgain
    >>> g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])    # 1 / (s + 1)
    >>> from casbeam.lti import append
    >>> append(g, g).shape
    (2, 2)
    """
    gs = [as_lti(s) for s in systems]
    if not gs:
        raise ValueError("append needs at least one system")
    return LTISystem(sla.block_diag(*[g.A for g in gs]), sla.block_diag(*[g.B for g in gs]),
                     sla.block_diag(*[g.C for g in gs]), sla.block_diag(*[g.D for g in gs]))


def lft(P, K, nmeas: int | None = None, ncon: int | None = None) -> LTISystem:
    """Lower linear fractional transformation ``F_l(P, K)`` (closed loop ``w -> z``).

    ``P`` maps ``[w; u] -> [z; y]`` where the last ``ncon`` inputs are ``u`` and the last
    ``nmeas`` outputs are ``y``; the controller closes ``u = K y`` (positive feedback).

    Parameters
    ----------
    P : LTISystem or compatible
        Generalized plant.
    K : LTISystem or compatible
        Controller with ``nmeas`` inputs and ``ncon`` outputs.
    nmeas, ncon : int, optional
        Partition sizes; default to ``K.ninputs`` and ``K.noutputs``.

    Raises
    ------
    ValueError
        If the sizes do not match or the loop is ill-posed (``I - D22 DK`` singular).

    Examples
    --------
    >>> P = LTISystem([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 1.0], [1.0, 0.0]])
    >>> K = LTISystem([[-3.0]], [[1.0]], [[-1.0]], [[0.0]])
    >>> lft(P, K).nstates
    2
    """
    P, K = as_lti(P), as_lti(K)
    nmeas = K.ninputs if nmeas is None else int(nmeas)
    ncon = K.noutputs if ncon is None else int(ncon)
    _check_partition(P, nmeas, ncon)
    if K.shape != (ncon, nmeas):
        raise ValueError(f"K must have {nmeas} inputs and {ncon} outputs, got shape {K.shape}")
    A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, nmeas, ncon)
    Ak, Bk, Ck, Dk = K.A, K.B, K.C, K.D
    M = np.eye(nmeas) - D22 @ Dk
    if np.linalg.cond(M) > 1e12:
        raise ValueError("lft: the loop is ill-posed, I - D22*DK is singular")
    F = np.linalg.inv(M)
    # y = F (C2 x + D22 Ck xk + D21 w);  u = Ck xk + Dk y
    Yx, Yk, Yw = F @ C2, F @ D22 @ Ck, F @ D21
    Ux, Uk, Uw = Dk @ Yx, Ck + Dk @ Yk, Dk @ Yw
    Acl = np.block([[A + B2 @ Ux, B2 @ Uk], [Bk @ Yx, Ak + Bk @ Yk]])
    Bcl = np.vstack([B1 + B2 @ Uw, Bk @ Yw])
    Ccl = np.hstack([C1 + D12 @ Ux, D12 @ Uk])
    Dcl = D11 + D12 @ Uw
    return LTISystem(Acl, Bcl, Ccl, Dcl)


def feedback(sys1, sys2, sign: int = -1) -> LTISystem:
    """Closed loop ``y = sys1 (r + sign * sys2 y)``: negative feedback by default (as
    ``control.feedback``).  casbeam's controllers act as ``u = K y`` (positive feedback, as
    ``lft`` and ``closed_loop``): close them with ``sign=+1`` here and in python-control,
    ``ct.feedback(G_yu, K, sign=+1)``; the default flips such a controller's sign.

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import dcgain
    >>> g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])    # 1 / (s + 1)
    >>> from casbeam.lti import feedback, static_gain
    >>> float(dcgain(feedback(g, static_gain([[1.0]])))[0, 0])    # 1 / (s + 2)
    0.5
    >>> float(dcgain(feedback(g, static_gain([[-1.0]]), sign=+1))[0, 0])   # u = K y, K = -1
    0.5
    """
    G, K = as_lti(sys1), as_lti(sys2)
    if sign not in (-1, 1):
        raise ValueError(f"sign must be -1 or +1, got {sign!r}")
    p, m = G.shape
    if K.shape != (m, p):
        raise ValueError(f"feedback: sys2 must have shape ({m}, {p}), got {K.shape}")
    P = LTISystem(G.A, np.hstack([G.B, G.B]), np.vstack([G.C, G.C]), np.block([[G.D, G.D], [G.D, G.D]]))
    Ks = LTISystem(K.A, K.B, sign * K.C, sign * K.D)
    return lft(P, Ks, p, m)


def _check_partition(P: LTISystem, nmeas: int, ncon: int) -> None:
    for name, v, top, what in (("nmeas", nmeas, P.noutputs, "outputs"), ("ncon", ncon, P.ninputs, "inputs")):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise TypeError(f"{name} must be an int, got {v!r}")
        if not 1 <= v < top:
            raise ValueError(
                f"{name} = {v} is out of range: the plant has {top} {what}, so {name} must be in "
                f"[1, {top - 1}] (at least one exogenous signal must remain)"
            )


def partition(P, nmeas: int, ncon: int):
    """Split a generalized plant into ``A, B1, B2, C1, C2, D11, D12, D21, D22``.

    Examples
    --------
    >>> import numpy as np
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import partition
    >>> P = LTISystem([[-1.0]], [[1.0, 2.0]], [[3.0], [4.0]], np.zeros((2, 2)))
    >>> A, B1, B2, C1, C2, D11, D12, D21, D22 = partition(P, nmeas=1, ncon=1)
    >>> float(B2[0, 0]), float(C2[0, 0])
    (2.0, 4.0)
    """
    P = as_lti(P)
    _check_partition(P, nmeas, ncon)
    m1, p1 = P.ninputs - ncon, P.noutputs - nmeas
    A, B, C, D = P.matrices()
    return (A, B[:, :m1], B[:, m1:], C[:p1], C[p1:], D[:p1, :m1], D[:p1, m1:], D[p1:, :m1], D[p1:, m1:])


def poles(sys) -> np.ndarray:
    """Eigenvalues of A (rad/s).  Accepts anything :func:`as_lti` does, e.g. a ``BeamPlant``.

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import dcgain
    >>> g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])    # 1 / (s + 1)
    >>> from casbeam.lti import poles
    >>> poles(g).real.tolist()
    [-1.0]
    """
    return np.linalg.eigvals(as_lti(sys).A)


@_threads.limited
def zeros(sys) -> np.ndarray:
    """Invariant (transmission) zeros in rad/s: the finite ``s`` where the Rosenbrock matrix
    ``[[A - s I, B], [C, D]]`` loses rank below its normal rank.

    Square systems: the finite generalized eigenvalues of the pencil
    ``([[A, B], [C, D]], [[I, 0], [0, 0]])`` (Emami-Naeini & Van Dooren 1982).  Non-square
    systems: the zeros common to two random square compressions ``W1 G W2`` of the system,
    each confirmed by a rank drop of the Rosenbrock matrix (a generic non-square system has
    none).  Accepts anything :func:`as_lti` does, e.g. casbeam's ``BeamPlant``.

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> g = LTISystem([[-1.0, 0.0], [0.0, -2.0]], [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    >>> zeros(g).real.round(12).tolist()   # 1/(s+1) + 1/(s+2) = (2 s + 3) / ((s+1)(s+2))
    [-1.5]
    """
    g = as_lti(sys)
    n, m, p = g.nstates, g.ninputs, g.noutputs
    if n == 0 or m == 0 or p == 0:
        return np.zeros(0, dtype=complex)
    if m == p:
        return _square_zeros(g.A, g.B, g.C, g.D)
    k = min(m, p)
    rng = np.random.default_rng(0)           # fixed seed: a deterministic result
    cands = []
    for _ in range(2):
        W1 = np.linalg.qr(rng.standard_normal((p, k)))[0].T if p > k else np.eye(p)
        W2 = np.linalg.qr(rng.standard_normal((m, k)))[0] if m > k else np.eye(m)
        cands.append(_square_zeros(g.A, g.B @ W2, W1 @ g.C, W1 @ g.D @ W2))
    scale = max(1.0, float(np.linalg.norm(g.A, 1)))
    out = []
    for z in cands[0]:
        if cands[1].size and np.min(np.abs(cands[1] - z)) <= 1e-6 * max(scale, abs(z)):
            R = np.block([[g.A - z * np.eye(n), g.B], [g.C, g.D]])
            sv = np.linalg.svd(R, compute_uv=False)
            normal = min(n + p, n + m)
            if sv[normal - 1] <= 1e-8 * max(sv[0], 1.0):
                out.append(z)
    return np.asarray(out, dtype=complex)


def _square_zeros(A, B, C, D) -> np.ndarray:
    n, m = B.shape
    M = np.block([[A, B], [C, D]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    alpha, beta = sla.eigvals(M, N, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-10 * np.maximum(np.abs(alpha), 1.0) * max(1.0, np.linalg.norm(M, 1))
    return np.sort_complex(alpha[finite] / beta[finite])


def is_stable(sys, margin: float = 0.0) -> bool:
    """True if every pole has real part ``< -margin`` (``margin >= 0``, rad/s).

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import dcgain
    >>> g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])    # 1 / (s + 1)
    >>> from casbeam.lti import is_stable
    >>> is_stable(g), is_stable(g, margin=2.0)
    (True, False)
    """
    margin = nonnegative("margin", margin)
    p = poles(sys)
    return bool(p.size == 0 or np.max(p.real) < -margin)


class _Response:
    """Frequency response evaluator of one system (private; used by :func:`freqresp` and
    :func:`casbeam.hinf.hinfnorm`).

    The state is first scaled by the exact (powers of two) diagonal similarity of
    :func:`balance`, which equalises the rows and columns of ``[[A, B], [C, 0]]``: a badly
    scaled realisation (a state similarity 10^+-6, say) otherwise loses digits in any
    orthogonal reduction or pivoted solve, because rounding errors are relative to the
    largest entries.  Each frequency is then one LU solve of ``(j w I - A) X = B`` with
    partial pivoting (batched) and one step of extended-precision refinement.
    """

    __slots__ = ("A", "B", "C", "D", "n", "_hess")

    #: complex entries per batch of (j w I - A) matrices (16 bytes each: 32 MB)
    _BATCH = 2_000_000
    #: refinement precision (complex256 on x86 Linux; where long double is double, no gain)
    _EXT = np.clongdouble

    def __init__(self, g: "LTISystem", balanced: bool = False):
        gb = balance(g)[0] if g.nstates and not balanced else g
        self.A, self.B, self.C, self.D = gb.A, gb.B, gb.C, gb.D
        self.n = g.nstates
        self._hess = None

    def __call__(self, w: np.ndarray) -> np.ndarray:
        p, m = self.D.shape
        out = np.empty((w.size, p, m), dtype=complex)
        n = self.n
        if n == 0 or out.size == 0:
            out[:] = self.D
            return out
        step = max(1, self._BATCH // (n * n))
        eye = np.eye(n)
        for i in range(0, w.size, step):
            wk = w[i:i + step]
            M = (1j * wk)[:, None, None] * eye - self.A
            Bk = np.broadcast_to(self.B, (wk.size, n, m))
            X = np.linalg.solve(M, Bk)
            # Mixed-precision refinement (Higham, Accuracy and Stability, 2nd ed., ch. 12): a
            # solve is accurate to eps cond(j w I - A) only, ~1e-8..1e-5 on loops with time
            # scales spread by 1e7, noise a flat peak cannot rise above.  M is exact in
            # double (power-of-two balancing), so one step with the residual and C X + D in
            # long double gives the gain to ~eps_ld cond (1e-19 x cond).
            Xl = X.astype(self._EXT)
            R = Bk.astype(self._EXT) - M.astype(self._EXT) @ Xl
            Xl += np.linalg.solve(M, R.astype(complex)).astype(self._EXT)
            out[i:i + step] = (self.C.astype(self._EXT) @ Xl + self.D).astype(complex)
        return out

    def sigma_max_many(self, w) -> np.ndarray:
        """``sigma_max`` at many frequencies in O(n^2) each (instead of O(n^3)).

        The balanced ``A`` is reduced once to upper Hessenberg form ``H = Q' A Q`` by
        orthogonal similarity (backward stable); each ``(j w I - H) X = Q' B`` is then solved
        by Gaussian elimination with partial pivoting between the two rows each step can
        mix, vectorised over the frequencies (Golub & Van Loan, Matrix Computations, 4th ed.,
        sec. 3.2.12 / 7.1.7: Hessenberg systems).
        """
        w = np.asarray(w, dtype=float).reshape(-1)
        n = self.n
        if n <= 12 or w.size == 0:
            return self.sigma_max(w)        # batched LAPACK LU is faster on small orders
        if self._hess is None:
            H, Q = sla.hessenberg(self.A, calc_q=True)
            self._hess = (H, Q.T @ self.B, self.C @ Q)
        H, Bq, Cq = self._hess
        m = Bq.shape[1]
        out = np.empty(w.size)
        step = max(1, self._BATCH // (n * n))
        idx = np.arange(n)
        for i in range(0, w.size, step):
            wk = w[i:i + step]
            # frequency is the last (contiguous) axis: every step works on whole rows
            M = np.empty((n, n, wk.size), dtype=complex)
            M[:] = -H[:, :, None]
            M[idx, idx, :] += 1j * wk[None, :]
            X = np.empty((n, m, wk.size), dtype=complex)
            X[:] = Bq[:, :, None]
            with np.errstate(divide="ignore", invalid="ignore"):
                for k in range(n - 1):
                    sw = np.flatnonzero(np.abs(M[k + 1, k]) > np.abs(M[k, k]))
                    if sw.size:     # fancy indexing copies, so the tuple swap is safe
                        M[k, k:, sw], M[k + 1, k:, sw] = M[k + 1, k:, sw], M[k, k:, sw]
                        X[k][:, sw], X[k + 1][:, sw] = X[k + 1][:, sw], X[k][:, sw]
                    f = M[k + 1, k] / M[k, k]
                    M[k + 1, k + 1:] -= f * M[k, k + 1:]
                    X[k + 1] -= f * X[k]
                for k in range(n - 1, -1, -1):
                    if k < n - 1:
                        X[k] -= np.einsum("jw,jmw->mw", M[k, k + 1:], X[k + 1:])
                    X[k] /= M[k, k]
                G = np.einsum("pn,nmw->wpm", Cq, X) + self.D
            G[~np.isfinite(G)] = np.inf
            if G.shape[1] == 1 or G.shape[2] == 1:
                out[i:i + step] = np.sqrt(np.sum(np.abs(G) ** 2, axis=(1, 2)))
            else:
                out[i:i + step] = np.linalg.svd(G, compute_uv=False)[:, 0]
        return out

    def sigma_max(self, w) -> np.ndarray:
        """Largest singular value of ``G(j w)`` at each frequency of ``w`` (rad/s)."""
        w = np.asarray(w, dtype=float).reshape(-1)
        G = self(w)
        if G.shape[1] == 1 or G.shape[2] == 1:
            return np.sqrt(np.sum(np.abs(G) ** 2, axis=(1, 2)))
        return np.linalg.svd(G, compute_uv=False)[:, 0]


@_threads.limited
def freqresp(sys, w, *, layout: str = "casbeam") -> np.ndarray:
    """Frequency response ``G(j w)``, ``w`` in rad/s: ``layout="casbeam"`` (default) shape
    ``(nfreq, nout, nin)``; ``"python-control"`` ``(nout, nin, nfreq)``, as
    ``control.frequency_response(sys, w, squeeze=False).complex``.  The state is balanced
    (:func:`balance`) before the pivoted solves; ``LinAlgError`` if ``j w`` is a pole.

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])    # 1 / (s + 1)
    >>> from casbeam.lti import freqresp
    >>> round(float(abs(freqresp(g, [1.0])[0, 0, 0])), 6)    # 1 / sqrt(2) at w = 1 rad/s
    0.707107
    >>> freqresp(g, [0.1, 1.0, 10.0], layout="python-control").shape
    (1, 1, 3)
    """
    if layout not in ("casbeam", "python-control"):
        raise ValueError(f"layout must be 'casbeam' (nfreq, nout, nin) or 'python-control' "
                         f"(nout, nin, nfreq), got {layout!r}")
    g = as_lti(sys)
    w = finite_array("w", w).reshape(-1)
    H = _Response(g)(w)
    return np.moveaxis(H, 0, -1) if layout == "python-control" else H


@_threads.limited
def sigma(sys, w) -> np.ndarray:
    """Singular values of ``G(j w)``, shape (len(w), min(p, m)), descending.

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import dcgain
    >>> g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])    # 1 / (s + 1)
    >>> from casbeam.lti import sigma
    >>> sigma(g, [0.0, 1e6]).round(6).tolist()
    [[1.0], [1e-06]]
    """
    return np.linalg.svd(freqresp(sys, w), compute_uv=False)


@_threads.limited
def dcgain(sys) -> np.ndarray:
    """Static gain ``D - C A^{-1} B``.

    Raises
    ------
    ValueError
        If A is singular (a pole at s = 0 makes the DC gain infinite).

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import dcgain
    >>> g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])    # 1 / (s + 1)
    >>> dcgain(g).tolist()
    [[1.0]]
    """
    g = as_lti(sys)
    if g.nstates == 0:
        return g.D.copy()
    if np.linalg.cond(g.A) > 1e14:
        raise ValueError("dcgain: A is singular (pole at s = 0), the DC gain is infinite")
    return g.D - g.C @ np.linalg.solve(g.A, g.B)


@_threads.limited
def h2norm(sys) -> float:
    """H2 norm ``sqrt(trace(C P C'))`` with ``A P + P A' + B B' = 0``.

    Returns ``inf`` for an unstable system or one with ``D != 0`` (the H2 norm is infinite).

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import dcgain
    >>> g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])    # 1 / (s + 1)
    >>> from casbeam.lti import h2norm
    >>> round(h2norm(g), 6)    # sqrt(1/2)
    0.707107
    """
    g = as_lti(sys)
    if np.any(g.D != 0) or not is_stable(g):
        return float("inf")
    if g.nstates == 0:
        return 0.0
    Pc = sla.solve_continuous_lyapunov(g.A, -g.B @ g.B.T)
    return float(np.sqrt(max(np.trace(g.C @ Pc @ g.C.T), 0.0)))


def similarity_transform(sys, T) -> LTISystem:
    """State change ``x = T x_new``: returns ``(T^{-1} A T, T^{-1} B, C T, D)``.

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import dcgain
    >>> g = LTISystem([[-1.0]], [[1.0]], [[1.0]], [[0.0]])    # 1 / (s + 1)
    >>> from casbeam.lti import similarity_transform
    >>> h = similarity_transform(g, [[2.0]])
    >>> float(h.B[0, 0]), float(h.C[0, 0]), float(dcgain(h)[0, 0])    # same input-output map
    (0.5, 2.0, 1.0)
    """
    g = as_lti(sys)
    T = finite_array("T", T, shape=(g.nstates, g.nstates))
    try:
        Ti = np.linalg.inv(T)
    except np.linalg.LinAlgError:
        raise ValueError(f"T must be invertible, got a singular {T.shape} matrix") from None
    return LTISystem(Ti @ g.A @ T, Ti @ g.B, g.C @ T, g.D, input_names=g.input_names,
                     output_names=g.output_names)


def balance(sys) -> tuple[LTISystem, np.ndarray]:
    """Diagonal state scaling that balances the row/column norms of ``[[A, B], [C, 0]]``.

    Improves the conditioning of Hamiltonian and SDP computations without changing the
    input-output map.  Returns ``(balanced_system, t)`` with ``x = diag(t) x_new``.

    Examples
    --------
    >>> from casbeam import LTISystem
    >>> from casbeam.lti import balance, dcgain
    >>> gb, t = balance(LTISystem([[-1.0]], [[1e3]], [[1e-3]], [[0.0]]))
    >>> float(dcgain(gb)[0, 0])    # input-output map unchanged
    1.0
    """
    g = as_lti(sys)
    n = g.nstates
    if n == 0:
        return g, np.ones(0)
    # Balance the state block together with (aggregated) input/output couplings so that B and C
    # do not end up badly scaled; only the first n scalings are applied (states).
    bn = np.linalg.norm(g.B, axis=1) if g.ninputs else np.zeros(n)
    cn = np.linalg.norm(g.C, axis=0) if g.noutputs else np.zeros(n)
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = g.A
    M[:n, n] = bn
    M[n, :n] = cn
    _, (s, _perm) = sla.matrix_balance(M, permute=False, separate=True)
    t = s[:n] / s[n]
    # powers of two: exact in floating point
    return LTISystem(g.A * (1.0 / t)[:, None] * t[None, :], g.B / t[:, None], g.C * t[None, :], g.D,
                     input_names=g.input_names, output_names=g.output_names), t
