"""Generalized-plant builders: mixed sensitivity (S/KS/T) and weighted disturbance rejection.

Both return minimal-by-construction state-space realisations (each block's states appear once,
so an unstable G never produces a non-stabilisable duplicate).
"""

from __future__ import annotations

from numbers import Real

import numpy as np

from ..lti import LTISystem, append, as_lti, static_gain

__all__ = ["disturbance_rejection_plant", "mixed_sensitivity_plant"]


class _Sig:
    """A signal as an affine map of (global state, global input): value = C x + D w."""

    def __init__(self, C: np.ndarray, D: np.ndarray):
        self.C, self.D = C, D

    def __add__(self, o: _Sig) -> _Sig:
        return _Sig(self.C + o.C, self.D + o.D)

    def __neg__(self) -> _Sig:
        return _Sig(-self.C, -self.D)

    def rows(self, sl: slice) -> _Sig:
        return _Sig(self.C[sl], self.D[sl])


class _Builder:
    """Feed-forward interconnection of LTI blocks with explicitly allocated states."""

    def __init__(self, blocks: list[LTISystem], ninputs: int):
        self.blocks = blocks
        self.nx = sum(b.nstates for b in blocks)
        self.nu = ninputs
        self.A = np.zeros((self.nx, self.nx))
        self.B = np.zeros((self.nx, self.nu))
        self._off = np.cumsum([0] + [b.nstates for b in blocks])

    def input(self, sl: slice) -> _Sig:
        D = np.eye(self.nu)[sl]
        return _Sig(np.zeros((D.shape[0], self.nx)), D)

    def apply(self, k: int, u: _Sig) -> _Sig:
        """Output of block k driven by signal u (fills the block's state equations)."""
        b = self.blocks[k]
        s = slice(self._off[k], self._off[k + 1])
        self.A[s, s] += b.A
        self.A[s] += b.B @ u.C
        self.B[s] += b.B @ u.D
        Cx = b.D @ u.C
        Cx[:, s] += b.C
        return _Sig(Cx, b.D @ u.D)


def _weight(W, n_in: int, name: str) -> LTISystem | None:
    """None, a scalar, a matrix or an LTI weight; a SISO weight is repeated on each channel."""
    if W is None:
        return None
    if isinstance(W, Real) and not isinstance(W, bool):
        return static_gain(float(W) * np.eye(n_in))
    try:
        Wl = as_lti(W)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: {exc}") from None
    if Wl.ninputs == 1 and n_in > 1:
        Wl = append(*([Wl] * n_in))
    if Wl.ninputs != n_in:
        raise ValueError(f"{name} must have {n_in} inputs (or be SISO / a scalar), got {Wl.ninputs}")
    return Wl


def mixed_sensitivity_plant(G, W1=None, W2=None, W3=None) -> LTISystem:
    """Generalized plant of the S/KS/T mixed-sensitivity problem (as MATLAB ``augw``).

    Block diagram (w = reference/output disturbance, e = w - G u is measured)::

        z1 = W1 e,   z2 = W2 u,   z3 = W3 G u,   y = e = w - G u

    so that with ``u = K y``: ``T_zw = [W1 S; W2 K S; W3 T]``, ``S = (I + G K)^-1``,
    ``T = G K S``.  Inputs ``[w (p); u (m)]``, outputs ``[z1; z2; z3; y (p)]``; use
    ``nmeas = p``, ``ncon = m`` (``p, m`` = G's outputs and inputs).

    Parameters
    ----------
    G : LTISystem or compatible
        Plant, p x m.
    W1, W2, W3 : LTISystem, scalar, matrix or None
        Weights on S (input size p), KS (input size m) and T (input size p); omitted if None.
        W3 must be proper (W3 G is formed in state space).  SISO weights are repeated
        diagonally.

    Examples
    --------
    >>> from casbeam.hinf.weights import performance_weight
    >>> G = ([[-0.1]], [[1.0]], [[2.0]], [[0.0]])
    >>> P = mixed_sensitivity_plant(G, performance_weight(1.5, 1.0, 1e-3), 0.1)
    >>> P.shape
    (3, 2)
    """
    G = as_lti(G)
    p, m = G.shape
    W1, W2, W3 = _weight(W1, p, "W1"), _weight(W2, m, "W2"), _weight(W3, p, "W3")
    if W1 is None and W2 is None and W3 is None:
        raise ValueError("at least one of W1, W2, W3 must be given")
    blocks = [G] + [W for W in (W1, W2, W3) if W is not None]
    bld = _Builder(blocks, p + m)
    w, u = bld.input(slice(0, p)), bld.input(slice(p, p + m))
    yG = bld.apply(0, u)
    e = w + (-yG)
    outs, k = [], 1
    for W, sig in ((W1, e), (W2, u), (W3, yG)):
        if W is not None:
            outs.append(bld.apply(k, sig))
            k += 1
    outs.append(e)
    return LTISystem(bld.A, bld.B, np.vstack([o.C for o in outs]), np.vstack([o.D for o in outs]))


