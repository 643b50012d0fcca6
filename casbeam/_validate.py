"""Input validation at the public boundary (private helpers)."""

from __future__ import annotations

import math
from numbers import Real

import numpy as np


def real_scalar(name: str, value, *, low=None, high=None, low_open=False, high_open=False,
                allowed: str | None = None) -> float:
    """Return ``value`` as a finite float, or raise naming ``name`` and the allowed range."""
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        if isinstance(value, np.ndarray) and value.shape == ():
            value = value.item()
        else:
            raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    v = float(value)
    # the range text is built only when raising: this check sits on hot paths (warm solves)
    if not math.isfinite(v):
        rng = allowed or _range_text(low, high, low_open, high_open)
        raise ValueError(f"{name} must be finite, got {v!r} (allowed: {rng})")
    if (low is not None and (v < low or (low_open and v == low))) or \
            (high is not None and (v > high or (high_open and v == high))):
        rng = allowed or _range_text(low, high, low_open, high_open)
        raise ValueError(f"{name} = {v!r} is out of range (allowed: {rng})")
    return v


def positive(name: str, value) -> float:
    return real_scalar(name, value, low=0.0, low_open=True)


def nonnegative(name: str, value) -> float:
    return real_scalar(name, value, low=0.0)


def finite_array(name: str, value, *, shape=None, ndim=None) -> np.ndarray:
    """Return a float copy of ``value``; check finiteness and (optionally) shape."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an array of real numbers, got {value!r}") from None
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-dimensional, got shape {arr.shape}")
    if shape is not None:
        if len(shape) != arr.ndim or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
            want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
            raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite numbers (no NaN/inf), got {value!r}")
    return arr


def _range_text(low, high, low_open, high_open) -> str:
    if low is None and high is None:
        return "any finite number"
    if high is None:
        return f"{'>' if low_open else '>='} {low}"
    if low is None:
        return f"{'<' if high_open else '<='} {high}"
    return f"{'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"
