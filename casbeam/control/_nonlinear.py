"""The two nonlinear closed-loop integrators (exact piecewise-linear switching, Radau).

See :mod:`casbeam.control.simulation` for the method notes; the public entry point is
:func:`casbeam.simulate_closed_loop` with ``nonlinear=True``.
"""

from __future__ import annotations

from bisect import bisect_left

import numpy as np
import scipy.linalg as sla

from ..errors import CasbeamError
from ._linalg import _reachable

# ``cl`` below is always a casbeam.control.simulation.ClosedLoop; it is not imported here
# (simulation imports this module, and modules import in one direction only).


def _exp_factors(lam, tau):
    """``exp(lam tau)`` and ``(exp(lam tau) - 1) / lam`` (its tau-limit for tiny lam tau),
    for a scalar tau or a column of times against a row of eigenvalues."""
    lt = lam * tau
    e = np.exp(lt)
    small = np.abs(lt) < 1e-8
    return e, np.where(small, tau * (1 + lt / 2), (e - 1) / np.where(small, 1.0, lam))


class _Region:
    """Affine closed-loop dynamics ``X' = A X + B [w; n; 1]`` on one piece of the nonlinearity."""

    def __init__(self, A, B, dt):
        n, m = B.shape
        big = np.zeros((n + m, n + m))
        big[:n, :n] = A
        big[:n, n:] = B
        Phi = sla.expm(big * dt)
        self.Ad, self.Bd = Phi[:n, :n], Phi[:n, n:]
        self.A, self.B = A, B
        lam, V = np.linalg.eig(A)
        self.ok_eig = bool(np.linalg.cond(V) < 1e8)
        self.lam, self.V = lam, V
        self.Vinv = np.linalg.inv(V) if self.ok_eig else None
        self._times_key, self._times = None, None   # modal_many's factors, last times asked
        self._rows = {}                             # output_row's V^T c per element
        self._sub = {}                              # sample_rows' matrices per element
        self._dt = dt

    def sample_rows(self, i, c, d, n_sub):
        """Element ``i``'s input at the ``n_sub - 1`` interior sub-sample times of a full step.

        Returns ``S`` with ``S @ [X; Ue]`` the input ``c . X(tau_j) + d . Ue`` at
        ``tau_j = j dt / n_sub``, ``j = 1 .. n_sub - 1``: rows ``[c, d] expm(M dt/n_sub)^j``
        of the augmented matrix ``M = [[A, B], [0, 0]]``, so a full step's check is one real
        product instead of a modal transform of the state (once per region and element).
        """
        if i not in self._sub:
            n, m = self.B.shape
            big = np.zeros((n + m, n + m))
            big[:n, :n] = self.A
            big[:n, n:] = self.B
            Phi = sla.expm(big * (self._dt / n_sub))
            rows = np.empty((n_sub - 1, n + m))
            r = np.concatenate([c, d])
            for j in range(n_sub - 1):
                r = r @ Phi
                rows[j] = r
            self._sub[i] = rows
        return self._sub[i]

    def modal(self, X, Ue):
        """Modal coordinates of the state and of the (constant) forcing."""
        return self.Vinv @ X, self.Vinv @ (self.B @ Ue)

    def flow(self, z0, gz, tau):
        """State after ``tau`` from modal data (exact for constant forcing)."""
        e, phi = _exp_factors(self.lam, tau)
        return (self.V @ (e * z0 + phi * gz)).real

    def modal_many(self, z0, gz, taus):
        """Modal states after each of ``taus`` (rows): :meth:`flow` before the map back by V.

        The factors depend on the times only, and nearly every step asks for the same ones
        (the fixed sub-sample grid of a full step): they are kept for the last times asked.
        """
        key = taus.tobytes()
        if self._times_key != key:
            self._times_key, self._times = key, _exp_factors(self.lam[None, :], taus[:, None])
        e, phi = self._times
        return e * z0 + phi * gz

    def output_row(self, i, c):
        """``V^T c`` for element ``i``'s output row ``c``: outputs of modal states directly."""
        if i not in self._rows:
            self._rows[i] = self.V.T @ c
        return self._rows[i]

    def flow_expm(self, X, Ue, tau):
        n, m = self.B.shape
        big = np.zeros((n + m, n + m))
        big[:n, :n] = self.A
        big[:n, n:] = self.B
        Phi = sla.expm(big * tau)
        return Phi[:n, :n] @ X + Phi[:n, n:] @ Ue


