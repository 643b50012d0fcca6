"""Public statics solvers: one equilibrium (adaptive collocation) and tension sweeps."""

from __future__ import annotations

import inspect
import math
import time
import warnings
from typing import Sequence

import numpy as np

from .. import _threads
from .. import _validate as _v
from ..beam import Cable, TaperedBeam, load_hints, unit_hints
from ..errors import (AccuracyWarning, CasbeamWarning, ConvergenceError, NoEquilibriumError,
                      UnitsWarning, UnstableEquilibriumWarning)
from . import _warm
from ._collocation import problem
from ._continuation import continuation
from ._options import _DEFAULTS, _options, collocation_options
from ._path import describe, follow_path, symmetric_warning
from ._impl import CollocationImpl
from ._model import assemble_solution
from ._results import _IDX, _LAM, _LEN, ElasticaSolution, ElasticaSweep, parameter_vector

#: largest nondimensional warm step whose solution reuses the initial's adjoint (the estimate
#: then moves by about this fraction; it is recomputed whenever it nears the tolerance)
_ADJOINT_REUSE = 0.05
def _scalar(name, v, low, high):
    # a float in range passes without the general check (NaN and inf fail the comparison
    # and get the general check's message): warm solves validate on every call
    if type(v) is float and low <= v <= high:
        return v
    return _v.real_scalar(name, v, low=low, high=high)


def _check_inputs(beam, cable, tip_mass, tip_force, tip_moment, gravity):
    if not isinstance(beam, TaperedBeam):
        raise TypeError(f"beam must be a TaperedBeam, got {type(beam).__name__}")
    if cable is not None and not isinstance(cable, Cable):
        raise TypeError(f"cable must be a Cable or None, got {type(cable).__name__}")
    tip_mass = _scalar("tip_mass", tip_mass, 0.0, 1e9)
    if type(tip_force) is tuple and len(tip_force) == 2 and type(tip_force[0]) is float and \
            type(tip_force[1]) is float and abs(tip_force[0]) <= 1e12 and \
            abs(tip_force[1]) <= 1e12:
        tf = tip_force                     # the common case, checked without NumPy
    else:
        tf = _v.finite_array("tip_force", tip_force, shape=(2,))
        if np.max(np.abs(tf)) > 1e12:
            raise ValueError(f"tip_force = {tuple(tf)} is out of range (allowed: |component| "
                             "<= 1e12 N)")
    tip_moment = _scalar("tip_moment", tip_moment, -1e12, 1e12)
    gravity = _scalar("gravity", gravity, 0.0, 1e4)
    if cable is not None:
        gap = math.hypot(cable.anchor[0] - beam.length, cable.anchor[1])
        if gap < 1e-9 * beam.length:
            raise ValueError(f"cable anchor {cable.anchor} coincides with the undeformed tip "
                             f"({beam.length}, 0.0): the cable direction is undefined")
    return tip_mass, (float(tf[0]), float(tf[1])), tip_moment, gravity


