"""The loading path of a cold solve: load continuation from zero load, monitored for stability.

A cold solve returns the equilibrium reached by following the user's loads from the
unloaded rod, ``p(t) = p(0) + t (p - p(0))`` for t from 0 to 1.  The path is followed by
natural continuation with a tangent predictor whose steps are controlled by the stability
margin (the lowest eigenvalue of the energy Hessian): a step may not reduce the margin to
less than a quarter of its value, so the path approaches a critical point in steps that
shrink with the distance to it (down to ``_SWITCH_STEP`` of the load).

* Where a step of at most ``_SWITCH_STEP`` loses stability, the path has met a bifurcation
  (of a symmetric problem) or the sharp turn of a near-bifurcation (an imperfect one): the
  followed state continues on the stable branch next to it, on the side the imperfection
  deflects the rod to *before* the critical load (the projection of the last stable state
  on the critical mode).  Past the critical load the near-straight state is deflected to
  the other side (``a = eps / (1 - lambda)`` changes sign), so the side is never read there.
  A perfectly symmetric problem has no preferred side: ``branch`` ("up": the tip deflects
  to +y at first, the default; "down": the mirror image) chooses, with a warning.
* Near a critical point a step between two stable states must keep the side of the last
  state's critical mode (:func:`_side_kept`), else it is halved: past a sharp
  near-bifurcation a long step could land on the stable mirror image.
* Where the natural steps stall (a limit point), pseudo-arclength continuation follows the
  path through the fold (:func:`._continuation.continuation`); when the path comes back to
  the requested load, its equilibrium there is returned.
"""

from __future__ import annotations

import math

import numpy as np

from ._continuation import continuation, path_anchor_check
from ._impl import CollocationImpl
from ._results import _IDX, _LAM

#: a loss of stability inside a load step of at most this fraction is a bifurcation
_SWITCH_STEP = 1.0 / 512
#: a load step may lower the stability margin to this fraction of its value at most
_MARGIN_DROP = 0.25
#: natural steps shorter than this hand over to arclength continuation (a fold ahead)
_MIN_NATURAL = 1.0 / 1024
#: perturbation amplitudes (max |delta psi| [rad]) along the critical mode for the switch
_AMPLITUDES = (0.02, 0.1, 0.3, 0.8, 1.5)
#: |projection| [rad] below which a state has no side (round-off of an exactly straight rod)
_NO_SIDE = 1e-14
#: a path whose margin dipped below this fraction of its start and recovered is reported
_NEAR = 0.02
#: below this fraction of the starting margin, a step between two stable states must keep
#: the side of the critical mode (see :func:`_side_kept`)
_SIDE_CHECK = 0.5
BRANCH_OPTIONS = ("auto", "up", "down")


def is_symmetric(p, has_cable) -> bool:
    """Whether the loads are mirror-symmetric about the clamp axis (y -> -y): no gravity, no
    transverse tip force or moment, the anchor on the axis (or no cable tension)."""
    if p[_IDX["gravity"]] != 0.0 or p[_IDX["tip_force_y"]] != 0.0 or p[_IDX["tip_moment"]] != 0.0:
        return False
    return not has_cable or p[_IDX["tension"]] == 0.0 or p[_IDX["anchor_y"]] == 0.0


def critical_mode(impl):
    """(lowest eigenvalue, mode): the energy Hessian's critical mode as delta psi at the
    collocation points, scaled to max |delta psi| = 1 and oriented so that it moves the tip
    to +y (``delta y_tip = int cos(psi) delta psi du > 0``)."""
    prob = impl.prob
    ev, V = np.linalg.eigh(impl.reduced_hessian())
    mode = V[:, 0] / np.sqrt(prob.quad_weight)
    mode /= np.max(np.abs(mode))
    dy = float(prob.quad_weight @ (np.cos(impl.w[prob.coll_psi]) * mode))
    ref = dy if abs(dy) > 1e-8 else float(mode[np.argmax(np.abs(mode))])
    return float(ev[0]), (mode if ref > 0 else -mode)


def projection(prob, psi_c, mode) -> float:
    """L2 projection [rad] of the angles psi_c (at the collocation points) on the mode."""
    qw = prob.quad_weight
    return float((qw * mode) @ psi_c / ((qw * mode) @ mode))