#: steps the switching integrator checks at once when no breakpoint is near (the clipped
#: cable is slack for about a third of the random test: switches come every ~30 steps)
_QUIET = 16


def _loop_parts(cl, saturate: bool):
    """Pieces of a closed loop shared by the nonlinear integrators.

    Returns (plant, n_disturbances, plant ABCD (first order), controller ABCD, lag time
    constant, actuator gain, half dead-zone width, lowest cable force).
    """
    P = cl.plant
    nw = P.n_disturbances
    abcd = P.structural.first_order()
    if np.any(abcd[3][-1, nw:] != 0):
        raise CasbeamError("the nonlinear path needs a plant without actuator feedthrough to the "
                           "sensor (no static correction); simulate the full-order plant")
    fmin = -P.pretension if (saturate and P.pretension is not None) else -np.inf
    return (P, nw, abcd, cl.controller, P.actuator.time_constant, P.actuator.gain,
            0.5 * P.actuator.dead_zone, fmin)


def _simulate_switching(cl, t, U, x0, saturate):
    """Exact integration of the piecewise-linear loop (dead zone, slack clip, lag).

    The dead zone and the clip are continuous piecewise-linear functions, so on
    each piece the closed loop is an affine LTI system, integrated exactly by a
    matrix exponential over the zero-order-hold sample.  The switching
    function (distance of the element's input to its breakpoints) is sampled
    at 16 points of each step: over a full step by one product with rows
    ``[c, d] expm(M dt/16)^j`` kept per piece, within a step cut by a switch in
    closed form (eigen-decomposition of the piece's matrix); the first crossing
    is located by Brent's method on the closed-form flow, the integration
    switches to the next piece there and continues.  The states are kept per
    sample and the outputs formed from them at the end.  Crossings
    that enter and leave a piece between two of the 16 points are missed (the
    time scale of such a visit is below dt/16).
    """
    from scipy.optimize import brentq

    P, nw, (As, Bs, Cs, Ds), (Ak, Bk, Ck, Dk), lag, g, h, fmin = _loop_parts(cl, saturate)
    ns, nk = As.shape[0], Ak.shape[0]
    nf = 0 if lag is None else 1
    n = ns + nf + nk
    m = nw + 2  # [w; n; 1]
    Bw, bu = Bs[:, :nw], Bs[:, nw]
    Cy, Dyw = Cs[-1], Ds[-1, :nw]
    # command u_c = cu . X + du . [w; n; 1]
    cu = np.zeros(n)
    cu[:ns] = Dk[0, 0] * Cy
    if nk:
        cu[ns + nf:] = Ck[0]
    du = np.concatenate([Dk[0, 0] * Dyw, [Dk[0, 0]], [0.0]])
    # A0, B0: linear part with the nonlinear paths removed
    A0 = np.zeros((n, n))
    B0 = np.zeros((n, m))
    A0[:ns, :ns] = As
    B0[:ns, :nw] = Bw
    if nk:
        A0[ns + nf:, :ns] = np.outer(Bk[:, 0], Cy)
        A0[ns + nf:, ns + nf:] = Ak
        B0[ns + nf:, :nw] = np.outer(Bk[:, 0], Dyw)
        B0[ns + nf:, nw] = Bk[:, 0]
    # scalar piecewise-linear elements: (input row c, input feed d, breakpoints, pieces
    # [(slope, offset)], output column b)
    elems = []

    def pieces_dead_clip(scale, clip):
        """``clip(scale * dz(s))`` as ordered breakpoints and (slope, offset) pieces."""
        bps, pcs = [], []
        if np.isfinite(clip):
            s_clip = clip / scale - h  # scale*(s + h) = clip
            bps.append(s_clip)
            pcs.append((0.0, clip))
        pcs.append((scale, scale * h))  # s in (s_clip, -h]: scale (s + h)
        if h > 0:
            bps.append(-h)
            pcs.append((0.0, 0.0))
            bps.append(h)
            pcs.append((scale, -scale * h))
        else:
            pcs[-1] = (scale, 0.0)
        return np.array(bps), pcs

    if lag is None:
        bps, pcs = pieces_dead_clip(g, fmin)
        b = np.zeros(n)
        b[:ns] = bu
        elems.append((cu, du, bps, pcs, b))
    else:
        A0[ns, ns] = -1.0 / lag
        bps, pcs = pieces_dead_clip(g, -np.inf)
        b = np.zeros(n)
        b[ns] = 1.0 / lag
        elems.append((cu, du, bps, pcs, b))
        cf = np.zeros(n)
        cf[ns] = 1.0
        if np.isfinite(fmin):
            bps2, pcs2 = np.array([fmin]), [(0.0, fmin), (1.0, 0.0)]
        else:
            bps2, pcs2 = np.zeros(0), [(1.0, 0.0)]
        b2 = np.zeros(n)
        b2[:ns] = bu
        elems.append((cf, np.zeros(m), bps2, pcs2, b2))

    # outputs are formed at the end from the full state layout (E, cu, the structural block)
    E_out = np.array([c for c, _d, _bp, _p, _b in elems])
    # the states that no input, no element output and not x0 reach (the nonzero pattern of
    # every piece's matrices) stay exactly zero: only the others are integrated, which halves
    # a planar rod's loop (its out-of-plane FE states are never driven)
    pattern = A0 != 0
    for c, _d, _bp, _p, b in elems:
        pattern = pattern | np.outer(b != 0, c != 0)
    live = _reachable(pattern, np.column_stack([B0] + [b for *_r, b in elems] + [x0]))
    n_full = n
    if not live.all():
        n = int(live.sum())
        A0, B0 = A0[np.ix_(live, live)], B0[live]
        elems = [(c[live], d, bp, pcs, b[live]) for c, d, bp, pcs, b in elems]
        x0 = x0[live]
    dt = t[1] - t[0] if t.size > 1 else 1.0
    regions = {}

    def region(key):
        if key not in regions:
            A = A0.copy()
            B = B0.copy()
            for (c, d, _bp, pcs, b), k in zip(elems, key):
                a, off = pcs[k]
                A += a * np.outer(b, c)
                B += a * np.outer(b, d)
                B[:, -1] += off * b
            regions[key] = _Region(A, B, dt)
        return regions[key]

    def piece_of(val, bps):
        return int(np.searchsorted(bps, val, side="left"))

    # the elements' inputs E X + F Ue in one product (every step asks for all of them)
    E = np.array([c for c, _d, _bp, _p, _b in elems])
    F = np.array([d for _c, d, _bp, _p, _b in elems])
    bpl = [bp for _c, _d, bp, _p, _b in elems]
    bp_lists = [bp.tolist() for bp in bpl]

    def key_of(X, Ue):
        # bisect_left on the float breakpoints is searchsorted(side="left") (piece_of)
        s = (E @ X + F @ Ue).tolist()
        return tuple(bisect_left(bp, v) for v, bp in zip(s, bp_lists))

    N = t.size
    # [w; n; 1] per sample, and the state at each sample (outputs taken from them at the end)
    UE = np.column_stack([U[:, :nw], U[:, nw], np.ones(N)])
    Xs = np.empty((N, n))
    X = x0.astype(float).copy()
    taus = np.linspace(0.0, dt, 17)[1:]
    n_switch = 0

    def quiet_run(X, k):
        """Steps from sample ``k`` that cross no breakpoint, and the states they reach.

        The checks of the step-by-step path below (the piece at the start and at the end of
        each step, the sub-sample rows inside it) for up to ``_QUIET`` steps at once, on the
        states of the same products ``Ad x + Bd u``: only the first step that switches goes
        through the step-by-step path.
        """
        key = key_of(X, UE[k])
        R = region(key)
        m_ = min(_QUIET, N - 1 - k)
        Ub = UE[k:k + m_]
        Xb = np.empty((m_ + 1, n))
        Xb[0] = X
        for i in range(m_):
            Xb[i + 1] = R.Ad @ Xb[i] + R.Bd @ Ub[i]
        ok = np.ones(m_, bool)
        for rows in (Xb[:-1], Xb[1:]):
            Sv = rows @ E.T + Ub @ F.T
            for e, bp in enumerate(bpl):
                ok &= np.searchsorted(bp, Sv[:, e], side="left") == key[e]
        if R.ok_eig:          # (the step-by-step path checks inside a step only then)
            S, lo, hi = _step_bounds(R, elems, key, taus.size)
            V = np.hstack([Xb[:-1], Ub]) @ S.T
            ok &= np.all((V > lo) & (V <= hi), axis=1)
        bad = np.flatnonzero(~ok)
        return (m_ if bad.size == 0 else int(bad[0])), Xb

    k = -1
    while k < N - 1:
        k += 1
        Ue = UE[k]
        Xs[k] = X
        if k == N - 1:
            break
        run, Xb = quiet_run(X, k)
        if run:
            Xs[k + 1:k + run + 1] = Xb[1:run + 1]
            X = Xb[run]
            k += run - 1
            continue
        left = dt
        guard = 0
        while left > 0:
            key = key_of(X, Ue)
            R = region(key)
            if left == dt:
                X_end = R.Ad @ X + R.Bd @ Ue
            elif R.ok_eig:
                z0, gz = R.modal(X, Ue)
                X_end = R.flow(z0, gz, left)
            else:
                X_end = R.flow_expm(X, Ue, left)
            if left == dt:
                inside = _crosses_inside_step(R, X, Ue, elems, key, taus.size)
            else:
                inside = _crosses_inside(R, X, Ue, elems, key, left, taus * (left / dt))
            if key_of(X_end, Ue) == key and not inside:
                X = X_end
                break
            # locate the first crossing of a breakpoint inside [0, left]
            z0, gz = R.modal(X, Ue) if R.ok_eig else (None, None)

            def state(tau, X=X, Ue=Ue, R=R, z0=z0, gz=gz):
                return R.flow(z0, gz, tau) if R.ok_eig else R.flow_expm(X, Ue, tau)

            grid = taus * (left / dt)
            hit = None
            if R.ok_eig:
                # the elements' inputs at every grid time at once, from the modal states
                Z = R.modal_many(z0, gz, grid)
                V = np.column_stack([(Z @ R.output_row(i, c)).real + d @ Ue
                                     for i, (c, d, _bp, _p, _b) in enumerate(elems)])
                P_ = np.column_stack([np.searchsorted(bp, V[:, i], side="left")
                                      for i, bp in enumerate(bpl)])
                off = np.flatnonzero(np.any(P_ != np.asarray(key), axis=1))
                if off.size:
                    j = int(off[0])
                    hit = (grid[j - 1] if j else 0.0, grid[j])
                    ei = int(np.flatnonzero(P_[j] != np.asarray(key))[0])
            else:
                prev = 0.0
                for tau in grid:
                    if key_of(state(tau), Ue) != key:
                        hit = (prev, tau)
                        break
                    prev = tau
                if hit is not None:
                    Xh = state(hit[1])
                    ei = next(i for i, (c, d, bp, _p, _b) in enumerate(elems)
                              if piece_of(c @ Xh + d @ Ue, bp) != key[i])
            if hit is None:  # only the end point changed by round-off: accept it
                X = X_end
                break
            # the first element that changed at hit[1], and the breakpoint it crossed
            c, d, bp, _p, _b = elems[ei]
            k_old = key[ei]
            k_new = piece_of((c @ state(hit[1])) + d @ Ue, bp) if not R.ok_eig else int(P_[j, ei])
            edge = bp[min(k_old, k_new)]
            if R.ok_eig:
                w_row, c0 = R.output_row(ei, c), d @ Ue - edge

                def fn(tau, w_row=w_row, c0=c0, z0=z0, gz=gz, R=R):
                    e, phi = _exp_factors(R.lam, tau)
                    return float((w_row @ (e * z0 + phi * gz)).real) + c0
            else:
                def fn(tau, c=c, d=d, edge=edge, Ue=Ue):
                    return c @ state(tau) + d @ Ue - edge
            a_, b_ = hit
            try:
                tau_s = brentq(fn, a_, b_, xtol=1e-14 * dt, rtol=1e-12)
            except ValueError:
                tau_s = b_
            # step just past the crossing so the new piece is seen
            tau_s = min(left, tau_s + 1e-12 * dt)
            X = state(tau_s)
            left -= tau_s
            n_switch += 1
            guard += 1
            if guard > 1000:
                raise CasbeamError("too many switchings of the dead zone / slack cable within "
                                   "one sample; reduce dt")
            if left <= 1e-15 * dt:
                break
    # outputs at the samples: [z; sensor (noise-free); command u; applied force]
    if n < n_full:
        Xs_live, Xs = Xs, np.zeros((N, n_full))
        Xs[:, live] = Xs_live
    Xp = Xs[:, :ns]
    uc = Xs @ cu + UE @ du
    S = Xs @ E_out.T + UE @ F.T
    ef = 0 if lag is None else 1           # the element whose output is the cable force
    pcs_f = np.array(elems[ef][3], dtype=float)
    idx = np.searchsorted(bpl[ef], S[:, ef], side="left")
    force = pcs_f[idx, 0] * S[:, ef] + pcs_f[idx, 1]
    if lag is None:
        requested = g * np.sign(uc) * np.maximum(np.abs(uc) - h, 0.0)
    else:
        requested = Xs[:, ns].copy()
    out = np.column_stack([Xp @ Cs[:-1].T + U[:, :nw] @ Ds[:-1, :nw].T,
                           Xp @ Cs[-1] + U[:, :nw] @ Dyw, uc, force])
    stats = {"method": "exact-switching", "n_switches": n_switch, "n_regions": len(regions),
             "requested": requested}
    return out, stats


