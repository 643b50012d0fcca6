"""Baseline elastica solvers: the paper's shooting method and scipy's ``solve_bvp``.

Both integrate the same first-order system as the collocation solver (see
:mod:`casbeam.elastica`); they exist as independent cross-checks and as the
comparison point of ``benchmarks/bench_elastica.py``.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_bvp, solve_ivp
from scipy.optimize import root

from ..errors import ConvergenceError
from ._model import DenseImpl, assemble_solution, numeric_model

_GX, _GW = np.polynomial.legendre.leggauss(40)


def _finish(beam, cable, tip_mass, tip_force, tip_moment, gravity, method, interp, fx, fyL,
            stats, initial=None, n_grid=201):
    _, fy_profile, _ = numeric_model(beam, cable, tip_mass, tip_force, tip_moment, gravity)

    def forces(s):
        s = np.asarray(s, float)
        return np.full_like(s, fx), np.asarray(fy_profile(s, fyL, 1.0), float).reshape(s.shape)

    impl = DenseImpl(interp, forces)
    grid = np.linspace(0.0, beam.length, n_grid)
    st = impl.evaluate(None, grid)
    return assemble_solution(beam, cable, tip_mass, tip_force, tip_moment, gravity, method, st,
                             stats, impl, branch="zero-load branch" if initial is None
                             else "warm start")


def _straight_guess(beam, tip_force_at, tip_moment, gravity):
    L = beam.length
    fx, fyL = tip_force_at(np.array([L, 0.0]), 1.0)
    s = 0.5 * L * (_GX + 1)
    weight_moment = beam.rho * gravity * 0.5 * L * float(_GW @ (s * beam.area(s)))
    return np.array([tip_moment + L * fyL - weight_moment, fx, fyL])


def solve_shooting(beam, cable, tip_mass, tip_force, tip_moment, gravity, *, initial=None,
                   rtol=1e-11, tol=1e-10, max_steps=40):
    """Shooting on (m(0), Fx, Fy(L)) with ``solve_ivp`` (DOP853) and ``root`` (hybr)."""
    t0 = time.perf_counter()
    L = beam.length
    tip_force_at, _, rhs = numeric_model(beam, cable, tip_mass, tip_force, tip_moment, gravity)
    n_ivp = [0]

    def shoot(z, lam, dense=False):
        n_ivp[0] += 1
        return solve_ivp(lambda s, X: rhs(s, X, z[1], z[2], lam), (0.0, L),
                         np.array([0.0, 0.0, 0.0, z[0]]), method="DOP853", rtol=rtol,
                         atol=rtol * 1e-2, dense_output=dense)

    def residual(z, lam):
        sol = shoot(z, lam)
        Xb = sol.y[:, -1]
        fx, fy = tip_force_at(Xb[:2], lam)
        return np.array([Xb[3] - lam * tip_moment, z[1] - fx, z[2] - fy])

    if initial is not None:
        st = initial.evaluate(np.array([0.0]))
        z = np.array([st.moment[0], initial.force_x[-1], initial.force_y[-1]])
    else:
        z = _straight_guess(beam, tip_force_at, tip_moment, gravity)
    lam, dlam, steps = 0.0, 1.0, 0
    if initial is None:
        z = z * 0.0
    while lam < 1.0:
        target = min(1.0, lam + dlam)
        r = root(residual, z, args=(target,), method="hybr", options={"xtol": 1e-13})
        steps += 1
        res = float(np.max(np.abs(residual(r.x, target))))
        if res <= tol:
            z, lam = r.x, target
            dlam *= 2.0
        else:
            dlam *= 0.5
            if dlam < 1e-4 or steps > max_steps:
                raise ConvergenceError("shooting did not converge", residual=res,
                                       hint="use method='collocation' (more robust) or a warm start")
    final = shoot(z, 1.0, dense=True)
    res = float(np.max(np.abs(residual(z, 1.0))))
    stats = {"iterations": steps, "residual": res, "time": time.perf_counter() - t0,
             "n_unknowns": 3, "ivp_solves": n_ivp[0], "solver": "solve_ivp+hybr",
             "continuation_steps": steps}
    return _finish(beam, cable, tip_mass, tip_force, tip_moment, gravity, "shooting", final.sol,
                   z[1], z[2], stats, initial)


def solve_scipy_bvp(beam, cable, tip_mass, tip_force, tip_moment, gravity, *, initial=None,
                    tol=1e-9, max_nodes=200000, n_initial=41):
    """``scipy.integrate.solve_bvp`` on the same system, Fx and Fy(L) as unknown parameters."""
    t0 = time.perf_counter()
    L = beam.length
    tip_force_at, _, rhs = numeric_model(beam, cable, tip_mass, tip_force, tip_moment, gravity)
    s = np.linspace(0.0, L, n_initial)
    if initial is not None:
        st = initial.evaluate(s)
        X0 = np.vstack([st.x, st.y, st.psi, st.moment])
        p0 = np.array([initial.force_x[-1], initial.force_y[-1]])
    else:
        X0 = np.vstack([s, 0 * s, 0 * s, 0 * s])
        p0 = np.zeros(2)

    def solve_at(lam, x, X, p):
        def bc(Xa, Xb, q):
            fx, fy = tip_force_at(Xb[:2], lam)
            return np.array([Xa[0], Xa[1], Xa[2], Xb[3] - lam * tip_moment, q[0] - fx, q[1] - fy])
        sol = solve_bvp(lambda ss, Y, q: rhs(ss, Y, q[0], q[1], lam), bc, x, X, p=p, tol=tol,
                        max_nodes=max_nodes)
        return sol, bc

    # load continuation (as for shooting): solve_bvp alone fails from the straight rod at
    # large tension
    lam, dlam, steps = (1.0, 1.0, 0) if initial is not None else (0.0, 1.0, 0)
    x, X, p = s, X0, p0
    sol, bc = solve_at(1.0, x, X, p) if initial is not None else (None, None)
    while sol is None or not sol.success:
        if initial is not None and steps == 0:
            lam = 0.0  # warm start failed: fall back to continuation from the unloaded rod
            x, X, p = s, np.vstack([s, 0 * s, 0 * s, 0 * s]), np.zeros(2)
        target = min(1.0, lam + dlam)
        cand, bc_c = solve_at(target, x, X, p)
        steps += 1
        if cand.success:
            lam, x, X, p = target, cand.x, cand.y, cand.p
            dlam *= 2.0
            if lam >= 1.0:
                sol, bc = cand, bc_c
        else:
            dlam *= 0.5
            if dlam < 1e-3 or steps > 60:
                raise ConvergenceError(f"solve_bvp failed: {cand.message}",
                                       residual=float(np.max(cand.rms_residuals)),
                                       hint="give a warm start (initial=) or use method='collocation'")
    res = float(np.max(np.abs(bc(sol.y[:, 0], sol.y[:, -1], sol.p))))
    stats = {"iterations": int(sol.niter), "residual": float(np.max(sol.rms_residuals)),
             "bc_residual": res, "time": time.perf_counter() - t0, "n_unknowns": sol.x.size * 4 + 2,
             "solver": "scipy.solve_bvp", "continuation_steps": steps}
    return _finish(beam, cable, tip_mass, tip_force, tip_moment, gravity, "solve_bvp", sol.sol,
                   sol.p[0], sol.p[1], stats, initial)
