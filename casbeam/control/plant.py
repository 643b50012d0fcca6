"""The beam plant: damping, cable actuator, in-line sensor and modal reduction.

This stage turns a finite-element model of the guyed rod (mass ``M`` and
stiffness ``K`` on the free DOFs, clamped root removed) into the linear plant
used for H-infinity design and simulation (paper, eq. 27-28)::

    M q'' + D q' + K q = B_w w + b_u f_a,        y = C_q q + C_v q' (+ D_yu f_a)

* ``w`` - disturbance forces at the tip along global X, Y and/or Z [N];
* ``f_a`` - the cable actuator force [N]: the change of cable tension beyond the
  static pretension, applied at the tip along the static cable direction
  (tip -> anchor), so positive ``f_a`` pulls the tip towards the anchor;
* outputs: tip displacement components ``tip_x``, ``tip_y``, ``tip_z`` [m] and
  the cable-line displacement ``cable`` = ``d . u_tip`` [m] with ``d`` the unit
  vector tip -> anchor.  ``cable`` is positive when the tip moves towards the
  anchor, i.e. when the tip-anchor distance shortens (the in-line spring sensor
  of the paper is compressed); velocity outputs carry a ``v`` (``tip_vy``,
  ``cable_v``).

Damping is Rayleigh ``D = sigma M + tau K`` (eq. 28, paper values
``sigma = 1e-5``, ``tau = 1e-3``) or per-mode damping ratios.  The plant can be
kept at full order (for validation and simulation) or reduced to chosen modes
(by index or by plane; the paper keeps the first two in-plane modes of config 2)
with an optional static correction of the truncated modes.  The servo (torque
mode) is a first-order lag appended in series with the force input; its dead
zone and the unilateral cable are nonlinear and handled by
:mod:`casbeam.control.simulation`.

Convention of every first-order plant here: inputs ``[w; u]`` (disturbances
first, the actuator command last), outputs ``[z; y]`` (physical outputs first,
the sensor signal last), as :func:`casbeam.hinfsyn` expects (``ncon = nmeas = 1``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from .. import _threads
from .. import _validate as _v
from .. import lti as _lti
from .._display import SummaryMixin
from ._linalg import (_abcd, _classify_planes, _damping_matrix, _dense, _dof, _eig,
                      _select_modes, _sym)
from .components import _AXES, _OUTPUT_NAMES, _VELOCITY_OF, Actuator, RayleighDamping, Sensor

__all__ = [
    "rod_plant",
    "BeamPlant",
    "SecondOrderModel",
    "append_actuator",
    "beam_plant",
    "modal_reduce",
    "plant_from_arrays",
    "plant_from_control",
    "plant_to_control",
    "structural_model",
]


@dataclass(frozen=True, eq=False, repr=False)
class SecondOrderModel(SummaryMixin):
    """Second-order structural model ``M q'' + D q' + K q = B f``, ``y = Cq q + Cv q' + F f``.

    Parameters
    ----------
    M, D, K : ndarray (n, n)
        Mass [kg], damping [N s/m] and stiffness [N/m] matrices (dense,
        symmetric; generalised units for rotations / modal coordinates).
    B : ndarray (n, m)
        Force input matrix (columns in ``input_names`` order).
    Cq, Cv : ndarray (p, n)
        Displacement and velocity output matrices.
    F : ndarray (p, m)
        Static feedthrough (nonzero only for a modal model with static
        correction of truncated modes).
    input_names, output_names : tuple of str
    omega : ndarray or None
        Undamped natural frequencies [rad/s] of the coordinates when modal.

    Examples
    --------
    Build one with :func:`structural_model` (here 1 kg on a 4 N/m spring):

    >>> from casbeam import structural_model
    >>> m = structural_model([[1.0]], [[4.0]], [[1.0]], [[1.0]])
    >>> type(m).__name__, float(m.static_gain()[0, 0])      # [m/N]
    ('SecondOrderModel', 0.25)
    """

    M: np.ndarray
    D: np.ndarray
    K: np.ndarray
    B: np.ndarray
    Cq: np.ndarray
    Cv: np.ndarray
    F: np.ndarray
    input_names: tuple
    output_names: tuple
    omega: np.ndarray | None = None

    @property
    def n(self) -> int:
        return self.M.shape[0]

    def first_order(self):
        """``(A, B, C, D)`` with state ``[q; q']`` (eq. 27), full order, dense."""
        n = self.n
        Minv_K = np.linalg.solve(self.M, self.K)
        Minv_D = np.linalg.solve(self.M, self.D)
        Minv_B = np.linalg.solve(self.M, self.B)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv_K, -Minv_D]])
        B = np.vstack([np.zeros_like(self.B), Minv_B])
        C = np.hstack([self.Cq, self.Cv])
        return A, B, C, self.F.copy()

    def frequency_response(self, omega) -> np.ndarray:
        """Complex response ``H(j w)`` [out/in], shape ``(len(omega), p, m)``.

        Solved directly in second-order form, ``(K - w^2 M + j w D)^-1 B``, so it
        is an independent check of :meth:`first_order` and of modal reduction.
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        out = np.empty((w.size, self.Cq.shape[0], self.B.shape[1]), dtype=complex)
        for i, wi in enumerate(w):
            q = np.linalg.solve(self.K - wi**2 * self.M + 1j * wi * self.D, self.B)
            out[i] = (self.Cq + 1j * wi * self.Cv) @ q + self.F
        return out

    def static_gain(self) -> np.ndarray:
        """DC gain ``Cq K^-1 B + F`` (static compliance for force inputs) [m/N]."""
        return self.Cq @ np.linalg.solve(self.K, self.B) + self.F

    def _summary(self):
        out = [("coordinates", self.n), ("inputs", self.input_names),
               ("outputs", self.output_names)]
        if self.omega is not None:
            out.append(("omega [rad/s]", self.omega))
        return out


@dataclass(frozen=True, eq=False, repr=False)
class BeamPlant(SummaryMixin):
    """First-order beam plant ready for H-infinity design and simulation.

    ``x' = A x + B [w; u]``, ``[z; y_s] = C x + D [w; u]``.  The last input is
    the actuator command ``u`` [N]; the last output is the sensor signal.

    Attributes
    ----------
    A, B, C, D : ndarray
        State-space matrices (states ``[q; q']`` or modal ``[eta; eta']``,
        then the actuator-lag state ``f_a`` when the actuator has a lag).
    input_names, output_names : tuple of str
    n_disturbances : int
        Number of disturbance inputs (the rest, 1, is the control input).
    structural : SecondOrderModel
        The structural model the plant was built from (reduced or full).
    full : SecondOrderModel
        The full-order structural model (kept for validation / simulation).
    modes : ndarray of int or None
        Indices (0-based, ascending frequency) of the kept modes; None at full order.
    mode_planes : ndarray of str
        ``"in-plane"`` / ``"out-of-plane"`` of every mode of the full model.
    omega_full : ndarray
        All undamped natural frequencies of the full model [rad/s].
    actuator, sensor : Actuator, Sensor
    damping : RayleighDamping or ModalDamping
    pretension : float or None
        Static cable tension [N] (the cable goes slack when ``pretension + f_a < 0``).
    static_correction : bool
    rod_length : float or None
        Length of the rod [m] when built from an FE model (the scale of "small" motion for
        the linear model: plots flag tip motion beyond 10 % of it).

    Examples
    --------
    Get one from :func:`beam_plant` or :func:`paper_plant`:

    >>> from casbeam import paper_plant
    >>> G = paper_plant()
    >>> G.input_names, G.output_names[-1]
    (('w_x', 'w_y', 'u'), 'sensor')
    >>> G.n_disturbances, G.pretension                      # static tension [N]
    (2, 0.98)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    input_names: tuple
    output_names: tuple
    n_disturbances: int
    structural: SecondOrderModel
    full: SecondOrderModel
    modes: np.ndarray | None
    mode_planes: np.ndarray
    omega_full: np.ndarray
    actuator: Actuator
    sensor: Sensor
    damping: object
    pretension: float | None = None
    static_correction: bool = False
    _phi_full: np.ndarray | None = field(default=None, repr=False)
    rod_length: float | None = None

    # --------------------------------------------------------------- shape info
    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_outputs(self) -> int:
        return self.C.shape[0]

    @property
    def omega(self) -> np.ndarray:
        """Natural frequencies [rad/s] of the modes in this plant (all at full order)."""
        return self.omega_full if self.modes is None else self.omega_full[self.modes]

    def output_index(self, name: str) -> int:
        """Row of output ``name`` (``"sensor"`` is the last one)."""
        try:
            return self.output_names.index(name)
        except ValueError:
            raise ValueError(f"output {name!r} not in this plant; it has {self.output_names}") \
                from None

    def input_index(self, name: str) -> int:
        try:
            return self.input_names.index(name)
        except ValueError:
            raise ValueError(f"input {name!r} not in this plant; it has {self.input_names}") \
                from None

    # --------------------------------------------------------------- conversions
    @property
    def abcd(self) -> tuple:
        """Plain ``(A, B, C, D)`` copies."""
        return self.A.copy(), self.B.copy(), self.C.copy(), self.D.copy()

    def as_lti(self):
        """The plant as :class:`casbeam.LTISystem` (plain tuple if that class is absent)."""
        cls = getattr(_lti, "LTISystem", None)
        return self.abcd if cls is None else cls(*self.abcd)

    def to_control(self):
        """python-control ``StateSpace`` (optional dependency)."""
        return plant_to_control(self)

    def full_order(self) -> BeamPlant:
        """The same plant (damping, actuator, sensor, outputs) at full order."""
        if self.modes is None:
            return self
        return replace(_assemble(self.full, self.full, None, self.mode_planes, self.omega_full,
                                 self.actuator, self.sensor, self.damping, self.pretension,
                                 False, self.n_disturbances, self._phi_full),
                       rod_length=self.rod_length)

    def reduced(self, *, modes=None, planes=None, n_modes=None,
                static_correction: bool = False) -> BeamPlant:
        """Modal reduction of the full model, see :func:`beam_plant` for the arguments."""
        idx = _select_modes(self.omega_full, self.mode_planes, modes, planes, n_modes)
        struct = modal_reduce(self.full, self._phi_full, idx, static_correction=static_correction)
        return replace(_assemble(struct, self.full, idx, self.mode_planes, self.omega_full,
                                 self.actuator, self.sensor, self.damping, self.pretension,
                                 static_correction, self.n_disturbances, self._phi_full),
                       rod_length=self.rod_length)

    def frequency_response(self, omega) -> np.ndarray:
        """Complex ``H(j w)``, shape ``(len(omega), n_outputs, n_inputs)`` (first-order form)."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        n = self.n_states
        out = np.empty((w.size, self.C.shape[0], self.B.shape[1]), dtype=complex)
        for i, wi in enumerate(w):
            out[i] = self.C @ np.linalg.solve(1j * wi * np.eye(n) - self.A, self.B) + self.D
        return out

    def static_shares(self, input: str = "u", output: str = "sensor") -> np.ndarray:
        """Share of each full-model mode in the static gain of one channel.

        ``share_i = (c phi_i)(phi_i^T b) / w_i^2 / (c K^-1 b)`` with ``b`` the
        force input and ``c`` the displacement output (mass-normalised modes);
        the shares sum to 1 because ``K^-1 = sum_i phi_i phi_i^T / w_i^2``.  For
        the collocated cable channel (``u -> sensor``) they are all >= 0 and tell
        which modes a reduced design model must keep: a large share left out
        is a spillover risk.
        """
        j = self.input_index(input)
        i = self.output_index(output)
        b = self.full.B[:, j]
        c = self.full.Cq[i]
        phi = self._phi_full
        total = c @ np.linalg.solve(self.full.K, b)
        if total == 0:
            raise ValueError(f"the static gain {input!r} -> {output!r} is zero")
        return (c @ phi) * (phi.T @ b) / self.omega_full**2 / total

    def dc_gain(self) -> np.ndarray:
        """Static gain ``D - C A^-1 B``."""
        return self.D - self.C @ np.linalg.solve(self.A, self.B)

    def _summary(self):
        order = "full" if self.modes is None else f"{self.modes.size} modes"
        return [("order", order), ("states", self.n_states), ("inputs", self.input_names),
                ("outputs", self.output_names), ("modes [rad/s]", self.omega),
                ("pretension [N]", self.pretension), ("sensor", self.sensor.output)]


@_threads.limited
def structural_model(M, K, B, Cq, *, Cv=None, damping=None, input_names=None,
                     output_names=None) -> SecondOrderModel:
    """Full-order :class:`SecondOrderModel` from plain arrays (the geometric entry point).

    Parameters
    ----------
    M, K : array_like or scipy.sparse (n, n)
        Mass and stiffness matrices (symmetric, ``M`` positive definite).
    B : array_like (n, m)
        Force input matrix.
    Cq : array_like (p, n)
        Displacement output matrix; ``Cv`` (p, n) the velocity one (default 0).
    damping : RayleighDamping, ModalDamping or None
        Default: the paper's Rayleigh damping (sigma = 1e-5, tau = 1e-3).

    Examples
    --------
    >>> m = structural_model([[1.0]], [[4.0]], [[1.0]], [[1.0]])
    >>> float(m.static_gain()[0, 0])
    0.25
    """
    M = _dense("M", M)
    K = _dense("K", K)
    n = M.shape[0]
    if M.shape != (n, n) or K.shape != (n, n):
        raise ValueError(f"M and K must be square of the same size, got {M.shape} and {K.shape}")
    for name, a in (("M", M), ("K", K)):
        # the eigen-solvers symmetrise; a visibly non-symmetric input is a user error, not
        # round-off (FE assembly is symmetric to ~1e-16 relative)
        if np.max(np.abs(a - a.T), initial=0.0) > 1e-8 * max(np.max(np.abs(a), initial=0.0), 1e-300):
            raise ValueError(f"{name} must be symmetric, got max |{name} - {name}^T| = "
                             f"{np.max(np.abs(a - a.T)):.3e} (max |{name}| = {np.max(np.abs(a)):.3e})")
    B = _v.finite_array("B", B)
    B = B.reshape(n, -1) if B.ndim == 1 else B
    Cq = np.atleast_2d(_v.finite_array("Cq", Cq))
    if B.shape[0] != n or Cq.shape[1] != n:
        raise ValueError(f"B must have {n} rows and Cq {n} columns, got {B.shape} and {Cq.shape}")
    Cv = np.zeros_like(Cq) if Cv is None else np.atleast_2d(_v.finite_array("Cv", Cv))
    if Cv.shape != Cq.shape:
        raise ValueError(f"Cv must have the shape of Cq {Cq.shape}, got {Cv.shape}")
    damping = RayleighDamping() if damping is None else damping
    D = _damping_matrix(M, K, damping)
    m, p = B.shape[1], Cq.shape[0]
    in_names = tuple(input_names) if input_names is not None else tuple(f"u{i}" for i in range(m))
    out_names = tuple(output_names) if output_names is not None else tuple(f"y{i}" for i in range(p))
    if len(in_names) != m or len(out_names) != p:
        raise ValueError(f"need {m} input names and {p} output names, got {len(in_names)} and "
                         f"{len(out_names)}")
    return SecondOrderModel(M, D, K, B, Cq, Cv, np.zeros((p, m)), in_names, out_names)


@_threads.limited
def modal_reduce(model: SecondOrderModel, phi: np.ndarray | None, modes,
                 *, static_correction: bool = False) -> SecondOrderModel:
    """Project a second-order model on chosen mass-normalised modes.

    ``q = Phi_r eta``: ``eta'' + Phi_r^T D Phi_r eta' + Omega_r^2 eta = Phi_r^T B f``.
    With ``static_correction`` the truncated modes' static response is kept as
    the feedthrough ``F = Cq (K^-1 - Phi_r Omega_r^-2 Phi_r^T) B`` (residual
    flexibility), so the DC gain of the reduced model equals the full one.

    Parameters
    ----------
    model : SecondOrderModel
        Full-order model.
    phi : ndarray (n, n) or None
        Mass-normalised modes of ``(K, M)`` (columns, ascending frequency);
        computed when None.
    modes : sequence of int
        Indices of the modes to keep.

    Examples
    --------
    Truncating the stiff mode loses its static response; the static correction
    restores the full DC gain ``K^-1 B = (1, 0.25)`` [m/N]:

    >>> import numpy as np
    >>> from casbeam import structural_model, modal_reduce
    >>> m = structural_model(np.eye(2), np.diag([1.0, 4.0]), [[1.0], [1.0]], np.eye(2))
    >>> modal_reduce(m, None, [0]).static_gain().ravel()
    array([1., 0.])
    >>> modal_reduce(m, None, [0], static_correction=True).static_gain().ravel()
    array([1.  , 0.25])
    """
    if phi is None:
        _, phi = _eig(model.M, model.K)
    idx = np.asarray(modes, dtype=int)
    if idx.ndim != 1 or idx.size == 0 or np.any(idx < 0) or np.any(idx >= phi.shape[1]):
        raise ValueError(f"modes must be indices in [0, {phi.shape[1] - 1}], got {modes!r}")
    P = phi[:, idx]
    Kr = P.T @ model.K @ P
    Mr = P.T @ model.M @ P
    Dr = P.T @ model.D @ P
    w = np.sqrt(np.clip(np.diag(Kr), 0.0, None))
    Br = P.T @ model.B
    F = model.F.copy()
    if static_correction:
        resid = np.linalg.solve(model.K, model.B) - P @ np.linalg.solve(Kr, Br)
        F = F + model.Cq @ resid
    return SecondOrderModel(_sym(Mr), _sym(Dr), _sym(Kr), Br, model.Cq @ P, model.Cv @ P, F,
                            model.input_names, model.output_names, w)


@_threads.limited
def beam_plant(model, *, disturbances: Sequence[str] = ("x", "y"),
               outputs: Sequence[str] = ("tip_x", "tip_y", "tip_z", "cable"),
               damping=None, actuator: Actuator | None = None, sensor: Sensor | None = None,
               modes=None, planes=None, n_modes: int | None = None,
               static_correction: bool = False) -> BeamPlant:
    """Beam plant (eq. 27) from a finite-element model, full order or modally reduced.

    Parameters
    ----------
    model : FEModel
        From :func:`casbeam.build_fe_model` (uses ``K``, ``M``, ``dof_index``,
        ``tip_node``, ``node_coords``, ``cable_direction``, ``load_vector`` and
        ``static.cable.tension``).
    disturbances : sequence of {"x", "y", "z"}
        Tip disturbance forces [N] along global X, Y, Z (inputs ``w_x`` ...).
    outputs : sequence of str
        Physical outputs, from ``tip_x, tip_y, tip_z, cable`` [m] and their
        velocities ``tip_vx, tip_vy, tip_vz, cable_v`` [m/s].  ``cable`` is the
        tip displacement along the static cable direction (tip -> anchor).  The
        sensor signal is appended as the last output ``"sensor"``.
    damping : RayleighDamping or ModalDamping, optional
        Default: the paper's ``RayleighDamping(1e-5, 1e-3)`` (eq. 28).
    actuator : Actuator, optional
        Default: ideal (no lag).  A lag appends one state ``f_a``.
    sensor : Sensor, optional
        Default: the in-line cable sensor with unit gain.
    modes : sequence of int, optional
        Keep these modes (0-based, ascending frequency).  ``planes`` keeps the
        lowest modes of one plane instead (``"in-plane"`` = XY, the bending
        plane of the static shape, or ``"out-of-plane"``), ``n_modes`` of them.
        All None: full order.
    static_correction : bool
        Add the truncated modes' static response as a feedthrough (see
        :func:`modal_reduce`).

    Returns
    -------
    BeamPlant
        Inputs ``[w_x, w_y, ..., u]``, outputs ``[outputs..., sensor]``.

    Examples
    --------
    The paper's design model, config 2 (0.98 N), two in-plane modes:

    >>> import casbeam
    >>> from casbeam import paper
    >>> sol = casbeam.solve_elastica(paper.TABLE1_BEAM, cable=paper.cable(2), tip_mass=0.015)
    >>> G = beam_plant(casbeam.build_fe_model(sol), planes="in-plane", n_modes=2)
    >>> G.A.shape, G.input_names
    ((4, 4), ('w_x', 'w_y', 'u'))
    >>> G.structural.omega.round(1)              # kept modes [rad/s]
    array([ 49. , 154.9])
    """
    dist = tuple(disturbances)
    for d in dist:
        if d not in _AXES:
            raise ValueError(f"disturbances must be among ('x', 'y', 'z'), got {d!r}")
    if len(set(dist)) != len(dist):
        raise ValueError(f"disturbances must not repeat, got {dist!r}")
    outs = tuple(outputs)
    for o in outs:
        if o not in _OUTPUT_NAMES:
            raise ValueError(f"outputs must be among {_OUTPUT_NAMES}, got {o!r}")
    actuator = Actuator() if actuator is None else actuator
    sensor = Sensor() if sensor is None else sensor
    damping = RayleighDamping() if damping is None else damping
    if not isinstance(actuator, Actuator) or not isinstance(sensor, Sensor):
        raise TypeError("actuator must be an Actuator and sensor a Sensor")

    if not all(hasattr(model, a) for a in ("M", "K", "tip_node", "cable_direction")):
        raise TypeError(f"model must be an FEModel (from casbeam.build_fe_model), got "
                        f"{type(model).__name__}")
    M = _dense("model.M", model.M)
    K = _dense("model.K", model.K)
    n = M.shape[0]
    tip = int(model.tip_node)
    d_cable = np.asarray(model.cable_direction, dtype=float).reshape(3)
    if not np.isfinite(d_cable).all() or abs(np.linalg.norm(d_cable) - 1.0) > 1e-6:
        raise ValueError(f"model.cable_direction must be a unit 3-vector, got {d_cable!r}")
    cols = [np.asarray(model.load_vector(tip, _AXES[d]), dtype=float).reshape(n) for d in dist]
    cols.append(np.asarray(model.load_vector(tip, d_cable), dtype=float).reshape(n))
    B = np.column_stack(cols)
    # displacement of the tip along a unit direction e: sum_k e_k u_k (translational DOFs)
    tip_rows = {}
    for axis, comp in zip("xyz", ("ux", "uy", "uz")):
        row = np.zeros(n)
        idx = _dof(model, tip, comp)
        if idx is not None:
            row[idx] = 1.0
        tip_rows[axis] = row
    cable_row = sum(d_cable[k] * tip_rows[a] for k, a in enumerate("xyz"))
    rows = {"tip_x": tip_rows["x"], "tip_y": tip_rows["y"], "tip_z": tip_rows["z"],
            "cable": cable_row}
    phys = list(outs) + [sensor.output]
    Cq = np.zeros((len(phys), n))
    Cv = np.zeros((len(phys), n))
    for i, name in enumerate(phys):
        if name in _VELOCITY_OF:
            Cv[i] = rows[_VELOCITY_OF[name]]
        else:
            Cq[i] = rows[name]
    Cq[-1] *= sensor.gain
    Cv[-1] *= sensor.gain
    names_in = tuple(f"w_{d}" for d in dist) + ("u",)
    names_out = outs + ("sensor",)
    full = structural_model(M, K, B, Cq, Cv=Cv, damping=damping, input_names=names_in,
                            output_names=names_out)
    omega, phi = _eig(M, K)
    full = replace(full, omega=omega)
    planes_all = _classify_planes(model, phi, n)
    pre = None
    static = getattr(model, "static", None)
    cab = getattr(static, "cable", None)
    if cab is not None:
        pre = float(cab.tension)
    length = getattr(getattr(static, "beam", None), "length", None)
    length = None if length is None else float(length)
    if modes is None and planes is None and n_modes is None:
        G = _assemble(full, full, None, planes_all, omega, actuator, sensor, damping, pre,
                      False, len(dist), phi)
        return replace(G, rod_length=length)
    idx = _select_modes(omega, planes_all, modes, planes, n_modes)
    struct = modal_reduce(full, phi, idx, static_correction=static_correction)
    return replace(_assemble(struct, full, idx, planes_all, omega, actuator, sensor, damping, pre,
                             static_correction, len(dist), phi), rod_length=length)


@_threads.limited
def plant_from_arrays(M, K, B_w, b_u, C_q, *, C_v=None, damping=None, actuator=None,
                      sensor_row=None, output_names=None, disturbance_names=None,
                      pretension: float | None = None) -> BeamPlant:
    """:class:`BeamPlant` from plain second-order arrays (no FE model needed).

    ``B_w`` (n, nw) disturbance inputs, ``b_u`` (n,) actuator input, ``C_q``
    (p, n) physical outputs; the sensor signal (last output) is ``sensor_row``
    (n,) applied to ``q`` (default: the last row of ``C_q``).  Disturbance
    inputs are named ``w_x, w_y, w_z`` (or ``w_<name>`` for ``disturbance_names``),
    ``pretension`` [N] is the static cable tension used for slack checks.
    Useful for textbook checks (a single damped mode, a two-mass chain).

    Examples
    --------
    >>> G = plant_from_arrays([[1.0]], [[100.0]], [[1.0]], [1.0], [[1.0]])
    >>> G.input_names, G.output_names
    (('w_x', 'u'), ('y0', 'sensor'))
    """
    B_w = np.atleast_2d(_v.finite_array("B_w", B_w))
    M_arr = _dense("M", M)
    n = M_arr.shape[0]
    # explicit shape checks: a bare reshape would fail with numpy's message, naming no argument
    if M_arr.shape != (n, n):
        raise ValueError(f"M must be a square (n, n) matrix, got shape {M_arr.shape}")
    K_arr = _dense("K", K)
    if K_arr.shape != (n, n):
        raise ValueError(f"K must have the shape of M {(n, n)}, got {K_arr.shape}")
    if B_w.size % n or (B_w.shape[0] != n and B_w.shape != (1, n)):
        raise ValueError(f"B_w must have shape (n, nw) = ({n}, nw), got {B_w.shape}")
    B_w = B_w.reshape(n, -1)
    b_u = _v.finite_array("b_u", b_u)
    if b_u.size != n:
        raise ValueError(f"b_u must have n = {n} entries, got shape {b_u.shape}")
    b_u = b_u.reshape(n, 1)
    C_q = np.atleast_2d(_v.finite_array("C_q", C_q))
    if C_q.shape[1] != n:
        raise ValueError(f"C_q must have shape (p, n) = (p, {n}), got {C_q.shape}")
    if sensor_row is None:
        srow = C_q[-1]
    else:
        srow = _v.finite_array("sensor_row", sensor_row)
        if srow.size != n:
            raise ValueError(f"sensor_row must have n = {n} entries, got shape {srow.shape}")
        srow = srow.reshape(n)
    Cq = np.vstack([C_q, srow])
    Cv = np.zeros_like(Cq)
    if C_v is not None:
        Cv[:-1] = np.atleast_2d(_v.finite_array("C_v", C_v))
    names_out = (tuple(output_names) if output_names is not None
                 else tuple(f"y{i}" for i in range(C_q.shape[0]))) + ("sensor",)
    nw = B_w.shape[1]
    dn = tuple(disturbance_names) if disturbance_names is not None else ("x", "y", "z")[:nw]
    if len(dn) != nw:
        raise ValueError(f"need {nw} disturbance_names, got {disturbance_names!r}")
    names_in = tuple(f"w_{d}" for d in dn) + ("u",)
    pre = None if pretension is None else _v.nonnegative("pretension", pretension)
    damping = RayleighDamping() if damping is None else damping
    full = structural_model(M, K, np.hstack([B_w, b_u]), Cq, Cv=Cv, damping=damping,
                            input_names=names_in, output_names=names_out)
    omega, phi = _eig(full.M, full.K)
    full = replace(full, omega=omega)
    planes_all = np.full(omega.size, "in-plane")
    return _assemble(full, full, None, planes_all, omega, actuator or Actuator(), Sensor(),
                     damping, pre, False, nw, phi)


def append_actuator(A, B, C, D, actuator: Actuator, *, control_column: int = -1):
    """Put an actuator in series with one input column of ``(A, B, C, D)``.

    The command ``u`` drives ``T f' = -f + g u``; the plant sees ``f``.  With
    no lag (``time_constant=None``) only the gain ``g`` is applied.  Returns
    new ``(A, B, C, D)``; the actuator state (if any) is the last state.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices of the plant (inputs in force units [N]).
    actuator : Actuator
        ``time_constant`` [s] (or None) and ``gain`` [N per unit command].
    control_column : int
        Index of the input column the actuator drives (default the last).

    Returns
    -------
    tuple of ndarray
        ``(A, B, C, D)`` of the plant with the actuator in series (inputs unchanged).

    Examples
    --------
    A 10 ms lag in front of ``1 / (s + 1)`` adds the pole at -100 rad/s:

    >>> import numpy as np
    >>> from casbeam import Actuator, append_actuator
    >>> A, B, C, D = append_actuator([[-1.0]], [[1.0]], [[1.0]], [[0.0]],
    ...                              Actuator(time_constant=0.01))
    >>> np.sort(np.linalg.eigvals(A))
    array([-100.,   -1.])
    """
    A, B, C, D = (np.array(a, dtype=float) for a in (A, B, C, D))
    j = control_column % B.shape[1]
    g = actuator.gain
    if actuator.time_constant is None:
        B[:, j] *= g
        D[:, j] *= g
        return A, B, C, D
    T = actuator.time_constant
    n = A.shape[0]
    A2 = np.zeros((n + 1, n + 1))
    A2[:n, :n] = A
    A2[:n, n] = B[:, j]
    A2[n, n] = -1.0 / T
    B2 = np.zeros((n + 1, B.shape[1]))
    B2[:n] = B
    B2[:n, j] = 0.0
    B2[n, j] = g / T
    C2 = np.hstack([C, D[:, [j]]])
    D2 = D.copy()
    D2[:, j] = 0.0
    return A2, B2, C2, D2


def plant_to_control(plant):
    """python-control ``StateSpace`` of a BeamPlant / LTISystem / (A, B, C, D).

    Parameters
    ----------
    plant : BeamPlant, LTISystem or (A, B, C, D)

    Returns
    -------
    control.StateSpace
        A BeamPlant's signal names are kept (inputs ``w_x, w_y, u``, outputs ``tip_x``, ...,
        ``sensor``).

    Examples
    --------
    >>> from casbeam import plant_to_control, paper_plant
    >>> sys = plant_to_control(([[-1.0]], [[1.0]], [[2.0]], [[0.0]]))    # 2 / (s + 1)
    >>> sys.nstates, float(sys.dcgain())
    (1, 2.0)
    >>> plant_to_control(paper_plant().reduced(planes="in-plane", n_modes=2)).input_labels
    ['w_x', 'w_y', 'u']
    """
    import control  # optional dependency, imported only here

    A, B, C, D = _abcd(plant)
    names = {}
    if isinstance(plant, BeamPlant):  # keep the signal names (w_x, ..., u -> tip_x, ..., sensor)
        names = {"inputs": list(plant.input_names), "outputs": list(plant.output_names)}
    return control.ss(A, B, C, D, **names)


def plant_from_control(sys) -> tuple:
    """Plain ``(A, B, C, D)`` arrays of a python-control ``StateSpace`` (copies).

    Parameters
    ----------
    sys : control.StateSpace (or anything :func:`plant_to_control` accepts)

    Returns
    -------
    tuple of ndarray
        ``(A, B, C, D)``.

    Examples
    --------
    >>> import control
    >>> from casbeam import plant_from_control
    >>> A, B, C, D = plant_from_control(control.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]]))
    >>> A.shape, float(C[0, 0])
    ((1, 1), 2.0)
    """
    return _abcd(sys)


@_threads.limited
def rod_plant(beam, cable, *, tip_mass: float = 0.0, tension: float | None = None,
              n_elements: int = 10, fe_options: dict | None = None,
              statics_options: dict | None = None,
              disturbances: Sequence[str] = ("x", "y"),
              outputs: Sequence[str] = ("tip_x", "tip_y", "tip_z", "cable"),
              damping=None, actuator: Actuator | None = None,
              sensor: Sensor | None = None) -> BeamPlant:
    """Full-order plant of any cable-guyed rod: statics, FE model on the static shape, plant.

    :func:`casbeam.solve_elastica` (large-deflection statics with the cable), then
    :func:`casbeam.build_fe_model` on the deformed shape, then :func:`beam_plant`.

    Parameters
    ----------
    beam : TaperedBeam
        The rod (SI: length [m], diameters [m], E [Pa], rho [kg/m^3]).
    cable : Cable
        Anchor [m], tension [N] and line stiffness [N/m]; the actuator pulls along it.
    tip_mass : float
        Tip mass [kg], >= 0 (statics and dynamics; ``fe_options={"tip_mass": m}`` sets a
        different dynamic one).
    tension : float, optional
        Cable tension [N] overriding ``cable.tension`` (for sweeps over tension).
    n_elements : int
        FE elements.
    fe_options, statics_options : dict, optional
        Extra keywords of :func:`casbeam.build_fe_model` / :func:`casbeam.solve_elastica`.
    disturbances, outputs, damping, actuator, sensor
        As in :func:`beam_plant`.

    Returns
    -------
    BeamPlant

    Examples
    --------
    A 2 m carbon rod (E 120 GPa, 12 -> 4 mm) guyed with 5 N:

    >>> from casbeam import TaperedBeam, Cable, rod_plant
    >>> rod = TaperedBeam(length=2.0, d_root=0.012, d_tip=0.004, E=120e9, rho=1600.0)
    >>> G = rod_plant(rod, Cable(anchor=(0.08, -0.48), tension=5.0), tip_mass=0.02)
    >>> G.n_states, G.pretension                            # 10 elements x 6 DOF x 2; [N]
    (120, 5.0)
    """
    import dataclasses

    from ..beam import Cable, TaperedBeam
    from ..elastica import solve_elastica
    from ..fem import build_fe_model

    if not isinstance(beam, TaperedBeam):
        raise TypeError(f"beam must be a TaperedBeam, got {type(beam).__name__}")
    if not isinstance(cable, Cable):
        raise TypeError(f"cable must be a Cable (the actuator pulls along it), got "
                        f"{type(cable).__name__}")
    m = _v.nonnegative("tip_mass", tip_mass)
    if tension is not None:
        cable = dataclasses.replace(cable, tension=_v.nonnegative("tension", tension))
    static = solve_elastica(beam, cable=cable, tip_mass=m, **(statics_options or {}))
    fe = build_fe_model(static, **{"n_elements": n_elements, **(fe_options or {})})
    return beam_plant(fe, disturbances=disturbances, outputs=outputs, damping=damping,
                      actuator=actuator, sensor=sensor)


def _assemble(struct, full, idx, planes_all, omega_full, actuator, sensor, damping, pre,
              static_correction, n_w, phi) -> BeamPlant:
    A, B, C, D = struct.first_order()
    A, B, C, D = append_actuator(A, B, C, D, actuator)
    return BeamPlant(A, B, C, D, struct.input_names, struct.output_names, n_w, struct, full,
                     None if idx is None else np.asarray(idx, dtype=int), planes_all,
                     omega_full, actuator, sensor, damping, pre, static_correction, phi)

