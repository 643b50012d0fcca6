"""Discretisation of a controller for a real-time loop, checked on the sampled closed loop.

:func:`discretize_controller` gives the controller at a sample time ``dt`` [s] (zero-order
hold or Tustin, optionally prewarped, with the poles beyond the sampling rate residualised).
Given the plant, it also closes the sampled loop (the plant ZOH-discretised), stores its
spectral radius, and warns naming the method that works when the loop is unstable.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .. import _threads
from .. import _validate as _v
from ..errors import CasbeamWarning, DesignWarning
from ._linalg import _abcd
from ._controllers import DiscreteController, _controller_abcd, _freq, _residualize

__all__ = ["DiscreteController", "discretize_controller"]


# ---------------------------------------------------------------------------- public
@_threads.limited
def discretize_controller(K, dt: float, method: str = "zoh", *,
                          fast_modes: str = "residualize", plant=None,
                          prewarp: float | None = None) -> DiscreteController:
    """Discrete controller for a real-time loop at sample time ``dt`` [s].

    Parameters
    ----------
    K : LTISystem, HinfResult, DesignCaseResult, (A, B, C, D) or control.StateSpace
        Continuous controller ``u = K y``.
    dt : float
        Sample time [s], > 0.
    method : {"zoh", "tustin"}
        ``"zoh"``: zero-order hold on the input (the step response is reproduced exactly at
        the samples); ``"tustin"``: bilinear transform (``s = 2 (z - 1) / (dt (z + 1))``;
        the response at ``w`` equals the continuous one at ``(2/dt) tan(w dt / 2)``, stable
        maps to stable for any ``dt``).
    fast_modes : {"residualize", "keep"}
        What to do with controller modes faster than the Nyquist frequency ``pi / dt``
        (H-infinity controllers often have one far above the loop bandwidth, e.g. the paper's
        Riccati design: a real pole at -2e5 rad/s).  ``"residualize"`` (default) replaces
        them by their static gain (singular perturbation: the DC gain and the response well
        below ``pi / dt`` are kept) before discretising; a sampled loop cannot act at those
        frequencies anyway, and ZOH-sampling such a mode can destabilise the loop (the
        paper's design at 1 kHz: ZOH with the mode kept gives a closed-loop eigenvalue of
        modulus 1.004, residualised 0.9996).  ``"keep"`` discretises them as they are and
        warns.
    plant : BeamPlant, LTISystem, (A, B, C, D) or control.StateSpace, optional
        The plant the controller runs on, to check the sampled loop.  A ``BeamPlant``
        contributes its full-order channel ``u -> sensor``; an LTI system must map the
        controller's outputs to its inputs (``u -> y``, continuous).  The plant is
        ZOH-discretised at ``dt`` and closed with the discrete controller (``u[k]`` from
        ``y[k]``, no computation delay); the spectral radius is stored as ``sampled_loop_radius``.  If
        it is >= 1 (unstable) the other methods are tried (Tustin, Tustin prewarped at the
        loop's gain crossover, ZOH) and a :class:`casbeam.errors.DesignWarning` names their
        radii and the one that works.
    prewarp : float, optional
        Tustin only: frequency [rad/s] where the discrete response equals the continuous
        one exactly (``s = (w0 / tan(w0 dt / 2)) (z - 1) / (z + 1)``), below ``pi / dt``.

    Returns
    -------
    DiscreteController
        With ``sampled_loop_radius`` (and, when unstable, ``alternatives``) if ``plant``
        was given.

    Warns
    -----
    CasbeamWarning
        With ``fast_modes="keep"``, when a controller pole lies above the Nyquist frequency
        ``pi / dt``: the sampled controller cannot reproduce the designed loop there.
    DesignWarning
        With ``plant``, when the sampled closed loop is unstable (spectral radius >= 1);
        the message gives the radius of every method tried and names the stable one.

    Examples
    --------
    A ZOH-discretised first-order lag has the pole ``exp(-a dt)``:

    >>> import numpy as np
    >>> from casbeam import discretize_controller
    >>> Kd = discretize_controller(([[-10.0]], [[1.0]], [[10.0]], [[0.0]]), 1e-2)
    >>> bool(np.isclose(Kd.A[0, 0], np.exp(-0.1)))
    True
    >>> discretize_controller(([[-10.0]], [[1.0]], [[10.0]], [[0.0]]), 1e-2, "tustin").method
    'tustin'

    A mode at 1e4 rad/s is above the Nyquist frequency of 1 kHz sampling (3142 rad/s): it is
    residualised, keeping the static gain 1 of ``1e4 / (s + 1e4)``:

    >>> Kd = discretize_controller(([[-1e4]], [[1.0]], [[1e4]], [[0.0]]), 1e-3)
    >>> Kd.nstates, Kd.n_residualized, float(Kd.D[0, 0])
    (0, 1, 1.0)

    With the plant the sampled loop is checked: ``u = -y`` on ``1 / (s + 1)`` at 10 Hz:

    >>> Kd = discretize_controller(([], [], [], [[-1.0]]), 0.1,
    ...                            plant=([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))
    >>> round(Kd.sampled_loop_radius, 4), Kd.sampled_loop_stable     # 2 e^-0.1 - 1
    (0.8097, True)
    """
    A, B, C, D, _ = _controller_abcd(K, "K")
    if _ is not None:
        raise ValueError(f"K is already discrete (dt = {_} s); discretise the continuous "
                         "controller")
    dt = _v.positive("dt", dt)
    method = method.lower() if isinstance(method, str) else method
    fast_modes = fast_modes.lower() if isinstance(fast_modes, str) else fast_modes
    if method not in ("zoh", "tustin"):
        raise ValueError(f"method must be 'zoh' or 'tustin' (any case), got {method!r}")
    if fast_modes not in ("residualize", "keep"):
        raise ValueError(f"fast_modes must be 'residualize' or 'keep', got {fast_modes!r}")
    if prewarp is not None:
        if method != "tustin":
            raise ValueError("prewarp applies to method='tustin' only")
        prewarp = _v.positive("prewarp", prewarp)
        if not prewarp < math.pi / dt:
            raise ValueError(f"prewarp must be below the Nyquist frequency pi/dt = "
                             f"{math.pi / dt:.6g} rad/s, got {prewarp!r}")
    Kd = _discretize(A, B, C, D, dt, method, fast_modes, prewarp, warn=True)
    if plant is None:
        return Kd
    Pd = _plant_zoh(plant, dt, Kd)
    rho = _radius(_sampled_loop(Pd, Kd))
    alts = {}
    if not rho < 1.0:
        wc = _crossover(plant, (A, B, C, D))
        tries = [("tustin", "tustin", None), ("zoh", "zoh", None)]
        if wc is not None and wc < math.pi / dt:
            tries.insert(1, (f"tustin prewarp {wc:.4g} rad/s", "tustin", wc))
        for label, m, w0 in tries:
            if m == method and w0 == prewarp and fast_modes == "residualize":
                continue                       # the one just measured
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", CasbeamWarning)
                Ka = _discretize(A, B, C, D, dt, m, "residualize", w0, warn=False)
            alts[label] = _radius(_sampled_loop(Pd, Ka))
        ok = [k for k, v in alts.items() if v < 1.0]
        this = method + (f" prewarp {prewarp:.4g} rad/s" if prewarp else "") + \
            (", fast modes kept" if fast_modes == "keep" else "")
        radii = ", ".join(f"{k}: {v:.6g}" for k, v in alts.items())
        hint = (f"use method={ok[0].split()[0]!r}" + (f", prewarp={wc:.4g}" if "prewarp" in
                ok[0] else "") + " (or a smaller dt)") if ok else \
            "no method is stable at this dt: sample faster or limit the controller bandwidth"
        warnings.warn(f"discretize_controller: the sampled closed loop at dt = {dt:.4g} s "
                      f"({1.0 / dt:.4g} Hz) with {this} is UNSTABLE (spectral radius "
                      f"{rho:.6g} >= 1). Other methods: {radii}. Hint: {hint}",
                      DesignWarning, stacklevel=3)
    return DiscreteController(Kd.A, Kd.B, Kd.C, Kd.D, dt, method, Kd.n_residualized,
                              prewarp, float(rho), alts)


def _discretize(A, B, C, D, dt, method, fast_modes, prewarp, warn):
    from scipy.signal import cont2discrete

    nyquist = math.pi / dt
    n0 = A.shape[0]
    if n0 and fast_modes == "residualize":
        A, B, C, D = _residualize(A, B, C, D, nyquist)
    elif n0 and warn:
        fastest = float(np.max(np.abs(np.linalg.eigvals(A))))
        if fastest > nyquist:
            warnings.warn(f"the controller has a pole at {fastest:.4g} rad/s, above the "
                          f"Nyquist frequency pi/dt = {nyquist:.4g} rad/s of dt = {dt:.4g}"
                          " s; the sampled loop will differ from the design there (use "
                          f"dt < {math.pi / fastest:.3g} s or fast_modes='residualize')",
                          CasbeamWarning, stacklevel=4)
    if A.shape[0]:
        # prewarped Tustin = Tustin at the sample time that maps w0 onto itself
        T = dt if prewarp is None else 2.0 * math.tan(prewarp * dt / 2.0) / prewarp
        Ad, Bd, Cd, Dd, _dt_out = cont2discrete((A, B, C, D), T,
                                                method="zoh" if method == "zoh" else "bilinear")
    else:  # a static gain is the same at any sample time
        Ad, Bd, Cd, Dd = A, B, C, D
    return DiscreteController(Ad, Bd, Cd, Dd, dt, method, n0 - A.shape[0], prewarp)


def _plant_channel(plant):
    """``(A, B, C, D)`` of the plant's control channel ``u -> y`` (continuous)."""
    if hasattr(plant, "full_order") and hasattr(plant, "n_disturbances"):
        F = plant.full_order()
        A, B, C, D = (np.asarray(m, dtype=float) for m in F.abcd)
        nw = F.n_disturbances
        return A, B[:, nw:], C[-1:], D[-1:, nw:]
    if getattr(plant, "dt", 0) not in (0, None):
        raise ValueError("plant must be continuous-time (it is ZOH-discretised here)")
    try:
        return _abcd(plant)
    except TypeError:
        raise TypeError(f"plant must be a BeamPlant or an LTI system u -> y, got "
                        f"{type(plant).__name__}") from None


def _plant_zoh(plant, dt, Kd):
    from scipy.signal import cont2discrete

    A, B, C, D = _plant_channel(plant)
    if B.shape[1] != Kd.D.shape[0] or C.shape[0] != Kd.D.shape[1]:
        raise ValueError(f"plant has {B.shape[1]} inputs and {C.shape[0]} outputs; the "
                         f"controller needs {Kd.D.shape[0]} and {Kd.D.shape[1]}")
    if not A.size:
        return A, B, C, D
    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C, D), dt, method="zoh")
    return Ad, Bd, Cd, Dd


