"""Modal analysis of an :class:`~casbeam.fem.FEModel`: frequencies, shapes, planes, tracking.

Solves the generalised eigenproblem ``K phi = omega^2 M phi`` (paper, section
"Dynamic characteristics") with a dense LAPACK ``eigh`` for small models and a
sparse shift-invert Lanczos ``eigsh`` for large ones.  Each mode is labelled
"in-plane" (XY, the paper's asterisk in Table 2) or "out-of-plane" from the
split of its modal kinetic energy between the in-plane DOFs (ux, uy, rz) and
the out-of-plane DOFs (uz, rx, ry).  :func:`mac` and :func:`track_modes`
follow modes through a parameter sweep (e.g. cable tension) by the modal
assurance criterion, so branches stay continuous where frequencies cross.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla

from . import _threads
from . import _validate as _v
from ._display import SummaryMixin
from .errors import ConvergenceError, InaccurateSolutionWarning
from .fem import FEModel
from .fem import _elements as _fe_elements
from .fem import _physics as _fe_physics
from .fem._model import _refined as _refined_fe_model

__all__ = ["DENSE_MAX_DOF", "ILL_CONDITIONED", "ModalResult", "ModeTracks", "mac", "modal_analysis",
           "pencil_condition", "track_modes"]

#: Above this many free DOFs ``method="auto"`` uses the sparse shift-invert path.
DENSE_MAX_DOF = _fe_elements.DENSE_MAX_DOF

#: Convergence rate of the frequencies in the element size h used by the Richardson error
#: estimate: O(h^2) on a curved static shape (straight elements; measured 1.94-2.18 on the
#: paper's config 3 and 1.97-2.04 on a full loop in tests/test_modal.py), O(h^4) only on a
#: straight rod, where 2 overestimates the error.
RICHARDSON_RATE = 2.0

_IN_PLANE = ("ux", "uy", "rz")
_OUT_PLANE = ("uz", "rx", "ry")


@dataclass(frozen=True, eq=False, repr=False)
class ModalResult(SummaryMixin):
    """Natural frequencies and mass-normalised mode shapes.

    Attributes
    ----------
    frequencies_hz : ndarray (n_modes,)
        Natural frequencies [Hz], ascending.
    omega : ndarray (n_modes,)
        Circular frequencies [rad/s] (0 for rigid-body modes).
    eigenvalues : ndarray (n_modes,)
        ``omega^2`` [rad^2/s^2] as computed (tiny negative values kept for rigid-body modes).
    mode_shapes : ndarray (n_dof, n_modes)
        Mass-normalised (``phi^T M phi = I``) shapes over the free DOFs.
    planes : ndarray of str (n_modes,)
        "in-plane" or "out-of-plane" (by kinetic-energy fraction).
    inplane_fraction : ndarray (n_modes,)
        Share of the modal kinetic energy in the in-plane DOFs (ux, uy, rz), in [0, 1].
    participation : ndarray (n_modes, 3)
        Modal participation factors ``phi^T M r_d`` [kg^0.5] for rigid translations along X, Y, Z.
    effective_mass : ndarray (n_modes, 3)
        Effective modal masses ``participation^2`` [kg]; summed over all modes they give
        the mass moving with a rigid translation of the free nodes.
    residual : ndarray (n_modes,)
        Normwise backward error ``||K phi - lam M phi|| / ((||K|| + |lam| ||M||) ||phi||)``
        (recomputed and checked, the solver's status is not trusted).
    method : str
        "dense" or "sparse".
    model : FEModel
    frequency_error : ndarray (n_modes,) or None
        With ``modal_analysis(..., error_estimate=True)``: Richardson estimate of the
        discretisation error of each frequency [Hz] (this mesh against the mesh with twice
        the elements, rate :data:`RICHARDSON_RATE`); None otherwise.

    Examples
    --------
    Get one from :func:`casbeam.modal_analysis`:

    >>> import numpy as np
    >>> from casbeam import paper, solve_elastica, build_fe_model, modal_analysis
    >>> sol = solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015)
    >>> res = modal_analysis(build_fe_model(sol), n_modes=4)
    >>> res.frequencies_hz.round(2)                       # [Hz]
    array([ 2.69,  7.79, 15.14, 24.65])
    >>> res.planes[:2].tolist()
    ['out-of-plane', 'in-plane']
    >>> bool(res.residual.max() < 1e-12)                  # backward error, recomputed
    True
    """

    frequencies_hz: np.ndarray
    omega: np.ndarray
    eigenvalues: np.ndarray
    mode_shapes: np.ndarray
    planes: np.ndarray
    inplane_fraction: np.ndarray
    participation: np.ndarray
    effective_mass: np.ndarray
    residual: np.ndarray
    method: str
    model: Any = field(default=None, repr=False)
    frequency_error: np.ndarray | None = None

    def _summary(self):
        out = [("n_modes", self.n_modes), ("frequencies_hz", self.frequencies_hz),
               ("method", self.method), ("max_backward_error", float(self.residual.max()))]
        if self.frequency_error is not None:
            out.append(("max_rel_frequency_error",
                        float(np.max(self.frequency_error / self.frequencies_hz))))
        return out

    @property
    def n_modes(self) -> int:
        """Number of computed modes."""
        return int(self.frequencies_hz.size)

    def mode_at(self, mode: int, node: int) -> np.ndarray:
        """Global DOF values (ux, uy, uz, rx, ry, rz) of ``mode`` at ``node`` (0: constrained)."""
        idx = self.model.dof_map[node]
        out = np.zeros(6)
        out[idx >= 0] = self.mode_shapes[idx[idx >= 0], mode]
        return out


def _plane_masks(model: FEModel):
    ins, outs, _ = _with_extra_dofs(model)
    return ins, outs


def _translations(model: FEModel) -> np.ndarray:
    """(n_dof, 3): free-DOF vectors of unit rigid translations along X, Y, Z."""
    return _with_extra_dofs(model)[2]


def _with_extra_dofs(model: FEModel):
    """The standard layout's sets, grown by the DOFs a physics option appends after it (the
    hanging weight, the cable string: :func:`casbeam.fem._physics.extra_dofs` gives their plane
    and translation)."""
    ins, outs, R = _dof_sets(model.n_nodes, bool(model._clamp))
    if model.n_dof == ins.size:
        return ins, outs, R
    x_in, x_R = _fe_physics.extra_dofs(model)
    if ins.size + x_in.size != model.n_dof:
        raise ValueError(f"model has {model.n_dof} DOFs, the standard layout {ins.size} and "
                         f"its physics options {x_in.size} extra")
    return (np.concatenate([ins, x_in]), np.concatenate([outs, ~x_in]),
            np.vstack([R, x_R]))


@functools.lru_cache(maxsize=32)
def _dof_sets(n_nodes: int, clamp: bool):
    """In-plane / out-of-plane DOF masks and rigid translations of the standard DOF layout
    (cached: they depend only on the node count and the root clamp)."""
    dm = np.arange(6 * n_nodes).reshape(n_nodes, 6)
    if clamp:
        dm = dm - 6
        dm[0] = -1
    n = int(dm.max()) + 1
    ins = np.zeros(n, bool)
    outs = np.zeros(n, bool)
    R = np.zeros((n, 3))
    for c in range(6):
        idx = dm[:, c]
        idx = idx[idx >= 0]
        (ins if c in (0, 1, 5) else outs)[idx] = True
        if c < 3:
            R[idx, c] = 1.0
    for a in (ins, outs, R):
        a.setflags(write=False)
    return ins, outs, R


@_threads.limited
def modal_analysis(model: FEModel, n_modes: int = 10, *, method: str = "auto",
                   sigma: float | None = None, tol: float = 1e-8,
                   error_estimate: bool = False) -> ModalResult:
    """Lowest ``n_modes`` natural modes of ``model``.

    Parameters
    ----------
    model : FEModel
    n_modes : int
        Number of modes, 1 <= n_modes <= model.n_dof (``n_modes < n_dof`` on the sparse path).
    method : {"auto", "dense", "sparse"}
        "auto" is dense up to :data:`DENSE_MAX_DOF` free DOFs, sparse above.
    sigma : float, optional
        Shift [rad^2/s^2] of the sparse shift-invert, in [-1e12, 0); default -1 (0.16 Hz
        below zero) so ``K - sigma M`` is positive definite even with rigid-body modes.
        The shift-invert finds the eigenvalues nearest to ``sigma``, which are the lowest
        only for a shift below the spectrum: a positive shift is refused (``sigma=1e12``
        returned 7 kHz modes as "the lowest").
    tol : float
        Maximal accepted backward error of an eigenpair; above it a
        :class:`~casbeam.errors.ConvergenceError` is raised.
    error_estimate : bool
        Also estimate the discretisation error of every frequency
        (:attr:`ModalResult.frequency_error`, Hz): the model is rebuilt on its static
        solution with twice the elements and ``|f_h - f_h/2| 2^p / (2^p - 1)`` with
        ``p =`` :data:`RICHARDSON_RATE` is the error of this mesh.  Needs a model from
        :func:`casbeam.build_fe_model` with a uniform mesh (about 3x the cost).

    Returns
    -------
    ModalResult

    Examples
    --------
    >>> import numpy as np
    >>> from casbeam import TaperedBeam, build_fe_model_from_geometry, modal_analysis
    >>> rod = TaperedBeam(1.0, 0.01, 0.01, 70e9, 2700.0)
    >>> xyz = np.c_[np.linspace(0, 1, 21), np.zeros(21), np.zeros(21)]
    >>> res = modal_analysis(build_fe_model_from_geometry(rod, xyz), n_modes=2)
    >>> round(float(res.frequencies_hz[0]), 3)    # 1.8751^2 sqrt(EI/rhoA)/(2 pi)
    7.123

    With an error estimate (paper rod, 10 elements):

    >>> import casbeam
    >>> sol = casbeam.solve_elastica(casbeam.paper.TABLE1_BEAM, cable=casbeam.paper.cable(2),
    ...                              tip_mass=0.015)
    >>> r = modal_analysis(casbeam.build_fe_model(sol), 4, error_estimate=True)
    >>> (r.frequency_error / r.frequencies_hz).round(3)    # relative: the 1st in-plane 1.7 %
    array([0.001, 0.017, 0.002, 0.002])
    """
    if not isinstance(model, FEModel):
        raise TypeError(f"model must be an FEModel, got {type(model).__name__}")
    n = model.n_dof
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)):
        raise TypeError(f"n_modes must be an integer, got {type(n_modes).__name__}")
    if not 1 <= n_modes <= n:
        raise ValueError(f"n_modes = {n_modes} is out of range (allowed: 1..{n}, the number of "
                         "free DOFs)")
    if method not in ("auto", "dense", "sparse"):
        raise ValueError(f"method must be 'auto', 'dense' or 'sparse', got {method!r}")
    tol = _v.real_scalar("tol", tol, low=0.0, high=1e-2, low_open=True)
    if sigma is not None:
        sigma = _v.real_scalar("sigma", sigma, low=-1e12, high=0.0, high_open=True,
                               allowed="[-1e12, 0) rad^2/s^2: a shift below the spectrum, "
                                       "so that the modes nearest to it are the lowest")
    if not isinstance(error_estimate, (bool, np.bool_)):
        raise TypeError(f"error_estimate must be True or False, got {error_estimate!r}")
    if method == "auto":
        method = "dense" if n <= DENSE_MAX_DOF else "sparse"
    if method == "sparse" and n_modes >= n:
        raise ValueError(f"n_modes = {n_modes} must be < n_dof = {n} on the sparse path; "
                         "use method='dense'")
    if method == "dense":
        res = _dense_modes(model, int(n_modes), tol)
    else:
        res = _sparse_modes(model, int(n_modes), tol, sigma)
    _warn_conditioning(model, res)
    if error_estimate:
        res = dataclasses.replace(res, frequency_error=_frequency_error(model, res))
    return res


#: ``eps * kappa`` above which the FE pencil counts as ill-conditioned (kappa: the largest
#: diagonal ratio K_ii / M_ii, an estimate of the largest eigenvalue, over the lowest one)
ILL_CONDITIONED = 1.0


def pencil_condition(model, lowest) -> float:
    """Condition estimate of the pencil (K, M): ``max_i K_ii / M_ii`` over ``lowest`` [rad^2/s^2]."""
    dk, dm = model.K.diagonal(), model.M.diagonal()
    ok = dm > 0
    if not np.any(ok) or not lowest > 0:
        return math.inf
    return float(np.max(dk[ok] / dm[ok]) / lowest)


def _warn_conditioning(model, res):
    lam = res.eigenvalues[res.eigenvalues > 0]
    if lam.size == 0:
        return
    kappa = pencil_condition(model, float(lam[0]))
    if np.finfo(float).eps * kappa > ILL_CONDITIONED:
        warnings.warn(f"the FE stiffness-mass pencil is ill-conditioned (condition estimate "
                      f"{kappa:.1e} with {model.n_elements} elements: rounding, not the mesh, "
                      "limits the frequencies' accuracy, about 1e-5 relative or worse); use "
                      "fewer elements, e.g. n_elements='auto'", InaccurateSolutionWarning,
                      stacklevel=3)


def _check_backward_error(rel, tol):
    bad = rel > tol
    if np.any(bad):
        raise ConvergenceError(
            f"eigen backward error of mode(s) {np.flatnonzero(bad).tolist()} is "
            f"{rel[bad].max():.2e} > tol={tol:.1e}", residual=float(rel.max()),
            hint="use method='dense' or another shift sigma")


def _finish(model, lam, phi, Kphi, Mphi, rel, planes_frac, method):
    lam_c = np.where(lam < 0, 0.0, lam)
    if np.any(lam < -1e-6 * max(float(np.max(np.abs(lam))), 1.0)):
        warnings.warn("negative eigenvalues: K is not positive semi-definite (unstable "
                      "prestressed state?)", InaccurateSolutionWarning, stacklevel=6)
    omega = np.sqrt(lam_c)
    frac = planes_frac
    planes = np.where(frac >= 0.5, "in-plane", "out-of-plane")
    part = Mphi.T @ _translations(model)
    arrays = {"frequencies_hz": omega / (2 * np.pi), "omega": omega, "eigenvalues": lam,
              "mode_shapes": phi, "planes": planes, "inplane_fraction": frac,
              "participation": part, "effective_mass": part**2, "residual": rel}
    for a in arrays.values():
        a.setflags(write=False)
    return ModalResult(**arrays, method=method, model=model)


def _dense_modes(model, n_modes, tol):
    """Dense LAPACK path on the model's dense matrices (no sparse indexing afterwards)."""
    if model._dense is not None:
        Kd, Md = model._dense
    else:
        Kd, Md = model.K.toarray(), model.M.toarray()
    dk, dm = np.diagonal(Kd), np.diagonal(Md)
    # symmetric Jacobi scaling: same eigenvalues, but the graded matrix (axial stiffness
    # ~1e6 x bending for slender rods) loses much less relative accuracy in LAPACK
    dg = dk + dm * max(float(np.mean(dk / dm)), 0)
    sc = 1.0 / np.sqrt(np.where(dg > 0, dg, 1.0))
    S = sc[:, None] * sc[None, :]
    try:
        lam, phi = sla.eigh(Kd * S, Md * S, subset_by_index=(0, n_modes - 1),
                            check_finite=False)
    except np.linalg.LinAlgError as exc:
        raise ConvergenceError(f"dense eigensolver failed: {exc}",
                               hint="check that M is positive definite (free DOFs "
                                    "without mass?)") from exc
    phi = phi * sc[:, None]
    return _post(model, Kd, Md, lam, phi, tol, "dense")


