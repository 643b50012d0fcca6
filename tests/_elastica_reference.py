"""Independent reference for the guyed-rod elastica: Chebyshev spectral collocation.

Shares no code with ``casbeam.elastica`` (nor with casbeam at all: plain floats in, NumPy
out).  One global Chebyshev-Gauss-Lobatto grid on the whole rod, the first-order system in
its own nondimensional form (arc length / L, moment * L / EI_root, force * L^2 / EI_root),
boundary conditions by row replacement, a hand-written analytic Jacobian, natural load
continuation from the unloaded rod with a secant predictor, and p-refinement until two
successive grids agree on the tip to ``tol`` (1e-12 L by default): spectral accuracy makes
the finer of the two exact to round-off.
"""

from __future__ import annotations

import math

import numpy as np


def _cheb(n):
    """Chebyshev-Gauss-Lobatto points on [0, 1] (increasing) and the differentiation matrix."""
    k = np.arange(n + 1)
    x = np.cos(np.pi * k / n)                       # 1 .. -1
    c = np.ones(n + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** k
    X = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (X + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    # map [-1, 1] -> [0, 1] with u = (1 - x) / 2 so u increases with the index
    u = (1.0 - x) / 2.0
    return u, -2.0 * D


def _bary(u_nodes, values, u_new):
    """Barycentric interpolation on Chebyshev-Lobatto points (rows of values)."""
    n = len(u_nodes) - 1
    w = (-1.0) ** np.arange(n + 1)
    w[0] *= 0.5
    w[-1] *= 0.5
    diff = u_new[:, None] - u_nodes[None, :]
    exact = np.isclose(diff, 0.0, atol=1e-15, rtol=0)
    diff[exact] = 1.0
    t = w / diff
    M = t / t.sum(axis=1, keepdims=True)
    rows = exact.any(axis=1)
    M[rows] = exact[rows].astype(float)
    return M @ values


class Rod:
    """Linear-taper rod, tip loads and cable, all SI; ``solve()`` returns the tip."""

    def __init__(self, length, d_root, d_tip, E, rho, *, gravity=9.81, tip_mass=0.0,
                 tip_force=(0.0, 0.0), tip_moment=0.0, anchor=None, tension=0.0):
        self.L, self.d0, self.d1, self.E, self.rho, self.g = length, d_root, d_tip, E, rho, gravity
        self.EI0 = E * math.pi * d_root**4 / 64.0
        self.fscale = self.EI0 / length**2
        self.mscale = self.EI0 / length
        self.tip_mass, self.tip_force, self.tip_moment = tip_mass, tip_force, tip_moment
        self.anchor = None if anchor is None else (anchor[0] / length, anchor[1] / length)
        self.tension = tension
        self.failed_at = None      # load factor where the continuation ended, if it did

    # nondimensional data at normalised arc length u
    def _ratio(self, u):
        return ((self.d0 + (self.d1 - self.d0) * u) / self.d0) ** 4

    def _weight_beyond(self, u):
        """rho g int_u^1 A(u') L du' in units of EI_root / L^2."""
        a, b = self.d0, self.d1 - self.d0
        # int_u^1 (a + b t)^2 dt = [(a + b t)^3 / (3 b)] or (1 - u) a^2 for b = 0
        if abs(b) < 1e-15 * a:
            integral = a * a * (1.0 - u)
        else:
            integral = ((a + b) ** 3 - (a + b * u) ** 3) / (3.0 * b)
        return self.rho * self.g * math.pi / 4.0 * integral * self.L / self.fscale

    def _tip_load(self, tip, lam):
        """Nondimensional tip force and its derivative by the nondimensional tip position."""
        fx = self.tip_force[0] / self.fscale
        fy = (self.tip_force[1] - self.tip_mass * self.g) / self.fscale
        J = np.zeros((2, 2))
        if self.anchor is not None and self.tension > 0.0:
            v = np.array(self.anchor) - tip
            r = math.hypot(*v)
            e = v / r
            T = self.tension / self.fscale
            fx += T * e[0]
            fy += T * e[1]
            J = -T * (np.eye(2) - np.outer(e, e)) / r
        return lam * fx, lam * fy, lam * J

    def _residual(self, z, lam, u, D, with_jac=True):
        n1 = len(u)
        X = z.reshape(4, n1)
        x, y, psi, m = X
        fx, fyL, dfdr, = self._tip_load(np.array([x[-1], y[-1]]), lam)
        W = lam * self._weight_beyond_vec(u)
        fy = fyL - W
        c, s = np.cos(psi), np.sin(psi)
        r = self._ratio(u)
        F = np.vstack([c, s, m / r, fx * s - fy * c])
        R = D @ X.T - F.T                           # (n1, 4)
        R = R.T.copy()
        # boundary rows: clamp at u = 0 for x, y, psi; tip moment at u = 1
        R[0, 0], R[1, 0], R[2, 0] = x[0], y[0], psi[0]
        R[3, -1] = m[-1] - lam * self.tip_moment / self.mscale
        if not with_jac:
            return R.ravel(), None
        N = 4 * n1
        J = np.zeros((N, N))
        I = np.arange(n1)
        blk = [slice(i * n1, (i + 1) * n1) for i in range(4)]
        for i in range(4):
            J[blk[i], blk[i]] = D
        J[I, 2 * n1 + I] += s                      # -(-sin psi) for x' = cos psi
        J[n1 + I, 2 * n1 + I] -= c
        J[2 * n1 + I, 3 * n1 + I] -= 1.0 / r
        J[3 * n1 + I, 2 * n1 + I] -= fx * c + fy * s
        # tip-position dependence of the cable force (dense columns at the last node)
        for k, col in ((0, n1 - 1), (1, 2 * n1 - 1)):
            J[3 * n1 + I, col] -= dfdr[0, k] * s - dfdr[1, k] * c
        for row, col in ((0, 0), (n1, n1), (2 * n1, 2 * n1)):
            J[row] = 0.0
            J[row, col] = 1.0
        J[4 * n1 - 1] = 0.0
        J[4 * n1 - 1, 4 * n1 - 1] = 1.0
        return R.ravel(), J

    def _weight_beyond_vec(self, u):
        return np.array([self._weight_beyond(float(v)) for v in u])

    def _newton(self, z, lam, u, D, tol=1e-13, max_iter=30):
        for it in range(max_iter):
            R, J = self._residual(z, lam, u, D)
            if not np.all(np.isfinite(R)):
                return z, False, it
            try:
                dz = np.linalg.solve(J, -R)
            except np.linalg.LinAlgError:
                return z, False, it
            z = z + dz
            if np.max(np.abs(dz)) < tol:
                R, _ = self._residual(z, lam, u, D, with_jac=False)
                return z, bool(np.max(np.abs(R)) < 1e-9), it + 1
        return z, False, max_iter

    def _continuation(self, u, D, max_steps=4000):
        n1 = len(u)
        z = np.concatenate([u, np.zeros(3 * n1)])
        lam, dl = 0.0, 0.05
        prev = None
        steps = 0
        while lam < 1.0:
            steps += 1
            if steps > max_steps or dl < 1e-7:
                self.failed_at = lam
                raise RuntimeError(f"reference continuation failed at load factor {lam:.4g}")
            target = min(1.0, lam + dl)
            guess = z if prev is None else z + (z - prev[0]) * (target - lam) / (lam - prev[1])
            z_new, ok, its = self._newton(guess, target, u, D, max_iter=12)
            if ok and np.max(np.abs(z_new - guess)) < 0.2:
                prev, z, lam = (z, lam), z_new, target
                if its <= 4:
                    dl *= 1.5
            else:
                dl *= 0.5
        return z, steps

    def solve(self, n0=48, tol=1e-12, n_max=320):
        """Tip position [m], the converged grid, the state and the continuation step count."""
        n = n0
        u, D = _cheb(n)
        z, steps = self._continuation(u, D)
        tip_prev = np.array([z[n], z[2 * (n + 1) - 1]])
        while True:
            n_new = int(round(1.5 * n))
            if n_new > n_max:
                raise RuntimeError(f"reference not converged to {tol:g} L on {n_max} points")
            u_new, D_new = _cheb(n_new)
            X = _bary(u, z.reshape(4, n + 1).T, u_new).T.ravel()
            z_new, ok, _ = self._newton(X, 1.0, u_new, D_new)
            if not ok:
                raise RuntimeError("reference Newton failed after refinement")
            tip = np.array([z_new[n_new], z_new[2 * (n_new + 1) - 1]])
            n, u, D, z = n_new, u_new, D_new, z_new
            if np.max(np.abs(tip - tip_prev)) < tol:
                return tip * self.L, n, z, steps
            tip_prev = tip

    def shape(self, z, n, s):
        """(x, y) [m] at arc lengths s [m] from a solve() state."""
        u, _ = _cheb(n)
        X = _bary(u, z.reshape(4, n + 1).T, np.asarray(s) / self.L)
        return X[:, 0] * self.L, X[:, 1] * self.L


# ------------------------------------------------------------------ campaign rods
def random_rods(n, seed):
    """Rods across the issue's ranges: length 0.3-3 m, root 2-20 mm, taper 0.1-1,
    E 1-200 GPa, tip mass 0-0.1 kg, cable anywhere, tip force and moment."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        L = rng.uniform(0.3, 3.0)
        d0 = math.exp(rng.uniform(math.log(2e-3), math.log(20e-3)))
        d1 = d0 * rng.uniform(0.1, 1.0)
        E = math.exp(rng.uniform(math.log(1e9), math.log(200e9)))
        rho = rng.uniform(1000.0, 8000.0)
        EI0 = E * math.pi * d0**4 / 64
        EIt = E * math.pi * d1**4 / 64
        m = rng.uniform(0.0, 0.1) if rng.random() < 0.7 else 0.0
        f = tuple(rng.normal(0.0, 1.0, 2) * EI0 / L**2) if rng.random() < 0.5 else (0.0, 0.0)
        M = rng.uniform(-6, 6) * EIt / L if rng.random() < 0.5 else 0.0
        cable = None
        if rng.random() < 0.6:
            while True:
                a = rng.uniform(-1.5, 1.5, 2) * L
                if math.hypot(a[0] - L, a[1]) > 0.2 * L:
                    break
            cable = (tuple(a), rng.uniform(0.0, 5.0) * EI0 / L**2)
        out.append(dict(L=L, d0=d0, d1=d1, E=E, rho=rho, m=m, f=f, M=M, cable=cable))
    return out


def extreme_rods():
    """Off the happy path on purpose: heavy hanging rods (self weight up to ~1e3 EI/L^2)
    and tip moments that curl the tip through more than one full turn."""
    rods = []
    for L, d0, E, rho in ((3.0, 2e-3, 1e9, 8000.0), (2.5, 2.5e-3, 2e9, 7800.0),
                          (2.8, 3e-3, 1.5e9, 7000.0), (3.0, 4e-3, 1e9, 7500.0)):
        rods.append(dict(L=L, d0=d0, d1=0.5 * d0, E=E, rho=rho, m=0.05, f=(0.0, 0.0), M=0.0,
                         cable=None))
    for kappa, taper in ((7.5, 1.0), (9.0, 0.9), (8.0, 0.8), (12.0, 1.0)):
        L, d0, E = 1.0, 0.01, 70e9
        EI0 = E * math.pi * d0**4 / 64
        rods.append(dict(L=L, d0=d0, d1=taper * d0, E=E, rho=2700.0, m=0.0, f=(0.0, 0.0),
                         M=kappa * EI0 * taper**4 / L, cable=None))
    return rods
