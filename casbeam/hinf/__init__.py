"""H-infinity analysis and synthesis: norm, Riccati and LMI synthesis, weights, generalized plants."""

from ._common import HinfResult
from .norm import hinfnorm
from .riccati import hinfsyn_riccati

__all__ = ["HinfResult", "hinfnorm", "hinfsyn_riccati"]