def _sparse_modes(model, n_modes, tol, sigma):
    K, M = model.K, model.M
    if sigma is None:
        # a shift just below zero keeps K - sigma M definite (rigid-body modes allowed)
        # while leaving the lowest eigenvalues well separated after the inversion
        sigma = -1.0
    import scipy.sparse.linalg as spla   # lazy: 25 ms at import, for large models only

    try:
        # tol 1e-10 on the shifted-inverted problem: the Rayleigh quotients below make the
        # eigenvalues accurate to ~tol^2 and the backward error is checked independently
        lam, phi = spla.eigsh(K.tocsc(), k=n_modes, M=M.tocsr(), sigma=float(sigma),
                              which="LM", mode="normal", tol=1e-10)
    except (spla.ArpackNoConvergence, RuntimeError) as exc:
        raise ConvergenceError(f"sparse shift-invert eigsh failed: {exc}",
                               hint="try method='dense' or another sigma") from exc
    order = np.argsort(lam)
    return _post(model, K, M, lam[order], phi[:, order], tol, "sparse")


def _post(model, K, M, lam, phi, tol, method):
    """Normalise, Rayleigh quotients, degenerate pairs, signs, backward error, planes.

    ``K, M`` are dense arrays (dense path) or the CSR matrices (sparse path).  The plane
    energies use masked products on the dense path and the two diagonal blocks of ``M``,
    extracted once, on the sparse path.
    """
    dense = isinstance(K, np.ndarray)
    Mphi = M @ phi
    # mass-normalise explicitly (do not rely on the solver's normalisation)
    mm = np.einsum("ij,ij->j", phi, Mphi)
    phi = phi / np.sqrt(mm)[None, :]
    # Rayleigh quotients with the assembled matrices: the eigenvalue error is quadratic in
    # the vector error, and a slender rod's pencil is so graded (axial vs bending stiffness)
    # that LAPACK's normwise-stable eigenvalues drift by ~1e-6 relative while its vectors
    # do not
    lam = np.einsum("ij,ij->j", phi, K @ phi)
    order = np.argsort(lam)
    lam, phi = lam[order], phi[:, order]
    ins, outs = _plane_masks(model)
    if dense:
        # kinetic energy of a DOF subset as (mask * X)^T M (mask * X): no block extraction
        def energy(X, mask):
            Xm = X * mask[:, None]
            return Xm.T @ (M @ Xm)
    else:
        blocks = {id(ins): M[ins][:, ins], id(outs): M[outs][:, outs]}

        def energy(X, mask):
            Xm = X[mask]
            return Xm.T @ (blocks[id(mask)] @ Xm)
    phi = _split_degenerate(lam, phi, lambda X: energy(X, ins))
    # sign convention: largest component positive, for reproducible shapes
    imax = np.argmax(np.abs(phi), axis=0)
    phi = phi * np.sign(phi[imax, np.arange(phi.shape[1])])[None, :]
    Kphi = K @ phi
    Mphi = M @ phi
    # normwise backward error (Higham): the eigenpair is exact for a perturbation of K, M of
    # this relative size, independent of the huge axial/bending stiffness ratio
    if dense:
        nK = float(np.abs(K).sum(axis=0).max())
        nM = float(np.abs(M).sum(axis=0).max())
    else:
        nK = float(abs(K).sum(axis=0).max())
        nM = float(abs(M).sum(axis=0).max())
    res = np.linalg.norm(Kphi - Mphi * lam[None, :], axis=0)
    rel = res / ((nK + np.abs(lam) * nM) * np.linalg.norm(phi, axis=0))
    _check_backward_error(rel, tol)
    e_in = np.diagonal(energy(phi, ins)).copy()
    e_out = np.diagonal(energy(phi, outs)).copy()
    frac = e_in / np.maximum(e_in + e_out, 1e-300)
    return _finish(model, lam, phi, Kphi, Mphi, rel, frac, method)


