"""Optional boundary physics of the FE model: a compliant clamp and an extended tip body.

``build_fe_model(static, physics={...})`` adds, each with its own physical parameter:

* ``root_rotational_stiffness`` [N m/rad] and ``root_translational_stiffness`` [N/m]: the
  clamp as springs from the root node to the ground, scalar (the same about / along X, Y,
  Z) or (3,) per global axis; ``inf`` (or None) = rigid.  With either given, the root node's
  six DOFs are free (``clamp=False`` layout) and rigid directions get a penalty spring of
  :data:`RIGID_FACTOR` times the root's own diagonal stiffness (relative effect ~1e-6).
* ``tip_body_drop`` [m] and ``tip_body_inertia`` [kg m^2]: the tip mass as a rigid body whose
  centre of mass hangs ``drop`` below the tip node (global -Y, so its weight adds no static
  moment), with rotary inertia about its centre of mass (scalar or (3,) about X, Y, Z).  Its
  mass is the model's dynamic tip mass; the inertia coupling is exact for small rotations
  (``u_cg = u + th x r``), and the weight of the hanging body (the static tip mass times
  gravity) adds the pendulum load stiffness ``m g drop`` on the tip rotations about X and Z.

Every term is constant in the other parameters except the body's mass coupling (linear in
the dynamic tip mass); :func:`derivative` gives the exact (dK, dM) of each physics
parameter and of the dynamic tip mass, so frequency sensitivities stay exact.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np
import scipy.sparse as sp

__all__ = ["PHYSICS_OPTIONS", "RIGID_FACTOR", "apply", "check", "derivative", "needs_free_root"]

#: Names accepted in ``build_fe_model(physics=...)``.
PHYSICS_OPTIONS = ("root_rotational_stiffness", "root_translational_stiffness",
                   "tip_body_drop", "tip_body_inertia")
#: Penalty of a rigid root direction, relative to the root node's diagonal stiffness of the
#: unclamped assembly (frequencies within ~1e-6 of the clamped model, tests/test_physics.py).
RIGID_FACTOR = 1e6
_ROOT = ("root_translational_stiffness", "root_rotational_stiffness")


def _vec3(name, value):
    if value is None:
        return np.full(3, np.inf)
    v = np.asarray(value, dtype=float)
    v = np.full(3, float(v)) if v.ndim == 0 else v.ravel()
    if v.shape != (3,) or np.any(np.isnan(v)) or np.any(v < 0):
        raise ValueError(f"physics[{name!r}] must be a nonnegative scalar or 3 values "
                         f"(inf = rigid), got {value!r}")
    return v


def check(physics) -> dict:
    """Validated copy of a ``physics`` mapping ({} for None)."""
    if physics is None:
        return {}
    if not isinstance(physics, Mapping):
        raise TypeError(f"physics must be a mapping of {PHYSICS_OPTIONS}, got "
                        f"{type(physics).__name__}")
    unknown = set(physics) - set(PHYSICS_OPTIONS)
    if unknown:
        raise ValueError(f"unknown physics option(s) {sorted(unknown)}; allowed: "
                         f"{list(PHYSICS_OPTIONS)}")
    out = {}
    for k, v in physics.items():
        if k in _ROOT:
            out[k] = _vec3(k, v)
        elif k == "tip_body_inertia":
            j = _vec3(k, v)
            if not np.all(np.isfinite(j)):
                raise ValueError(f"physics['tip_body_inertia'] must be finite, got {v!r}")
            out[k] = j
        else:
            d = float(v)
            if not np.isfinite(d) or d < 0:
                raise ValueError(f"physics['tip_body_drop'] must be finite and >= 0 [m], got {v!r}")
            out[k] = d
    return out


def needs_free_root(physics: Mapping) -> bool:
    """Whether the model must keep the root node's DOFs (a compliant clamp)."""
    return any(k in physics for k in _ROOT)


def _root_springs(model, phys):
    """(diag values (6,), free-DOF indices (6,)) of the root springs, or None."""
    if not needs_free_root(phys):
        return None
    k = np.concatenate([phys.get(n, np.full(3, np.inf)) for n in _ROOT])
    idx = model.dof_map[0]
    base = np.asarray(model.K.diagonal())[idx]
    return np.where(np.isfinite(k), k, RIGID_FACTOR * base), idx