@_threads.limited
def solve_elastica(beam: TaperedBeam, *, cable: Cable | None = None, tip_mass: float = 0.0,
                   tip_force: Sequence[float] = (0.0, 0.0), tip_moment: float = 0.0,
                   gravity: float = 9.81, method: str = "collocation",
                   initial: ElasticaSolution | None = None, **options) -> ElasticaSolution:
    """Solve the large-deflection statics of the guyed tapered rod.

    Parameters
    ----------
    beam : TaperedBeam
        Rod geometry and material (SI).
    cable : Cable, optional
        Constant-tension cable pulling the tip towards ``cable.anchor``.
    tip_mass : float
        Point mass at the tip [kg]; its weight ``tip_mass * gravity`` acts at the tip.
    tip_force : (float, float)
        Additional fixed-direction tip force (fx, fy) [N].
    tip_moment : float
        Tip moment [N m], positive counter-clockwise (eq. 15).
    gravity : float
        Gravitational acceleration along -y [m/s^2], in [0, 1e4].  The self weight is
        ``rho g A(s)`` per unit length (eq. 12, re-derived).
    method : {"collocation", "shooting", "solve_bvp"}
        Solver; only collocation gives exact derivatives, error estimates and stability.
    initial : ElasticaSolution, optional
        Warm start (any method or mesh; it is interpolated onto this mesh).
    **options
        Collocation: ``n_intervals`` (8, the starting mesh, integer in [1, 256], with
        ``n_intervals * degree <= 1280``),
        ``degree`` (5, in [1, 12]), ``scheme`` ("legendre" or "radau"), ``grading`` (1.6;
        interval bounds ``1 - (1 - k/N)^grading`` cluster toward the thin tip),
        ``adaptive`` (True: double the mesh until the estimated tip error is at most
        ``tol_position``), ``tol_position`` (default ``1e-8 L`` [m]), ``max_intervals``
        (128, at most 256 and 1280 / degree; beyond it the best solution is returned with an :class:`AccuracyWarning`),
        ``solver`` ("newton" without line search and QR, "fast_newton", or "kinsol"),
        ``tol`` (1e-10, in (0, 1e-4], inf-norm of the nondimensional residual, checked
        independently of the solver's flag), ``max_iter`` (30, integer in [1, 1000]),
        ``continuation`` ("auto": direct Newton, then load continuation from the unloaded
        rod if that fails; "always"; "never"), ``max_jump`` (0.5, largest accepted
        predictor-corrector distance in nondimensional units -- lengths / L, angles in
        rad, moments / (E I_root / L) -- which keeps continuation on its branch),
        ``check_stability`` (True: warn with :class:`UnstableEquilibriumWarning` when the
        equilibrium is unstable).  Shooting / solve_bvp: ``rtol`` (1e-11), ``tol`` (1e-10).

    Returns
    -------
    ElasticaSolution
        With ``error_estimate``, ``stable``, ``stability_margin`` and ``branch``.

    Raises
    ------
    ValueError, TypeError
        Invalid input (the message names the argument and the allowed range).
    NoEquilibriumError
        The load path from the unloaded rod ends before the requested load (the tip
        reaches the cable anchor, or a limit point); the message gives the load factor.
    ConvergenceError
        The solver failed for another reason; the exception carries the residual and a hint.

    Warns
    -----
    AccuracyWarning
        The estimated tip error exceeds ``tol_position`` (the mesh budget is exhausted or
        adaptivity is off).
    UnstableEquilibriumWarning
        The equilibrium found is unstable.

    Examples
    --------
    >>> from casbeam import paper, solve_elastica
    >>> sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(6), tip_mass=0.015)
    >>> bool(sol.error_estimate.tip < 1e-8 * paper.TABLE1_BEAM.length), sol.stable
    (True, True)
    """
    return _solve_elastica(beam, cable, tip_mass, tip_force, tip_moment, gravity, method, initial,
                           None, options)


#: (name, default) of solve_elastica's keywords that _solve_elastica takes by position,
#: read from its own signature (studies unpack their input dicts with them)
_POSITIONAL = tuple((n, inspect.signature(solve_elastica).parameters[n].default)
                    for n in ("cable", "tip_mass", "tip_force", "tip_moment", "gravity", "method"))


def _solve_elastica(beam, cable, tip_mass, tip_force, tip_moment, gravity, method, initial,
                    predictor, options):
    # solve_elastica's body; ``predictor`` (internal: parameter studies) is a Newton start
    # ``(prob, w)`` extrapolated from earlier points, as in solve_elastica_sweep
    tip_mass, tip_force, tip_moment, gravity = _check_inputs(beam, cable, tip_mass, tip_force,
                                                             tip_moment, gravity)
    if method not in ("collocation", "shooting", "solve_bvp"):
        raise ValueError(f"method must be 'collocation', 'shooting' or 'solve_bvp', got {method!r}")
    if initial is not None and not isinstance(initial, ElasticaSolution):
        raise TypeError(f"initial must be an ElasticaSolution, got {type(initial).__name__}")
    args = (beam, cable, tip_mass, tip_force, tip_moment, gravity)
    hints = None
    if initial is None:         # cold solves only: warm steps (studies) keep their hot path
        hints = load_hints(beam, tip_mass, cable.tension if cable is not None else 0.0, gravity)
        for msg in hints.values():
            warnings.warn(msg, UnitsWarning, stacklevel=4)
    try:
        if method == "collocation":
            return _solve_collocation(*args, initial=initial, predictor=predictor, **options)
        from .baselines import solve_scipy_bvp, solve_shooting
        fn = solve_shooting if method == "shooting" else solve_scipy_bvp
        return fn(*args, initial=initial, **options)
    except ConvergenceError as err:
        every = {**unit_hints(beam.length, beam.d_root, beam.d_tip, beam.E, beam.rho),
                 **(hints or {})}
        if not every:
            raise
        raise _with_note(err, "; implausible input (a unit slip?): " + "; ".join(every.values()),
                         hint="fix the units first") from None


