"""Controller containers shared by discretisation and export (private module).

:class:`DiscreteController` (a sampled controller) and :class:`StoredController` (a controller
read back from a file), and the reader that takes the matrices of anything holding a
controller.  :mod:`.discretize` and :mod:`.export` build on this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _validate as _v
from .._display import SummaryMixin
from ..lti import LTISystem


@dataclass(frozen=True, eq=False, repr=False)
class DiscreteController(SummaryMixin):
    """Discrete-time controller ``x[k+1] = A x[k] + B y[k]``, ``u[k] = C x[k] + D y[k]``.

    Attributes
    ----------
    A, B, C, D : ndarray
        Discrete state-space matrices (read-only copies).
    dt : float
        Sample time [s].
    method : str
        ``"zoh"`` or ``"tustin"`` (how it was obtained from the continuous controller).
    n_residualized : int
        Controller modes faster than the Nyquist frequency that were residualised (replaced
        by their static gain) before the discretisation; see :func:`discretize_controller`.
    prewarp : float or None
        Tustin prewarping frequency [rad/s] (the response is exact there), None otherwise.
    sampled_loop_radius : float
        Spectral radius of the sampled closed loop (ZOH-discretised plant with this
        controller, ``u[k]`` computed from ``y[k]``) when ``discretize_controller`` was
        given the plant: < 1 is stable; ``nan`` when no plant was given.
    alternatives : dict
        When the sampled loop was checked and is unstable: the spectral radius with each
        other method tried (``"tustin"``, ``"tustin prewarp <w> rad/s"``, ``"zoh"``);
        empty otherwise.

    Examples
    --------
    Get one from :func:`discretize_controller`:

    >>> from casbeam import discretize_controller
    >>> Kd = discretize_controller(([[-10.0]], [[1.0]], [[10.0]], [[0.0]]), 1e-3)
    >>> Kd.dt, Kd.method, round(float(Kd.dc_gain()[0, 0]), 12)          # 10/(s+10): DC 1
    (0.001, 'zoh', 1.0)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    method: str
    n_residualized: int = 0
    prewarp: float | None = None
    sampled_loop_radius: float = float("nan")
    alternatives: dict = field(default_factory=dict)

    @property
    def sampled_loop_stable(self) -> bool | None:
        """The sampled closed loop is stable (spectral radius < 1); None if not checked."""
        r = self.sampled_loop_radius
        return None if math.isnan(r) else bool(r < 1.0)

    def __post_init__(self):
        for k in "ABCD":
            a = np.array(getattr(self, k), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, k, a)

    @property
    def nstates(self) -> int:
        """Number of controller states."""
        return self.A.shape[0]

    def matrices(self) -> tuple:
        """Writable copies of ``(A, B, C, D)``."""
        return self.A.copy(), self.B.copy(), self.C.copy(), self.D.copy()

    def frequency_response(self, omega) -> np.ndarray:
        """``C (e^{j w dt} I - A)^-1 B + D`` at ``omega`` [rad/s], shape ``(len, p, m)``."""
        w = _v.finite_array("omega", omega).reshape(-1)
        return _freq(self.A, self.B, self.C, self.D, np.exp(1j * w * self.dt))

    def dc_gain(self) -> np.ndarray:
        """Static gain ``C (I - A)^-1 B + D`` (the value at ``z = 1``)."""
        n = self.nstates
        if n == 0:
            return self.D.copy()
        return self.C @ np.linalg.solve(np.eye(n) - self.A, self.B) + self.D

    def to_control(self):
        """python-control ``StateSpace`` with sample time ``dt`` (optional dependency)."""
        import control

        return control.ss(*self.matrices(), self.dt)

    def _summary(self):
        out = [("states", self.nstates), ("dt [s]", self.dt),
               ("sample rate [Hz]", 1.0 / self.dt), ("method", self.method),
               ("residualized modes", self.n_residualized)]
        if not math.isnan(self.sampled_loop_radius):
            out.append(("sampled loop radius", self.sampled_loop_radius))
        return out


