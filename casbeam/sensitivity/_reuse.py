"""One configuration's model evaluation, shared between calibrations (private).

Private helper of :mod:`casbeam.sensitivity.calibration` (which imports this module, never
the other way round): :func:`evaluate` is the body of ``_Model.evaluate``.

*What depends on what.*  A configuration's statics, FE model and modal analysis depend only
on its static inputs and FE options once the parameter vector is applied (``_Model.setup``),
not on the split it is fitted in, the measured values or the mode pairing.  The same holds
for the full-mode frequency sensitivities.  Inside :func:`shared` (the report's calibration
step, :func:`crossval.split_intervals`) both are kept by a fingerprint of those inputs, so
the 20 splits, which all start from the default split's point, the assignment phase, which
starts at the rank phase's optimum, the post-fit evaluation and the held-out prediction and
its intervals at the same point evaluate each configuration once.  The pairing (cheap) is
redone every time.  Outside :func:`shared` nothing is kept: every call computes afresh.

*Linear FE-only terms.*  The FE tip mass and the cable spring enter ``M`` and ``K`` linearly,
at the tip: ``dM / d m_tip`` is the identity on the tip translations and ``dK / d k`` is
``e e^T`` with ``e`` the unit vector tip -> ground.  They are assembled here directly in the
scatter order of :func:`casbeam.fem._elements.values`, the same numbers the complex step
through the whole assembly returns (tests/test_calibration_reuse.py: to 1e-12).
"""

from __future__ import annotations

import contextlib
import pickle
import threading
from collections import OrderedDict

import numpy as np

from ..fem import _elements as _el
from ..fem import build_fe_model, fe_matrix_derivatives
from ..fem._physics import PHYSICS_OPTIONS as _PHYSICS
from ..fem._physics import derivative as _physics_derivative
from ..modal import modal_analysis
from . import _matching
from .core import GAP_RTOL, _df_from_dlambda, _eigen_derivatives, frequency_sensitivities

__all__ = ["evaluate", "shared"]

_FE_ONLY = ("dynamic_tip_mass",) + _PHYSICS
#: Entries kept inside :func:`shared` (least recently used dropped): a split's calibration
#: touches about 40 (configuration, point) pairs, the shared start point 6.
MAX_ENTRIES = 256
_local = threading.local()      # one cache per thread: calibrations in threads stay apart


def _current() -> OrderedDict | None:
    return getattr(_local, "cache", None)


@contextlib.contextmanager
def shared():
    """Keep configuration evaluations for the duration of the block (nestable)."""
    depth = getattr(_local, "depth", 0)
    if depth == 0:
        _local.cache = OrderedDict()
    _local.depth = depth + 1
    try:
        yield
    finally:
        _local.depth = depth
        if depth == 0:
            _local.cache = None


def _key(model, inp, fo):
    """Fingerprint of everything a configuration's statics, FE model and modes depend on."""
    return pickle.dumps((inp, sorted(fo.items(), key=lambda kv: kv[0]), model.n_elements,
                         model.n_modes, sorted(model.static_options.items())), protocol=5)


def _lookup(cache, key):
    if key not in cache:
        return None
    cache.move_to_end(key)
    return cache[key]


def _store(cache, key, entry):
    cache[key] = entry
    while len(cache) > MAX_ENTRIES:
        cache.popitem(last=False)


def _tip_directions(model, parameter):
    """Dense (dK, dM) of the FE tip mass or the cable spring stiffness (linear, at the tip)."""
    pat = _el.pattern(model.n_nodes, model._clamp)
    n_el = (model.n_nodes - 1) * 144
    kv, mv = np.zeros(n_el + 15), np.zeros(n_el + 15)
    if parameter == "tip_mass":
        mv[n_el + 9:n_el + 12] = 1.0
    elif model.cable_ground is not None:        # cable_stiffness, as _elements.tip_values
        d = model.cable_ground - model.node_coords[-1]
        e = d / np.sqrt(np.sum(d * d))
        kv[n_el:n_el + 9] = np.outer(e, e).ravel()
    return _el.dense_only(kv, pat), _el.dense_only(mv, pat)