def _crosses_inside_step(R, X, Ue, elems, key, n_sub):
    """:func:`_crosses_inside` over a full step (the fixed sub-sample grid), from
    :meth:`_Region.sample_rows`: the same check without the state's modal transform.

    Piece ``k`` of an element is ``bp[k-1] < s <= bp[k]`` (``searchsorted``, side left), so
    the check is one product and two comparisons against the region's bounds (kept on it).
    """
    if not R.ok_eig:
        return False
    S, lo, hi = _step_bounds(R, elems, key, n_sub)
    vals = S @ np.concatenate([X, Ue])
    return not bool(np.all((vals > lo) & (vals <= hi)))


def _step_bounds(R, elems, key, n_sub):
    """``(S, lo, hi)`` of region ``R`` (its piece ``key``): the sub-sample rows of every
    element and the bounds of its piece, built once per region."""
    chk = getattr(R, "_step_check", None)
    if chk is None:
        rows, lo, hi = [], [], []
        for i, ((c, d, bp, _p, _b), k) in enumerate(zip(elems, key)):
            S = R.sample_rows(i, c, d, n_sub)
            rows.append(S)
            lo.append(np.full(S.shape[0], bp[k - 1] if k > 0 else -np.inf))
            hi.append(np.full(S.shape[0], bp[k] if k < bp.size else np.inf))
        chk = R._step_check = (np.vstack(rows), np.concatenate(lo), np.concatenate(hi))
    return chk