@dataclass(frozen=True, eq=False, repr=False)
class StoredController(SummaryMixin):
    """A controller read back by :func:`load_controller`.

    Attributes
    ----------
    controller : LTISystem or DiscreteController
        Continuous (``dt`` None) or discrete controller ``u = K y``.
    metadata : dict
        Design metadata (``gamma``, ``method``, ``weights``, ``plant``, ``casbeam_version``,
        ``created_utc``, ``convention`` and whatever the caller added).
    omega : ndarray
        Frequencies [rad/s] of the stored response sample.
    response : ndarray (len(omega), 1, 1) complex
        The controller's frequency response at ``omega`` (checked against the matrices).
    closed_loop : LTISystem or None
        The weighted closed loop of the synthesis, when saved from an ``HinfResult``.
    path : str

    Examples
    --------
    >>> import os, tempfile
    >>> from casbeam import save_controller, load_controller
    >>> path = os.path.join(tempfile.mkdtemp(), "K.json")
    >>> _ = save_controller(([[-10.0]], [[1.0]], [[10.0]], [[0.0]]), path,
    ...                     metadata={"note": "first-order roll-off"})
    >>> s = load_controller(path)
    >>> s.dt, s.metadata["note"], s.controller.nstates
    (None, 'first-order roll-off', 1)
    """

    controller: object
    metadata: dict
    omega: np.ndarray
    response: np.ndarray
    closed_loop: LTISystem | None = None
    path: str = ""
    _extra: dict = field(default_factory=dict)

    @property
    def dt(self) -> float | None:
        """Sample time [s], None for a continuous controller."""
        return getattr(self.controller, "dt", None)

    @property
    def A(self):
        return self.controller.A

    @property
    def B(self):
        return self.controller.B

    @property
    def C(self):
        return self.controller.C

    @property
    def D(self):
        return self.controller.D

    def _summary(self):
        out = [("states", self.controller.A.shape[0]),
               ("dt [s]", "continuous" if self.dt is None else self.dt)]
        for k in ("gamma", "method", "weights_source"):
            if self.metadata.get(k) is not None:
                v = self.metadata[k]
                # the label only (the full text stays in metadata): before its colon
                out.append((k, v.split(":", 1)[0] if isinstance(v, str) else v))
        out.append(("path", self.path))
        return out


def _controller_abcd(obj, name):
    """(A, B, C, D, dt) of anything that holds a controller; dt None when continuous."""
    if isinstance(obj, tuple) and len(obj) == 2 and hasattr(obj[1], "controller"):
        obj = obj[1]  # (DesignProblem, HinfResult) from design_controller
    for attr in ("synthesis",):  # DesignCaseResult, DesignResult
        if hasattr(obj, attr) and hasattr(getattr(obj, attr), "controller"):
            obj = getattr(obj, attr)
    if isinstance(obj, StoredController):
        obj = obj.controller
    if hasattr(obj, "controller") and not all(hasattr(obj, k) for k in "ABCD"):
        obj = obj.controller
    dt = None
    if isinstance(obj, DiscreteController):
        dt = obj.dt
    elif all(hasattr(obj, k) for k in "ABCD") and getattr(obj, "dt", 0) not in (0, None):
        d = getattr(obj, "dt")  # python-control discrete StateSpace (dt True: unspecified)
        if d is True:
            raise ValueError(f"{name} is discrete with an unspecified sample time (dt=True)")
        dt = float(d)
    if isinstance(obj, (tuple, list)) and len(obj) == 4:
        mats = obj
    elif all(hasattr(obj, k) for k in "ABCD"):
        mats = (obj.A, obj.B, obj.C, obj.D)
    else:
        raise TypeError(f"{name} must be a controller (LTISystem, (A, B, C, D), StateSpace, "
                        f"DiscreteController) or a design result holding one, got "
                        f"{type(obj).__name__}")
    try:
        K = LTISystem(*(np.asarray(m, dtype=float) for m in mats))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: {exc}") from None
    return K.A.copy(), K.B.copy(), K.C.copy(), K.D.copy(), dt


def _freq(A, B, C, D, s):
    n = A.shape[0]
    out = np.empty((s.size, D.shape[0], D.shape[1]), dtype=complex)
    if n == 0:
        out[:] = D
        return out
    eye = np.eye(n)
    for i, si in enumerate(s):
        out[i] = C @ np.linalg.solve(si * eye - A, B) + D
    return out


def _residualize(A, B, C, D, wc):
    """Replace the modes with ``|lambda| > wc`` by their static gain (singular perturbation).

    An ordered real Schur form puts the slow modes first, ``[[A11, A12], [0, A22]]``; the
    Sylvester equation ``A11 X - X A22 + A12 = 0`` decouples the blocks exactly (they share
    no eigenvalue), and the fast block's ``x2' = 0`` gives ``D - C2 A22^-1 B2``.
    """
    lam = np.linalg.eigvals(A)
    if np.all(np.abs(lam) <= wc):
        return A, B, C, D
    if np.any(lam[np.abs(lam) > wc].real >= 0):
        raise ValueError(f"the controller has an unstable or marginal mode faster than the "
                         f"Nyquist frequency {wc:.4g} rad/s; it cannot be residualised "
                         "(choose a smaller dt)")
    import scipy.linalg as sla

    T, Z, k = sla.schur(A, output="real", sort=lambda re, im: np.hypot(re, im) <= wc)
    A11, A12, A22 = T[:k, :k], T[:k, k:], T[k:, k:]
    X = sla.solve_sylvester(A11, -A22, -A12)
    Bz, Cz = Z.T @ B, C @ Z
    B1, B2 = Bz[:k] - X @ Bz[k:], Bz[k:]
    C1, C2 = Cz[:, :k], Cz[:, :k] @ X + Cz[:, k:]
    return A11, B1, C1, D - C2 @ np.linalg.solve(A22, B2)