def _frequency_error(model, res) -> np.ndarray:
    """Richardson estimate [Hz] of the discretisation error of ``res``'s frequencies."""
    fine = _refined_fe_model(model, 2)
    k = res.n_modes
    f2 = modal_analysis(fine, min(k, fine.n_dof)).frequencies_hz
    q = 2.0**RICHARDSON_RATE
    err = np.abs(res.frequencies_hz - f2) * q / (q - 1.0)
    err.setflags(write=False)
    return err


def mac(phi_a, phi_b, M=None) -> np.ndarray | float:
    """Modal assurance criterion between mode shapes.

    ``MAC_ij = |a_i^T M b_j|^2 / ((a_i^T M a_i)(b_j^T M b_j))`` in [0, 1]
    (``M = I`` if not given).

    Parameters
    ----------
    phi_a, phi_b : array_like, shape (n,) or (n, k)
        Mode shapes (columns).
    M : array or sparse matrix (n, n), optional
        Weighting (mass) matrix.

    Returns
    -------
    float for two vectors, else ndarray (k_a, k_b).

    Examples
    --------
    >>> import numpy as np
    >>> from casbeam.modal import mac
    >>> float(mac(np.array([1.0, 2.0]), np.array([-2.0, -4.0])))    # same shape up to scale
    1.0
    >>> float(mac(np.array([1.0, 0.0]), np.array([0.0, 1.0])))     # orthogonal
    0.0
    """
    a = np.asarray(phi_a)
    b = np.asarray(phi_b)
    vec = a.ndim == 1 and b.ndim == 1
    a2 = a.reshape(a.shape[0], -1)
    b2 = b.reshape(b.shape[0], -1)
    if a2.shape[0] != b2.shape[0]:
        raise ValueError(f"phi_a and phi_b must have the same number of rows, got {a2.shape[0]} "
                         f"and {b2.shape[0]}")
    if not (np.all(np.isfinite(a2)) and np.all(np.isfinite(b2))):
        raise ValueError("mode shapes must be finite")
    Mb = b2 if M is None else M @ b2
    Ma = a2 if M is None else M @ a2
    num = np.abs(np.conj(a2).T @ Mb) ** 2
    na = np.real(np.einsum("ij,ij->j", np.conj(a2), Ma))
    nb = np.real(np.einsum("ij,ij->j", np.conj(b2), Mb))
    den = np.outer(na, nb)
    if np.any(den <= 0):
        raise ValueError("a mode shape has zero (M-)norm")
    out = num / den
    return float(out[0, 0]) if vec else out