def switch_branch(impl, mode, side, stats=None):
    """Stable equilibrium next to the unstable ``impl`` (same loads) on ``side`` (+1, -1) of
    the critical ``mode``, or None: Newton from the state perturbed along the mode with
    growing amplitudes; a result on the other side is not accepted."""
    prob, w, p = impl.prob, impl.w, impl.p
    u_c = prob.u_grid[prob._coll_points()]
    shape = np.interp(prob.u_grid, np.concatenate([[0.0], u_c]), np.concatenate([[0.0], mode]))
    for amp in _AMPLITUDES:
        w0 = w.copy()
        w0[2::4] += side * amp * shape
        w_b, ok, _, _ = prob.newton(w0, p)
        if stats is not None:
            stats["continuation_steps"] = stats.get("continuation_steps", 0) + 1
        if ok and side * projection(prob, w_b[prob.coll_psi], mode) > 0 and \
                CollocationImpl(prob, w_b, p).is_stable():
            return w_b
    return None


def _side_kept(prob, w, w1, p_w, cache):
    """Whether the step from the stable state ``w`` (loads ``p_w``) to the stable ``w1``
    stays on the same side of ``w``'s critical mode.

    Close to a near-bifurcation, three equilibria lie close together: the stable branch the
    path is on, the unstable near-straight one and the stable mirror-image branch.  A step
    whose tangent predictor overshoots the sharp turn can converge to the mirror image,
    which is stable too, so neither the margin nor the jump bound notices (issue 20: a dead
    load at 1.62x the buckling load with a 5e-4 imperfection ended on the wrong side).  On
    the stable path of an imperfect problem the projection on the critical mode keeps its
    sign (``a = eps / (1 - lambda)`` below the critical load, the buckled amplitude beyond
    it), so a change of sign means a jump.  ``cache`` holds ``w``'s mode (one ``eigh`` per
    accepted state).
    """
    if cache.get("w") is not w:
        cache["w"], cache["mode"] = w, critical_mode(CollocationImpl(prob, w, p_w))[1]
    mode = cache["mode"]
    before = projection(prob, w[prob.coll_psi], mode)
    if abs(before) <= _NO_SIDE:
        return True              # no side yet (an exactly straight, symmetric state)
    return projection(prob, w1[prob.coll_psi], mode) * before > 0


def side_name(side):
    return "up" if side > 0 else "down"


class PathEvent:
    """What the loading path met at load factor ``t``: a bifurcation (``kind``
    "bifurcation", ``side`` taken, ``path_side`` the imperfection's, 0 when symmetric), a
    loss of stability with no stable neighbour ("unstable"), or a near-bifurcation the path
    turned through smoothly ("near", lowest ``margin``)."""

    def __init__(self, kind, t, side=0, path_side=0, margin=math.nan):
        self.kind, self.t, self.side, self.path_side = kind, float(t), side, path_side
        self.margin = margin


