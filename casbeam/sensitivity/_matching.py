"""Pairing of measured peaks with model modes, and the Jacobian of models with extra DOFs.

Private helpers of :mod:`casbeam.sensitivity.calibration` (which imports this module, never
the other way round).

*Matching.*  ``"rank"`` pairs entry ``i`` with the ``rank``-th model mode of its plane
(:meth:`CalibrationCase.pairing`): right as long as the model has exactly the measured
mode families.  A physics option that adds a mode (the hanging weight's bounce) shifts every
rank above it, and the naive pairing then compares unrelated modes (a previous throwaway:
10.8 % instead of 5.9 %).  ``"assign"`` solves, per plane, the minimum-cost assignment of
the measured entries to distinct model modes of that plane with the cost
``ln(f_model / f_meas)^2`` (:func:`scipy.optimize.linear_sum_assignment`).  That cost is
convex in the log-frequency difference, so the optimal assignment preserves the order of
both lists: it can only *skip* model modes (a mode the accelerometer did not see, e.g. the
weight bouncing on the cable spring), never swap two.  Unmeasured (NaN) entries keep their
rank slot among the modes left over (they only appear in ``Prediction.model_hz``).
``"assign_any"`` assigns over both planes together (the plane labels of Table 3 come from
the paper's model, Table 2, and near-degenerate in-/out-of-plane pairs may be swapped).

*Extra DOFs.*  :func:`casbeam.fem._physics.apply` appends the hanging weight's DOF after the
rod's standard layout (or the cable string's DOFs); the standard derivatives (``fe_matrix_derivatives``, the sensitivity
core) have the standard size.  :func:`extended_sensitivities` pads them with zeros and adds
the coupling terms of the appended DOFs (:func:`casbeam.fem._physics.coupling_derivative`),
so the Jacobian stays exact.
"""

from __future__ import annotations

import numpy as np

from ..errors import CasbeamError
from ..fem import fe_matrix_derivatives
from ..fem._physics import derivative as _physics_derivative
from ..fem._physics import coupling_derivative, extra_dofs
from .core import _STATIC_PARAMETERS, GAP_RTOL, TUBE_SENSITIVITY_PARAMETERS, _df_from_dlambda, _eigen_derivatives, _fe_directions

__all__ = ["MATCHING", "extended_sensitivities", "pair_modes"]

#: Accepted ``matching=`` values of :func:`casbeam.calibrate`.
MATCHING = ("rank", "assign", "assign_any")


def _check(matching):
    if matching not in MATCHING:
        raise ValueError(f"matching must be one of {MATCHING}, got {matching!r}")
    return matching


def appended_share(modal) -> np.ndarray:
    """Kinetic-energy share of the appended DOFs (the hanging weight) in every mode [-].

    With mass-normalised modes the share is ``phi_x^T M_xx phi_x`` over the appended block
    (the weight: one diagonal entry; the cable string: its consistent mass); 0 for a model
    without appended DOFs.
    """
    model = modal.model
    n_x = extra_dofs(model)[0].size if model is not None else 0
    if n_x == 0:
        return np.zeros(modal.n_modes)
    phi = np.asarray(modal.mode_shapes)[-n_x:]
    Mx = model.M[-n_x:, -n_x:]
    Mx = Mx.toarray() if hasattr(Mx, "toarray") else np.asarray(Mx)
    return np.einsum("qj,qj->j", phi, Mx @ phi)