def _tip_body(model, phys, static, unit_mass=False):
    """(K, M) extra terms (dense 12-DOF block on the tip's u, th) of the tip body."""
    e = phys.get("tip_body_drop", 0.0)
    J = phys.get("tip_body_inertia", np.zeros(3))
    m = 1.0 if unit_mass else model.tip_mass
    r = np.array([0.0, -e, 0.0])
    S = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])  # [r]x
    # u_cg = u + th x r = u - [r]x th: kinetic energy m |u_cg|^2 minus the point mass already in M
    Mb = np.zeros((6, 6))
    Mb[:3, 3:] = -m * S
    Mb[3:, :3] = m * S
    Mb[3:, 3:] = -m * (S @ S) + (0.0 if unit_mass else np.diag(J))
    Kb = np.zeros((6, 6))
    if not unit_mass and static is not None and e > 0:
        gvec = np.array([0.0, -float(static.gravity), 0.0])
        W = float(static.tip_mass)
        Kb[3:, 3:] = -W * (0.5 * (np.outer(gvec, r) + np.outer(r, gvec)) - (gvec @ r) * np.eye(3))
    return Kb, Mb, model.dof_map[model.tip_node]


def _extras(model, phys, static):
    n = model.n_dof
    K = np.zeros((n, n))
    M = np.zeros((n, n))
    root = _root_springs(model, phys)
    if root is not None:
        K[root[1], root[1]] += root[0]
    if "tip_body_drop" in phys or "tip_body_inertia" in phys:
        Kb, Mb, idx = _tip_body(model, phys, static)
        ok = idx >= 0
        K[np.ix_(idx[ok], idx[ok])] += Kb[np.ix_(ok, ok)]
        M[np.ix_(idx[ok], idx[ok])] += Mb[np.ix_(ok, ok)]
    return K, M


def apply(model, physics: Mapping, static=None):
    """``model`` with the physics terms added to K and M (the model itself if none).

    A compliant clamp needs ``model`` built with ``clamp=False`` (:func:`needs_free_root`).
    """
    phys = check(physics)
    if not phys:
        return model
    if needs_free_root(phys) and model._clamp:
        raise ValueError("a compliant clamp needs the model assembled with clamp=False")
    Kx, Mx = _extras(model, phys, static)
    if model._dense is not None:
        Kd = model._dense[0] + Kx
        Md = model._dense[1] + Mx
        Kd.setflags(write=False)
        Md.setflags(write=False)
        return dataclasses.replace(model, K=sp.csr_matrix(Kd), M=sp.csr_matrix(Md),
                                   _dense=(Kd, Md))
    return dataclasses.replace(model, K=(model.K + sp.csr_matrix(Kx)).tocsr(),
                               M=(model.M + sp.csr_matrix(Mx)).tocsr())


def derivative(model, name: str):
    """Exact (dK, dM) (dense) of the physics terms for a unit change of ``name``.

    ``name``: ``"root_rotational_stiffness"`` / ``"root_translational_stiffness"`` (all
    three axes together, rigid ones excluded), ``"tip_body_drop"``, ``"tip_body_inertia"``
    (all three axes) or ``"dynamic_tip_mass"`` (the point mass *and* the body coupling).
    """
    phys = check((model._options or {}).get("physics"))
    n = model.n_dof
    dK, dM = np.zeros((n, n)), np.zeros((n, n))
    if name in _ROOT:
        if name not in phys:
            raise ValueError(f"{name!r} is not an option of this model")
        free = np.isfinite(phys[name])
        off = 0 if name == _ROOT[0] else 3
        idx = model.dof_map[0][off:off + 3][free]
        dK[idx, idx] = 1.0
        return dK, dM
    tip = model.dof_map[model.tip_node]
    ok = tip >= 0
    if name == "dynamic_tip_mass":
        dM[tip[:3][ok[:3]], tip[:3][ok[:3]]] = 1.0
        if "tip_body_drop" in phys:
            _, Mb, _ = _tip_body(model, phys, None, unit_mass=True)
            dM[np.ix_(tip[ok], tip[ok])] += Mb[np.ix_(ok, ok)]
        return dK, dM
    if name == "tip_body_inertia":
        r = tip[3:][ok[3:]]
        dM[r, r] = 1.0
        return dK, dM
    if name == "tip_body_drop":
        # the terms are quadratic in the drop: a central difference is exact (to rounding)
        e = phys.get("tip_body_drop", 0.0)
        step = 1e-3
        body = {k: v for k, v in phys.items() if k not in _ROOT}
        K1, M1 = _extras(model, {**body, "tip_body_drop": e + step}, model.static)
        K2, M2 = _extras(model, {**body, "tip_body_drop": e - step}, model.static)
        return (K1 - K2) / (2 * step), (M1 - M2) / (2 * step)
    raise ValueError(f"unknown physics parameter {name!r}; allowed: {list(PHYSICS_OPTIONS)} "
                     "or 'dynamic_tip_mass'")
