"""Validation of the collocation options of :func:`solve_elastica` (once per option set).

A warm re-solve (a sweep's or a study's next point) passes the same options every time:
each set is validated once and the validated dict is shared, read only.
"""

from __future__ import annotations

from numbers import Integral

import numpy as np

from .. import _validate as _v
from ._path import BRANCH_OPTIONS

_DEFAULTS = dict(n_intervals=8, degree=5, scheme="legendre", grading=1.6, solver="newton",
                 tol=1e-10, max_iter=30, continuation="auto", max_jump=0.5, adaptive=True,
                 tol_position=None, max_intervals=128, check_stability=True, branch="auto")
#: largest mesh (measured at the maximum, 256 x 5 on the paper's rod: about 6 s and 0.5 GB,
#: tip within 1e-15 m of a degree-8 reference); the energy Hessian of the stability check is
#: dense in the N d collocation angles, so N d is capped too (1024 intervals needed 6 GiB)
_MAX_INTERVALS = 256
_MAX_ANGLES = 1280


def _int_option(o, name, low, high):
    v = o[name]
    if isinstance(v, bool) or not isinstance(v, Integral):
        raise TypeError(f"{name} must be an integer in [{low}, {high}], got "
                        f"{type(v).__name__} {v!r}")
    if not low <= v <= high:
        raise ValueError(f"{name} = {v!r} is out of range (allowed: integers in [{low}, {high}])")
    return int(v)


def _bool_option(o, name):
    if not isinstance(o[name], (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {type(o[name]).__name__} "
                        f"{o[name]!r}")
    return bool(o[name])


_VALIDATED: dict = {}


def collocation_options(options: dict, length: float) -> dict:
    """The validated collocation options of :func:`solve_elastica` (internal).

    Parameters
    ----------
    options : dict
        Collocation keywords (see :func:`solve_elastica`); missing ones take the defaults.
    length : float
        Rod length [m] (the default ``tol_position`` is ``1e-8 * length``).

    Returns
    -------
    dict
        Every option, validated; a new dict, the caller's to change.

    Raises
    ------
    TypeError, ValueError
        An unknown keyword, or a value of the wrong type or out of range (the message
        names the option and the allowed values).

    Examples
    --------
    >>> from casbeam.elastica._options import collocation_options
    >>> o = collocation_options({"degree": 4}, 2.0)
    >>> o["degree"], o["tol_position"]
    (4, 2e-08)
    """
    return dict(_options(options, length))


def _options(options, length):
    # the warm-start hot path (sweeps, studies): each option set is validated once, and the
    # validated dict is shared (read only: the solver never writes to it)
    if not options:
        o = _VALIDATED.get(length)        # the common call: no options (no sort, no tuple)
        if o is not None:
            return o
        key = length
    else:
        try:
            key = (length, tuple(sorted(options.items())))
            hash(key)
        except TypeError:
            return _collocation_options(options, length)
        o = _VALIDATED.get(key)
        if o is not None:
            return o
    o = _collocation_options(options, length)
    if len(_VALIDATED) > 256:
        _VALIDATED.clear()
    _VALIDATED[key] = o
    return o


def _collocation_options(options, length):
    unknown = sorted(set(options) - set(_DEFAULTS))
    if unknown:
        raise TypeError(f"solve_elastica() got an unexpected keyword argument {unknown[0]!r} "
                        f"(keywords: beam, cable, tip_mass, tip_force, tip_moment, gravity, "
                        f"method, initial; collocation options: {sorted(_DEFAULTS)})")
    o = {**_DEFAULTS, **options}
    o["n_intervals"] = _int_option(o, "n_intervals", 1, _MAX_INTERVALS)
    o["degree"] = _int_option(o, "degree", 1, 12)
    o["max_iter"] = _int_option(o, "max_iter", 1, 1000)
    o["max_intervals"] = _int_option(o, "max_intervals", 1, _MAX_INTERVALS)
    if o["n_intervals"] * o["degree"] > _MAX_ANGLES:
        raise ValueError(f"n_intervals * degree = {o['n_intervals']} * {o['degree']} = "
                         f"{o['n_intervals'] * o['degree']} is out of range (allowed: at most "
                         f"{_MAX_ANGLES}: the stability check's energy Hessian is dense in "
                         "these collocation angles); lower n_intervals or degree")
    # the adaptive budget stays within the same cap
    o["max_intervals"] = min(o["max_intervals"], max(o["n_intervals"], _MAX_ANGLES // o["degree"]))
    if o["scheme"] not in ("legendre", "radau"):
        raise ValueError(f"scheme must be 'legendre' or 'radau', got {o['scheme']!r}")
    if o["solver"] not in ("newton", "fast_newton", "kinsol"):
        raise ValueError(f"solver must be 'newton', 'fast_newton' or 'kinsol', got {o['solver']!r}")
    if o["continuation"] not in ("auto", "always", "never"):
        raise ValueError(f"continuation must be 'auto', 'always' or 'never', got {o['continuation']!r}")
    o["grading"] = _v.real_scalar("grading", o["grading"], low=1.0, high=4.0)
    # the residual is nondimensional: 1e-4 is already a loose solve, 0 is unreachable
    o["tol"] = _v.real_scalar("tol", o["tol"], low=0.0, low_open=True, high=1e-4)
    o["max_jump"] = _v.real_scalar("max_jump", o["max_jump"], low=0.0, low_open=True, high=10.0)
    if o["branch"] not in BRANCH_OPTIONS:
        raise ValueError(f"branch must be one of {BRANCH_OPTIONS}, got {o['branch']!r}")
    o["adaptive"] = _bool_option(o, "adaptive")
    o["check_stability"] = _bool_option(o, "check_stability")
    if o["tol_position"] is None:
        o["tol_position"] = 1e-8 * length
    o["tol_position"] = _v.real_scalar("tol_position", o["tol_position"], low=0.0,
                                       low_open=True, high=1e-2 * length,
                                       allowed=f"(0, {1e-2 * length:g}] m (1e-2 L)")
    return o