def follow_path(prob, p, max_jump, stats, branch="auto", start=None):
    """Equilibrium at p reached from the unloaded rod (or from ``start``, a solved
    ``(w, p_start)`` on the same mesh: the sweep), and the path's events.

    Returns ``(w, events)``; ``stats["limit_points"]`` lists the folds passed by arclength
    continuation.  Raises NoEquilibriumError / ConvergenceError from the continuation.
    """
    if start is None:
        p0 = p.copy()
        p0[_LAM] = 0.0
        w = prob.straight()
    else:
        w, p0 = start
    dp = p - p0
    symmetric = is_symmetric(p, prob.has_cable)
    t = 0.0
    mu = mu_start = CollocationImpl(prob, w, p0).branch_check()[0]
    dt, events, low, mode_cache = 1.0, [], (math.inf, 0.0), {}
    while t < 1.0:
        dt = min(dt, 1.0 - t)
        if dt < _MIN_NATURAL:
            # a limit point (or the anchor) ahead: arclength continuation, through folds
            w = continuation(prob, w, p0 + t * dp, p, max_jump, stats=stats,
                             first_step=_MIN_NATURAL, t0=t)
            return w, events
        t1 = t + dt
        w_pred = w + dt * prob.tangent(w, p0 + t * dp, dp)
        w1, ok, it, _ = prob.newton(w_pred, p0 + t1 * dp, short=True)
        stats["continuation_steps"] = stats.get("continuation_steps", 0) + 1
        if not ok or np.max(np.abs(w1 - w_pred)) > max_jump:
            dt *= 0.5
            continue
        path_anchor_check(prob, w1, p0 + t1 * dp, t1)
        impl1 = CollocationImpl(prob, w1, p0 + t1 * dp)
        mu1 = impl1.branch_check()[0]
        if mu > 0 and mu1 <= 0:
            if dt > _SWITCH_STEP:
                dt *= 0.5             # locate the loss of stability within a short step
                continue
            _, mode = critical_mode(CollocationImpl(prob, w, p0 + t * dp))
            proj = projection(prob, w[prob.coll_psi], mode)
            path_side = 0 if (symmetric or abs(proj) <= _NO_SIDE) else (1 if proj > 0 else -1)
            side = {"up": 1, "down": -1}.get(branch, path_side or 1)
            w_s = switch_branch(impl1, mode, side, stats)
            if w_s is not None:
                events.append(PathEvent("bifurcation", t1, side, path_side))
                w, t = w_s, t1
                mu = CollocationImpl(prob, w, p0 + t * dp).branch_check()[0]
                continue
            events.append(PathEvent("unstable", t1))
        elif mu > 0 and mu1 < _MARGIN_DROP * mu and dt > _SWITCH_STEP:
            dt *= 0.5                 # approach a critical point in shrinking steps
            continue
        elif mu > 0 and mu1 > 0 and min(mu, mu1) < _SIDE_CHECK * mu_start and \
                not _side_kept(prob, w, w1, p0 + t * dp, mode_cache):
            dt *= 0.5                 # jumped to the mirror-image branch: a shorter step
            continue
        w, t, mu = w1, t1, mu1
        if 0 < mu < low[0]:
            low = (mu, t)
        if 0 <= it <= 4:
            dt *= 2.0
    if low[0] < _NEAR * mu_start and mu > 4 * low[0] and not events:
        # the margin dipped and recovered: the path turned through a near-bifurcation
        events.append(PathEvent("near", low[1], margin=low[0]))
    return w, events


def describe(events, stats):
    """``sol.branch`` text of a cold solve's path."""
    parts = []
    for ev in events:
        if ev.kind == "bifurcation":
            if ev.path_side == 0:
                parts.append(f"buckled '{side_name(ev.side)}' at a symmetric bifurcation at "
                             f"load factor {ev.t:.4g} (mirror image: branch="
                             f"'{side_name(-ev.side)}')")
            elif ev.side == ev.path_side:
                parts.append(f"buckled '{side_name(ev.side)}' at load factor {ev.t:.4g} (the "
                             "side the imperfection selects)")
            else:
                parts.append(f"buckled '{side_name(ev.side)}' at load factor {ev.t:.4g} as "
                             f"requested; the loading path itself goes "
                             f"'{side_name(ev.path_side)}'")
        elif ev.kind == "near":
            parts.append(f"turned through a near-bifurcation at load factor {ev.t:.4g}, "
                         f"stability margin down to {ev.margin:.2g}")
        else:
            parts.append(f"lost stability at load factor {ev.t:.4g} with no stable branch "
                         "next to it")
    folds = stats.get("limit_points", [])
    if folds:
        parts.append("through limit point(s) at load factor "
                     + ", ".join(f"{f:.4g}" for f in folds))
    return "zero-load branch" + (" (" + "; ".join(parts) + ")" if parts else "")


def symmetric_warning(events, branch_opt):
    """Warning text for a symmetric bifurcation chosen by default, else None."""
    for ev in events:
        if ev.kind == "bifurcation" and ev.path_side == 0 and branch_opt == "auto":
            return (f"the loading path reaches a bifurcation of a mirror-symmetric problem at "
                    f"load factor {ev.t:.4g}: both buckled branches are connected to it; "
                    f"returned branch '{side_name(ev.side)}' (the tip deflects to "
                    f"{'+' if ev.side > 0 else '-'}y); pass branch='{side_name(-ev.side)}' for "
                    "its mirror image, or break the symmetry with a small imperfection (anchor "
                    "y, tip_force y or tip_moment)")
    return None


def fold_factor(err) -> float:
    """Load factor of a NoEquilibriumError or ConvergenceError (NaN if it has none)."""
    return float(getattr(err, "load_factor", math.nan))