@dataclass(frozen=True, repr=False)
class ModeTracks(SummaryMixin):
    """Modes followed through a sweep.

    Attributes
    ----------
    frequencies_hz : ndarray (n_steps, n_branches)
        Frequency of each branch at each step [Hz].
    planes : ndarray of str (n_steps, n_branches)
    index : ndarray of int (n_steps, n_branches)
        Index of the branch's mode in each step's ModalResult.
    mac : ndarray (n_steps, n_branches)
        MAC between the branch's shape at a step and at the previous step (1 at step 0).

    Examples
    --------
    Get one from :func:`track_modes`:

    >>> from casbeam import paper, solve_elastica, build_fe_model, modal_analysis, track_modes
    >>> runs = [modal_analysis(build_fe_model(solve_elastica(
    ...     paper.TABLE1_BEAM, cable=paper.cable(2, P), tip_mass=0.015)), n_modes=4)
    ...     for P in (0.5, 1.0, 1.5)]                     # tensions [N]
    >>> tr = track_modes(runs)
    >>> tr.frequencies_hz.shape                           # (steps, branches) [Hz]
    (3, 4)
    >>> bool(tr.mac.min() > 0.9)                          # shapes change little per step
    True
    """

    frequencies_hz: np.ndarray
    planes: np.ndarray
    index: np.ndarray
    mac: np.ndarray

    def _summary(self):
        return [("n_steps", self.frequencies_hz.shape[0]),
                ("n_branches", self.frequencies_hz.shape[1]), ("min_mac", float(self.mac.min()))]