def disturbance_rejection_plant(G, n_dist: int, n_perf: int, Wd=None, Wn=None, Wp=None,
                                Wu=None) -> LTISystem:
    """Weighted disturbance-rejection plant (the reference paper's Figure 8 structure).

    ``G`` has inputs ``[d (n_dist disturbance forces); u (control forces)]`` and outputs
    ``[y_perf (n_perf, e.g. tip displacements); y_meas (measured displacements)]``.
    Block diagram::

        w_d --Wd--> d --+                      +--> y_perf --Wp--> z_p
                        |--> [ G ] ------------+
        u --------------+--------------------- | -> Wu --> z_u
                                               +--> y_meas --(+)--> y
        w_n --Wn--> n ----------------------------------------^

    Generalized plant inputs ``[w_d (n_dist); w_n (nmeas, if Wn given); u (ncon)]``, outputs
    ``[z_p (Wp's outputs); z_u (Wu's outputs, if Wu given); y (nmeas)]``, so call
    ``hinfsyn(P, nmeas, ncon)`` with ``nmeas = G.noutputs - n_perf`` and
    ``ncon = G.ninputs - n_dist``; the controller acts as ``u = K y``.

    Parameters
    ----------
    G : LTISystem or compatible
        Plant with the partition above.
    n_dist, n_perf : int
        Number of disturbance inputs and of performance outputs of G.
    Wd : weight on d (input size n_dist), default identity.
    Wn : weight on the measurement noise (input size nmeas); None = no noise channel (then
        D21 is usually rank deficient: only the LMI method applies).
    Wp : weight on y_perf (input size n_perf), default identity.
    Wu : weight on u (input size ncon); None = no control-effort output (D12 rank deficient).

    Examples
    --------
    >>> G = ([[0, 1], [-100, -0.2]], [[0, 0], [1, 1]], [[1, 0], [1, 0]], [[0, 0], [0, 0]])
    >>> P = disturbance_rejection_plant(G, 1, 1, Wn=0.01, Wu=0.1)
    >>> P.shape      # [z_p, z_u, y] x [w_d, w_n, u]
    (3, 3)
    """
    G = as_lti(G)
    for name, v, top in (("n_dist", n_dist, G.ninputs), ("n_perf", n_perf, G.noutputs)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 1 <= v < top:
            raise ValueError(f"{name} = {v!r} must be an int in [1, {top - 1}] (G has {top} "
                             f"{'inputs' if name == 'n_dist' else 'outputs'})")
    ncon, nmeas = G.ninputs - n_dist, G.noutputs - n_perf
    Wd = _weight(1.0 if Wd is None else Wd, n_dist, "Wd")
    Wp = _weight(1.0 if Wp is None else Wp, n_perf, "Wp")
    Wn, Wu = _weight(Wn, nmeas, "Wn"), _weight(Wu, ncon, "Wu")
    blocks = [Wd, G, Wp] + [W for W in (Wn, Wu) if W is not None]
    nw = n_dist + (nmeas if Wn is not None else 0)
    bld = _Builder(blocks, nw + ncon)
    wd = bld.input(slice(0, n_dist))
    u = bld.input(slice(nw, nw + ncon))
    d = bld.apply(0, wd)
    gin = _Sig(np.vstack([d.C, u.C]), np.vstack([d.D, u.D]))
    yg = bld.apply(1, gin)
    zp = bld.apply(2, yg.rows(slice(0, n_perf)))
    y = yg.rows(slice(n_perf, None))
    outs = [zp]
    k = 3
    if Wn is not None:
        y = y + bld.apply(k, bld.input(slice(n_dist, nw)))
        k += 1
    if Wu is not None:
        outs.append(bld.apply(k, u))
    outs.append(y)
    return LTISystem(bld.A, bld.B, np.vstack([o.C for o in outs]), np.vstack([o.D for o in outs]))
