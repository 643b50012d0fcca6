"""Beam geometry, material and loads: the inputs of every casbeam stage.

A :class:`TaperedBeam` is a circular rod whose diameter varies along the
arc length ``s`` (0 at the clamp, ``length`` at the free tip).  By default the
diameter tapers linearly from ``d_root`` to ``d_tip`` (paper, eq. 6); any other
profile (stepped, multi-taper, measured) can be given as a callable or as an
``(s, D)`` table.  Hollow tubes have a constant wall (``wall``), a linearly tapered inner
diameter (``d_inner_root``, ``d_inner_tip``) or a tabulated one (an ``(s, D, Di)`` table).
A :class:`Cable` pulls the tip towards a fixed anchor with a constant tension.

All quantities are SI: metres, newtons, pascals, kilograms.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import _validate as _v
from .errors import UnitsWarning

__all__ = ["TaperedBeam", "Cable", "MAX_PROFILE_POINTS", "unit_hints", "load_hints"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_MAX_LENGTH = 1.0e4          # m
_E_RANGE = (1.0e3, 1.0e15)   # Pa: soft gels to 1000 x diamond (scaled studies)
_MAX_RHO = 1.0e8             # kg/m^3 (osmium: 2.3e4; scaled studies go beyond)
_MAX_TENSION = 1.0e12        # N
_MAX_ANCHOR = 1.0e6          # m
#: largest profile table (points): the statics align a collocation interval with every
#: segment, and a mesh has at most 256 intervals (a 2001-point table hung the solver)
MAX_PROFILE_POINTS = 257


def unit_hints(length=None, d_root=None, d_tip=None, E=None, rho=None) -> dict:
    """Hints for beam values that are valid numbers but look like a wrong unit (SI expected).

    Parameters
    ----------
    length, d_root, d_tip : float, optional
        [m].
    E : float, optional
        [Pa].
    rho : float, optional
        [kg/m^3].

    Returns
    -------
    dict
        ``{field: message}``; each message says what is implausible and "did you mean ...?".
        The CLI prefixes them with the file and ``[beam]``; :class:`TaperedBeam` warns them as
        :class:`~casbeam.errors.UnitsWarning`.

    Examples
    --------
    >>> from casbeam.beam import unit_hints
    >>> unit_hints(E=40e3)["E"]
    'E = 40000 Pa is implausibly small for a rod (< 1e8 Pa); did you mean E = 4e+10 Pa (40000 MPa)?'
    """
    real = lambda v: isinstance(v, (int, float, np.floating, np.integer)) and \
        not isinstance(v, bool) and np.isfinite(v)  # noqa: E731
    out = {}
    if real(E) and 0 < E < 1e8:
        # a structural material below 0.1 GPa is rubber or a unit slip (GPa or MPa typed)
        if E < 1e3:
            mean = f"did you mean E = {E * 1e9:.3g} Pa ({E:g} GPa)?"
        elif E < 1e6:
            mean = f"did you mean E = {E * 1e6:.3g} Pa ({E:g} MPa)?"
        else:
            mean = "did you mean GPa or MPa? (E is in Pa: 70e9 for aluminium)"
        out["E"] = f"E = {E:g} Pa is implausibly small for a rod (< 1e8 Pa); {mean}"
    for key, d in (("d_root", d_root), ("d_tip", d_tip)):
        if real(d) and real(length) and length > 0 and (d > 0.5 or d > length / 10):
            # read as mm only when that gives a rod diameter (>= 0.1 mm); otherwise a stubby
            # column the slender-rod model does not describe
            mean = (f"did you mean {key} = {d / 1000:g} m ({d:g} mm)?" if d >= 0.1 else
                    "the model assumes a slender rod (diameters in m)")
            out[key] = (f"{key} = {d:g} m is larger than "
                        f"{'0.5 m' if d > 0.5 else f'L/10 = {length / 10:g} m'}, outside "
                        f"slender-rod theory; {mean}")
    if real(rho) and rho > 0 and not 100.0 <= rho <= 25000.0:
        guess, unit = (rho * 1000.0, "g/cm^3") if rho < 100.0 else (rho / 1000.0, "g/m^3")
        out["rho"] = (f"rho = {rho:g} kg/m^3 is outside the range of solids (100-25000 "
                      f"kg/m^3); did you mean rho = {guess:g} kg/m^3 ({rho:g} {unit})?")
    if real(length) and length > 50.0 and real(d_root) and d_root > 0 and \
            length / d_root > 1e4 and length / 1000 / d_root >= 10:
        out["length"] = (f"length = {length:g} m is {length / d_root:.3g} root diameters, "
                         f"thinner than a fishing line; did you mean length = "
                         f"{length / 1000:g} m ({length:g} mm)?")
    return out


def load_hints(beam, tip_mass=0.0, tension=0.0, gravity=9.81) -> dict:
    """Hints for loads that are valid but implausible next to the rod (a unit slip).

    A tip mass above 100 times the rod's mass (grams typed as kg), and a cable tension above
    1000 times both the rod's weight and its bending scale ``E I_root / L^2`` [N].

    Examples
    --------
    >>> from casbeam import paper
    >>> from casbeam.beam import load_hints
    >>> print(load_hints(paper.TABLE1_BEAM, tip_mass=30.0)["tip_mass"])   # doctest: +ELLIPSIS
    tip_mass = 30 kg is 6...x the rod's mass (0.0... kg); did you mean tip_mass = 0.03 kg (30 g)?
    """
    out = {}
    mass = beam.mass
    if tip_mass > 100.0 * mass:
        out["tip_mass"] = (f"tip_mass = {tip_mass:g} kg is {tip_mass / mass:.3g}x the rod's mass "
                           f"({mass:.3g} kg); did you mean tip_mass = {tip_mass / 1000:g} kg "
                           f"({tip_mass:g} g)?")
    EI_L2 = float(beam.EI(0.0)) / beam.length**2
    weight = mass * max(gravity, 9.81)
    if tension > 1000.0 * max(EI_L2, weight):
        out["tension"] = (f"tension = {tension:g} N is {tension / EI_L2:.3g} E I_root / L^2 "
                          f"({EI_L2:.3g} N) and {tension / weight:.3g}x the rod's weight: far "
                          f"beyond bending the rod; did you mean tension = {tension / 1000:g} N "
                          f"({tension:g} mN), or a unit slip in E or the diameters?")
    return out


def tube_d4(D, t):
    """``D^4 - (D - 2 t)^4`` [m^4] without cancellation for thin walls (any array type,
    complex included: the FE complex step goes through it)."""
    Di = D - 2.0 * t
    return (D * D + Di * Di) * (D + Di) * (2.0 * t)


def annulus_d4(D, Di):
    """``D^4 - Di^4`` [m^4] of outer/inner diameters [m], factored so that only the given
    ``D - Di`` carries the thin-wall cancellation (any array type, complex and CasADi too).

    Examples
    --------
    >>> from casbeam.beam import annulus_d4
    >>> annulus_d4(2.0, 1.0)
    15.0
    """
    return (D * D + Di * Di) * (D + Di) * (D - Di)


def annulus_d2(D, Di):
    """``D^2 - Di^2`` [m^2] of outer/inner diameters [m] (factored as :func:`annulus_d4`).

    Examples
    --------
    >>> from casbeam.beam import annulus_d2
    >>> annulus_d2(2.0, 1.0)
    3.0
    """
    return (D + Di) * (D - Di)


def _linear_square_integral(L, a, b, u):
    """``int_0^{u L} (a + (b - a) s / L)^2 ds`` [m^3] of a linear diameter (vectorised)."""
    dd = b - a
    return L * (a * a * u + a * dd * u**2 + dd * dd * u**3 / 3.0)


@dataclass(frozen=True, eq=False)
class TaperedBeam:
    """Circular rod, solid or a hollow tube, with a diameter profile along its arc length.

    Parameters
    ----------
    length : float
        Arc length ``L`` [m], in (0, 1e4].
    d_root, d_tip : float
        Diameter at the clamp (s = 0) and at the tip (s = L) [m], in (0, L].  With no
        ``profile`` the diameter is linear in between (paper, eq. 6).
    E : float
        Young's modulus [Pa], in [1e3, 1e15].
    rho : float
        Density [kg/m^3], in (0, 1e8].
    nu : float, optional
        Poisson's ratio, in (-1, 0.5]; sets the shear modulus ``G = E / (2 (1 + nu))``.
    profile : callable or (s, D) table, optional
        General diameter profile.  A callable maps arc length(s) [m] to
        diameter(s) [m] (vectorised); a table is a pair of equal-length arrays
        ``(s, D)`` with ``s`` non-decreasing from 0 to ``length`` and linear
        interpolation in between (repeat an ``s`` value to make a step), at most
        :data:`MAX_PROFILE_POINTS` (257) points.  A table ``(s, D, Di)`` also gives the
        inner diameter ``Di`` [m] of a tube at the same points.  When a
        profile is given, ``d_root`` and ``d_tip`` must match its end values;
        use :meth:`from_profile` to have them filled in.
    wall : float, optional
        Constant wall thickness ``t`` [m] of a hollow tube (fishing rod, mast, whip),
        ``0 < t <= D(s) / 2`` everywhere (``t = D/2`` is locally solid).  ``None`` (default):
        a solid rod.  The inner diameter is ``D - 2 t``; see :meth:`inner_diameter`.
    d_inner_root, d_inner_tip : float, optional
        Inner diameter [m] of a hollow tube at the clamp and at the tip, linear in between
        and independent of the outer profile (a tube drawn on a tapered mandrel), with
        ``0 <= Di(s) < D(s)`` everywhere.  Give both or neither; exclusive of ``wall`` and of
        a tabulated inner diameter.  A tabulated inner diameter is a third column of the
        profile table, ``profile=(s, D, Di)`` (linear in every segment as ``D``).

    Notes
    -----
    Section properties: ``A = pi D^2 / 4``, ``I = pi D^4 / 64`` (eq. 5) and the
    polar moment ``J = pi D^4 / 32`` (exact torsion constant of a solid circle).  For a
    tube (``wall = t``, inner diameter ``Di = D - 2 t``) the exact annulus values
    ``A = pi t (D - t)``, ``I = pi (D^4 - Di^4) / 64`` and ``J = 2 I`` (the exact torsion
    constant of a circular annulus); mass and rotary inertia follow as ``rho A``, ``rho I``.
    With an inner diameter profile ``Di(s)``: ``A = pi (D^2 - Di^2) / 4`` and the same I, J.

    Examples
    --------
    >>> from casbeam import TaperedBeam
    >>> rod = TaperedBeam(length=0.965, d_root=8.1e-3, d_tip=1.5e-3, E=35e9, rho=2150.0)
    >>> round(rod.diameter(0.965 / 2) * 1e3, 3)
    4.8

    A tube whose bore tapers from 6 mm to 1 mm (inner diameter at mid-length, [m]):

    >>> tube = rod.replace(d_inner_root=6e-3, d_inner_tip=1e-3)
    >>> round(tube.inner_diameter(0.965 / 2) * 1e3, 3)
    3.5
    """

    length: float
    d_root: float
    d_tip: float
    E: float
    rho: float
    nu: float = 0.3
    profile: Callable | tuple | None = field(default=None, repr=False)
    wall: float | None = None
    d_inner_root: float | None = None
    d_inner_tip: float | None = None
    _table: tuple | None = field(default=None, init=False, repr=False)
    #: ``(s, Di)`` of a tabulated inner diameter (third profile column), else None
    _inner_table: tuple | None = field(default=None, init=False, repr=False)

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        # Ranges wide enough for any physical rod (a 10 km tether, a gel, osmium) but
        # finite: 1e300 m or 1e-300 Pa would otherwise overflow the solvers' scaling.
        set_("length", _v.real_scalar("length", self.length, low=0.0, low_open=True,
                                      high=_MAX_LENGTH))
        L = self.length
        set_("d_root", _v.real_scalar("d_root", self.d_root, low=0.0, low_open=True, high=L))
        set_("d_tip", _v.real_scalar("d_tip", self.d_tip, low=0.0, low_open=True, high=L))
        try:
            set_("E", _v.real_scalar("E", self.E, low=_E_RANGE[0], high=_E_RANGE[1]))
        except ValueError as exc:
            hint = unit_hints(E=self.E).get("E")      # e.g. E = 35 (GPa typed)
            if hint is None:
                raise
            raise ValueError(f"{exc}; {hint.split('; ')[-1]}") from None
        set_("rho", _v.real_scalar("rho", self.rho, low=0.0, low_open=True, high=_MAX_RHO))
        set_("nu", _v.real_scalar("nu", self.nu, low=-1.0, high=0.5, low_open=True))
        for msg in unit_hints(L, self.d_root, self.d_tip, self.E, self.rho).values():
            warnings.warn(msg, UnitsWarning, stacklevel=4)
        if self.wall is not None:
            set_("wall", _v.real_scalar("wall", self.wall, low=0.0, low_open=True, high=L))
        self._init_inner()
        prof = self.profile
        if prof is None:
            self._check_wall(min(self.d_root, self.d_tip))
            self._check_inner(np.array([0.0, L]), np.array([self.d_root, self.d_tip]))
            return
        if callable(prof):
            probe = np.asarray(prof(np.linspace(0.0, self.length, 257)), dtype=float)
            if probe.shape != (257,):
                raise ValueError("profile callable must map an array of s to an array of "
                                 f"diameters of the same shape, got shape {probe.shape}")
            if not np.all(np.isfinite(probe)) or np.any(probe <= 0):
                raise ValueError("profile must give finite diameters > 0 on [0, length]")
            ends = probe[0], probe[-1]
            self._check_wall(float(probe.min()))
            # a callable is checked on its probe grid (the finest a general function allows)
            self._check_inner(np.linspace(0.0, self.length, 257), probe)
        else:
            if not isinstance(prof, (tuple, list)) or len(prof) not in (2, 3):
                raise TypeError("profile must be a callable, an (s, D) pair or an (s, D, Di) "
                                "triple of arrays")
            s_tab = _v.finite_array("profile s", prof[0], ndim=1)
            d_tab = _v.finite_array("profile D", prof[1], ndim=1)
            if s_tab.shape != d_tab.shape or s_tab.size < 2:
                raise ValueError("profile s and D must have the same length >= 2, got "
                                 f"{s_tab.size} and {d_tab.size}")
            if s_tab.size > MAX_PROFILE_POINTS:
                raise ValueError(f"profile table has {s_tab.size} points, out of range "
                                 f"(allowed: 2..{MAX_PROFILE_POINTS}: the statics put a "
                                 "collocation interval on every segment); resample the table, "
                                 "or pass a smooth callable (e.g. a scipy interpolator)")
            if np.any(np.diff(s_tab) < 0):
                raise ValueError("profile s must be non-decreasing")
            if abs(s_tab[0]) > 1e-12 * self.length or abs(s_tab[-1] - self.length) > 1e-9 * self.length:
                raise ValueError(f"profile s must run from 0 to length={self.length}, got "
                                 f"[{s_tab[0]}, {s_tab[-1]}]")
            if np.any(d_tab <= 0):
                raise ValueError("profile D must be > 0 everywhere")
            s_tab[0], s_tab[-1] = 0.0, self.length
            set_("_table", (s_tab, d_tab))
            ends = d_tab[0], d_tab[-1]
            self._check_wall(float(d_tab.min()))
            if len(prof) == 3:
                self._init_inner_table(s_tab, d_tab, prof[2])
            # D - Di is piecewise linear between the table points: checking them is exact
            self._check_inner(s_tab, d_tab)
        for name, want, got in (("d_root", ends[0], self.d_root), ("d_tip", ends[1], self.d_tip)):
            if abs(want - got) > 1e-9 * max(want, got):
                raise ValueError(f"{name} = {got!r} does not match the profile's end diameter "
                                 f"{want!r}; use TaperedBeam.from_profile(...)")

    def _init_inner(self) -> None:
        """Validate ``d_inner_root``/``d_inner_tip`` (both or neither, not with ``wall``)."""
        di0, di1 = self.d_inner_root, self.d_inner_tip
        if di0 is None and di1 is None:
            return
        if di0 is None or di1 is None:
            given = "d_inner_root" if di1 is None else "d_inner_tip"
            raise ValueError(f"{given} needs its partner: give both d_inner_root and d_inner_tip "
                             "[m] (equal values for a constant bore)")
        if self.wall is not None:
            raise ValueError(f"wall = {self.wall!r} and d_inner_root/d_inner_tip both give the "
                             "inner diameter: use one of them")
        for k in ("d_inner_root", "d_inner_tip"):
            # no upper bound here: Di < D is checked with the outer profile (and a mm hint)
            object.__setattr__(self, k, _v.real_scalar(k, getattr(self, k), low=0.0,
                                                       allowed="0 <= Di < D [m]"))

    def _init_inner_table(self, s_tab, d_tab, di) -> None:
        di_tab = _v.finite_array("profile Di", di, ndim=1)
        if di_tab.shape != s_tab.shape:
            raise ValueError(f"profile Di must have as many points as s ({s_tab.size}), got "
                             f"{di_tab.size}")
        if self.wall is not None or self.d_inner_root is not None:
            raise ValueError("an (s, D, Di) profile gives the inner diameter: wall and "
                             "d_inner_root/d_inner_tip must then be None")
        if np.any(di_tab < 0):
            k = int(np.argmin(di_tab))
            raise ValueError(f"profile Di = {di_tab[k]!r} m at s = {s_tab[k]:g} m is out of "
                             "range (allowed: 0 <= Di < D)")
        object.__setattr__(self, "_inner_table", (s_tab, di_tab))

    def _check_inner(self, s_pts, d_pts) -> None:
        """Raise unless ``0 <= Di < D`` at the points (s_pts, D = d_pts) [m]."""
        if self.d_inner_root is None and self._inner_table is None:
            return
        if self._inner_table is not None:
            di = self._inner_table[1]
        else:
            u = s_pts / self.length
            di = self.d_inner_root + (self.d_inner_tip - self.d_inner_root) * u
        bad = np.flatnonzero(di >= d_pts)
        if bad.size == 0:
            return
        k = int(bad[np.argmax(di[bad] - d_pts[bad])])      # the worst point
        if self._inner_table is not None:
            name, val = "profile Di", float(di[k])
        else:   # name the end of the linear bore nearest the worst point
            name = "d_inner_root" if s_pts[k] < 0.5 * self.length else "d_inner_tip"
            val = float(getattr(self, name))
        # a bore wider than the rod that fits once read as mm is a unit slip
        hint = (f"; did you mean {name} = {val / 1000:g} m ({val:g} mm)?"
                if val > float(np.max(d_pts)) and np.all(di / 1000 < d_pts) else "")
        raise ValueError(f"{name} = {val!r} m gives an inner diameter {di[k]:g} m >= the outer "
                         f"diameter {d_pts[k]:g} m at s = {s_pts[k]:g} m: a tube needs "
                         f"0 <= Di < D everywhere{hint}")

    def _check_wall(self, d_min: float) -> None:
        t = self.wall
        if t is None or t <= 0.5 * d_min * (1 + 1e-12):
            return
        hint = (f"; did you mean wall = {t / 1000:g} m ({t:g} mm)?"
                if t / 1000 <= 0.5 * d_min else "")
        raise ValueError(f"wall = {t!r} m is thicker than half the smallest outer diameter "
                         f"({d_min:g} m): a tube needs 0 < wall <= D/2 everywhere{hint}")

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_profile(cls, length: float, profile, E: float, rho: float, nu: float = 0.3,
                     wall: float | None = None, d_inner_root: float | None = None,
                     d_inner_tip: float | None = None) -> "TaperedBeam":
        """Beam with a general diameter profile [m], ``d_root``/``d_tip`` read from it.

        Parameters
        ----------
        length, E, rho, nu, wall, d_inner_root, d_inner_tip
            As for :class:`TaperedBeam` (SI units).
        profile : callable, (s, D) or (s, D, Di) table
            Outer diameter ``D(s)`` [m]; a third table column is the inner diameter [m].

        Examples
        --------
        >>> from casbeam import TaperedBeam
        >>> tube = TaperedBeam.from_profile(1.0, ([0, 0.5, 1.0], [0.02, 0.015, 0.01],
        ...                                       [0.016, 0.012, 0.0]), 70e9, 2700.0)
        >>> tube.is_tube, round(tube.inner_diameter(0.25) * 1e3, 3)
        (True, 14.0)
        """
        length = _v.positive("length", length)
        if callable(profile):
            d0, d1 = (float(v) for v in np.asarray(profile(np.array([0.0, length])), float))
        else:
            if not isinstance(profile, (tuple, list)) or len(profile) not in (2, 3):
                raise TypeError("profile must be a callable, an (s, D) pair or an (s, D, Di) "
                                "triple of arrays")
            d_tab = _v.finite_array("profile D", profile[1], ndim=1)
            if d_tab.size < 2:
                raise ValueError("profile needs at least two points")
            d0, d1 = d_tab[0], d_tab[-1]
        return cls(length, d0, d1, E, rho, nu, profile=profile, wall=wall,
                   d_inner_root=d_inner_root, d_inner_tip=d_inner_tip)

    def replace(self, **changes) -> "TaperedBeam":
        """Copy with some fields changed (validated again)."""
        if self.profile is not None and ({"d_root", "d_tip"} & set(changes)):
            raise ValueError("d_root/d_tip cannot be changed on a beam with a general profile")
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------------ geometry
    @property
    def is_linear_taper(self) -> bool:
        """True when the diameter is the linear taper of eq. 6 (no general profile)."""
        return self.profile is None

    @property
    def is_tube(self) -> bool:
        """True for a hollow tube (``wall``, ``d_inner_root``/``d_inner_tip`` or an
        ``(s, D, Di)`` profile table given)."""
        return self._hollow != "solid"

    @property
    def _hollow(self) -> str:
        """How the bore is given: "solid", "wall" (constant wall), "inner" (linear inner
        taper, its diameters are parameters) or "inner-table" (tabulated, numeric only)."""
        if self.wall is not None:
            return "wall"
        if self.d_inner_root is not None:
            return "inner"
        return "solid" if self._inner_table is None else "inner-table"

    @property
    def G(self) -> float:
        """Shear modulus ``E / (2 (1 + nu))`` [Pa]."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def breakpoints(self) -> np.ndarray:
        """Arc lengths [m] where the profile may have a kink or a step (always includes 0, L)."""
        if self._table is None:
            return np.array([0.0, self.length])
        return np.unique(self._table[0])

    def diameter(self, s) -> np.ndarray | float:
        """Diameter ``D(s)`` [m] at arc length(s) ``s`` [m] (vectorised).

        ``s`` must be finite and lie in ``[0, length]`` (a relative round-off of 1e-9 is
        accepted); outside the rod the linear taper would extrapolate to a zero or negative
        diameter, so a ValueError is raised instead.
        """
        s_arr = np.asarray(s, dtype=float)
        self._check_s(s_arr)
        if self.profile is None:
            d = self.d_root + (self.d_tip - self.d_root) * (s_arr / self.length)
        elif self._table is not None:
            d = np.interp(s_arr, *self._table)
        else:
            d = np.asarray(self.profile(s_arr), dtype=float).reshape(s_arr.shape)
        return d if d.ndim else float(d)

    def _check_s(self, s_arr: np.ndarray) -> None:
        # one min/max pass: cheap next to the interpolation, and NaN fails both comparisons
        if s_arr.ndim == 0:  # scalar fast path: ODE right-hand sides call this per step
            lo = hi = float(s_arr)
        elif s_arr.size == 0:
            return
        else:
            lo, hi = float(s_arr.min()), float(s_arr.max())
        tol = 1e-9 * self.length
        if not (lo >= -tol and hi <= self.length + tol):
            raise ValueError(f"s must be finite and lie in [0, length={self.length}] m, got "
                             f"values in [{lo!r}, {hi!r}]")

    def inner_diameter(self, s):
        """Inner diameter ``Di(s)`` [m] at arc length(s) ``s`` [m]: ``D - 2 wall``, the
        linear ``d_inner_root .. d_inner_tip`` or the table's ``Di``; 0 for a solid rod."""
        kind = self._hollow
        if kind in ("solid", "wall"):
            d = np.asarray(self.diameter(s))
            out = np.zeros_like(d) if kind == "solid" else d - 2.0 * self.wall
        else:
            s_arr = np.asarray(s, dtype=float)
            self._check_s(s_arr)
            if kind == "inner":
                di0 = self.d_inner_root
                out = di0 + (self.d_inner_tip - di0) * (s_arr / self.length)
            else:
                out = np.interp(s_arr, *self._inner_table)
        return out if out.ndim else float(out)

    def area(self, s):
        """Cross-section area ``pi D^2 / 4`` [m^2] (tube: ``pi t (D - t)`` or
        ``pi (D^2 - Di^2) / 4``)."""
        if self.wall is not None:
            return np.pi * self.wall * (np.asarray(self.diameter(s)) - self.wall)
        if self.is_tube:
            return np.pi / 4.0 * annulus_d2(np.asarray(self.diameter(s)),
                                            np.asarray(self.inner_diameter(s)))
        return np.pi * np.asarray(self.diameter(s)) ** 2 / 4.0

    def inertia(self, s):
        """Second moment of area ``pi D^4 / 64`` [m^4] (eq. 5; tube: ``pi (D^4 - Di^4) / 64``)."""
        if self.wall is not None:
            return np.pi / 64.0 * tube_d4(np.asarray(self.diameter(s)), self.wall)
        if self.is_tube:
            return np.pi / 64.0 * annulus_d4(np.asarray(self.diameter(s)),
                                             np.asarray(self.inner_diameter(s)))
        return np.pi * np.asarray(self.diameter(s)) ** 4 / 64.0

    def polar(self, s):
        """Polar moment / torsion constant ``pi D^4 / 32`` [m^4] (tube: ``2 I``, exact)."""
        if self.is_tube:
            return 2.0 * self.inertia(s)
        return np.pi * np.asarray(self.diameter(s)) ** 4 / 32.0

    def EA(self, s):
        """Axial stiffness [N]."""
        return self.E * self.area(s)

    def EI(self, s):
        """Bending stiffness [N m^2]."""
        return self.E * self.inertia(s)

    def GJ(self, s):
        """Torsional stiffness [N m^2]."""
        return self.G * self.polar(s)

    def mass_per_length(self, s):
        """Linear density ``rho A(s)`` [kg/m]."""
        return self.rho * self.area(s)

    def area_integral(self, s) -> np.ndarray | float:
        """Integral of ``A`` from 0 to ``s`` [m^3] (exact for tables and the linear taper).

        ``s`` in ``[0, length]`` [m], as for :meth:`diameter`.
        """
        s_arr = np.asarray(s, dtype=float)
        self._check_s(s_arr)
        s_arr = np.atleast_1d(s_arr)
        exact = self.profile is None or self._table is not None
        if self.wall is not None and exact:
            # tube: pi t (int_0^s D - t s), int D exact (linear in every segment)
            out = np.pi * self.wall * (self._diameter_integral(s_arr) - self.wall * s_arr)
        elif exact:
            # solid outer disc minus the bore (both exact: linear in every segment)
            out = self._outer_area_integral(s_arr) - self._inner_area_integral(s_arr)
        else:  # smooth callable: composite Gauss on a fine grid
            nodes = np.linspace(0.0, self.length, 129)
            out = np.array([self._integrate_area(nodes, si) for si in s_arr])
        return out.reshape(np.shape(s)) if np.ndim(s) else float(out[0])

    def _diameter_integral(self, s_arr):
        """``int_0^s D`` [m^2]: exact for the linear taper and tables, composite Gauss on a
        fine grid for a callable (as :meth:`area_integral`); vectorised."""
        s_arr = np.atleast_1d(np.asarray(s_arr, dtype=float))
        if self.profile is not None and self._table is None:
            nodes = np.linspace(0.0, self.length, 129)
            return np.array([self._integrate_area(nodes, si, self.diameter) for si in s_arr])
        if self.profile is None:
            L, d0, dd = self.length, self.d_root, self.d_tip - self.d_root
            u = s_arr / L
            return L * (d0 * u + dd * u**2 / 2.0)
        st, dt = self._table
        h = np.diff(st)
        cum = np.concatenate([[0.0], np.cumsum(h * (dt[:-1] + dt[1:]) / 2.0)])
        k = np.clip(np.searchsorted(st, s_arr, side="right") - 1, 0, len(h) - 1)
        x = np.clip(s_arr - st[k], 0.0, None)
        slope = np.divide(dt[k + 1] - dt[k], h[k], out=np.zeros_like(x), where=h[k] > 0)
        return cum[k] + dt[k] * x + slope * x**2 / 2.0

    def _outer_area_integral(self, s_arr):
        """``int_0^s pi D^2 / 4`` [m^3] of the outer disc (linear taper or table: exact)."""
        if self.profile is None:   # the solid rod's expression, kept bit-identical
            d0, dd, L = self.d_root, self.d_tip - self.d_root, self.length
            u = s_arr / L
            return np.pi / 4.0 * L * (d0**2 * u + d0 * dd * u**2 + dd**2 * u**3 / 3.0)
        return self._table_area_integral(s_arr)

    def _inner_area_integral(self, s_arr):
        """``int_0^s pi Di^2 / 4`` [m^3] of the bore (0 for solid rods and walls), exact."""
        kind = self._hollow
        if kind == "inner":
            u = s_arr / self.length
            return np.pi / 4.0 * _linear_square_integral(self.length, self.d_inner_root,
                                                         self.d_inner_tip, u)
        if kind == "inner-table":
            return self._table_area_integral(s_arr, self._inner_table)
        return np.zeros_like(s_arr)

    def _table_area_integral(self, s_arr, table=None):
        """Exact ``int_0^s pi D^2 / 4`` of the piecewise-linear table, vectorised [m^3]."""
        st, dt = self._table if table is None else table
        h = np.diff(st)
        seg = np.pi / 4.0 * h * (dt[:-1] ** 2 + dt[:-1] * dt[1:] + dt[1:] ** 2) / 3.0
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        k = np.clip(np.searchsorted(st, s_arr, side="right") - 1, 0, len(h) - 1)
        x = np.clip(s_arr - st[k], 0.0, None)
        slope = np.divide(dt[k + 1] - dt[k], h[k], out=np.zeros_like(x), where=h[k] > 0)
        # int_0^x (D_k + slope u)^2 du
        part = dt[k] ** 2 * x + dt[k] * slope * x**2 + slope**2 * x**3 / 3.0
        return cum[k] + np.pi / 4.0 * part

    def _integrate_area(self, nodes, s_end, f=None):
        f = self.area if f is None else f
        total = 0.0
        for a, b in zip(nodes[:-1], nodes[1:]):
            if a >= s_end:
                break
            b = min(b, s_end)
            if b <= a:
                continue
            xs = 0.5 * (a + b) + 0.5 * (b - a) * _GL_X
            # evaluate strictly inside the segment so steps take the correct side
            total += 0.5 * (b - a) * float(_GL_W @ f(xs))
        return total

    @property
    def mass(self) -> float:
        """Total mass of the rod [kg]."""
        return self.rho * self.area_integral(self.length)