def _with_note(err, note, hint=None):
    """A copy of the ConvergenceError ``err`` with ``note`` appended to its message."""
    kw = dict(residual=err.residual, hint=hint or err.hint)
    if isinstance(err, NoEquilibriumError):
        kw.update(load_factor=err.load_factor, tension=err.tension)
    new = type(err)(_error_text(err) + note, **kw)
    if hasattr(err, "reason"):
        new.reason = err.reason
    return new


def solve_elastica_chained(inputs: dict, history: list, values: tuple,
                           options: dict) -> ElasticaSolution:
    """Next point of a parameter path (internal: studies).

    :func:`solve_elastica` with ``**inputs`` and ``**options``, warm-started from the last
    solution in ``history`` (a list of ``(values, solution)``, appended to here).  When the
    point differs from the last one in one parameter only, Newton starts from the sweep's
    extrapolation of the previous points on that line (same as
    :func:`solve_elastica_sweep`: two iterations instead of four on the paper's 0.05 N
    steps); the equilibrium is the same, to the solver's tolerance.
    """
    initial = history[-1][1] if history else None
    predictor = None
    if history and inputs.get("method", "collocation") == "collocation":
        last = history[-1][0]
        diff = [k for k, (a, b) in enumerate(zip(values, last)) if a != b]
        if len(diff) == 1:
            i = diff[0]
            line = []
            for v, sol in reversed(history):
                if not isinstance(sol._impl, CollocationImpl) or \
                        any(a != b for k, (a, b) in enumerate(zip(v, values)) if k != i):
                    break
                line.append((float(v[i]), sol._impl))
            line.reverse()
            predictor = _extrapolate(line, float(values[i]))
    kw = dict(inputs)
    args = [kw.pop("beam", None)] + [kw.pop(k, d) for k, d in _POSITIONAL]
    sol = _solve_elastica(*args, initial, predictor, {**kw, **options})
    history.append((tuple(values), sol))
    del history[:-_PREDICT_POINTS]
    return sol




#: the last mesh chosen, ``(beam, options, n_intervals, has_cable, prob)``: a warm re-solve
#: of the same (frozen) rod with the same validated options takes it without rebuilding
#: the mesh key (one entry, compared by identity; replaced as a whole, so thread-safe)
_LAST_MESH: list = [None]


def _prob(beam, cable, o, n_intervals):
    return problem(beam, cable is not None, n_intervals, o["degree"], o["scheme"], o["grading"],
                   o["solver"], o["tol"], o["max_iter"])


def _error_text(err):
    """The message of a ConvergenceError without its appended residual and hint."""
    text = str(err)
    for cut in (". Hint: ", " (residual "):
        text = text.split(cut)[0]
    return text


def _cold_path(beam, cable, p, o, stats, n0):
    """``(prob, w, events)``: :func:`follow_path` on the starting mesh; where the path ends
    before the load (a limit point, a stall, the tip nearing the anchor), again on meshes
    doubled up to ``max_intervals``: a coarse mesh's fold can be an artefact of its
    discretisation error.  The error is raised once two meshes agree on where the path ends
    (to 1 % of the load factor), or with the finest mesh's answer."""
    n, prev = n0, None
    while True:
        prob = _prob(beam, cable, o, n)
        n = prob.N                 # a profile's breakpoints may have set a finer mesh
        stats["limit_points"] = []
        try:
            w, events = follow_path(prob, p, o["max_jump"], stats, o["branch"])
        except ConvergenceError as err:
            reason = getattr(err, "reason", "stall")
            lf = getattr(err, "load_factor", math.nan)
            if reason == "anchor":
                raise              # an equilibrium within 1e-3 L of the anchor: no artefact
            agree = prev is not None and prev[0] == reason and abs(lf - prev[1]) <= 0.01 * lf
            # a stall (no load factor) is retried on one finer mesh only: it is rarely the
            # mesh, and heavy paths cost seconds per attempt
            if agree or 2 * n > o["max_intervals"] or (reason == "stall" and prev is not None):
                note = (f"; confirmed on meshes of {prev[2]} and {n} intervals" if agree else
                        f"; on {n} intervals (mesh budget max_intervals={o['max_intervals']})")
                err.reason = reason
                raise _with_note(err, note) from None
            prev, n = (reason, lf, n), 2 * n
            continue
        stats["path_intervals"] = n
        return prob, w, events


