"""Plant components: damping models, the cable actuator and the sensor (specifications only).

Output names used throughout :mod:`casbeam.control`: tip displacements ``tip_x``, ``tip_y``,
``tip_z`` [m], the cable-line displacement ``cable`` [m] (positive towards the anchor) and
their velocities ``tip_vx`` ... ``cable_v`` [m/s].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate as _v

__all__ = [
    "Actuator",
    "ModalDamping",
    "RayleighDamping",
    "Sensor",
]


_COMPONENTS = ("ux", "uy", "uz", "rx", "ry", "rz")


_AXES = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]),
         "z": np.array([0.0, 0.0, 1.0])}


_OUT_OF_PLANE = ("uz", "rx", "ry")


_VELOCITY_OF = {"tip_vx": "tip_x", "tip_vy": "tip_y", "tip_vz": "tip_z", "cable_v": "cable"}


_OUTPUT_NAMES = ("tip_x", "tip_y", "tip_z", "cable",
                 "tip_vx", "tip_vy", "tip_vz", "cable_v")


@dataclass(frozen=True)
class RayleighDamping:
    """Proportional damping ``D = sigma M + tau K`` (paper, eq. 28).

    Parameters
    ----------
    sigma : float
        Mass coefficient [1/s], >= 0 (paper: 1e-5).
    tau : float
        Stiffness coefficient [s], >= 0 (paper: 1e-3).

    Notes
    -----
    Mode ``i`` gets the damping ratio ``zeta_i = sigma / (2 w_i) + tau w_i / 2``:
    with ``tau = 1e-3`` modes above 2000 rad/s are overdamped.

    Examples
    --------
    >>> round(float(RayleighDamping().ratio(36.2)), 5)
    0.0181
    """

    sigma: float = 1e-5
    tau: float = 1e-3

    def __post_init__(self):
        object.__setattr__(self, "sigma", _v.nonnegative("sigma", self.sigma))
        object.__setattr__(self, "tau", _v.nonnegative("tau", self.tau))

    def ratio(self, omega):
        """Damping ratio of a mode of natural frequency ``omega`` [rad/s]."""
        w = np.asarray(omega, dtype=float)
        return self.sigma / (2.0 * w) + self.tau * w / 2.0


@dataclass(frozen=True, eq=False)
class ModalDamping:
    """Per-mode viscous damping ratios ``zeta_i`` (dimensionless, >= 0).

    ``zeta`` is one number for every mode, or one per mode (lowest first; modes
    beyond the array get its last value).  The full-order damping matrix is
    ``D = M Phi diag(2 zeta_i w_i) Phi^T M`` with mass-normalised ``Phi``.

    Examples
    --------
    >>> ModalDamping(0.02).zeta
    array([0.02])
    """

    zeta: np.ndarray | float = 0.01

    def __post_init__(self):
        z = np.atleast_1d(_v.finite_array("zeta", self.zeta))
        if z.ndim != 1 or z.size == 0 or np.any(z < 0):
            raise ValueError(f"zeta must be a non-empty 1-D array of ratios >= 0, got {self.zeta!r}")
        object.__setattr__(self, "zeta", z)

    def ratios(self, n: int) -> np.ndarray:
        z = self.zeta
        return np.concatenate([z[:n], np.full(max(0, n - z.size), z[-1])])


@dataclass(frozen=True)
class Actuator:
    """Servo motor in torque mode pulling the cable over a pulley.

    Parameters
    ----------
    time_constant : float or None
        First-order lag ``T`` [s] between the command ``u`` and the cable force
        ``f_a`` (``T f_a' + f_a = u``), > 0; ``None`` for an ideal actuator.
    dead_zone : float
        Full width [N] of the servo's dead zone (commands with ``|u| <= width/2``
        give no force), >= 0.  Linear design ignores it; used by simulation.
    gain : float
        Static gain from command to cable force [N/N] (torque / pulley radius
        folded into one number), > 0.

    Examples
    --------
    >>> Actuator(time_constant=0.005).time_constant
    0.005
    """

    time_constant: float | None = None
    dead_zone: float = 0.0
    gain: float = 1.0

    def __post_init__(self):
        if self.time_constant is not None:
            object.__setattr__(self, "time_constant",
                               _v.positive("time_constant", self.time_constant))
        object.__setattr__(self, "dead_zone", _v.nonnegative("dead_zone", self.dead_zone))
        object.__setattr__(self, "gain", _v.positive("gain", self.gain))


@dataclass(frozen=True)
class Sensor:
    """The in-line cable sensor (or any other plant output used for feedback).

    Parameters
    ----------
    output : str
        Which physical output is measured (default ``"cable"``: tip motion along
        the cable line, positive towards the anchor) - one of ``tip_x``,
        ``tip_y``, ``tip_z``, ``cable`` or their velocity versions.
    gain : float
        Sensor gain [V/m or 1], nonzero.  The sensor signal is ``gain * output``.
    noise_rms : float
        RMS of additive measurement noise in sensor units, >= 0 (simulation only).

    Examples
    --------
    >>> from casbeam import Sensor
    >>> s = Sensor("tip_y", gain=100.0, noise_rms=1e-3)     # 100 V/m, 1 mV RMS noise
    >>> s.output, s.gain
    ('tip_y', 100.0)
    """

    output: str = "cable"
    gain: float = 1.0
    noise_rms: float = 0.0

    def __post_init__(self):
        if self.output not in _OUTPUT_NAMES:
            raise ValueError(f"sensor output must be one of {_OUTPUT_NAMES}, got {self.output!r}")
        g = _v.real_scalar("gain", self.gain)
        if g == 0.0:
            raise ValueError("sensor gain must be nonzero, got 0.0")
        object.__setattr__(self, "gain", g)
        object.__setattr__(self, "noise_rms", _v.nonnegative("noise_rms", self.noise_rms))