def _sampled_loop(plant_d, K):
    """State matrix of the sampled closed loop: discrete plant ``x+ = Ad x + Bd u``,
    ``y = Cd x + Dd u`` and discrete controller ``u = K y`` (same sample time, no
    computation delay: ``u[k]`` uses ``y[k]``, as ZOH-discretised with the plant).

    Parameters
    ----------
    plant_d : (Ad, Bd, Cd, Dd)
        Discrete plant ``u -> y``.
    K : DiscreteController or (Ak, Bk, Ck, Dk)

    Returns
    -------
    ndarray
        ``[[Ad + Bd E Dk Cd, Bd E Ck], [Bk (Cd + Dd E Dk Cd), Ak + Bk Dd E Ck]]`` with
        ``E = (I - Dk Dd)^-1``; stable iff its spectral radius is < 1.
    """
    Ad, Bd, Cd, Dd = (np.atleast_2d(np.asarray(m, dtype=float)) for m in plant_d)
    mats = (K.A, K.B, K.C, K.D) if hasattr(K, "A") else K
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(m, dtype=float)) for m in mats)
    n, nk = Ad.shape[0], Ak.shape[0]
    Bd, Cd = Bd.reshape(n, -1), Cd.reshape(-1, n)
    Bk, Ck = Bk.reshape(nk, Cd.shape[0]), Ck.reshape(Bd.shape[1], nk)
    E = np.linalg.inv(np.eye(Dk.shape[0]) - Dk @ Dd)
    return np.block([[Ad + Bd @ E @ Dk @ Cd, Bd @ E @ Ck],
                     [Bk @ (Cd + Dd @ E @ Dk @ Cd), Ak + Bk @ Dd @ E @ Ck]])


def _radius(M) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(M)))) if M.size else 0.0


def _crossover(plant, K):
    """Highest gain-crossover frequency [rad/s] of the continuous loop ``|P K| = 1`` (largest
    singular value), None if the loop gain never crosses 1 on 1e-2..1e6 rad/s."""
    A, B, C, D = _plant_channel(plant)
    w = np.geomspace(1e-2, 1e6, 800)
    P = _freq(A, B, C, D, 1j * w)
    Kr = _freq(*K, 1j * w)
    g = np.linalg.svd(P @ Kr, compute_uv=False)[:, 0]
    up = np.flatnonzero((g[:-1] - 1.0) * (g[1:] - 1.0) <= 0)
    if not up.size:
        return None
    i = int(up[-1])
    lg0, lg1 = np.log(g[i]), np.log(g[i + 1])
    f = 0.0 if lg1 == lg0 else lg0 / (lg0 - lg1)
    return float(np.exp(np.log(w[i]) + f * (np.log(w[i + 1]) - np.log(w[i]))))