def _solve_collocation(beam, cable, tip_mass, tip_force, tip_moment, gravity, *, initial=None,
                       predictor=None, **options):
    o = _options(options, beam.length)
    t0 = time.perf_counter()
    # a warm start from a finer adaptive mesh starts on that mesh
    n0 = o["n_intervals"]
    if o["adaptive"] and initial is not None and isinstance(initial._impl, CollocationImpl) \
            and "n_intervals" not in options:
        n0 = max(n0, min(initial._impl.prob.N, o["max_intervals"]))
    has_cable = cable is not None
    last = _LAST_MESH[0]
    if last is not None and last[0] is beam and last[1] is o and last[2] == n0 and \
            last[3] == has_cable:
        prob = last[4]
    else:
        prob = _prob(beam, cable, o, n0)
        _LAST_MESH[0] = (beam, o, n0, has_cable, prob)
    p = parameter_vector(beam, cable, tip_mass, tip_force, tip_moment, gravity)
    if initial is not None and o["continuation"] != "always":
        # the common warm step in one CasADi call (None: the general path below decides)
        sol, pre = _warm.solve(beam, cable, tip_mass, tip_force, tip_moment, gravity, prob, p,
                               initial, predictor, o, t0, time.perf_counter)
        if sol is not None:
            return sol
    else:
        pre = None
    stats = {"continuation_steps": 0}
    sym_warning = None
    if initial is None and o["continuation"] != "never":
        # a cold solve: the equilibrium the loading path from zero load reaches
        prob, w, events = _cold_path(beam, cable, p, o, stats, n0)
        res, iters, donor, parts = prob.residual_norm(w, p), stats["continuation_steps"], None, None
        branch = describe(events, stats)
        sym_warning = symmetric_warning(events, o["branch"])
    else:
        w, iters, res, branch, donor, parts = _solve_on(prob, p, beam, cable, initial, o, stats,
                                                        predictor, pre)
        if initial is None:
            branch = "direct Newton from the linear solution (continuation='never': the " \
                     "loading path was not followed)"
    impl = CollocationImpl(prob, w, p)
    impl._hess_parts = parts
    impl.iterations = iters if initial is not None else None    # a warm step's Newton count
    if donor is not None:        # reuse the initial solution's adjoint (and its point values)
        impl._adjoint, impl._phi = donor.adjoint(), donor.adjoint_points()
        impl._adjoint_fresh = False
    est = _estimate(impl, o["tol_position"], 0)
    if not impl.adjoint_fresh and est.tip > 0.1 * o["tol_position"]:
        impl.post(fresh=True)        # close to the tolerance: no reused adjoint
        est = _estimate(impl, o["tol_position"], 0)
    refinements = 0
    while o["adaptive"] and est.tip > o["tol_position"] and prob.N * 2 <= o["max_intervals"]:
        fine = _prob(beam, cable, o, prob.N * 2)
        w0 = _warm_vector(fine, impl, p)
        w_f, ok, it_f, res_f = fine.newton(w0, p)
        if not ok:
            break
        prob, w, res = fine, w_f, res_f
        iters += max(it_f, 0)
        refinements += 1
        impl = CollocationImpl(prob, w, p)
        est = _estimate(impl, o["tol_position"], refinements)
    if est.tip > o["tol_position"]:
        why = ("adaptive refinement is off" if not o["adaptive"] else
               f"the mesh budget max_intervals={o['max_intervals']} is exhausted")
        warnings.warn(f"estimated tip error {est.tip:.2e} m exceeds tol_position "
                      f"{o['tol_position']:.2e} m on {prob.N} intervals ({why}); raise "
                      "max_intervals or degree", AccuracyWarning, stacklevel=4)
    if sym_warning is not None:
        warnings.warn(sym_warning, CasbeamWarning, stacklevel=4)
    if o["check_stability"] and not impl.is_stable():
        warnings.warn(f"the equilibrium found is unstable (stability margin "
                      f"{impl.stability_margin():.3g} < 0, {branch}): a small disturbance "
                      "moves the rod to another equilibrium; follow the load from zero with "
                      "solve_elastica_sweep to stay on a stable branch",
                      UnstableEquilibriumWarning, stacklevel=4)
    stats.update(iterations=iters, residual=res, time=time.perf_counter() - t0, n_unknowns=prob.n,
                 solver=o["solver"], n_intervals=prob.N, degree=prob.degree, scheme=prob.scheme,
                 refinements=refinements)
    st = impl.evaluate_grid(beam)
    return assemble_solution(beam, cable, tip_mass, tip_force, tip_moment, gravity, "collocation",
                             st, stats, impl, est, branch)