def _crosses_inside(R, X, Ue, elems, key, left, taus):
    """True if some element's input leaves its piece at one of the interior sample times."""
    if not R.ok_eig:
        return False
    z0, gz = R.modal(X, Ue)
    # all interior sample times at once (one product instead of one per time: this check
    # runs at every step of the clipped-cable simulation)
    Z = R.modal_many(z0, gz, np.asarray(taus[:-1], dtype=float))
    for i, ((c, d, bp, _p, _b), k) in enumerate(zip(elems, key)):
        vals = (Z @ R.output_row(i, c)).real + d @ Ue
        if np.any(np.searchsorted(bp, vals, side="left") != k):
            return True
    return False


def _simulate_nonlinear(cl, t, U, x0, saturate, rtol, atol):
    """Radau integration of the loop with dead zone / lag / slack clip (see module notes)."""
    from scipy.integrate import solve_ivp  # lazily: it pulls in scipy.optimize

    # full order (closed_loop used full_order)
    P, nw, (As, Bs, Cs, Ds), (Ak, Bk, Ck, Dk), lag, g, half, f_min = _loop_parts(cl, saturate)
    ns, nk = As.shape[0], Ak.shape[0]
    nf = 0 if lag is None else 1
    # state layout: [structural (ns); lag (nf); controller (nk)] = closed-loop layout of cl
    Bw, bu = Bs[:, :nw], Bs[:, nw]
    Cy, Dyw = Cs[-1], Ds[-1, :nw]

    def command(X, w, nse):
        y = Cy @ X[:ns] + Dyw @ w + nse
        return float(Ck[0] @ X[ns + nf:]) + Dk[0, 0] * y, y

    def dead(uc):
        return np.sign(uc) * max(abs(uc) - half, 0.0)

    def forces(X, w, nse):
        uc, y = command(X, w, nse)
        fd = g * dead(uc)
        f_req = X[ns] if lag is not None else fd
        return uc, y, fd, f_req, max(f_req, f_min)

    def jac_matrix(X, w, nse):
        uc, _, _, f_req, _ = forces(X, w, nse)
        J = np.zeros((ns + nf + nk, ns + nf + nk))
        J[:ns, :ns] = As
        J[ns + nf:, :ns] = np.outer(Bk[:, 0], Cy) if nk else 0.0
        if nk:
            J[ns + nf:, ns + nf:] = Ak
        du_dX = np.zeros(ns + nf + nk)
        du_dX[:ns] = Dk[0, 0] * Cy
        if nk:
            du_dX[ns + nf:] = Ck[0]
        active_dz = abs(uc) > half
        if lag is None:
            if active_dz and f_req > f_min:
                J[:ns] += np.outer(bu, g * du_dX)
        else:
            if f_req > f_min:
                J[:ns, ns] = bu
            J[ns, ns] = -1.0 / lag
            if active_dz:
                J[ns] += g * du_dX / lag
        return J

    def rhs(_t, X, w, nse):
        _uc, y, fd, _f_req, f = forces(X, w, nse)
        dX = np.empty_like(X)
        dX[:ns] = As @ X[:ns] + Bw @ w + bu * f
        if lag is not None:
            dX[ns] = (fd - X[ns]) / lag
        if nk:
            dX[ns + nf:] = Ak @ X[ns + nf:] + Bk[:, 0] * y
        return dX

    def make_events():
        evs = []
        if half > 0:
            for s in (half, -half):
                ev = (lambda _t, X, w, nse, s=s: command(X, w, nse)[0] - s)
                ev.terminal = True
                evs.append(ev)
        if np.isfinite(f_min):
            if lag is None:
                ev = (lambda _t, X, w, nse: forces(X, w, nse)[3] - f_min)
            else:
                ev = (lambda _t, X, w, nse: X[ns] - f_min)
            ev.terminal = True
            evs.append(ev)
        return evs

    events = make_events() or None
    X = x0.copy()
    N = t.size
    out = np.empty((N, cl.C.shape[0]))
    requested = np.empty(N)
    n_events = 0
    n_fev = 0

    def record(k, X, w, nse):
        uc, _y, _fd, f_req, f = forces(X, w, nse)
        z = Cs[:-1] @ X[:ns] + Ds[:-1, :nw] @ w
        out[k] = np.concatenate([z, [Cs[-1] @ X[:ns] + Dyw @ w], [uc], [f]])
        requested[k] = f_req

    for k in range(N):
        w, nse = U[k, :nw], U[k, nw]
        record(k, X, w, nse)
        if k == N - 1:
            break
        t0, t1 = t[k], t[k + 1]
        guard = 0
        while t0 < t1 - 1e-15 * max(1.0, t1):
            sol = solve_ivp(rhs, (t0, t1), X, method="Radau", args=(w, nse), rtol=rtol,
                            atol=atol, jac=lambda _t, X, w, nse: jac_matrix(X, w, nse),
                            events=events)
            n_fev += sol.nfev
            if sol.status < 0:
                raise CasbeamError(f"Radau integration failed at t = {t0:.6g} s: {sol.message}; "
                                   "try a smaller sample time or looser tolerances")
            X = sol.y[:, -1]
            if sol.status == 1:  # stopped at a kink: step a hair past it and restart
                n_events += 1
                t_ev = sol.t[-1]
                nudge = min(1e-9 * max(1.0, t1), t1 - t_ev)
                X = X + nudge * rhs(t_ev, X, w, nse)
                t0 = t_ev + nudge
                guard += 1
                if guard > 10_000:
                    raise CasbeamError("too many dead-zone/slack switchings in one sample "
                                       "(chattering); increase the dead zone or the actuator lag")
            else:
                t0 = t1
    # the cl output order: physical..., sensor, u, force
    stats = {"method": "radau-events", "n_events": n_events, "nfev": n_fev,
             "requested": requested}
    return out, stats