@dataclass(frozen=True)
class Cable:
    """Guy cable pulling the beam tip towards a fixed anchor with constant tension.

    Parameters
    ----------
    anchor : (float, float)
        Anchor point (x, y) [m] in the plane of the beam (clamp at the origin, x
        along the undeformed beam, y up), each coordinate within +-1e6 m.
    tension : float
        Constant cable tension ``P`` [N], in [0, 1e12] (the paper's hanging weights over a
        pulley).  The force on the tip is ``P`` times the unit vector from the tip
        to the anchor, so its direction depends on the unknown tip position
        (eq. 4, 11).
    stiffness : float, optional
        Axial stiffness of the cable line [N/m], >= 0, used by the finite-element
        stage as a spring between the tip and its grounding point (1 kN/m in the
        paper).

    Examples
    --------
    >>> from casbeam import Cable
    >>> Cable(anchor=(0.040, -0.233), tension=0.98, stiffness=1e3).tension
    0.98
    """

    anchor: tuple
    tension: float
    stiffness: float = 1.0e3

    def __post_init__(self):
        a = _v.finite_array("anchor", self.anchor, shape=(2,))
        if np.max(np.abs(a)) > _MAX_ANCHOR:
            raise ValueError(f"anchor = {tuple(a)} is out of range (allowed: each coordinate "
                             f"in [-{_MAX_ANCHOR:g}, {_MAX_ANCHOR:g}] m)")
        object.__setattr__(self, "anchor", (float(a[0]), float(a[1])))
        object.__setattr__(self, "tension", _v.real_scalar("tension", self.tension, low=0.0,
                                                           high=_MAX_TENSION))
        object.__setattr__(self, "stiffness", _v.real_scalar("stiffness", self.stiffness,
                                                             low=0.0, high=1.0e15))

    def replace(self, **changes) -> "Cable":
        """Copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)