def _with_tension(cable, tension):
    """``cable.replace(tension=tension)`` for a tension already checked by the sweep (finite,
    in [0, 1e12] N, Cable's own range): a copy of the validated cable (every other field
    kept as validated) without re-running the validation of the anchor and stiffness."""
    c = object.__new__(type(cable))       # copy.copy without its reduce protocol (~4 us)
    c.__dict__.update(cable.__dict__)
    c.__dict__["tension"] = float(tension)
    return c


def _solve_collocation_kw(beam, *, cable, tip_mass, tip_force, tip_moment, gravity, initial,
                          predictor=None, **options):
    # the sweep's per-point call, with validated loads (solve_elastica's keywords)
    return _solve_collocation(beam, cable, tip_mass, tip_force, tip_moment, gravity,
                              initial=initial, predictor=predictor, **options)


def _estimate(impl, tol_position, refinements):
    from ._results import ErrorEstimate
    contrib, local = impl.post()                    # (N, 2) nondimensional, and the max
    L = impl.p[_LEN]
    vx, vy = contrib.sum(axis=0)
    vec = np.array((vx * L, vy * L))
    tip = math.hypot(vec[0], vec[1])
    per = np.hypot(contrib[:, 0], contrib[:, 1])
    per *= L
    return ErrorEstimate(tip, vec, tip + local * L, float(tol_position), impl.prob.N,
                         refinements, per)


def _solve_on(prob, p, beam, cable, initial, o, stats, predictor=None, pre=None):
    """Newton (warm or from the linear solution), falling back to load continuation.

    ``predictor`` (optional): ``(prob, w)``, a better Newton start than ``initial`` on the
    same nondimensional mesh (the sweep's extrapolation); the jump check still measures
    from ``initial``.  ``pre`` (optional): the warm step's Newton result
    ``(w, converged, iterations, residual, parts)`` already computed by the one-call warm
    solve (:mod:`._warm`), used instead of computing it again.
    """
    w = donor = parts = parts_w = None  # donor: the initial solution whose adjoint is reused
    iters, res = 0, np.inf
    same = initial is not None and _same_problem(initial, beam, cable)
    src = initial._impl if initial is not None else None
    if not isinstance(src, CollocationImpl):
        src = None
    # the initial solution on this mesh with the same nondimensional scale (rod length, E,
    # root diameter): its vector is the start as it is, and its parameters are p0
    native = same and src is not None and src.prob is prob and _same_scale(src.p, p)
    if native:
        w0, p0 = src.w, src.p
        branch = initial.branch
    elif initial is not None:
        w0 = _warm_vector(prob, src if src is not None else initial, p)
        p0 = parameter_vector(initial.beam, initial.cable, initial.tip_mass, initial.tip_force,
                              initial.tip_moment, initial.gravity)
        if initial.cable is None and cable is not None:  # the old solution had no cable
            p0[_IDX["anchor_x"]], p0[_IDX["anchor_y"]] = cable.anchor
            p0[_IDX["tension"]] = 0.0
        branch = initial.branch if same else "zero-load branch"
    else:
        w0, p0 = prob.straight(), p.copy()
        p0[_LAM] = 0.0
        branch = "zero-load branch"
    if o["continuation"] != "always":
        if initial is None:
            # start Newton from the linear (tangent) solution of the unloaded rod
            w0 = w0 + prob.tangent(w0, p0, p - p0)
        start = w0
        if native and predictor is not None and predictor[0] is prob:
            start = predictor[1]
        # (bytes compare: 0.1 us against 1.4 for array_equal; -0.0 vs 0.0 only costs a Newton)
        if native and p.tobytes() == p0.tobytes():
            # the same parameters on the same mesh: the initial solution itself, verified
            # by its residual (a re-solve, e.g. when loading a saved solution)
            res = prob.residual_norm(w0, p)
            w, ok, iters = w0, res <= o["tol"], 0
            if not ok:
                w, ok, iters, res = prob.newton(w0, p)
        elif native and (src.iterations is None or
                         src.iterations <= (2 if start is not w0 else 3)):
            # a warm step: up to two Newton iterations from the initial solution, one from the
            # sweep's extrapolated start, in one call; taken when the step that produced the
            # initial solution converged that fast (a chain of equal steps repeats its
            # iteration count: at 1 N a 0.02 N step of the paper's rod needs three, where
            # the root finder alone is cheaper than two steps and a fallback)
            # (``pre``: the same Newton, already run by the one-call warm solve)
            w, ok, iters, res, parts = pre if pre is not None else \
                prob.newton_steps(start, p, 1 if start is not w0 else 2)
            parts_w = w
        else:
            w, ok, iters, res = prob.newton(start, p, short=initial is None)
        step = float(np.max(np.abs(w - w0))) if ok else np.inf
        # a small warm step reuses the initial solution's adjoint for the error estimate
        if ok and src is not None and src.prob is prob and step <= _ADJOINT_REUSE:
            donor = src
        # A converged Newton far from its start may have jumped to another equilibrium (at a
        # few N the guyed rod has several): accept it only within the continuation's step bound.
        jumped = ok and step > o["max_jump"]
        if not ok or (jumped and o["continuation"] == "auto"):
            w = donor = None
            if initial is None:
                w0 = prob.straight()
            else:
                w0 = _warm_vector(prob, initial._impl if isinstance(initial._impl, CollocationImpl)
                                  else initial, p0)
        elif jumped and initial is not None:
            branch = "warm start"
    if w is None:
        if o["continuation"] == "never":
            raise ConvergenceError("Newton did not converge", residual=res,
                                   hint="allow continuation ('auto'), give a warm start, or "
                                        "increase n_intervals")
        if initial is not None and not same:
            w0, p0 = prob.straight(), p.copy()
            p0[_LAM] = 0.0
        # the full step from the unloaded rod was just tried (and failed): start at half
        first = 0.5 if (initial is None and o["continuation"] == "auto") else 1.0
        w = continuation(prob, w0, p0, p, o["max_jump"], stats=stats, first_step=first)
        res = prob.residual_norm(w, p)
    if not res <= o["tol"]:
        raise ConvergenceError("collocation solve failed", residual=res,
                               hint="increase n_intervals or use a sweep with warm starts")
    if parts is not None and w is not parts_w:
        parts = None            # the Hessian parts belong to the fixed-step result only
    return w, iters, res, branch, donor, parts