@_threads.limited
def track_modes(results: Sequence[ModalResult], *, use_mass: bool = True) -> ModeTracks:
    """Follow modes through a parameter sweep by MAC (continuous branches through crossings).

    Consecutive results are matched by the assignment that maximises the sum
    of MAC values (Hungarian algorithm), so two modes whose frequencies cross
    keep their identity (shape) instead of their rank.  Branches are numbered by
    the order of the modes in the first result.

    Parameters
    ----------
    results : sequence of ModalResult
        Same DOF count and number of modes, in sweep order.
    use_mass : bool
        Weight the MAC by the (later) mass matrix.

    Returns
    -------
    ModeTracks

    Examples
    --------
    >>> from casbeam import paper, solve_elastica, build_fe_model, modal_analysis, track_modes
    >>> runs = [modal_analysis(build_fe_model(solve_elastica(
    ...     paper.TABLE1_BEAM, cable=paper.cable(2, P), tip_mass=0.015)), n_modes=4)
    ...     for P in (0.5, 1.0, 1.5)]                     # tensions [N]
    >>> tr = track_modes(runs)
    >>> tr.index[0].tolist()                              # branches numbered as at step 0
    [0, 1, 2, 3]
    >>> str(tr.planes[-1, 1])
    'in-plane'
    """
    results = list(results)
    if not results:
        raise ValueError("results must hold at least one ModalResult")
    for r in results:
        if not isinstance(r, ModalResult):
            raise TypeError(f"results must be ModalResult objects, got {type(r).__name__}")
    nm = results[0].n_modes
    nd = results[0].mode_shapes.shape[0]
    for r in results:
        if r.n_modes != nm or r.mode_shapes.shape[0] != nd:
            raise ValueError("all results must have the same number of modes and DOFs")
    ns = len(results)
    idx = np.zeros((ns, nm), int)
    macs = np.ones((ns, nm))
    idx[0] = np.arange(nm)
    for k in range(1, ns):
        prev = results[k - 1].mode_shapes[:, idx[k - 1]]
        M = results[k].model.M if (use_mass and results[k].model is not None) else None
        C = mac(prev, results[k].mode_shapes, M)
        from scipy.optimize import linear_sum_assignment   # lazy: a start-up cost

        rows, cols = linear_sum_assignment(-C)
        idx[k, rows] = cols
        macs[k] = C[rows, cols]
    freqs = np.array([r.frequencies_hz[i] for r, i in zip(results, idx, strict=True)])
    planes = np.array([r.planes[i] for r, i in zip(results, idx, strict=True)])
    return ModeTracks(frequencies_hz=freqs, planes=planes, index=idx, mac=macs)


def _split_degenerate(lam, phi, in_plane_energy, rtol=1e-7):
    """Within clusters of (numerically) equal eigenvalues pick the basis that separates planes.

    A straight rod has exactly repeated XY/XZ frequencies and the solver returns an
    arbitrary mix of the two; diagonalising the in-plane kinetic energy inside the
    cluster's M-orthonormal basis gives pure in-plane / out-of-plane shapes.
    ``in_plane_energy(X)`` is ``X_in^T M_in X_in`` for the in-plane rows of ``X``.
    """
    n = lam.size
    scale = max(float(np.max(np.abs(lam))), 1e-300)
    close = np.abs(np.diff(lam)) <= rtol * np.maximum(np.abs(lam[:-1]), 1e-12 * scale)
    if not np.any(close):
        return phi
    phi = phi.copy()
    i = 0
    while i < n:
        j = i + 1
        while j < n and abs(lam[j] - lam[i]) <= rtol * max(abs(lam[i]), 1e-12 * scale):
            j += 1
        if j - i > 1:
            blk = phi[:, i:j]
            C = in_plane_energy(blk)
            _, Q = np.linalg.eigh(0.5 * (C + C.T))
            phi[:, i:j] = blk @ Q[:, ::-1]
        i = j
    return phi
