"""H-infinity analysis and synthesis (under construction)."""
__all__ = []