def _sweep_switch(impl, prev, o):
    """The sweep's point ``impl`` (unstable, after the stable point ``prev``) again, by
    :func:`follow_path` from ``prev``: on the stable branch where the path meets a
    bifurcation, through limit points by arclength.  ``(w, events)`` or None."""
    if prev is None or not isinstance(prev._impl, CollocationImpl):
        return None
    prob, src = impl.prob, prev._impl
    w_a = src.w if src.prob is prob else _warm_vector(prob, src, src.p)
    w_a, ok, _, _ = prob.newton(w_a, src.p)
    if not ok:
        return None
    try:
        return follow_path(prob, impl.p, o["max_jump"], {}, o["branch"], start=(w_a, src.p))
    except ConvergenceError:
        return None


#: sweep points the Newton predictor extrapolates from (degree 4): its start error on the
#: paper's 0.05 N steps is about 1e-7..1e-6 (measured), where Newton needs two iterations
#: instead of four from the last point alone (error 1e-2)
_PREDICT_POINTS = 5
#: largest sum of |Lagrange weights| accepted (31 for five equal steps): uneven steps
#: that would amplify the points' rounding more drop the oldest points instead
_PREDICT_GAIN = 40.0


def _extrapolate(history, P):
    """Newton start at tension P from the last sweep points: Lagrange extrapolation of the
    nondimensional vectors in the tension, ``(prob, w)`` or None.

    Points on another mesh than the last one (an adaptive refinement in between) or with a
    repeated tension are not used.  The start only changes Newton's path, not the
    equilibrium it converges to (the jump check still measures from the last point).
    """
    if len(history) < 2:
        return None
    # a sweep keeps the rod, so points on one mesh share the nondimensional scale too
    prob = history[-1][1].prob
    T, W = [], []
    for Pk, impl in reversed(history):
        if impl.prob is not prob or Pk in T:
            break
        T.append(Pk)
        W.append(impl.w)
    while len(T) >= 2:
        # plain floats: five points cost a few us, NumPy's per-call overhead would not
        lag = []
        for i, Ti in enumerate(T):
            li = 1.0
            for k, Tk in enumerate(T):
                if k != i:
                    li *= (P - Tk) / (Ti - Tk)
            lag.append(li)
        if sum(abs(v) for v in lag) <= _PREDICT_GAIN:
            return prob, np.dot(lag, W)
        T.pop()
        W.pop()
    return None