def pair_modes(case, modal, matching: str = "rank") -> np.ndarray:
    """Model mode index of every entry of ``case`` (see the module docstring).

    Modes whose kinetic energy is mostly (> 1/2) in appended DOFs (the hanging weight
    bouncing on the cable spring) are not rod modes: they never take an entry's rank.
    """
    _check(matching)
    planes = np.asarray(modal.planes).copy()
    planes[appended_share(modal) > 0.5] = "appended"
    pairing = case.pairing()
    idx = np.zeros(len(pairing), dtype=int)
    groups: dict = {}
    if matching == "assign_any":
        planes[planes != "appended"] = "any"
    for i, (plane, rank) in enumerate(pairing):
        groups.setdefault("any" if matching == "assign_any" else plane, []).append((i, rank))
    f_model = np.asarray(modal.frequencies_hz, float)
    for plane, entries in groups.items():
        cand = np.flatnonzero(planes != "appended") if plane is None else \
            np.flatnonzero(planes == plane)
        need = max(r for _, r in entries) + 1 if matching == "rank" else len(entries)
        if need > cand.size:
            raise CasbeamError(f"case {case.name!r}: the model has only {cand.size} "
                               f"{plane or ''} modes among its {modal.n_modes}, the entries "
                               f"need {need}. Increase n_modes")
        if matching == "rank":
            for i, r in entries:
                idx[i] = cand[r]
            continue
        meas = [(i, case.measured_hz[i]) for i, _ in entries if np.isfinite(case.measured_hz[i])]
        used = set()
        if meas:
            from scipy.optimize import linear_sum_assignment   # lazy: scipy.optimize is slow
            fm = np.array([f for _, f in meas])
            fc = np.maximum(f_model[cand], 1e-300)
            cost = np.log(fc[None, :] / fm[:, None]) ** 2
            rows, cols = linear_sum_assignment(cost)
            for r_, c_ in zip(rows, cols):
                idx[meas[r_][0]] = cand[c_]
                used.add(int(c_))
        rest = [c for c in range(cand.size) if c not in used]
        for i, r in entries:
            if not np.isfinite(case.measured_hz[i]):
                idx[i] = cand[rest[min(r, len(rest) - 1)]] if rest else cand[min(r, cand.size - 1)]
    return idx


def _pad(A, n):
    A = A.toarray() if hasattr(A, "toarray") else np.asarray(A)
    if A.shape[0] == n:
        return A
    out = np.zeros((n, n), dtype=A.dtype)
    out[:A.shape[0], :A.shape[1]] = A
    return out


def extended_sensitivities(static, model, modal, parameters, fe_only, fe_options) -> dict:
    """d f / d p [Hz per unit] of every mode for a model with appended DOFs.

    Parameters
    ----------
    static : ElasticaSolution
    model : FEModel
        With the DOFs of :func:`casbeam.fem._physics.extra_dofs` after the standard layout.
    modal : ModalResult
        Of ``model``.
    parameters : iterable of str
        Static / FE parameters (:data:`casbeam.SENSITIVITY_PARAMETERS`).
    fe_only : iterable of str
        ``"dynamic_tip_mass"`` and physics options.
    fe_options : mapping
        The model's FE options without ``physics``.

    Returns
    -------
    dict name -> ndarray (n_modes,)

    Examples
    --------
    >>> import casbeam
    >>> from casbeam.sensitivity._matching import extended_sensitivities
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> m = casbeam.build_fe_model(sol, cable_ground=(0.0, 0.0),
    ...                            physics={"hanging_weight_ratio": 1.0})
    >>> r = casbeam.modal_analysis(m, 4)
    >>> d = extended_sensitivities(sol, m, r, ["cable_stiffness"], [], {"cable_ground": (0, 0)})
    >>> d["cable_stiffness"].shape
    (4,)
    """
    n = model.n_dof
    if extra_dofs(model)[0].size == 0:
        raise ValueError("extended_sensitivities needs a model with extra DOFs")
    freq = np.asarray(modal.frequencies_hz, float)
    out = {}

    def finish(p, dK, dM):
        dlam, _ = _eigen_derivatives(modal, dK, dM, GAP_RTOL)
        out[p] = _df_from_dlambda(freq, dlam)

    for p in parameters:
        dK, dM = _fe_directions(static, model, p, fe_options, dense=True)
        d_tip = None
        if p in _STATIC_PARAMETERS or p in TUBE_SENSITIVITY_PARAMETERS:   # as core
            ev = static.derivative_at(p, model.s_nodes[-1:])
            d_tip = np.array([float(np.ravel(ev.x)[-1]), float(np.ravel(ev.y)[-1]), 0.0])
        wK, wM = coupling_derivative(model, p, d_tip)
        finish(p, _pad(dK, n) + wK, _pad(dM, n) + wM)
    for p in fe_only:
        if p == "dynamic_tip_mass" and "tip_body_drop" not in (
                (model._options or {}).get("physics") or {}):
            dK, dM = fe_matrix_derivatives(model, None, {"tip_mass": 1.0})
        else:
            dK, dM = _physics_derivative(model, p)
        finish(p, _pad(dK, n), _pad(dM, n))
    return out