def _stage1(model, case, inp, fo):
    st = model._static(case, inp)
    fem = build_fe_model(st, n_elements=model.n_elements, **fo)
    # n_modes counts rod modes: appended DOFs (weight, cable string) add their own
    modal = modal_analysis(fem, n_modes=min(fem.n_dof, model.n_modes + fem.n_dof
                                            - int(fem.dof_map.max()) - 1))
    return {"static": st, "fem": fem, "modal": modal, "sens": {}}


def _sensitivities(model, case, entry, fo):
    """Full-mode d f / d p of every parameter of ``model`` acting on ``case``."""
    st, fem, modal = entry["static"], entry["fem"], entry["modal"]
    needed = sorted({p for (p, c) in model.parsed if model.applies(case, p, c)
                     and p not in _FE_ONLY})
    fs = {k: v for k, v in fo.items() if k != "physics"}  # the FE model is reused
    fe_only = {p for p, c in model.parsed if p in _FE_ONLY and model.applies(case, p, c)}
    freq = np.asarray(modal.frequencies_hz, float)
    if fem.n_dof > fem.dof_map.max() + 1:     # appended DOFs (hanging weight, string)
        sens = _matching.extended_sensitivities(st, fem, modal, needed, fe_only, fs)
        return {p: np.asarray(v) for p, v in sens.items()}
    fast = [p for p in needed if p == "cable_stiffness"]
    slow = [p for p in needed if p not in fast]
    sens = {p: np.asarray(v) for p, v in
            (frequency_sensitivities(st, slow, modal=modal, **fs) if slow else {}).items()}
    for p in fast + sorted(fe_only):
        # FE-only: the tip mass alone (point mass, plus the tip body's coupling), the cable
        # spring, or a physics option (exact dK, dM of its terms)
        if p == "cable_stiffness":
            dK, dM = _tip_directions(fem, "cable_stiffness")
        elif p == "dynamic_tip_mass" and "tip_body_drop" not in fo.get("physics", {}):
            dK, dM = _tip_directions(fem, "tip_mass")
        elif p == "dynamic_tip_mass":
            dK, dM = fe_matrix_derivatives(fem, None, {"tip_mass": 1.0})
        else:
            dK, dM = _physics_derivative(fem, p)
        dlam, _ = _eigen_derivatives(modal, dK, dM, GAP_RTOL)
        sens[p] = _df_from_dlambda(freq, dlam)
    return sens


def evaluate(model, theta, jacobian=True):
    """Paired model frequencies (per case, all entries) and d f / d theta (entries x n).

    ``model`` is a ``calibration._Model``: its ``setup``, ``_static`` (warm-started statics
    on the principal branch), ``parsed``, ``applies``, ``matching`` and settings.
    """
    out, jac = {}, {}
    cache = _current()
    for case in model.cases:
        inp, fo = model.setup(case, theta)
        key = None if cache is None else _key(model, inp, fo)
        entry = None if cache is None else _lookup(cache, key)
        if entry is None:
            entry = _stage1(model, case, inp, fo)
            if cache is not None:
                _store(cache, key, entry)
        model.warm[case.name] = entry["static"]
        modal = entry["modal"]
        modes = _matching.pair_modes(case, modal, model.matching)
        out[case.name] = np.asarray(modal.frequencies_hz)[modes]
        if jacobian:
            names = tuple(sorted({p for p, c in model.parsed if model.applies(case, p, c)}))
            if names not in entry["sens"]:
                entry["sens"][names] = _sensitivities(model, case, entry, fo)
            sens = entry["sens"][names]
            J = np.zeros((modes.size, len(model.names)))
            for k, (p, c) in enumerate(model.parsed):
                if model.applies(case, p, c):
                    J[:, k] = sens[p][modes]
            jac[case.name] = J
    return out, jac