def _same_scale(p0, p):
    """Whether two parameter vectors share the nondimensional units (L, E, d_root)."""
    return p0[_LEN] == p[_LEN] and p0[_E] == p[_E] and p0[_D0] == p[_D0]


_E, _D0 = _IDX["E"], _IDX["d_root"]


def _same_problem(initial, beam, cable):
    return initial.beam.length == beam.length and (initial.cable is None) == (cable is None)


def _warm_vector(prob, source, p):
    """Nondimensional start vector on prob's grid from a solution or a CollocationImpl."""
    if isinstance(source, CollocationImpl):
        if source.prob is prob:
            X = source.Xp
        else:
            X = source.evaluate_states(prob.u_grid)
    else:
        s = np.clip(prob.u_grid * source.beam.length, 0.0, source.beam.length)
        st = source.evaluate(s)
        X = np.column_stack([st.x, st.y, st.psi, st.moment])
    return (X / prob.scale(p)).ravel()


@_threads.limited
def solve_elastica_sweep(beam: TaperedBeam, tensions, *, cable: Cable, tip_mass: float = 0.0,
                         tip_force: Sequence[float] = (0.0, 0.0), tip_moment: float = 0.0,
                         gravity: float = 9.81, progress: bool = False, check_branch: bool = True,
                         **options) -> ElasticaSweep:
    """Solve along a sequence of cable tensions, warm-starting each from the last.

    The path is followed continuously from the first tension (put 0 first to stay
    on the branch that starts at the unloaded rod); when a step fails, it is subdivided by
    load continuation.  At large tensions (about 20 N for the paper's rod) the elastica has
    several equilibria: the sweep keeps following its branch and reports the stability of
    each point, and ``jacobian_sign`` flags where the path crosses a singular point.

    Parameters
    ----------
    beam : TaperedBeam
    tensions : array_like
        Cable tensions [N], >= 0, in the order to follow.
    cable : Cable
        Anchor and stiffness (its own tension is ignored).
    progress : bool
        Show a tqdm progress bar.
    check_branch : bool
        Compute the stability margin of every point (the lowest eigenvalue of the tangent
        stiffness, a small dense eigenproblem) and the sign of the tangent-stiffness
        determinant, which changes where det(dg/dw) does (limit points, bifurcations);
        ``jacobian_sign`` is 0 when off.
    **options
        Collocation options of :func:`solve_elastica`.

    Examples
    --------
    >>> import numpy as np
    >>> from casbeam import paper, solve_elastica_sweep
    >>> sw = solve_elastica_sweep(paper.TABLE1_BEAM, np.linspace(0, 5, 11), cable=paper.cable(1),
    ...                           tip_mass=0.015)
    >>> sw.tip.shape, bool(np.all(sw.stability_margin > 0))
    ((11, 2), True)
    """
    if not isinstance(cable, Cable):
        raise TypeError(f"cable must be a Cable, got {type(cable).__name__}")
    for name, val in (("progress", progress), ("check_branch", check_branch)):
        if not isinstance(val, (bool, np.bool_)):
            raise TypeError(f"{name} must be True or False, got {type(val).__name__} {val!r}")
    values = _v.finite_array("tensions", tensions, ndim=1)
    if values.size == 0:
        raise ValueError("tensions must not be empty")
    if np.any(values < 0) or np.any(values > 1e12):
        raise ValueError(f"tensions must lie in [0, 1e12] N, got [{values.min()}, {values.max()}]")
    if values.size > 1_000_000:
        raise ValueError(f"tensions has {values.size} points (allowed: at most 1e6)")
    t0 = time.perf_counter()
    iterator = values
    if progress:
        from tqdm.auto import tqdm
        iterator = tqdm(values, desc="elastica sweep", unit="pt")
    sols, signs, margins, switched, history = [], [], [], [], []
    prev, prev_stable = None, True
    opts = dict(options)
    if opts.get("method", "collocation") == "collocation":
        opts.setdefault("check_stability", False)     # reported per point below instead
    elif check_branch:
        raise ValueError(f"check_branch=True needs method='collocation' (the stability margin "
                         f"is the collocation energy Hessian's), got method={opts['method']!r}; "
                         "pass check_branch=False for the baseline solvers")
    if "method" in opts or "initial" in opts:
        solve = solve_elastica
    else:
        # the rod, loads and anchor are the same at every point and the tensions are checked
        # above: validate them once (with the first tension) instead of once per point
        tip_mass, tip_force, tip_moment, gravity = _check_inputs(
            beam, cable.replace(tension=float(values[0])), tip_mass, tip_force, tip_moment,
            gravity)
        for msg in load_hints(beam, tip_mass, float(values.max()), gravity).values():
            warnings.warn(msg, UnitsWarning, stacklevel=3)
        solve = _solve_collocation_kw
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableEquilibriumWarning)
        for P in iterator:
            c = _with_tension(cable, P)
            extra = {}
            if solve is _solve_collocation_kw:
                extra["predictor"] = _extrapolate(history, float(P))
            sol = solve(beam, cable=c, tip_mass=tip_mass, tip_force=tip_force,
                        tip_moment=tip_moment, gravity=gravity, initial=prev, **extra, **opts)
            if check_branch and isinstance(sol._impl, CollocationImpl):
                # the lowest eigenvalue first: it decides stability too (no Cholesky)
                margin, sign = sol._impl.branch_check()
            if check_branch and prev_stable and isinstance(sol._impl, CollocationImpl) and \
                    not sol._impl.is_stable():
                # the followed path lost stability: continue on the stable branch next to it
                found = _sweep_switch(sol._impl, prev, collocation_options(
                    {k: v for k, v in opts.items() if k in _DEFAULTS}, beam.length))
                w_b = found[0] if found is not None else None
                if w_b is not None and not CollocationImpl(sol._impl.prob, w_b,
                                                           sol._impl.p).is_stable():
                    w_b = None
                if w_b is not None:
                    impl_b = CollocationImpl(sol._impl.prob, w_b, sol._impl.p)
                    sol = assemble_solution(beam, c, sol.tip_mass, sol.tip_force, sol.tip_moment,
                                            sol.gravity, "collocation", impl_b.evaluate_grid(beam),
                                            dict(sol.stats), impl_b,
                                            _estimate(impl_b, sol.error_estimate.tolerance, 0),
                                            "zero-load branch (switched to the stable branch "
                                            "where the followed path lost stability)")
                    switched.append(float(P))
                    history.clear()      # a new branch: extrapolate from its points only
                    margin, sign = impl_b.branch_check()
            if isinstance(sol._impl, CollocationImpl):
                history.append((float(P), sol._impl))
                del history[:-_PREDICT_POINTS]
            else:
                history.clear()
            sols.append(sol)
            if check_branch:
                sol._cache["stability_margin"] = margin
                margins.append(margin)
                signs.append(sign)
                prev_stable = margin > 0
            else:
                signs.append(0)
            prev = sol
    signs = np.array(signs)
    margins = np.array(margins)
    changes = np.flatnonzero(np.diff(signs) != 0)
    if not check_branch:
        branch = f"continued from tension {values[0]:g} N (singular points not checked)"
    elif switched:
        branch = (f"continued from tension {values[0]:g} N; switched to the stable branch at "
                  f"{', '.join(f'{v:g}' for v in switched)} N where the followed path lost "
                  "stability (bifurcation)")
    elif changes.size == 0:
        branch = f"principal branch, continued from tension {values[0]:g} N (no singular point crossed)"
    else:
        at = ", ".join(f"{values[i]:g}-{values[i + 1]:g} N" for i in changes)
        branch = f"continued from tension {values[0]:g} N; singular point(s) crossed at {at}"
        warnings.warn(f"elastica sweep crossed a singular point (limit point or bifurcation) at {at}",
                      CasbeamWarning, stacklevel=3)
    if check_branch and np.any(margins <= 0):
        bad = values[margins <= 0]
        warnings.warn(f"the followed branch is unstable at {bad.size} of {values.size} "
                      f"tension(s), from {bad[0]:g} N", UnstableEquilibriumWarning, stacklevel=3)
    return ElasticaSweep("tension", values, tuple(sols), np.array([s.tip for s in sols]),
                         np.array([s.tip_angle for s in sols]), signs, branch,
                         time.perf_counter() - t0, margins)
