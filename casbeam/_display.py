"""Short text and HTML summaries of result objects (one-line ``repr``, Jupyter tables).

A result class lists what matters in ``_summary()``, a list of ``(label, value)`` pairs; the
mixin turns it into ``ClassName(label=value, ...)`` for ``repr`` and into a two-column table
for Jupyter's ``_repr_html_``.  Dataclasses that use it must say ``repr=False`` (otherwise the
generated ``__repr__`` of every array field wins).
"""

from __future__ import annotations

import html
from numbers import Integral, Real

import numpy as np


def fmt(value, digits: int = 4) -> str:
    """Compact text for a summary value (numbers rounded, arrays shortened)."""
    if value is None:
        return "None"
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, Integral):
        return str(int(value))
    if isinstance(value, Real):
        v = float(value)
        return f"{v:.{digits}g}"
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple, np.ndarray)):
        a = np.asarray(value)
        if a.dtype.kind in "fiub" and a.ndim <= 1:
            items = [fmt(x, digits) for x in a.ravel()[:6]]
            more = ", ..." if a.size > 6 else ""
            return "[" + ", ".join(items) + more + "]"
        if a.ndim >= 2:
            return f"array{a.shape}"
        return "[" + ", ".join(fmt(x, digits) for x in list(value)[:6]) + \
            (", ..." if len(value) > 6 else "") + "]"
    return type(value).__name__


class SummaryMixin:
    """``__repr__`` and ``_repr_html_`` from ``_summary()`` (see the module docstring)."""

    __slots__ = ()

    def _summary(self) -> list:  # pragma: no cover - every user overrides it
        return []

    def __repr__(self) -> str:
        body = ", ".join(f"{k}={fmt(v)}" for k, v in self._summary())
        return f"{type(self).__name__}({body})"

    def _repr_html_(self) -> str:
        rows = "".join(
            f"<tr><td style='text-align:left'>{html.escape(str(k))}</td>"
            f"<td style='text-align:left'>{html.escape(fmt(v, 6))}</td></tr>"
            for k, v in self._summary())
        return (f"<table><caption style='text-align:left'><b>{type(self).__name__}</b>"
                f"</caption>{rows}</table>")
